//! The model's parameter set in SI units and its defaults (the locomotive case of
//! docs/MODEL.md, "Numbers for the locomotive pair"). Its validation, `ModelParams::validate`,
//! lives in `physics::validation`, which depends on this set (not the other way round): every
//! refusal names the parameter and its valid range.

pub use super::error::ParamError;
use super::geometry::GearPairInput;
use super::relief::{ReliefShape, ReliefSpec, ReliefStart};
use serde::{Deserialize, Serialize};

/// Single tooth pair stiffness model (docs/MODEL.md, "Single tooth pair stiffness"); the
/// numbers are the FMU enumeration items.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StiffnessModel {
    /// One constant single-pair stiffness c' (ISO 6336-1 default): rectangular-wave mesh stiffness.
    Constant = 1,
    /// Weber–Banaschek theoretical stiffness, linear in the deflection (the paper's WBlin).
    WbLinear = 2,
    /// Weber–Banaschek with non-linear Hertzian flattening (the paper's WBHKp).
    WbNonlinear = 3,
}

impl StiffnessModel {
    /// The model for an enumeration item number, if there is one.
    pub fn from_item(i: i32) -> Option<Self> {
        match i {
            1 => Some(Self::Constant),
            2 => Some(Self::WbLinear),
            3 => Some(Self::WbNonlinear),
            _ => None,
        }
    }
}

/// All parameters of the gear mesh model, SI units.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ModelParams {
    /// Pair geometry.
    pub pair: GearPairInput,
    /// Young's modulus of both gears, Pa.
    pub e_modulus: f64,
    /// Poisson's ratio of both gears.
    pub nu: f64,
    /// Moment of inertia of the pinion side, kg·m².
    pub j1: f64,
    /// Moment of inertia of the wheel side, kg·m².
    pub j2: f64,
    /// Tip relief of the pinion [0] and the wheel [1].
    pub relief: [ReliefSpec; 2],
    /// Whether the tip corners may touch outside A..E (corner contact).
    pub corner_contact: bool,
    /// Tip edge radii of pinion and wheel, m (0: sharp corners).
    pub r_k: [f64; 2],
    /// Single tooth pair stiffness model.
    pub stiffness_model: StiffnessModel,
    /// Single-pair stiffness per face width for the constant model, N/m² (0 = ISO 6336-1 c').
    pub c_prime: f64,
    /// Web thickness of a built-up wheel, m (0 = solid gear); enters C_R.
    pub b_s: f64,
    /// Rim thickness of a built-up wheel, m (0 = solid gear); enters C_R.
    pub s_r: f64,
    /// Specific load at which wb_linear linearizes the Hertzian flattening, N/m.
    pub p_ref: f64,
    /// Ratio of real to theoretical (Weber–Banaschek) stiffness, ISO 6336-1's C_M.
    pub c_m: f64,
    /// Mesh damping ratio ζ of the stiffness-proportional damping.
    pub zeta: f64,
    /// Use one constant damping coefficient per pair (`k_pair`) instead of ζ.
    pub damping_constant: bool,
    /// Constant damping coefficient per pair, N·s/m.
    pub k_pair: f64,
    /// Normal backlash, m (≥ 0.01 m switches the back flanks off).
    pub j_bn: f64,
    /// Initial pinion angle, rad (0: pair 0 at the pitch point).
    pub phi1_start: f64,
    /// Initial pinion speed, rad/s (the wheel starts at the kinematic speed).
    pub w1_start: f64,
    /// Relative tolerance of the integrator.
    pub tol: f64,
    /// Fixed nominal force for V_Σ, N (0 = T2 / r_b2).
    pub f_nom: f64,
}

impl Default for ModelParams {
    fn default() -> Self {
        Self {
            pair: GearPairInput::locomotive(),
            e_modulus: 206e9,
            nu: 0.3,
            j1: 12.10,
            j2: 27.39,
            relief: [ReliefSpec {
                amount: 50e-6,
                start: ReliefStart::Long,
                d_ca: 0.0,
                shape: ReliefShape::Linear,
            }; 2],
            corner_contact: true,
            r_k: [0.0; 2],
            p_ref: 300e3,
            c_m: 0.8,
            stiffness_model: StiffnessModel::WbLinear,
            c_prime: 0.0,
            b_s: 0.0,
            s_r: 0.0,
            zeta: 0.05,
            damping_constant: false,
            k_pair: 3e4,
            j_bn: 0.4e-3,
            phi1_start: 0.0,
            w1_start: 0.0,
            tol: 1e-8,
            f_nom: 0.0,
        }
    }
}

impl ModelParams {
    /// Reduced mass on the line of action m_red = J1 J2 / (J1 r_b2² + J2 r_b1²), kg.
    pub fn reduced_mass(&self, r_b1: f64, r_b2: f64) -> f64 {
        self.j1 * self.j2 / (self.j1 * r_b2 * r_b2 + self.j2 * r_b1 * r_b1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_refused() {
        assert!(ModelParams::default().validate().is_ok());
        let mut p = ModelParams::default();
        p.relief[0].amount = -1e-6;
        assert_eq!(p.validate().unwrap_err().parameter, "C_a1");
        let p = ModelParams {
            zeta: f64::NAN,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().parameter, "zeta");
    }

    #[test]
    fn locomotive_reduced_mass_per_face_width() {
        // docs/MODEL.md, "Numbers for the locomotive pair": m_red = 0.5428 kg per mm of face width.
        let p = ModelParams::default();
        let g = super::super::geometry::GearPairGeometry::new(&p.pair).unwrap();
        let m = p.reduced_mass(g.r_b1, g.r_b2) / (p.pair.b * 1e3);
        assert!((m - 0.5428).abs() < 5e-4, "m_red/b = {m}");
    }
}
