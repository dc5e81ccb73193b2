//! The mesh-cycle bookkeeping (docs/MODEL.md, "Dynamics"; docs/NUMERICS.md, "Outputs"): the
//! maximum of V_Σ per mesh cycle and the cycle's mean mesh force from the pinion's momentum
//! balance, over the samples `sampling` takes at fixed fractions of every internal step.
//! The tracker owns every update of its state; the simulation only hands it samples.

use super::super::mesh::fast_floor;
use super::super::params::ModelParams;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// V_Σ is sampled at K evenly spaced points of each internal step (the last at its end, or at
/// the end of a step cut at an event), K = max(MIN_SAMPLES, ⌈SAMPLES_PER_MAX_STEP · h / h_max⌉):
/// at least 160 samples per mesh natural period 2π/ω_s = 10 h_max whatever the step sizes.
const MIN_SAMPLES: usize = 4;
/// Samples per largest internal step h_max (see MIN_SAMPLES).
const SAMPLES_PER_MAX_STEP: f64 = 16.0;

/// K, the samples of an internal step of length h (s) when the largest step is h_max (s);
/// the event location scans the step's interior at the same points.
pub(super) fn samples_in_step(h: f64, h_max: f64) -> usize {
    ((SAMPLES_PER_MAX_STEP * h / h_max).ceil() as usize)
        .clamp(MIN_SAMPLES, 4 * SAMPLES_PER_MAX_STEP as usize)
}

/// One sample of the mesh force for the tracker.
pub(super) struct Sample {
    /// Time, s.
    pub t: f64,
    /// Mesh cycle of the pinion angle there.
    pub cycle: i64,
    /// Mesh force F_N, N.
    pub f: f64,
    /// V_Σ.
    pub v: f64,
    /// Pinion speed, rad/s.
    pub w1: f64,
    /// Driving torque T1, N·m.
    pub t1: f64,
}

/// Per mesh cycle: maximum of V_Σ over the samples and the time mean of F_N from the
/// pinion's momentum balance, r_b1 ∫F_N dt = ∫T1 dt − J1 Δω1 over the cycle (exact whatever
/// the force does between samples; docs/NUMERICS.md, "Outputs").
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub(super) struct CycleTracker {
    cycle: i64,
    current_max: f64,
    last_max: Option<f64>,
    /// ∫T1 dt since the cycle's first sample, N·m·s.
    int_t1: f64,
    /// Time since the cycle's first sample, s.
    int_t: f64,
    /// ω1 at the cycle's first sample, rad/s.
    w1_start: f64,
    last_mean: Option<f64>,
    /// The last sample: time (s), mesh force (N), ω1 (rad/s).
    prev: Option<(f64, f64, f64)>,
    /// Where the ∫T1 of the next sample interval starts: time (s) and T1 there (N·m), moved
    /// to the communication point when the inputs change, with the part before it kept in
    /// `t1_pending` (N·m·s).
    t1_mark: (f64, f64),
    t1_pending: f64,
}

impl CycleTracker {
    /// No sample yet, in mesh cycle `cycle`, at time t (s) with pinion speed w1 (rad/s) and
    /// driving torque t1 (N·m).
    pub(super) fn new(cycle: i64, t: f64, w1: f64, t1: f64) -> Self {
        CycleTracker {
            cycle,
            current_max: f64::NEG_INFINITY,
            last_max: None,
            int_t1: 0.0,
            int_t: 0.0,
            w1_start: w1,
            last_mean: None,
            prev: None,
            t1_mark: (t, t1),
            t1_pending: 0.0,
        }
    }

    /// Mean F_N (N) since the cycle's first sample, from the momentum balance of the pinion
    /// (inertia j1 in kg·m², base radius rb1 in m); None before a second sample.
    fn cycle_mean(&self, j1: f64, rb1: f64) -> Option<f64> {
        let (_, _, w1) = self.prev?;
        (self.int_t > 0.0).then(|| (self.int_t1 - j1 * (w1 - self.w1_start)) / (rb1 * self.int_t))
    }

    /// Takes the sample s; j1 (kg·m²) and rb1 (m), the pinion's, close a cycle's mean.
    #[inline]
    pub(super) fn record(&mut self, s: Sample, j1: f64, rb1: f64) {
        let Sample {
            t,
            cycle,
            f,
            v,
            w1,
            t1,
        } = s;
        if cycle != self.cycle {
            self.last_max = Some(self.current_max);
            if let Some(mean) = self.cycle_mean(j1, rb1) {
                self.last_mean = Some(mean);
            }
            self.current_max = f64::NEG_INFINITY;
            self.int_t1 = 0.0;
            self.int_t = 0.0;
            self.w1_start = self.prev.map_or(w1, |p| p.2);
            self.cycle = cycle;
        }
        if let Some((tp, _, _)) = self.prev {
            let (tm, t1m) = self.t1_mark;
            self.int_t1 += self.t1_pending + 0.5 * (t1m + t1) * (t - tm);
            self.int_t += t - tp;
        }
        self.t1_pending = 0.0;
        self.t1_mark = (t, t1);
        self.prev = Some((t, f, w1));
        self.current_max = self.current_max.max(v);
    }

    /// The inputs change at time t (s) from a driving torque t1_old to t1_new there (N·m):
    /// the ∫T1 of the cycle mean takes the old inputs up to t, the new ones after it.
    pub(super) fn inputs_changed(&mut self, t: f64, t1_old: f64, t1_new: f64) {
        let (tm, t1m) = self.t1_mark;
        if t > tm {
            self.t1_pending += 0.5 * (t1m + t1_old) * (t - tm);
        }
        self.t1_mark = (t, t1_new);
    }

    /// V_Σ,max: of the last completed mesh cycle, before the first the running maximum.
    pub(super) fn v_sigma_max(&self) -> f64 {
        self.last_max.unwrap_or(self.current_max)
    }

    /// F_mean (N): of the last completed mesh cycle, before the first the running mean, and
    /// before a second sample `f`.
    pub(super) fn f_mean(&self, j1: f64, rb1: f64, f: f64) -> f64 {
        self.last_mean
            .or_else(|| self.cycle_mean(j1, rb1))
            .unwrap_or(f)
    }

    /// Whether every number of the bookkeeping is finite (and the integration time ≥ 0).
    pub(super) fn is_finite(&self) -> bool {
        self.current_max.is_finite()
            && self.int_t1.is_finite()
            && self.w1_start.is_finite()
            && self.t1_pending.is_finite()
            && self.t1_mark.0.is_finite()
            && self.t1_mark.1.is_finite()
            && self.int_t.is_finite()
            && self.int_t >= 0.0
            && self.last_max.is_none_or(f64::is_finite)
            && self.last_mean.is_none_or(f64::is_finite)
            && self
                .prev
                .is_none_or(|(a, b, c)| a.is_finite() && b.is_finite() && c.is_finite())
    }
}

/// The mesh cycle of pinion angle φ1 (rad) for parameters p: ⌊φ1 z1 / 2π⌋.
pub(super) fn mesh_cycle(p: &ModelParams, phi1: f64) -> i64 {
    fast_floor(phi1 * p.pair.z1 as f64 / (2.0 * PI))
}
