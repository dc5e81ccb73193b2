//! The simulation's tests: static start, the step loop and its work limit, the envelope,
//! inputs, output derivatives and saved states.

use super::signals::outputs_finite;
use super::*;
use crate::physics::integrator::StepError;
use crate::physics::params::{ModelParams, StiffnessModel};
use std::f64::consts::PI;
use std::sync::Arc;

fn loaded(load_n_per_mm: f64, rpm: f64) -> (ModelParams, Inputs) {
    let p = ModelParams {
        w1_start: rpm * 2.0 * PI / 60.0,
        ..Default::default()
    };
    let g = super::super::geometry::GearPairGeometry::new(&p.pair).unwrap();
    let f = load_n_per_mm * p.pair.b * 1e3;
    (p, Inputs::constant(f * g.r_b1, f * g.r_b2))
}

#[test]
fn static_equilibrium_at_rest_stays_put() {
    let (p, u) = loaded(500.0, 0.0);
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    let ds0 = s.outputs.dsigma;
    for _ in 0..100 {
        s.do_step(1e-4).unwrap();
    }
    assert!(
        (s.outputs.dsigma - ds0).abs() < 1e-6 * ds0,
        "{} vs {ds0}",
        s.outputs.dsigma
    );
    assert!((s.outputs.v_sigma - 1.0).abs() < 1e-6);
}

#[test]
fn a_non_finite_input_is_an_error_not_a_hang() {
    let (p, u) = loaded(300.0, 300.0);
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    s.set_inputs(Inputs::constant(f64::NAN, u.t2));
    let e = s.do_step(1e-3).unwrap_err();
    assert!(matches!(e, StepError::OutsideEnvelope { .. }), "{e:?}");
    assert!(e.to_string().contains("T1 = NaN"), "{e}");
    assert_eq!(s.time, 0.0);
}

/// Two equal simulations of `loaded(load, rpm)` and their inputs.
fn twins(load_n_per_mm: f64, rpm: f64) -> (Simulation, Simulation, Inputs) {
    let (p, u) = loaded(load_n_per_mm, rpm);
    let a = Simulation::new(&p, 0.0, u).unwrap();
    (a.clone(), a, u)
}

#[test]
fn communication_step_does_not_change_the_trajectory() {
    let (mut a, mut b, _) = twins(300.0, 300.0);
    for _ in 0..10 {
        a.do_step(1e-3).unwrap();
    }
    for _ in 0..1000 {
        b.do_step(1e-5).unwrap();
    }
    assert!((a.outputs.dsigma - b.outputs.dsigma).abs() < 1e-12);
    assert_eq!(a.outputs.v_sigma_max, b.outputs.v_sigma_max);
}

#[test]
fn a_second_simulation_with_the_same_tables_shares_the_mesh() {
    let (p, u) = loaded(500.0, 600.0);
    let a = Simulation::new(&p, 0.0, u).unwrap();
    let q = ModelParams {
        zeta: 0.02,
        j1: 20.0,
        w1_start: 10.0,
        ..p.clone()
    };
    let b = Simulation::new(&q, 0.0, u).unwrap();
    assert!(Arc::ptr_eq(&a.mesh, &b.mesh));
    // ζ lives in the simulation, not in the shared tables.
    assert_ne!(a.damping, b.damping);
}

#[test]
fn an_absurd_torque_leaves_the_envelope_within_a_few_steps() {
    let (p, u) = loaded(500.0, 600.0);
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    s.do_step(1e-3).unwrap();
    let before = s.clone();
    s.set_inputs(Inputs {
        t1: 1e12,
        t_ref: s.time,
        ..u
    });
    for _ in 0..10 {
        // 50 internal steps are enough to see the speed or deflection leave the envelope:
        // the error is the envelope's, not the work limit's.
        let e = s.do_step_with_budget(1e-3, 50).unwrap_err();
        assert!(matches!(e, StepError::OutsideEnvelope { .. }), "{e}");
        assert!(!e.recoverable());
        // With the full budget the same.
        let e2 = s.do_step(1e-3).unwrap_err();
        assert_eq!(e, e2);
        assert_eq!(s.time, before.time);
        assert_eq!(s.outputs, before.outputs);
    }
}

#[test]
fn a_torque_of_1e300_is_refused_not_integrated_to_absurd_speeds() {
    let (p, u) = loaded(500.0, 600.0);
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    s.set_inputs(Inputs::constant(1e300, u.t2));
    let e = s.do_step(1e-3).unwrap_err();
    assert!(!e.recoverable(), "{e}");
    assert_eq!(s.time, 0.0);
    assert!(s.outputs.w1.abs() < 100.0, "{}", s.outputs.w1);
    assert!(outputs_finite(&s.outputs));
}

#[test]
fn the_work_limit_is_recoverable_and_leaves_the_state_untouched() {
    let (p, u) = loaded(500.0, 600.0);
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    s.do_step(1e-3).unwrap();
    let mut reference = s.clone();
    let e = s.do_step_with_budget(1e-3, 5).unwrap_err();
    assert!(
        matches!(e, StepError::WorkLimit { steps: 5, h, .. } if h == 1e-3),
        "{e:?}"
    );
    assert!(e.recoverable());
    assert!(e.to_string().contains("smaller communication step"), "{e}");
    assert_eq!(s, reference);
    // The same state goes on exactly as if the failed call had never happened.
    s.do_step(1e-3).unwrap();
    reference.do_step(1e-3).unwrap();
    assert_eq!(s.outputs, reference.outputs);
}

#[test]
fn the_work_budget_leaves_room_at_nominal_load_and_grows_with_the_step() {
    let (p, u) = loaded(500.0, 1600.0);
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    let h = 1e-3;
    for _ in 0..50 {
        let (a, r, e) = s.step_counts();
        s.do_step(h).unwrap();
        let (a2, r2, e2) = s.step_counts();
        let spent = (a2 - a) + (r2 - r) + (e2 - e);
        assert!(
            spent * 2 < s.work_budget(h),
            "{spent} of {}",
            s.work_budget(h)
        );
    }
    assert!(s.work_budget(100.0) > 99 * s.work_budget(1.0) / 100 * 100);
}

#[test]
fn a_stiff_parameter_set_hits_the_work_limit_instead_of_running_for_minutes() {
    // Inertias of 1e-6 kg·m² raise ω_s about 3500-fold: h_max ≈ 30 ns, so the bound per
    // largest step alone would allow 3e9 internal steps per simulated second.
    let (mut p, _) = loaded(500.0, 600.0);
    p.j1 = 1e-6;
    p.j2 = 1e-6;
    let g = super::super::geometry::GearPairGeometry::new(&p.pair).unwrap();
    let f = 500.0 * p.pair.b * 1e3;
    let mut s = Simulation::new(&p, 0.0, Inputs::constant(f * g.r_b1, f * g.r_b2)).unwrap();
    assert!(WORK_STEPS_PER_MAX_STEP / s.integrator.h_max > 100.0 * WORK_STEPS_PER_SECOND_MAX);
    assert!(s.work_budget(1.0) <= WORK_BASE_STEPS + WORK_STEPS_PER_SECOND_MAX as u64);
    let before = s.clone();
    let e = s.do_step(1e-2).unwrap_err();
    assert!(
        matches!(e, StepError::WorkLimit { .. }) && e.recoverable(),
        "{e}"
    );
    assert_eq!(s.time, before.time);
}

#[test]
fn rejections_over_the_instance_life_do_not_end_a_run() {
    let (p, u) = loaded(500.0, 600.0);
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    s.integrator.rejected = 5_000_000;
    s.integrator.accepted = 50_000_000;
    s.do_step(1e-3).unwrap();
}

#[test]
fn a_long_communication_step_completes() {
    // 100 s in one call at nominal torques (heavy inertias keep the test cheap: the mesh
    // natural period, and so h_max, is about 300 × the locomotive's).
    let (mut p, u) = loaded(500.0, 0.0);
    p.j1 = 1e6;
    p.j2 = 1e6;
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    s.do_step(100.0).unwrap();
    assert_eq!(s.time, 100.0);
    assert!(
        (s.outputs.v_sigma - 1.0).abs() < 1e-6,
        "{}",
        s.outputs.v_sigma
    );
}

#[test]
fn no_static_equilibrium_is_refused_naming_the_cause() {
    let (mut p, u) = loaded(500.0, 600.0);
    p.stiffness_model = StiffnessModel::Constant;
    p.c_prime = 1e3;
    let e = Simulation::new(&p, 0.0, u).unwrap_err();
    assert_eq!(e.parameter, "c_prime");
    assert!(e.valid.contains("static equilibrium"), "{e}");
    // The same stiffness carries a small enough load (at rest: the soft mesh has a low
    // main resonance, and 600 rpm would be beyond the envelope's speed).
    p.w1_start = 0.0;
    let tiny = Inputs::constant(1e-3, 1e-3);
    if let Err(e) = Simulation::new(&p, 0.0, tiny) {
        panic!("{e}");
    }
    // A WB model under an absurd load: the load is named.
    let (q, _) = loaded(500.0, 600.0);
    let e = Simulation::new(&q, 0.0, Inputs::constant(0.0, 1e12)).unwrap_err();
    assert_eq!(e.parameter, "T2");
    // A coast load without back flanks.
    let r = ModelParams {
        j_bn: 0.02,
        ..q.clone()
    };
    let e = Simulation::new(&r, 0.0, Inputs::constant(0.0, -1e4)).unwrap_err();
    assert_eq!(e.parameter, "T2");
}

#[test]
fn a_start_speed_outside_the_envelope_is_refused() {
    let (mut p, u) = loaded(500.0, 0.0);
    p.j1 = 1e6;
    p.j2 = 1e6;
    p.w1_start = 1e4;
    let e = Simulation::new(&p, 0.0, u).unwrap_err();
    assert_eq!(e.parameter, "w1_start");
    assert!(e.valid.contains("rpm"), "{e}");
}

#[test]
fn a_vanishing_load_gives_finite_v_sigma() {
    let (p, _) = loaded(500.0, 600.0);
    let mut s = Simulation::new(&p, 0.0, Inputs::constant(0.0, 5e-324)).unwrap();
    assert!(outputs_finite(&s.outputs), "{:?}", s.outputs);
    assert_eq!(s.outputs.v_sigma, 0.0);
    for _ in 0..20 {
        s.do_step(1e-3).unwrap();
        assert!(outputs_finite(&s.outputs), "{:?}", s.outputs);
        assert_eq!(s.outputs.v_sigma, 0.0);
    }
}

#[test]
fn re_setting_equal_inputs_does_not_change_the_trajectory() {
    let (mut a, mut b, u) = twins(500.0, 600.0);
    for _ in 0..200 {
        // As an importer that sets the inputs before every step does (new reference time).
        a.set_inputs(Inputs { t_ref: a.time, ..u });
        a.do_step(1e-4).unwrap();
        b.do_step(1e-4).unwrap();
    }
    assert_eq!(a.outputs, b.outputs);
    assert_eq!(a.step_counts(), b.step_counts());
    // A changed slope is a change.
    let s = Inputs { dt2: 1.0, ..u };
    assert!(!a.same_inputs(&s));
}

#[test]
fn a_new_load_torque_updates_v_sigma_at_once() {
    let (p, u) = loaded(500.0, 600.0);
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    s.do_step(1e-3).unwrap();
    let v0 = s.outputs.v_sigma;
    s.set_inputs(Inputs {
        t2: 2.0 * u.t2,
        t_ref: s.time,
        ..u
    });
    let expect = s.outputs.f_mesh / (2.0 * u.t2 / s.mesh.geo.r_b2);
    assert_eq!(s.outputs.v_sigma, expect);
    assert!((s.outputs.v_sigma - 0.5 * v0).abs() < 1e-12 * v0);
}

#[test]
fn output_derivatives_match_a_difference_of_the_outputs() {
    let (mut p, u) = loaded(300.0, 1200.0);
    // The difference quotient over 1e-8 s is taken on the dense output: it must be
    // accurate well below the 1e-4 asked of the derivatives (the default tol is not).
    p.tol = 1e-8;
    let mut s = Simulation::new(&p, 0.0, Inputs { dt2: 1e3, ..u }).unwrap();
    let mut checked = 0;
    for _ in 0..40 {
        s.do_step(1e-4).unwrap();
        let (o0, d0) = (s.outputs, s.output_derivatives());
        let dt = 1e-8;
        let mut n = s.clone();
        n.do_step(dt).unwrap();
        let (o1, d1) = (n.outputs, n.output_derivatives());
        if o0.n_contact != o1.n_contact || o0.tooth_1 != o1.tooth_1 || o0.n_contact == 0 {
            continue; // a contact change inside the interval
        }
        checked += 1;
        let close = |name: &str, x0: f64, x1: f64, dx0: f64, dx1: f64, scale: f64| {
            let diff = (x1 - x0) / dt;
            let mean = 0.5 * (dx0 + dx1);
            assert!(
                (diff - mean).abs() <= 1e-4 * scale,
                "{name}: difference {diff} vs derivative {mean} (scale {scale})"
            );
        };
        let fs = s.derived.f_nominal * s.derived.omega_s;
        close(
            "dsigma",
            o0.dsigma,
            o1.dsigma,
            d0.dsigma,
            d1.dsigma,
            1e-6 * s.derived.omega_s,
        );
        close("w1", o0.w1, o1.w1, d0.w1, d1.w1, d0.w1.abs().max(1.0));
        close("phi2", o0.phi2, o1.phi2, d0.phi2, d1.phi2, o0.w2.abs());
        close("f_mesh", o0.f_mesh, o1.f_mesh, d0.f_mesh, d1.f_mesh, fs);
        close(
            "v_sigma",
            o0.v_sigma,
            o1.v_sigma,
            d0.v_sigma,
            d1.v_sigma,
            s.derived.omega_s,
        );
        for k in 0..3 {
            close(
                "f_pair",
                o0.f_pair[k],
                o1.f_pair[k],
                d0.f_pair[k],
                d1.f_pair[k],
                fs,
            );
        }
        let cs = s.derived.c_gamma * s.derived.omega_s;
        close("c_mesh", o0.c_mesh, o1.c_mesh, d0.c_mesh, d1.c_mesh, cs);
        assert_eq!(d0.v_sigma_max, 0.0);
        assert_eq!(d0.f_mean, 0.0);
    }
    assert!(checked > 20, "{checked}");
}

#[test]
fn a_state_round_trips_without_the_mesh_and_bad_states_are_refused() {
    let (p, u) = loaded(500.0, 600.0);
    let mut s = Simulation::new(&p, 0.0, u).unwrap();
    for _ in 0..7 {
        s.do_step(1e-3).unwrap();
    }
    let bytes = bincode::serialize(&s).unwrap();
    assert!(bytes.len() < 2_000, "{} bytes", bytes.len());
    let r: Simulation = bincode::deserialize(&bytes).unwrap();
    assert!(Arc::ptr_eq(&r.mesh, &s.mesh));
    assert_eq!(r, s);
    assert!(s.check_consistency().is_ok());
    let mut bad = s.clone();
    bad.integrator.tol.rtol = f64::NAN;
    assert!(bad.check_consistency().unwrap_err().contains("tolerances"));
    let e = bincode::deserialize::<Simulation>(&bincode::serialize(&bad).unwrap());
    assert!(e.unwrap_err().to_string().contains("tolerances"));
    let mut bad = s.clone();
    bad.time = bad.integrator.t + 1.0;
    assert!(bad.check_consistency().is_err());
    let mut bad = s.clone();
    bad.integrator.y[2] = f64::INFINITY;
    assert!(bad.check_consistency().is_err());
    let mut bad = s.clone();
    bad.integrator.h = 0.0;
    assert!(bad.check_consistency().is_err());
    // A contact mode that is not the state's: a pair on a piece the contact function does not
    // have (it once ended the next step with an index out of bounds), or on another piece.
    for piece in [200u8, 1] {
        let mut bad = s.clone();
        assert!(!bad.mode.pairs().is_empty());
        bad.mode.pieces_mut()[0] = if piece == 1 {
            bad.mode.pieces()[0] ^ 1
        } else {
            piece
        };
        let e = bad.check_consistency().unwrap_err();
        assert!(e.contains("contact mode"), "{e}");
        let e = bincode::deserialize::<Simulation>(&bincode::serialize(&bad).unwrap());
        assert!(e.unwrap_err().to_string().contains("contact mode"));
    }
}
