//! The checks of a restored snapshot, field by field: what no serialized state of this
//! build can hold is refused by name, whatever the bytes' checksum says.

use super::Snapshot;
use crate::fmt::short;
use crate::model::Model;
use crate::vars::{Causality, VarKind, input_count};

impl<M: Model> Snapshot<M> {
    /// Checks a restored snapshot: sizes, finite values, the parameters by the model's
    /// validation, times in order, the state machine state against the simulation, and the
    /// simulation's own consistency (`Model::check_restored`, which also re-attaches what the
    /// model does not serialize).
    pub fn check(&mut self) -> Result<(), String> {
        self.check_values()?;
        self.check_times_and_inputs()?;
        let state = self.state;
        match self.sim.as_mut() {
            None if state.needs_simulation() => {
                Err(format!("state {state:?} without a simulation"))
            }
            Some(_) if state.before_simulation() => {
                Err(format!("state {state:?} with a simulation"))
            }
            None => Ok(()),
            Some(sim) => {
                M::check_restored(&self.values, sim)?;
                let t = M::time(sim);
                if !(t.is_finite() && t >= self.start_time) {
                    return Err(format!(
                        "simulation time {} s is not finite and after the start time",
                        short(t)
                    ));
                }
                if let Some(stop) = self.stop_time
                    && t > stop + 1e-9 * stop.abs().max(1.0)
                {
                    return Err(format!(
                        "simulation time {} s is after the stop time {} s",
                        crate::fmt::exact(t),
                        crate::fmt::exact(stop)
                    ));
                }
                Ok(())
            }
        }
    }

    /// One value per variable, each a valid value of its type. Before initialization a
    /// parameter may hold any value (it is checked on entering initialization mode); after
    /// it, every value is finite and the parameters pass the model's validation.
    fn check_values(&self) -> Result<(), String> {
        let vars = M::VARIABLES;
        if self.values.0.len() != vars.len() {
            return Err(format!(
                "{} values for {} variables",
                self.values.0.len(),
                vars.len()
            ));
        }
        let initialized = self.sim.is_some();
        for (v, x) in vars.iter().zip(&self.values.0) {
            let ok = match v.kind {
                VarKind::Real => x.is_finite() || (!initialized && v.causality != Causality::Input),
                VarKind::Boolean => *x == 0.0 || *x == 1.0,
                VarKind::Integer | VarKind::Enumeration => x.fract() == 0.0 && x.abs() < 2.2e9,
            };
            if !ok {
                return Err(format!(
                    "variable {} = {} is not a valid {:?}",
                    v.name,
                    short(*x),
                    v.kind
                ));
            }
        }
        Ok(())
    }

    /// Start and stop time in order; one finite slope and set time per input.
    fn check_times_and_inputs(&self) -> Result<(), String> {
        if !self.start_time.is_finite() {
            return Err(format!(
                "start time {} s is not finite",
                short(self.start_time)
            ));
        }
        if let Some(stop) = self.stop_time
            && !(stop.is_finite() && stop >= self.start_time)
        {
            return Err(format!(
                "stop time {} s is not finite and after the start time",
                short(stop)
            ));
        }
        let n_in = input_count::<M>();
        if self.input_slope.len() != n_in || self.input_set_at.len() != n_in {
            return Err(format!(
                "{} input slopes and {} input times for {n_in} inputs",
                self.input_slope.len(),
                self.input_set_at.len()
            ));
        }
        let inputs = M::VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Input);
        for (k, var) in inputs.enumerate() {
            if !(self.input_slope[k].is_finite() && self.input_set_at[k].is_finite()) {
                return Err(format!("input {} has a non-finite slope or time", var.name));
            }
        }
        Ok(())
    }
}
