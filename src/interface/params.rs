//! Between the FMU's value store and the physics: parameters in, outputs and calculated
//! parameters out. Every variable name used here is a generated index, so a variable missing
//! from modelDescription.xml fails to compile.

use super::variables::{Values, idx};
use crate::physics::dynamics::{Inputs, Simulation};
use crate::physics::geometry::GearPairInput;
use crate::physics::params::{ModelParams, ParamError, StiffnessModel};
use crate::physics::relief::{ReliefShape, ReliefSpec, ReliefStart};

/// The model parameters held in the value store.
pub fn params_from_values(v: &Values) -> Result<ModelParams, ParamError> {
    let int = |i: usize, name: &str| -> Result<i32, ParamError> {
        let x = v.get(i);
        if x.fract() == 0.0 && x.abs() < 1e9 {
            Ok(x as i32)
        } else {
            Err(ParamError::range(name, x, "an integer"))
        }
    };
    let model_item = int(idx::stiffness_model, "stiffness_model")?;
    let stiffness_model = StiffnessModel::from_item(model_item).ok_or_else(|| {
        ParamError::range(
            "stiffness_model",
            model_item as f64,
            "constant (1), wb_linear (2) or wb_nonlinear (3)",
        )
    })?;
    Ok(ModelParams {
        pair: GearPairInput {
            z1: int(idx::z1, "z1")?,
            z2: int(idx::z2, "z2")?,
            m_n: v.get(idx::m_n),
            alpha_n: v.get(idx::alpha_n),
            x1: v.get(idx::x1),
            x2: v.get(idx::x2),
            b: v.get(idx::b),
            h_ap: v.get(idx::h_aP),
            h_fp: v.get(idx::h_fP),
            rho_fp: v.get(idx::rho_fP),
            d_a1: v.get(idx::d_a1),
            d_a2: v.get(idx::d_a2),
            a_w: v.get(idx::a_w),
        },
        e_modulus: v.get(idx::E),
        nu: v.get(idx::nu),
        j1: v.get(idx::J1),
        j2: v.get(idx::J2),
        relief: [
            relief_spec(
                v,
                1,
                idx::C_a1,
                idx::relief_start1,
                idx::d_Ca1,
                idx::relief_shape1,
            )?,
            relief_spec(
                v,
                2,
                idx::C_a2,
                idx::relief_start2,
                idx::d_Ca2,
                idx::relief_shape2,
            )?,
        ],
        corner_contact: v.get(idx::corner_contact) != 0.0,
        r_k: [v.get(idx::r_k1), v.get(idx::r_k2)],
        p_ref: v.get(idx::p_ref),
        c_m: v.get(idx::C_M),
        stiffness_model,
        c_prime: v.get(idx::c_prime),
        b_s: v.get(idx::b_s),
        s_r: v.get(idx::s_R),
        zeta: v.get(idx::zeta),
        damping_constant: match v.get(idx::damping_model) {
            1.0 => false,
            2.0 => true,
            x => {
                return Err(ParamError::range(
                    "damping_model",
                    x,
                    "stiffness_proportional (1) or constant (2)",
                ));
            }
        },
        k_pair: v.get(idx::K_pair),
        j_bn: v.get(idx::j_bn),
        phi1_start: v.get(idx::phi1_start),
        w1_start: v.get(idx::w1_start),
        tol: v.get(idx::tol),
        f_nom: v.get(idx::F_nom),
    })
}

fn relief_spec(
    v: &Values,
    gear: u8,
    amount: usize,
    start: usize,
    d_ca: usize,
    shape: usize,
) -> Result<ReliefSpec, ParamError> {
    let start_item = v.get(start);
    let start = match start_item as i32 {
        1 if start_item == 1.0 => ReliefStart::Long,
        2 if start_item == 2.0 => ReliefStart::Short,
        3 if start_item == 3.0 => ReliefStart::Diameter,
        _ => {
            return Err(ParamError::range(
                &format!("relief_start{gear}"),
                start_item,
                "long (1), short (2) or diameter (3)",
            ));
        }
    };
    let shape_item = v.get(shape);
    let shape = match shape_item {
        1.0 => ReliefShape::Linear,
        2.0 => ReliefShape::Parabolic,
        _ => {
            return Err(ParamError::range(
                &format!("relief_shape{gear}"),
                shape_item,
                "linear (1) or parabolic (2)",
            ));
        }
    };
    Ok(ReliefSpec {
        amount: v.get(amount),
        start,
        d_ca: v.get(d_ca),
        shape,
    })
}

/// The input torques held in the value store, with their slopes (N·m/s) and the times (s)
/// at which they were set: both are rebased to the later of the two times.
pub fn inputs_from_values(v: &Values, slope: [f64; 2], set_at: [f64; 2]) -> Inputs {
    let t_ref = set_at[0].max(set_at[1]);
    Inputs {
        t1: v.get(idx::T1) + slope[0] * (t_ref - set_at[0]),
        t2: v.get(idx::T2) + slope[1] * (t_ref - set_at[1]),
        dt1: slope[0],
        dt2: slope[1],
        t_ref,
    }
}

/// Writes outputs and calculated parameters of the simulation into the value store.
pub fn write_outputs(sim: &Simulation, v: &mut Values) {
    let o = &sim.outputs;
    let d = &sim.derived;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    for (i, x) in [
        (idx::phi1, o.phi1),
        (idx::phi2, o.phi2),
        (idx::w1, o.w1),
        (idx::w2, o.w2),
        (idx::dsigma, o.dsigma),
        (idx::F_mesh, o.f_mesh),
        (idx::V_Sigma, o.v_sigma),
        (idx::V_Sigma_max, o.v_sigma_max),
        (idx::n_contact, o.n_contact as f64),
        (idx::F_pair_1, o.f_pair[0]),
        (idx::F_pair_2, o.f_pair[1]),
        (idx::F_pair_3, o.f_pair[2]),
        (idx::tooth_1, o.tooth_1 as f64),
        (idx::F_mean, o.f_mean),
        (idx::separated, flag(o.separated)),
        (idx::c_mesh, o.c_mesh),
        (idx::eps_alpha, d.eps_alpha),
        (idx::p_b, d.p_b),
        (idx::r_b1, d.r_b1),
        (idx::r_b2, d.r_b2),
        (idx::c_single_max, d.c_single_max),
        (idx::c_gamma, d.c_gamma),
        (idx::m_red, d.m_red),
        (idx::omega_s, d.omega_s),
        (idx::n_E1, d.n_e1),
        (idx::g_alpha, d.g_alpha),
    ] {
        v.set(i, x);
    }
}

#[cfg(test)]
mod tests {
    use super::super::variables::{Causality, VARIABLES, VarKind};
    use super::*;

    /// The start values of the description are the physics defaults (docs/MODEL.md, "Numbers for the locomotive pair").
    #[test]
    fn start_values_are_the_locomotive_defaults() {
        let p = params_from_values(&Values::start()).unwrap();
        assert_eq!(p, ModelParams::default());
    }

    /// Every parameter of the description reaches the physics: perturbing it changes
    /// ModelParams (or the Inputs, for inputs).
    #[test]
    fn every_parameter_and_input_is_wired() {
        let base = Values::start();
        let p0 = params_from_values(&base).unwrap();
        for (i, var) in VARIABLES.iter().enumerate() {
            if !matches!(var.causality, Causality::Parameter | Causality::Input) {
                continue;
            }
            let mut v = base.clone();
            let bump = match var.kind {
                VarKind::Real => v.get(i) * 1.01 + 1e-3,
                VarKind::Boolean => 1.0 - v.get(i),
                _ => v.get(i) + 1.0,
            };
            v.set(i, bump);
            let changed = match var.causality {
                Causality::Input => {
                    inputs_from_values(&v, [0.0; 2], [0.0; 2])
                        != inputs_from_values(&base, [0.0; 2], [0.0; 2])
                }
                _ => params_from_values(&v).map_or(true, |p| p != p0),
            };
            assert!(changed, "variable {} does not reach the physics", var.name);
        }
    }

    /// Every output and calculated parameter is written after initialization.
    #[test]
    fn every_output_and_calculated_parameter_is_written() {
        let p = ModelParams::default();
        let sim = Simulation::new(&p, 0.0, Inputs::constant(1e4, 1.2e4)).unwrap();
        let mut v = Values::new(vec![f64::NAN; VARIABLES.len()]);
        write_outputs(&sim, &mut v);
        for (i, var) in VARIABLES.iter().enumerate() {
            if matches!(
                var.causality,
                Causality::Output | Causality::CalculatedParameter
            ) {
                assert!(v.get(i).is_finite(), "{} not written", var.name);
            }
        }
    }
}
