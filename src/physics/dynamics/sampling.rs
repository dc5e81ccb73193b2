//! V_Σ sampled on the integrator's dense output at fixed fractions of every internal step
//! (`cycle::samples_in_step`), each sample checked against the envelope's force limit and
//! handed to the mesh-cycle tracker.

use super::super::integrator::{State, StepError};
use super::cycle::{Sample, mesh_cycle, samples_in_step};
use super::simulation::Simulation;

impl Simulation {
    /// Samples V_Σ at (t, y) into the cycle tracker, with F_N at the actual state (the first
    /// sample, at the start; the samples on the steps take it from the continuous extension,
    /// `process_samples`); Err when the mesh force is beyond the envelope's force limit.
    pub(super) fn sample(&mut self, t: f64, y: &State) -> Result<(), StepError> {
        let f = self.forces().force(y).0;
        self.sample_force_at(t, y[0], y[1], f)
    }

    /// Samples V_Σ at time t (s), pinion angle φ1 (rad) and speed ω1 (rad/s) with mesh
    /// force f (N).
    #[inline(always)]
    fn sample_force_at(&mut self, t: f64, phi1: f64, w1: f64, f: f64) -> Result<(), StepError> {
        // The force limit and V_Σ on one evaluation of the nominal force.
        let fnom = self.nominal_force(t);
        self.envelope.check_force(t, f, fnom)?;
        let v = self.v_sigma_for(f, fnom);
        let cycle = mesh_cycle(&self.params, phi1);
        let (j1, rb1) = (self.params.j1, self.mesh.geo.r_b1);
        let (t1, _) = self.inputs.at(t);
        let sample = Sample {
            t,
            cycle,
            f,
            v,
            w1,
            t1,
        };
        self.tracker.record(sample, j1, rb1);
        Ok(())
    }

    /// Samples V_Σ on the dense output of the last step for times in (processed_to, limit].
    pub(super) fn process_samples(&mut self, limit: f64) -> Result<(), StepError> {
        let Some(d) = self.last_step.clone() else {
            return Ok(());
        };
        let k = samples_in_step(d.h, self.integrator.h_max);
        for i in 1..=k {
            let th = i as f64 / k as f64;
            let ts = (d.t0 + th * d.h).min(d.t_end);
            if ts > self.processed_to && ts <= limit {
                // F_N = (T1 − J1 ω̇1) / r_b1 with ω̇1 from the continuous extension of the
                // step (exact at its end): no new evaluation of the mesh.
                // Only φ1 (for the mesh cycle) and ω̇1 are needed.
                let phi1 = if ts == d.t0 + d.h {
                    d.r[0][0] + d.r[1][0]
                } else {
                    d.component(ts, 0)
                };
                let (w1, a1) = d.component_with_derivative(ts, 1);
                let (t1, _) = self.inputs.at(ts);
                let f = (t1 - self.params.j1 * a1) / self.mesh.geo.r_b1;
                self.sample_force_at(ts, phi1, w1, f)?;
                self.processed_to = ts;
            }
            if ts >= d.t_end {
                break;
            }
        }
        self.processed_to = self.processed_to.max(limit.min(d.t1()));
        Ok(())
    }
}
