//! The model's validity envelope (docs/NUMERICS.md, "Validity envelope"): the speeds, travel
//! errors and mesh forces inside which the tooth model holds, computed once per simulation,
//! and the checks of a state and of a mesh force against it.

use super::super::integrator::{State, StepError};
use super::super::mesh::Mesh;
use super::super::params::ModelParams;
use super::signals::Derived;
use std::f64::consts::PI;

/// Envelope: |n1| ≤ SPEED_LIMIT_FACTOR · n_E1 (and the wheel at the same mesh frequency).
pub const SPEED_LIMIT_FACTOR: f64 = 10.0;
/// Envelope: the travel error stays within DEFLECTION_LIMIT_MODULES · m_n of the flanks
/// (Δσ ≤ 0.1 m_n on the drive side, Δσ ≥ −(j_bn + 0.1 m_n) on the coast side, j_bn taken as
/// at most one base pitch when the back flanks are off).
pub const DEFLECTION_LIMIT_MODULES: f64 = 0.1;
/// Envelope: |F_N| ≤ FORCE_LIMIT_FACTOR · max(|F_nom|, c̃_γ b · FORCE_REFERENCE_DEFLECTION).
pub const FORCE_LIMIT_FACTOR: f64 = 100.0;
/// Deflection whose engagement force is the floor of the force limit's reference, m.
pub const FORCE_REFERENCE_DEFLECTION: f64 = 10e-6;
/// Nominal forces below NOMINAL_FORCE_FLOOR_PER_WIDTH · b (N/m, i.e. 0.001 N/mm of face
/// width) count as no load: V_Σ = 0 by definition.
pub const NOMINAL_FORCE_FLOOR_PER_WIDTH: f64 = 1.0;

/// Limits of the model's validity envelope for one simulation (docs/NUMERICS.md,
/// "Validity envelope").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Envelope {
    /// Largest |ω1|, rad/s.
    pub w1_max: f64,
    /// Largest |ω2|, rad/s.
    pub w2_max: f64,
    /// Largest Δσ (drive side), m.
    pub dsigma_max: f64,
    /// Smallest Δσ (coast side), m.
    pub dsigma_min: f64,
    /// Floor of the reference force of the force limit, N.
    pub force_floor: f64,
}

impl Envelope {
    /// The envelope for parameters p with calculated parameters d on mesh m.
    pub fn new(p: &ModelParams, d: &Derived, m: &Mesh) -> Self {
        let w_mesh = SPEED_LIMIT_FACTOR * d.omega_s;
        let (dsigma_max, dsigma_min) = Self::deflection_limits(p, m);
        Envelope {
            w1_max: w_mesh / p.pair.z1 as f64,
            w2_max: w_mesh / p.pair.z2 as f64,
            dsigma_max,
            dsigma_min,
            force_floor: d.c_gamma * m.b * FORCE_REFERENCE_DEFLECTION,
        }
    }

    /// The travel error's limits (m) on the drive side and on the coast side: they do not
    /// depend on the calculated parameters, so the static start checks against them first.
    pub fn deflection_limits(p: &ModelParams, m: &Mesh) -> (f64, f64) {
        let ds = DEFLECTION_LIMIT_MODULES * p.pair.m_n;
        let pb = m.geo.p_b;
        (ds, -(m.backlash.unwrap_or(pb).min(pb) + ds))
    }

    /// Largest |F_N| (N) inside the envelope for the nominal force f_nominal (N).
    pub fn force_limit(&self, f_nominal: f64) -> f64 {
        let fnom = f_nominal.abs();
        FORCE_LIMIT_FACTOR
            * if fnom > self.force_floor {
                fnom
            } else {
                self.force_floor
            }
    }

    /// Err when the mesh force f (N) at time t is NaN or beyond the force limit of the
    /// nominal force fnom (N).
    #[inline]
    pub(super) fn check_force(&self, t: f64, f: f64, fnom: f64) -> Result<(), StepError> {
        let limit = self.force_limit(fnom);
        if f.is_nan() || f.abs() > limit {
            return Err(StepError::OutsideEnvelope {
                t,
                what: format!(
                    "mesh force F_N = {:.4e} kN beyond ±{:.4e} kN ({FORCE_LIMIT_FACTOR} × the \
                     nominal force, at least that of a {:.0} µm mesh deflection)",
                    f / 1e3,
                    limit / 1e3,
                    FORCE_REFERENCE_DEFLECTION * 1e6
                ),
            });
        }
        Ok(())
    }

    /// Err when the state y at time t on mesh m is outside the envelope (speeds, travel
    /// error, finite).
    pub(super) fn check_state(&self, t: f64, y: &State, m: &Mesh) -> Result<(), StepError> {
        let rpm = 30.0 / PI;
        let out = |what: String| Err(StepError::OutsideEnvelope { t, what });
        if !y.iter().all(|v| v.is_finite()) {
            return out(format!(
                "the state is not finite (φ1 = {} rad, ω1 = {} rad/s, Δσ = {} m)",
                y[0], y[1], y[2]
            ));
        }
        let (rb1, rb2) = (m.geo.r_b1, m.geo.r_b2);
        let w2 = (rb1 * y[1] - y[3]) / rb2;
        if y[1].abs() > self.w1_max {
            return out(format!(
                "pinion speed n1 = {:.4e} rpm beyond ±{:.0} rpm ({SPEED_LIMIT_FACTOR} × the main \
                 resonance speed n_E1)",
                y[1] * rpm,
                self.w1_max * rpm
            ));
        }
        if w2.abs() > self.w2_max {
            return out(format!(
                "wheel speed n2 = {:.4e} rpm beyond ±{:.0} rpm (mesh frequency {SPEED_LIMIT_FACTOR} \
                 × the mesh natural frequency)",
                w2 * rpm,
                self.w2_max * rpm
            ));
        }
        if y[2] > self.dsigma_max {
            return out(format!(
                "travel error Δσ = {:.1} µm beyond the tooth model's limit of {:.0} µm (0.1 m_n)",
                y[2] * 1e6,
                self.dsigma_max * 1e6
            ));
        }
        if y[2] < self.dsigma_min {
            return out(format!(
                "travel error Δσ = {:.1} µm below the coast-side limit of {:.0} µm (backlash + \
                 0.1 m_n)",
                y[2] * 1e6,
                self.dsigma_min * 1e6
            ));
        }
        Ok(())
    }
}
