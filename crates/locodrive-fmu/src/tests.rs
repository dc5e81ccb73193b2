//! Tests of the adapter: the value store to the drive and back, the refusals by name, the
//! step limits and the port motion between communication points.

use crate::model::{LocoDrive, LocoSim};
use crate::params::params_from_values;
use crate::variables::{Causality, VARIABLES, Values, Variability, by_name, idx, slot};
use fmi2_shell::model::{InputRamps, Model};
use locodrive::limits::{BLOW_UP_FACTOR, H_WARN_FRACTION, Limits};
use locodrive::{Drive, LocoParams, Ports};
use std::f64::consts::PI;

fn start_values() -> Values {
    Values::start()
}

/// The simulation initialized at t = 0 from `v`, the inputs without ramps.
fn initialized(v: &Values) -> LocoSim {
    LocoDrive::initialize(0.0, InputRamps::new(v, &[0.0; 4], &[0.0; 4])).unwrap()
}

/// The description's defaults are the physics crate's (docs/LOCODRIVE.md).
#[test]
fn start_values_are_the_crate_defaults() {
    let p = params_from_values(&start_values()).unwrap();
    assert_eq!(p, LocoParams::default());
}

/// Every bad value is refused with the parameter's name and range.
#[test]
fn bad_parameters_are_named_with_their_range() {
    for (name, x, expect) in [
        (
            "k_ms",
            -1.0,
            "parameter k_ms = -1 is outside its valid range [1, 1e12]",
        ),
        (
            "control",
            3.0,
            "parameter control = 3 is outside its valid range [1, 2]",
        ),
        ("command", 1.5, "parameter command = 1.5 is outside"),
        ("j_w", f64::NAN, "parameter j_w = NaN is outside"),
        (
            "n_axles",
            0.0,
            "parameter n_axles = 0 is outside its valid range [1, 64]",
        ),
    ] {
        let mut v = start_values();
        v.set(by_name(name).unwrap(), x);
        let e = params_from_values(&v).unwrap_err();
        assert!(e.starts_with(expect), "{e}");
    }
}

/// The step limits follow from the shaft frequencies of the defaults: the motor shaft is
/// the stiffer (√(2e6/10) = 447.2 rad/s against √(1e6/500) = 44.7 rad/s).
#[test]
fn limits_of_the_defaults() {
    let l = Limits::of(&LocoParams::default());
    assert!((l.omega_ms - 447.213_595_5).abs() < 1e-6);
    assert!((l.omega_q - 44.721_359_55).abs() < 1e-7);
    let period = 2.0 * PI / l.omega_ms;
    assert!((l.h_max - period / 50.0).abs() < 1e-15);
    assert!((l.h_warn - period / 20.0).abs() < 1e-15);
}

/// Settings beyond the cost limit are refused naming the parameter and the values that
/// would do; the value named as valid is accepted (found by tests/fuzz_fmi.rs: j_w at
/// its declared minimum made a step of 0.1 ms take 1.3e9 internal steps).
#[test]
fn costly_settings_are_refused_with_what_would_do() {
    let at = |name: &str, x: f64, v: &mut Values| v.set(by_name(name).unwrap(), x);
    // The creep force's time constant on a wheelset of 1e-6 kg.m2.
    let mut v = start_values();
    at("j_w", 1e-6, &mut v);
    let e = params_from_values(&v).unwrap_err();
    assert!(
        e.starts_with("parameter j_w = 0.000001 kg.m2 is invalid with f11"),
        "{e}"
    );
    let valid: f64 = e
        .split("valid is j_w >= ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    at("j_w", valid * 1.001, &mut v);
    params_from_values(&v).unwrap();
    at("j_w", valid * 0.999, &mut v);
    params_from_values(&v).unwrap_err();
    // The motor shaft: j_m at its minimum with a stiff shaft.
    let mut v = start_values();
    at("j_m", 1e-6, &mut v);
    at("k_ms", 1e12, &mut v);
    let e = params_from_values(&v).unwrap_err();
    assert!(
        e.starts_with(
            "parameter j_m = 0.000001 kg.m2 is invalid with k_ms = 1000000000000 N.m/rad"
        ),
        "{e}"
    );
    assert!(
        e.contains("valid is j_m >= 2.5330e-2 kg.m2 (or k_ms <= 3.9478e7 N.m/rad)"),
        "{e}"
    );
    // The defaults are far from the limit.
    let d = Drive::new(LocoParams::default(), 0.0, Ports::default()).unwrap();
    assert!((1.0 / d.max_substep() - 2.5955e4).abs() < 10.0);
}

/// A communication step beyond the work limit is discarded before it starts and leaves
/// the simulation as it was; a smaller one then runs.
#[test]
fn a_step_beyond_the_work_limit_is_discarded() {
    let v = start_values();
    let mut sim = initialized(&v);
    let before = sim.clone();
    let e = LocoDrive::do_step(&mut sim, 1e3).unwrap_err();
    assert!(
        e.recoverable
            && e.message
                .starts_with("work limit: the step needs 2.596e7 internal steps"),
        "{}",
        e.message
    );
    assert_eq!(sim, before);
    LocoDrive::do_step(&mut sim, 0.01).unwrap();
    assert_eq!(sim.drive.time, 0.01);
}

/// An angle's derivative set between steps (its reference time moves, its value does
/// not) leaves the port angle where the speed took it; a new angle value is taken.
#[test]
fn an_angle_derivative_does_not_reset_the_angle() {
    let mut v = start_values();
    v.set(idx::w1, 60.0);
    v.set(idx::w2, 60.0 * 53.0 / 65.0);
    let mut slope = [0.0; 4];
    let mut set_at = [0.0; 4];
    fn u<'a>(v: &'a Values, slope: &'a [f64], set_at: &'a [f64]) -> InputRamps<'a, LocoDrive> {
        InputRamps {
            values: v,
            slope,
            set_at,
        }
    }
    let mut sim = LocoDrive::initialize(0.0, u(&v, &slope, &set_at)).unwrap();
    LocoDrive::do_step(&mut sim, 0.5).unwrap();
    let twist = sim.twists().0;
    assert!(twist.abs() < 0.01, "{twist}");
    // fmi2SetRealInputDerivatives(phi1, 0) at t = 0.5 s.
    slope[slot::phi1] = 0.0;
    set_at[slot::phi1] = 0.5;
    LocoDrive::set_inputs(&mut sim, u(&v, &slope, &set_at));
    assert_eq!(sim.twists().0, twist);
    // fmi2SetReal(phi1 = 30 rad) at t = 0.5 s: taken.
    v.set(idx::phi1, 30.0);
    LocoDrive::set_inputs(&mut sim, u(&v, &slope, &set_at));
    assert_eq!(sim.ports.phi1, 30.0);
}

/// Under speed control a wheel speed of 1e12 rad/s (an absurd input, taken: every output
/// stays finite at the start) makes the state non-finite within the first step: the step
/// fails with the blow-up error, not with a panic (the controller's clamp to ±NaN
/// panicked, found by tests/fuzz_fmi.rs).
#[test]
fn a_non_finite_state_fails_the_step_without_a_panic() {
    let mut v = start_values();
    v.set(idx::control, 2.0);
    v.set(idx::w1, 30.0);
    v.set(idx::w2, 1e12);
    let mut sim = initialized(&v);
    let before = sim.clone();
    let e = LocoDrive::do_step(&mut sim, 0.01).unwrap_err();
    assert!(!e.recoverable, "{}", e.message);
    assert!(
        e.message.starts_with("the drive state is no longer finite")
            || e.message.contains("carries"),
        "{}",
        e.message
    );
    assert_eq!(sim, before);
}

/// A stiff shaft damper or a light train mass inside the declared ranges: the internal
/// step resolves it and the drive runs (the Runge–Kutta steps diverged before:
/// d_ms = 1e6 N.m.s/rad gave |λ dt| = d_ms/j_m · 3.85e-5 s = 3.9, beyond its stability
/// limit 2.78; found by tests/fuzz_fmi.rs as NaN states with every parameter in range);
/// beyond the cost limit such a setting is refused naming the damper or the train mass.
#[test]
fn stiff_dampers_and_light_train_masses_run_or_are_refused_by_name() {
    for (name, x) in [("d_ms", 1e6), ("d_q", 5e7), ("m_train", 1e3)] {
        let mut v = start_values();
        v.set(by_name(name).unwrap(), x);
        v.set(idx::w1, 30.0);
        v.set(idx::w2, 30.0 * 53.0 / 65.0);
        let mut sim = initialized(&v);
        for _ in 0..10 {
            LocoDrive::do_step(&mut sim, 1e-3).unwrap_or_else(|e| panic!("{name}: {}", e.message));
        }
        let (tw_ms, tw_q) = sim.twists();
        assert!(
            tw_ms.abs() < 0.1 && tw_q.abs() < 0.1,
            "{name}: {tw_ms} {tw_q}"
        );
    }
    for (set, expect) in [
        (
            vec![("j_m", 1e-6)],
            "parameter d_ms = 330 N.m.s/rad is invalid with j_m = 0.000001 kg.m2: the motor shaft damper's time constant j_m / d_ms = 3.0303e-9 s needs 6.600e8 internal steps per simulated second, more than the limit of 1e7 (the defaults need 2.6e4); valid is d_ms <= 5.0000e0 N.m.s/rad (or j_m >= 6.6000e-5 kg.m2)",
        ),
        (
            vec![("d_ms", 1e9)],
            "parameter d_ms = 1000000000 N.m.s/rad is invalid with j_m = 10 kg.m2",
        ),
        (
            vec![("m_train", 1.0), ("n_axles", 64.0)],
            "parameter m_train = 1 kg is invalid with n_axles = 64, f11 = 11865600 N, v_creep_min = 1 m/s, polach_ka + polach_ks = 1.4: the creep force's time constant on the axle's train mass",
        ),
    ] {
        let mut v = start_values();
        for (name, x) in &set {
            v.set(by_name(name).unwrap(), *x);
        }
        let e = params_from_values(&v).unwrap_err();
        assert!(e.starts_with(expect), "{e}");
    }
    // m_train >= 2e-7 s · (polach_ka + polach_ks) f11 / v_creep_min · n_axles = 212.6 kg.
    let mut v = start_values();
    v.set(idx::n_axles, 64.0);
    v.set(idx::m_train, 213.0);
    params_from_values(&v).unwrap();
    v.set(idx::m_train, 212.0);
    params_from_values(&v).unwrap_err();
}

/// The constants the description publishes for the masters are the drive's own.
#[test]
fn published_constants_are_the_drives() {
    for (i, value) in [
        (idx::blow_up_factor, BLOW_UP_FACTOR),
        (idx::step_warn_fraction, H_WARN_FRACTION),
    ] {
        let v = &VARIABLES[i];
        assert_eq!(v.start, Some(value), "{}", v.name);
        assert_eq!(
            (v.causality, v.variability),
            (Causality::Local, Variability::Constant),
            "{}",
            v.name
        );
        assert_eq!(Values::start().get(i), value, "{}", v.name);
    }
}
