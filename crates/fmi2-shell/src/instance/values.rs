//! The value store as the front end reads and writes it: typed get and set by value
//! reference (settable by causality, variability and state), and the output derivatives.

use super::{Instance, ModelState::*, Status};
use crate::fmt::short;
use crate::model::Model;
use crate::vars::{Causality, VarInfo, VarKind, Variability, input_slot, lookup_in};

/// A tunable parameter's value outside its declared range, as the refusal names it.
fn outside_range(var: &VarInfo, val: f64) -> Option<String> {
    let outside =
        !val.is_finite() || var.min.is_some_and(|m| val < m) || var.max.is_some_and(|m| val > m);
    let b = |x: Option<f64>, inf: &str| x.map_or(inf.to_string(), short);
    outside.then(|| {
        format!(
            "parameter {} = {} is outside its valid range [{}, {}]; the value is not taken",
            var.name,
            short(val),
            b(var.min, "-inf"),
            b(var.max, "inf")
        )
    })
}

impl<M: Model> Instance<M> {
    /// Table index of the variable of access type `kind` with value reference `vr`; the
    /// error names `func`.
    pub(super) fn index_of(&self, func: &str, kind: VarKind, vr: u32) -> Result<usize, Status> {
        lookup_in(M::VARIABLES, kind, vr).ok_or_else(|| {
            self.error(&format!(
                "{func}: no {kind:?} variable has value reference {vr}"
            ))
        })
    }

    /// fmi2GetReal / GetInteger / GetBoolean: values of `vrs` into `out` (as f64).
    pub fn get(&mut self, func: &str, kind: VarKind, vrs: &[u32], out: &mut [f64]) -> Status {
        if let Err(s) = self.refresh_initial_values() {
            return s;
        }
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            match self.index_of(func, kind, *vr) {
                Ok(i) => *o = self.data.values.get(i),
                Err(s) => return s,
            }
        }
        Status::Ok
    }

    /// Checks one value of fmi2SetReal / SetInteger / SetBoolean without applying it: the
    /// table index of its variable, or the refusal (logged).
    fn check_set(&self, func: &str, kind: VarKind, vr: u32, val: f64) -> Result<usize, Status> {
        let state = self.data.state;
        let i = self.index_of(func, kind, vr)?;
        let var = &M::VARIABLES[i];
        let settable = match state {
            StepComplete => {
                var.causality == Causality::Input
                    || (var.causality == Causality::Parameter
                        && var.variability == Variability::Tunable)
            }
            _ => matches!(var.causality, Causality::Input | Causality::Parameter),
        };
        if !settable {
            return Err(self.error(&format!(
                "{func}: {} ({:?}, {:?}) cannot be set in state {state:?}",
                var.name, var.causality, var.variability
            )));
        }
        if state == StepComplete && var.causality == Causality::Parameter {
            // A tunable parameter between steps: taken only when valid (there is no
            // later check that could refuse it without ending the simulation).
            if let Some(why) = outside_range(var, val) {
                return Err(self.error(&format!("{func}: {why}")));
            }
        }
        if var.causality == Causality::Input {
            // A parameter's non-finite value is refused later with its range; an input must
            // be finite and inside what the model represents now.
            if var.kind == VarKind::Real && !val.is_finite() {
                return Err(self.error(&format!(
                    "{func}: input {} = {} is not finite",
                    var.name,
                    short(val)
                )));
            }
            if let Err(why) = M::check_input(i, val) {
                return Err(self.error(&format!("{func}: {why}; the inputs are left as they were")));
            }
        }
        Ok(i)
    }

    /// fmi2SetReal / SetInteger / SetBoolean. The whole call is checked before any value is
    /// taken: a refused value leaves every variable as it was. Changed inputs reach the
    /// simulation at once (between steps); if it cannot take them, every value is rolled
    /// back.
    pub fn set(&mut self, func: &str, kind: VarKind, vrs: &[u32], vals: &[f64]) -> Status {
        let mut checked = Vec::with_capacity(vrs.len());
        for (vr, val) in vrs.iter().zip(vals) {
            match self.check_set(func, kind, *vr, *val) {
                Ok(i) => checked.push((i, *val)),
                Err(s) => return s,
            }
        }
        let mut inputs_changed = false;
        let saved = self.save_inputs();
        for (i, val) in checked {
            if M::VARIABLES[i].causality == Causality::Input {
                let k = input_slot::<M>(i);
                let now = self.time();
                if self.input_now(i, k, now) == val && self.data.input_slope[k] == 0.0 {
                    // The same constant input again: nothing changes (results do not depend
                    // on whether the importer re-sets inputs every step).
                    continue;
                }
                self.data.input_set_at[k] = now;
                inputs_changed = true;
            }
            self.data.values.set(i, val);
        }
        self.init_dirty = true;
        if inputs_changed {
            return self.apply_or_roll_back(func, saved);
        }
        Status::Ok
    }

    /// fmi2GetRealOutputDerivatives: first derivatives of the Real outputs the model
    /// provides (`Model::output_derivative`), order 1 only.
    pub fn get_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> Status {
        const F: &str = "fmi2GetRealOutputDerivatives";
        let Some(sim) = self.data.sim.as_ref() else {
            return self.error(&format!("{F}: not initialized"));
        };
        for ((vr, order), o) in vrs.iter().zip(orders).zip(out.iter_mut()) {
            let i = match self.index_of(F, VarKind::Real, *vr) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if *order != 1 {
                return self.error(&format!(
                    "{F}: order {order} is not provided (maxOutputDerivativeOrder = 1)"
                ));
            }
            let Some(d) = M::output_derivative(sim, i) else {
                return self.error(&format!(
                    "{F}: {} is not a Real output; derivatives are provided for the Real outputs",
                    M::VARIABLES[i].name
                ));
            };
            *o = d;
            if !o.is_finite() {
                return self.error(&format!(
                    "{F}: the derivative of {} is not finite at t = {} s",
                    M::VARIABLES[i].name,
                    M::time(sim)
                ));
            }
        }
        Status::Ok
    }
}
