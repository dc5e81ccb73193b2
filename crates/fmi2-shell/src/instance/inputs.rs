//! The ramped inputs: each input's value at the time it was set and its slope
//! (fmi2SetRealInputDerivatives), handed to the simulation between steps, with the save and
//! rollback that leaves the inputs as they were when the simulation cannot take new ones.

use super::{Instance, ModelState::*, Status};
use crate::fmt::short;
use crate::model::{InputRamps, Model};
use crate::vars::{Causality, Values, VarKind, input_slot};

/// The inputs as they were before a call changed them.
pub(super) struct SavedInputs<M: Model> {
    values: Values<M>,
    slope: Vec<f64>,
    set_at: Vec<f64>,
}

impl<M: Model> Instance<M> {
    /// Value at time `now` of input variable `i` (slot `k`), with its ramp.
    pub(super) fn input_now(&self, i: usize, k: usize, now: f64) -> f64 {
        self.data.inputs().at(i, k, now)
    }

    /// The inputs now, for `apply_or_roll_back`.
    pub(super) fn save_inputs(&self) -> SavedInputs<M> {
        SavedInputs {
            values: self.data.values.clone(),
            slope: self.data.input_slope.clone(),
            set_at: self.data.input_set_at.clone(),
        }
    }

    /// Hands changed inputs to the simulation; if it cannot take them, restores `saved`
    /// (handed on again) and returns the error of `func`.
    pub(super) fn apply_or_roll_back(&mut self, func: &str, saved: SavedInputs<M>) -> Status {
        let Err(msg) = self.apply_inputs() else {
            return Status::Ok;
        };
        self.data.values = saved.values;
        self.data.input_slope = saved.slope;
        self.data.input_set_at = saved.set_at;
        self.apply_inputs().ok();
        self.error(&format!("{func}: {msg}; the inputs are left as they were"))
    }

    /// Between steps: hands the inputs to the simulation at once, so that the outputs that
    /// depend directly on them are up to date before the next step.
    fn apply_inputs(&mut self) -> Result<(), String> {
        if self.data.state != StepComplete {
            return Ok(());
        }
        let data = &mut self.data;
        if let Some(sim) = data.sim.as_mut() {
            let inputs = InputRamps::new(&data.values, &data.input_slope, &data.input_set_at);
            M::set_inputs(sim, inputs);
            Self::commit_outputs(sim, &mut data.values)?;
        }
        Ok(())
    }

    /// fmi2SetRealInputDerivatives: first derivatives of Real inputs (order 1 only); each
    /// input keeps its value at this instant and ramps on with the new slope. The whole call
    /// is checked before any slope is taken: a refused entry leaves every input as it was.
    pub fn set_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], vals: &[f64]) -> Status {
        const F: &str = "fmi2SetRealInputDerivatives";
        let mut checked = Vec::with_capacity(vrs.len());
        for ((vr, order), val) in vrs.iter().zip(orders).zip(vals) {
            let i = match self.index_of(F, VarKind::Real, *vr) {
                Ok(i) => i,
                Err(s) => return s,
            };
            let name = M::VARIABLES[i].name;
            if M::VARIABLES[i].causality != Causality::Input {
                return self.error(&format!("{F}: {name} is not an input"));
            }
            if *order != 1 {
                return self.error(&format!(
                    "{F}: order {order} for {name} is not supported (only 1: linear interpolation)"
                ));
            }
            if !val.is_finite() {
                return self.error(&format!(
                    "{F}: derivative {} of {name} is not finite",
                    short(*val)
                ));
            }
            checked.push((i, *val));
        }
        let now = self.time();
        let saved = self.save_inputs();
        for (i, val) in checked {
            let k = input_slot::<M>(i);
            let current = self.input_now(i, k, now);
            self.data.values.set(i, current);
            self.data.input_slope[k] = val;
            self.data.input_set_at[k] = now;
        }
        self.init_dirty = true;
        self.apply_or_roll_back(F, saved)
    }
}
