//! The signals of the simulation: the input torques (ramping from the time they were set),
//! the outputs at a communication point and their first time derivatives, and the
//! calculated parameters of the static start.

use serde::{Deserialize, Serialize};

/// Input torques, N·m, ramping linearly from the time they were set:
/// T(t) = T + dT/dt (t − t_ref).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Inputs {
    /// Driving torque on the pinion at t_ref, N·m.
    pub t1: f64,
    /// Load torque on the wheel at t_ref, N·m.
    pub t2: f64,
    /// dT1/dt, N·m/s.
    pub dt1: f64,
    /// dT2/dt, N·m/s.
    pub dt2: f64,
    /// Time the values and slopes refer to, s.
    pub t_ref: f64,
}

impl Inputs {
    /// Constant torques.
    pub fn constant(t1: f64, t2: f64) -> Self {
        Self {
            t1,
            t2,
            ..Default::default()
        }
    }

    /// Torques at time t (s).
    pub fn at(&self, t: f64) -> (f64, f64) {
        let dt = t - self.t_ref;
        (self.t1 + self.dt1 * dt, self.t2 + self.dt2 * dt)
    }
}

/// Outputs at the current communication point.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Outputs {
    /// Pinion angle, rad.
    pub phi1: f64,
    /// Wheel angle, rad.
    pub phi2: f64,
    /// Pinion speed, rad/s.
    pub w1: f64,
    /// Wheel speed, rad/s.
    pub w2: f64,
    /// Travel error Δσ, m.
    pub dsigma: f64,
    /// Total normal mesh force F_N, N (coast forces negative).
    pub f_mesh: f64,
    /// Dynamic factor V_Σ = F_N / F_nom.
    pub v_sigma: f64,
    /// Maximum of V_Σ over the last completed mesh cycle.
    pub v_sigma_max: f64,
    /// Tooth pairs carrying force (both flanks).
    pub n_contact: u32,
    /// Drive-flank forces of up to three pairs, slot 0 the pair that entered last, N.
    pub f_pair: [f64; 3],
    /// Pinion tooth number (0..z1−1) of slot 0, −1 when no drive pair touches.
    pub tooth_1: i32,
    /// Mean mesh force over the last completed mesh cycle, N.
    pub f_mean: f64,
    /// No pair carries force.
    pub separated: bool,
    /// Realised mesh stiffness per face width: Σ tangent stiffness of the pairs carrying
    /// force / b, N/m².
    pub c_mesh: f64,
}

/// First time derivatives of the outputs at the communication point, each in its output's
/// unit per second. Outputs that are piecewise constant by definition (V_Σ,max, F_mean,
/// n_contact, tooth_1, separated) have derivative 0 (docs/NUMERICS.md, "Output derivatives").
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct OutputDerivatives {
    /// dφ1/dt = ω1, rad/s.
    pub phi1: f64,
    /// dφ2/dt = ω2, rad/s.
    pub phi2: f64,
    /// dω1/dt, rad/s².
    pub w1: f64,
    /// dω2/dt, rad/s².
    pub w2: f64,
    /// dΔσ/dt, m/s.
    pub dsigma: f64,
    /// dF_N/dt, N/s.
    pub f_mesh: f64,
    /// dV_Σ/dt, 1/s.
    pub v_sigma: f64,
    /// 0 (piecewise constant).
    pub v_sigma_max: f64,
    /// 0 (piecewise constant).
    pub n_contact: f64,
    /// dF_pair/dt of the three slots, N/s.
    pub f_pair: [f64; 3],
    /// 0 (piecewise constant).
    pub tooth_1: f64,
    /// 0 (piecewise constant).
    pub f_mean: f64,
    /// 0 (piecewise constant).
    pub separated: f64,
    /// dc_mesh/dt, N/(m²·s).
    pub c_mesh: f64,
}

/// Calculated parameters, evaluated at the nominal load at the end of initialization.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Derived {
    /// Transverse contact ratio ε_α.
    pub eps_alpha: f64,
    /// Base pitch, m.
    pub p_b: f64,
    /// Length of path of contact, m.
    pub g_alpha: f64,
    /// Base radius of the pinion, m.
    pub r_b1: f64,
    /// Base radius of the wheel, m.
    pub r_b2: f64,
    /// Maximum single-pair stiffness per face width, N/m².
    pub c_single_max: f64,
    /// Gear engagement stiffness c̃_γ per face width at the nominal load, N/m².
    pub c_gamma: f64,
    /// Reduced mass on the line of action, kg.
    pub m_red: f64,
    /// Mesh eigenfrequency ω_s = sqrt(c_γ b / m_red), rad/s.
    pub omega_s: f64,
    /// Pinion speed of the main resonance n_E1 = ω_s / z1, rad/s.
    pub n_e1: f64,
    /// Nominal force used for the calculated parameters, N.
    pub f_nominal: f64,
}

/// Whether every Real output is finite.
pub(super) fn outputs_finite(o: &Outputs) -> bool {
    [
        o.phi1,
        o.phi2,
        o.w1,
        o.w2,
        o.dsigma,
        o.f_mesh,
        o.v_sigma,
        o.v_sigma_max,
        o.f_mean,
        o.c_mesh,
    ]
    .iter()
    .chain(o.f_pair.iter())
    .all(|v| v.is_finite())
}
