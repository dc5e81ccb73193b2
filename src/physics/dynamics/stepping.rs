//! The step loop: a communication step `do_step(h)` runs internal steps of the integrator in
//! the frozen contact mode (`motion`), ends each at its first switch (`events`), samples V_Σ
//! on their dense output (`cycle`) and stops at the communication point, within a work
//! budget. New inputs restart the integration at the communication point.

use super::super::integrator::{State, StepError};
use super::events::StepEnd;
use super::motion::{MeshForces, Rhs};
use super::signals::{Inputs, outputs_finite};
use super::simulation::Simulation;

/// Work limit of one `do_step(h)`: internal steps (accepted + rejected + event cuts) allowed
/// are `WORK_BASE_STEPS + min(WORK_STEPS_PER_MAX_STEP · h / h_max, WORK_STEPS_PER_SECOND_MAX · h)`,
/// h_max the largest internal step (a tenth of the mesh natural period 2π/ω_s). See
/// docs/NUMERICS.md, "Work limit".
pub const WORK_BASE_STEPS: u64 = 200;
/// Internal steps allowed per largest internal step h_max of simulated time.
pub const WORK_STEPS_PER_MAX_STEP: f64 = 100.0;
/// Internal steps allowed per second of simulated time whatever h_max is: a stiff mesh (tiny
/// inertias) cannot make one call cost more than a few seconds per simulated second.
pub const WORK_STEPS_PER_SECOND_MAX: f64 = 2e6;

impl Simulation {
    /// State at the communication time.
    pub(super) fn state_at_time(&self) -> State {
        match &self.last_step {
            Some(d) if self.time < self.integrator.t && self.time >= d.t0 => d.eval(self.time),
            _ => self.integrator.y,
        }
    }

    /// Whether `u` is the same function of time as the inputs in effect: equal values at the
    /// current time and equal slopes (the reference time may differ).
    pub fn same_inputs(&self, u: &Inputs) -> bool {
        u.at(self.time) == self.inputs.at(self.time)
            && u.dt1 == self.inputs.dt1
            && u.dt2 == self.inputs.dt2
    }

    /// Sets the inputs for the next step. Inputs that are the same function of time as those
    /// in effect change nothing (the integrator goes on undisturbed); others restart the
    /// integration at the current communication point, and V_Σ (which depends directly on T2
    /// through the nominal force) is updated at once.
    pub fn set_inputs(&mut self, inputs: Inputs) {
        if self.same_inputs(&inputs) {
            return;
        }
        if self.integrator.t != self.time {
            let y = self.state_at_time();
            self.integrator.restart(self.time, y);
            self.last_step = None;
            self.mode = self.forces().mode(&y);
        } else {
            self.integrator.k1 = None;
        }
        self.processed_to = self.time;
        let t1_old = self.inputs.at(self.time).0;
        self.tracker
            .inputs_changed(self.time, t1_old, inputs.at(self.time).0);
        self.inputs = inputs;
        let v = self.v_sigma(self.time, self.outputs.f_mesh);
        self.outputs.v_sigma = if v.is_finite() { v } else { 0.0 };
    }

    /// One internal step in the frozen mode, cut at its first switch (`step_end`). Spends
    /// `budget`: a trial step one unit, an event cut another.
    fn internal_step(&mut self, budget: &mut u64) -> Result<(), StepError> {
        // The step is taken on the integrator in place: on an error `do_step_with_budget`
        // restores the whole simulation.
        let forces = MeshForces {
            mesh: &self.mesh,
            damping: self.damping,
        };
        let rhs = Rhs {
            force: forces.frozen(&self.mode),
            j1: self.params.j1,
            j2: self.params.j2,
            inputs: self.inputs,
            rb: (self.mesh.geo.r_b1, self.mesh.geo.r_b2),
        };
        let mut d = self.integrator.step(&rhs, f64::INFINITY, budget)?;
        if !d.r.iter().all(|r| r.iter().all(|v| v.is_finite())) {
            return Err(StepError::NonFinite(d.t0));
        }
        let y1 = self.integrator.y;
        self.envelope
            .check_state(self.integrator.t, &y1, &self.mesh)?;
        let end = self.step_end(&d, &y1, &rhs.force);
        if let StepEnd::Cut { t, y, .. } = end {
            d.t_end = t;
            self.integrator.t = t;
            self.integrator.y = y;
        }
        if !matches!(end, StepEnd::Smooth(_)) {
            self.integrator.k1 = None;
            self.events += 1;
            // An event cut costs a step's worth of work.
            *budget = budget.saturating_sub(1);
        }
        self.mode = end.mode();
        self.last_step = Some(d);
        Ok(())
    }

    /// Internal steps that one `do_step(h)` may spend: WORK_BASE_STEPS +
    /// min(WORK_STEPS_PER_MAX_STEP · h / h_max, WORK_STEPS_PER_SECOND_MAX · h).
    pub fn work_budget(&self, h: f64) -> u64 {
        let n = (WORK_STEPS_PER_MAX_STEP * h / self.integrator.h_max)
            .min(WORK_STEPS_PER_SECOND_MAX * h);
        WORK_BASE_STEPS.saturating_add(if n.is_finite() && n > 0.0 {
            n.ceil().min(1e18) as u64
        } else {
            0
        })
    }

    /// Advances the communication time by h (s), with the work limit of `work_budget(h)`.
    /// On error the simulation is left as it was at the start of the call (time, state and
    /// outputs of the last completed communication point).
    pub fn do_step(&mut self, h: f64) -> Result<(), StepError> {
        self.do_step_with_budget(h, self.work_budget(h))
    }

    /// `do_step` with an explicit work limit of `budget` internal steps.
    pub fn do_step_with_budget(&mut self, h: f64, budget: u64) -> Result<(), StepError> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(StepError::BadStepSize(h));
        }
        let i = &self.inputs;
        for (name, v) in [
            ("T1", i.t1),
            ("T2", i.t2),
            ("dT1/dt", i.dt1),
            ("dT2/dt", i.dt2),
        ] {
            if !v.is_finite() {
                return Err(StepError::OutsideEnvelope {
                    t: self.time,
                    what: format!("input {name} = {v} is not finite"),
                });
            }
        }
        let backup = self.clone();
        let result = self.advance(h, budget);
        if result.is_err() {
            *self = backup;
        }
        result
    }

    fn advance(&mut self, h: f64, budget: u64) -> Result<(), StepError> {
        let target = self.time + h;
        let mut left = budget;
        loop {
            self.process_samples(target)?;
            if self.integrator.t >= target {
                break;
            }
            self.internal_step(&mut left).map_err(|e| match e {
                StepError::WorkLimit { t, .. } => StepError::WorkLimit {
                    t,
                    steps: budget,
                    h,
                },
                e => e,
            })?;
        }
        self.time = target;
        let y = self.state_at_time();
        let o = self.outputs_at(&y);
        if !outputs_finite(&o) {
            return Err(StepError::NonFinite(target));
        }
        self.outputs = o;
        Ok(())
    }
}
