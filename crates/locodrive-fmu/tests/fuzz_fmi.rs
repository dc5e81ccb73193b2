//! Randomized FMI call sequences against LocoDrive's shared library (seeded, reproducible),
//! with the harness GearMesh's tests/fuzz_fmi.rs uses (crates/fmi2-testkit): right and
//! wrong order, good and absurd arguments, parameters inside, at and outside their declared
//! ranges (the tunable command and v_set between steps too), port motion sensible, abrupt
//! or absurd, FMU states saved, restored, serialized and corrupted. The oracle asserts the
//! status of every call and that no Real read with fmi2OK is non-finite; batches run in
//! child processes under a watchdog (docs/ROBUSTNESS.md, "LocoDrive").
//!
//! Short form (normal suite): 300 sequences. Long form:
//!     LOCODRIVE_FUZZ_FIRST=100000 LOCODRIVE_FUZZ_SEQUENCES=30000 \
//!       cargo nextest run -p locodrive-fmu --test fuzz_fmi -E 'test(sequences)' --no-capture
//! (its result is in docs/ROBUSTNESS.md, "LocoDrive").
//! One sequence again: LOCODRIVE_FUZZ_FIRST=<seed> LOCODRIVE_FUZZ_SEQUENCES=1.
//! The library is LOCODRIVE_SO if set (tests/run_all.sh: the shipped binary), else
//! target/release/liblocodrive_fmu.so (built here when missing or older than the sources).

fmi2_testkit::variable_table!(table);

use fmi2_testkit::fuzz::{InputSet, Rng, Target, WILD, params_of};
use std::path::{Path, PathBuf};

/// Gear ratio z2/z1 of GearMesh's default pair.
const RATIO: f64 = 65.0 / 53.0;

/// Port speeds in the gear ratio (pinion at rest up to 573 rpm); or, wild, an angle set
/// anew (the shaft twists at once: a torque step) or one absurd value.
fn inputs(rng: &mut Rng) -> InputSet {
    let w1: f64 = rng.pick(&[0.0, 10.0, 30.0, 60.0]);
    let mut names = vec!["w1", "w2"];
    let mut values = vec![w1, w1 / RATIO];
    let wild = rng.chance(0.3);
    if wild {
        if rng.chance(0.3) {
            names.push(rng.pick(&["phi1", "phi2"]));
            values.push(rng.pick(&[0.0, 0.5, -3.0, 1e3]));
        } else {
            let k = rng.below(2);
            values[k] = rng.pick(&WILD);
        }
    }
    InputSet {
        names,
        values,
        wild,
    }
}

/// The default step warning: 1/20 of the period of the motor shaft against the motor
/// inertia, 2π/√(k_ms/j_m)/20 with k_ms = 2e6 N·m/rad, j_m = 10 kg·m² (docs/LOCODRIVE.md).
fn default_h_warn() -> f64 {
    2.0 * std::f64::consts::PI / (2.0e6f64 / 10.0).sqrt() / 20.0
}

/// LocoDrive as the harness sees it: the port motion as inputs, steps above h_warn warn.
fn target() -> Target {
    Target {
        name: "LocoDrive",
        env: "LOCODRIVE",
        guid: table::GUID,
        vars: table::VARIABLES,
        params: params_of(table::VARIABLES),
        inputs,
        ramped: &["w1", "w2", "phi1"],
        slopes: &[0.0, 100.0, -100.0, f64::NAN],
        warn_above: Some(default_h_warn()),
        may_discard: false,
        calls_spread: 150,
        restart_bias: 0.5,
        derivatives_may_fail_wild: true,
        corners: false,
        envelope: Some(envelope),
    }
}

/// LocoDrive's validity envelope as the harness checks it after every completed step,
/// with the bounds over the whole declared parameter ranges (crates/locodrive/src/envelope.rs
/// bounds them by the parameters as set): speeds within 1e5 rad/s, the train within 1e3 m/s,
/// shaft torques within 100 times the largest t_max (1e7 N.m) or adhesion limit
/// (2 · 1e7 N · 2 m), kinetic and strain energy within what those speeds and torques allow.
fn envelope(name: &str, x: f64) -> Option<String> {
    let max = match name {
        "w_m" | "w_w" => 1e5,
        "v" => 1e3,
        "T1" | "T_m" => 100.0 * 1e7,
        "T2" => 100.0 * 2.0 * 1e7 * 2.0,
        "F_x" => 2.0 * 1e7 * 2.0,
        // ½ J ω² of motor and wheelset (1e6 kg.m2 at 1e5 rad/s) and ½ m v² of the train
        // (1e8 kg at 1e3 m/s).
        "E_kin" => 0.5 * (2.0 * 1e6 * 1e10 + 1e8 * 1e6),
        // (k θ)²/(2k) with k θ within the torque bound and k >= 1 N.m/rad.
        "E_strain" => 0.5 * (4e9f64).powi(2) * 2.0,
        _ => return None,
    };
    (x.abs() > max).then(|| format!("beyond the envelope bound {max:e}"))
}

/// The corner-of-range form: each sequence starts from a parameter set at the corners of
/// the declared ranges (each parameter at its minimum, maximum or start value), the same
/// calls otherwise; its own seeds (LOCODRIVE_CORNERS_FUZZ_FIRST, _SEQUENCES).
fn corner_target() -> Target {
    Target {
        env: "LOCODRIVE_CORNERS",
        corners: true,
        ..target()
    }
}

fn library() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    target().library(&root, "locodrive-fmu", "liblocodrive_fmu.so")
}

/// The harness sees every parameter of the description, with the declared ranges.
#[test]
fn the_harness_sets_every_parameter() {
    let t = target();
    let n = table::VARIABLES
        .iter()
        .filter(|v| v.causality == table::Causality::Parameter)
        .count();
    assert_eq!(t.params.len(), n);
    let cmd = t.params.iter().find(|p| p.name == "command").unwrap();
    assert!(cmd.tunable && cmd.lo == -1.0 && cmd.hi == 1.0);
    let ctl = t.params.iter().find(|p| p.name == "control").unwrap();
    assert!(ctl.integer && !ctl.tunable && ctl.lo == 1.0 && ctl.hi == 2.0);
    assert!((default_h_warn() - 7.0248e-4).abs() < 1e-7);
}

/// Child of `corner_of_range_sequences` (runs only with LOCODRIVE_CORNERS_FUZZ_CHILD set).
#[test]
fn fuzz_child_corners() {
    corner_target().fuzz_child();
}

/// Corner-of-range parameter sets (issue 21): 200 sequences in the normal suite, every
/// completed step with its outputs finite and inside the envelope. Long form:
///     LOCODRIVE_CORNERS_FUZZ_FIRST=100000 LOCODRIVE_CORNERS_FUZZ_SEQUENCES=30000 \
///       cargo nextest run -p locodrive-fmu --test fuzz_fmi -E 'test(corner)' --no-capture
#[test]
fn corner_of_range_sequences() {
    let t = corner_target();
    let (n, stats) = t.fuzz_parent(&library(), "fuzz_child_corners", 200);
    println!(
        "{} corners: {n} sequences as the oracle says: {stats}",
        t.name
    );
}

fmi2_testkit::fuzz_tests! {
    target: target(),
    library: library(),
    sequences: 300,
}
