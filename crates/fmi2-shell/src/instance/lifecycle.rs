//! The life cycle of an instance: experiment setup, initialization mode, the steps,
//! terminate and reset, with the outputs written after each (never a non-finite one).

use super::{Instance, ModelState::*, Status};
use crate::fmt::short;
use crate::model::{InputRamps, Model};
use crate::snapshot::Snapshot;
use crate::vars::{Causality, Values};

impl<M: Model> Instance<M> {
    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Status {
        if !start.is_finite() || stop.is_some_and(|t| t.is_nan() || t < start) {
            return self.error(&format!(
                "fmi2SetupExperiment: startTime = {} must be finite and stopTime ({}) not before it",
                short(start),
                stop.map_or("none".to_string(), short)
            ));
        }
        self.data.start_time = start;
        self.data.stop_time = stop;
        Status::Ok
    }

    /// Writes the outputs and calculated parameters of `sim` into `values`, unless one of
    /// them is not finite: then nothing is written and the error names it.
    pub(super) fn commit_outputs(sim: &M::Sim, values: &mut Values<M>) -> Result<(), String> {
        let mut v = values.clone();
        M::write_outputs(sim, &mut v);
        for (var, x) in M::VARIABLES.iter().zip(&v.0) {
            if matches!(
                var.causality,
                Causality::Output | Causality::CalculatedParameter
            ) && !x.is_finite()
            {
                return Err(format!(
                    "{} would be {x} at t = {} s: the model cannot represent this state",
                    var.name,
                    short(M::time(sim))
                ));
            }
        }
        *values = v;
        Ok(())
    }

    /// fmi2EnterInitializationMode: checks the parameters.
    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(msg) = M::check_parameters(&self.data.values) {
            self.data.state = Error;
            return self.error(&format!("fmi2EnterInitializationMode: {msg}"));
        }
        self.data.state = InitializationMode;
        self.init_dirty = true;
        Status::Ok
    }

    fn build_simulation(&mut self) -> Result<M::Sim, String> {
        M::initialize(self.data.start_time, self.data.inputs())
    }

    /// Brings outputs and calculated parameters up to date in initialization mode.
    pub(super) fn refresh_initial_values(&mut self) -> Result<(), Status> {
        if self.data.state != InitializationMode || !self.init_dirty {
            return Ok(());
        }
        match self
            .build_simulation()
            .and_then(|sim| Self::commit_outputs(&sim, &mut self.data.values))
        {
            Ok(()) => {
                self.init_dirty = false;
                Ok(())
            }
            Err(msg) => Err(self.error(&format!("initialization: {msg}"))),
        }
    }

    /// fmi2ExitInitializationMode: builds the model's simulation and lets the model judge it
    /// (`Model::accept`).
    pub fn exit_initialization_mode(&mut self) -> Status {
        const F: &str = "fmi2ExitInitializationMode";
        let built = self.build_simulation().and_then(|sim| {
            Self::commit_outputs(&sim, &mut self.data.values)?;
            Ok(sim)
        });
        let sim = match built {
            Ok(sim) => sim,
            Err(msg) => {
                self.data.state = Error;
                return self.error(&format!("{F}: {msg}"));
            }
        };
        if let Some(msg) = M::initialized_message(&sim) {
            self.event(&msg);
        }
        match M::accept(&sim) {
            Err(why) => {
                self.data.state = Error;
                self.error(&format!("{F}: {why}"))
            }
            Ok(warning) => {
                self.data.sim = Some(sim);
                self.data.state = StepComplete;
                match warning {
                    Some(msg) => self.warning(&format!("{F}: {msg}")),
                    None => Status::Ok,
                }
            }
        }
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Status {
        if let Some(msg) = self.data.sim.as_ref().and_then(M::terminated_message) {
            self.event(&msg);
        }
        self.data.state = Terminated;
        Status::Ok
    }

    /// fmi2Reset: back to the start values, state Instantiated.
    pub fn reset(&mut self) -> Status {
        self.data = Snapshot::new();
        self.init_dirty = true;
        Status::Ok
    }

    /// The arguments of fmi2DoStep against the instance's time and stop time.
    fn check_step(&self, t: f64, h: f64, now: f64) -> Result<(), Status> {
        let (t, h, now) = (Num(t), Num(h), Num(now));
        if !t.0.is_finite() {
            return Err(self.error(&format!(
                "fmi2DoStep: currentCommunicationPoint = {t} s is not finite (the FMU is at {now} s)"
            )));
        }
        if !(h.0 > 0.0 && h.0.is_finite()) {
            return Err(self.error(&format!(
                "fmi2DoStep: communicationStepSize = {h} s must be finite and > 0"
            )));
        }
        if now.0 + h.0 <= now.0 {
            return Err(self.error(&format!(
                "fmi2DoStep: communicationStepSize = {h} s is below the time resolution at t = {now} s"
            )));
        }
        if (t.0 - now.0).abs() > 1e-9 * now.0.abs().max(1.0) {
            return Err(self.error(&format!(
                "fmi2DoStep: currentCommunicationPoint = {} s but the FMU is at {} s",
                crate::fmt::exact(t.0),
                crate::fmt::exact(now.0)
            )));
        }
        if let Some(stop) = self.data.stop_time
            && now.0 + h.0 > stop + 1e-9 * stop.abs().max(1.0)
        {
            return Err(self.error(&format!(
                "fmi2DoStep: step to {} s goes beyond stopTime = {} s",
                Num(now.0 + h.0),
                Num(stop)
            )));
        }
        Ok(())
    }

    /// fmi2DoStep: a step of `h` seconds from `t` (the instance's time).
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        let (now_s, h_s) = (|x: f64| Num(x), Num(h));
        let Some(now) = self.data.sim.as_ref().map(M::time) else {
            return self.error("fmi2DoStep: not initialized");
        };
        if let Err(s) = self.check_step(t, h, now) {
            return s;
        }
        let data = &mut self.data;
        let sim = data.sim.as_mut().expect("initialized");
        let inputs = InputRamps::new(&data.values, &data.input_slope, &data.input_set_at);
        M::set_inputs(sim, inputs);
        let warning = M::step_warning(sim, h);
        let outcome = M::do_step(sim, h).map(|()| Self::commit_outputs(sim, &mut data.values));
        let now = now_s(now);
        match outcome {
            Ok(Ok(())) => match warning {
                Some(msg) => self.warning(&format!("fmi2DoStep from t = {now} s: {msg}")),
                None => Status::Ok,
            },
            Ok(Err(msg)) => {
                self.data.state = Error;
                self.error(&format!(
                    "fmi2DoStep from t = {now} s: {msg}; call fmi2Reset to start again"
                ))
            }
            Err(e) if e.recoverable => {
                // The simulation stays at the last completed communication point.
                self.data.state = StepFailed;
                self.discard(&format!(
                    "fmi2DoStep from t = {now} s over {h_s} s: {}; the FMU stays at t = {now} s (fmi2LastSuccessfulTime): restore an earlier FMU state and retry with a smaller communication step",
                    e.message
                ))
            }
            Err(e) => {
                self.data.state = Error;
                self.error(&format!(
                    "fmi2DoStep from t = {now} s: {}; call fmi2Reset to start again",
                    e.message
                ))
            }
        }
    }
}

/// A number in a message, in its short form (`crate::fmt::short`).
#[derive(Clone, Copy)]
struct Num(f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&short(self.0))
    }
}
