//! Tests of issue 21 ("Trust, third part") on the adapter: every output under a completed
//! step inside the validity envelope, corner-of-range parameter sets included; port inputs
//! outside what LocoDrive represents refused; restored states checked field by field.

use crate::model::{LocoDrive, LocoSim};
use crate::params::params_from_values;
use crate::variables::{Causality, VARIABLES, Values, VarKind, by_name, idx};
use fmi2_shell::model::{InputRamps, Model};
use fmi2_shell::snapshot::{Snapshot, crc32};
use fmi2_shell::state::ModelState;
use locodrive::envelope::{V_ENVELOPE, W_ENVELOPE};

/// The simulation initialized at t = 0 from `v`, the inputs without ramps.
fn initialized(v: &Values) -> Result<LocoSim, String> {
    LocoDrive::initialize(0.0, InputRamps::new(v, &[0.0; 4], &[0.0; 4]))
}

/// Every output of `sim` finite, speeds and train speed inside the envelope, the shaft
/// torques within 100 times what the shafts carry.
fn sane(sim: &LocoSim) -> Result<(), String> {
    let mut v = Values::start();
    LocoDrive::write_outputs(sim, &mut v);
    for (var, x) in VARIABLES.iter().zip(&v.0) {
        if var.causality == Causality::Output && !x.is_finite() {
            return Err(format!("{} = {x}", var.name));
        }
    }
    let p = &sim.drive.params;
    let checks = [
        ("w_m", v.get(idx::w_m).abs() <= W_ENVELOPE),
        ("w_w", v.get(idx::w_w).abs() <= W_ENVELOPE),
        ("v", v.get(idx::v).abs() <= V_ENVELOPE),
        ("T1", v.get(idx::T1).abs() <= 100.0 * p.t_max),
        (
            "T2",
            v.get(idx::T2).abs() <= 100.0 * p.mu0 * p.axle_load * p.r_w,
        ),
    ];
    match checks.iter().find(|(_, ok)| !ok) {
        Some((name, _)) => Err(format!(
            "{name} = {:e} beyond the envelope",
            v.get(by_name(name).unwrap())
        )),
        None => Ok(()),
    }
}

/// The reproduction: davis_b = 1e6 N.s/m, m_train = 1 kg, f11 = 1 N, w2 = 8 rad/s,
/// steps of 1e-4 s (below h_max). The Davis term's time constant on the train mass was not
/// part of the internal step: the train reached 8.8e83 m/s with fmi2OK. Now the internal
/// step resolves it and the train stops as it should, every output sane.
#[test]
fn a_large_davis_term_on_a_light_train_is_resolved() {
    let mut v = Values::start();
    v.set(idx::davis_b, 1e6);
    v.set(idx::m_train, 1.0);
    v.set(idx::f11, 1.0);
    v.set(idx::w2, 8.0);
    let mut sim = initialized(&v).unwrap();
    for k in 0..20 {
        LocoDrive::do_step(&mut sim, 1e-4).unwrap_or_else(|e| panic!("step {k}: {}", e.message));
        sane(&sim).unwrap_or_else(|e| panic!("step {k}: {e}"));
    }
    assert!(sim.drive.state.v.abs() < 5.0, "v = {}", sim.drive.state.v);
}

/// A step that would leave the envelope fails (not recoverable) naming the quantity, and
/// the simulation stays at its last communication point.
#[test]
fn a_step_outside_the_envelope_fails_and_stays() {
    let mut v = Values::start();
    v.set(idx::w1, 30.0);
    v.set(idx::w2, 30.0 * 53.0 / 65.0);
    let mut sim = initialized(&v).unwrap();
    sim.drive.state.v = 2.0 * V_ENVELOPE;
    let before = sim.clone();
    let e = LocoDrive::do_step(&mut sim, 1e-4).unwrap_err();
    assert!(!e.recoverable);
    assert!(
        e.message.starts_with("the train speed v would be 1999.99")
            && e.message
                .contains("m/s, beyond the envelope of 1000 m/s after the step"),
        "{}",
        e.message
    );
    assert_eq!(sim, before);
}

/// Corner-of-range parameter sets (each parameter at its minimum, its maximum or its
/// start value, seeded): a set is refused at initialization, or each step of 1e-4 s fails,
/// or it completes with every output sane. 4 of 150 such sets gave absurd outputs with
/// fmi2OK before (issue 21).
#[test]
fn corner_of_range_parameter_sets_never_complete_a_step_with_absurd_outputs() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let (mut refused, mut failed, mut completed) = (0, 0, 0);
    for _ in 0..400 {
        let mut v = Values::start();
        for (i, var) in VARIABLES.iter().enumerate() {
            if var.causality != Causality::Parameter || matches!(var.name, "control") {
                continue;
            }
            let x = match next() % 3 {
                0 => var.min,
                1 => var.max,
                _ => None,
            };
            if let Some(x) = x {
                v.set(i, x);
            }
            if var.kind == VarKind::Integer && var.name == "control" {
                v.set(i, (1 + next() % 2) as f64);
            }
        }
        v.set(idx::control, (1 + next() % 2) as f64);
        let w1 = [0.0, 8.0, 60.0][(next() % 3) as usize];
        v.set(idx::w1, w1);
        v.set(idx::w2, w1 * 53.0 / 65.0);
        if params_from_values(&v).is_err() {
            refused += 1;
            continue;
        }
        let Ok(mut sim) = initialized(&v) else {
            refused += 1;
            continue;
        };
        for _ in 0..3 {
            match LocoDrive::do_step(&mut sim, 1e-4) {
                Ok(()) => {
                    completed += 1;
                    sane(&sim).unwrap_or_else(|e| panic!("{e} with {:?}", sim.drive.params));
                }
                Err(_) => {
                    failed += 1;
                    break;
                }
            }
        }
    }
    assert!(
        completed > 100,
        "{refused} refused, {failed} failed, {completed} steps"
    );
}

/// A snapshot of an instance at its first communication point with `values`.
fn snapshot(values: &Values) -> Snapshot<LocoDrive> {
    let mut s = Snapshot::<LocoDrive>::new();
    s.values = values.clone();
    let sim = initialized(values).unwrap();
    LocoDrive::write_outputs(&sim, &mut s.values);
    s.sim = Some(sim);
    s.state = ModelState::StepComplete;
    s
}

/// The serialized form of `s` changed by `change` (on the snapshot) with its checksum
/// recomputed, read back: the refusal.
fn refusal(s: &Snapshot<LocoDrive>, change: impl Fn(&mut LocoSim)) -> String {
    let mut s = s.clone();
    change(s.sim.as_mut().unwrap());
    let mut bytes = s.serialize();
    let n = bytes.len() - 4;
    let crc = crc32(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
    Snapshot::<LocoDrive>::deserialize(&bytes).unwrap_err()
}

/// A change of a restored simulation.
type Change = Box<dyn Fn(&mut LocoSim)>;

/// States that pass the checksum but lie are refused by field: a controller gain of 1e300
/// (the parameters were compared after the controller had been copied), any other
/// parameter, a tunable out of range, a port beyond what LocoDrive represents, a state
/// outside the envelope.
#[test]
fn restored_states_are_checked_field_by_field() {
    let mut v = Values::start();
    v.set(idx::control, 2.0);
    v.set(idx::w1, 30.0);
    v.set(idx::w2, 30.0 * 53.0 / 65.0);
    let s = snapshot(&v);
    let intact = s.serialize();
    assert_eq!(Snapshot::<LocoDrive>::deserialize(&intact).unwrap(), s);
    let cases: [(&str, Change); 6] = [
        (
            "the restored parameter kp = 1e300 differs from the variable kp = 20000",
            Box::new(|sim| {
                if let locodrive::Control::Speed { kp, .. } = &mut sim.drive.params.control {
                    *kp = 1e300;
                }
            }),
        ),
        (
            "the restored parameter k_q = 2000000 differs from the variable k_q = 1000000",
            Box::new(|sim| sim.drive.params.k_q = 2e6),
        ),
        (
            "the restored tunable v_set = 1e300 m/s is outside its valid range [-150, 150]",
            Box::new(|sim| {
                if let locodrive::Control::Speed { v_set, .. } = &mut sim.drive.params.control {
                    *v_set = 1e300;
                }
            }),
        ),
        (
            "the restored controller TractiveEffort",
            Box::new(|sim| {
                sim.drive.params.control = locodrive::Control::TractiveEffort { command: 1.0 }
            }),
        ),
        (
            "the restored field ports.phi1 = NaN is not finite",
            Box::new(|sim| sim.ports.phi1 = f64::NAN),
        ),
        (
            "the restored drive state: the train speed v would be 50000 m/s",
            Box::new(|sim| sim.drive.state.v = 5e4),
        ),
    ];
    for (expect, change) in cases {
        let e = refusal(&s, change);
        assert!(e.starts_with(expect), "{e}\nexpected: {expect}");
    }
}

/// Inputs outside what LocoDrive represents are refused when set, with the range.
#[test]
fn port_inputs_outside_the_range_are_refused_with_it() {
    let e = LocoDrive::check_input(idx::phi1, 1e150).unwrap_err();
    assert_eq!(
        e,
        "input phi1 = 1.0000e150 rad is outside the range LocoDrive represents [-1.0000e9, 1.0000e9] rad"
    );
    let e = LocoDrive::check_input(idx::w2, -3e4).unwrap_err();
    assert_eq!(
        e,
        "input w2 = -30000 rad/s is outside the range LocoDrive represents [-10000, 10000] rad/s"
    );
    LocoDrive::check_input(idx::phi2, -1e9).unwrap();
    LocoDrive::check_input(idx::w1, 1e4).unwrap();
}

/// Numbers in the messages are short: a parameter of 1e300 is written 1e300, not in 301
/// digits (issue 21, item 7).
#[test]
fn a_huge_parameter_is_named_in_a_short_form() {
    let mut v = Values::start();
    v.set(idx::k_q, 1e300);
    let e = params_from_values(&v).unwrap_err();
    assert_eq!(
        e,
        "parameter k_q = 1e300 is outside its valid range [1, 1e12]"
    );
}

/// Steps of 1e-4 s for 0.1 s with the ports moving at `w1`, `w2` (rad/s) from rest: the
/// warnings of the steps.
fn coupling_warnings(w1: f64, w2: f64) -> Vec<String> {
    let mut v = Values::start();
    v.set(idx::w1, w1);
    v.set(idx::w2, w2);
    let mut sim = initialized(&v).unwrap();
    let mut warnings = Vec::new();
    for _ in 0..1000 {
        LocoDrive::set_inputs(&mut sim, InputRamps::new(&v, &[0.0; 4], &[0.0; 4]));
        if let Some(w) = LocoDrive::step_warning(&mut sim, 1e-4) {
            warnings.push(w);
        }
        LocoDrive::do_step(&mut sim, 1e-4).unwrap();
    }
    warnings
}

/// Ports swapped (the wheel's motion at phi1/w1, the pinion's at phi2/w2) or the wheel
/// mis-signed are warned of once, with the likely cause; ports in the gear ratio are not
/// (issue 21, item 5: GearMesh + LocoDrive ran 10 s swapped without a word).
#[test]
fn a_swapped_or_mis_signed_coupling_is_warned_of_once() {
    let (w1, ratio) = (60.0, 65.0 / 53.0);
    assert!(coupling_warnings(w1, w1 / ratio).is_empty());
    let swapped = coupling_warnings(w1 / ratio, w1);
    assert_eq!(swapped.len(), 1, "{swapped:?}");
    assert!(
        swapped[0].starts_with("the port motion contradicts the gear at the ports: since initialization the wheel port phi2 turned by 0.")
            && swapped[0].contains("the ports are likely swapped"),
        "{}",
        swapped[0]
    );
    let signed = coupling_warnings(w1, -w1 / ratio);
    assert_eq!(signed.len(), 1, "{signed:?}");
    assert!(
        signed[0].contains("a port is likely mis-signed"),
        "{}",
        signed[0]
    );
}
