//! Randomized FMI call sequences against GearMesh's shared library (seeded, reproducible),
//! with the harness of the test kit (crates/fmi2-testkit, `fuzz`; shared with LocoDrive's
//! crates/locodrive-fmu/tests/fuzz_fmi.rs): right and wrong order, good and absurd
//! arguments, FMU states saved, restored, serialized and corrupted. Each batch runs in a
//! child process under a watchdog; for every call the child asserts the status the standard
//! (and docs/ROBUSTNESS.md) prescribes, and that no Real read with fmi2OK is non-finite. A
//! crash, a hang or a wrong status fails the test with the seed.
//!
//! Short form (normal suite): 600 sequences. Long form:
//!     GEARMESH_FUZZ_FIRST=10000 GEARMESH_FUZZ_SEQUENCES=6000 \
//!       cargo nextest run -p gearmesh --test fuzz_fmi -E 'test(sequences)'
//! One sequence again: GEARMESH_FUZZ_FIRST=<seed> GEARMESH_FUZZ_SEQUENCES=1.
//! The library is GEARMESH_SO if set, else target/release/libgearmesh.so (built here when
//! missing or older than the sources). tests/valgrind.sh runs a short form under valgrind.

use fmi2_testkit::fuzz::{InputSet, Rng, Target, WILD, params_of};
use gearmesh::interface::variables::{GUID, VARIABLES};
use std::path::{Path, PathBuf};

/// Balanced torques for a specific load at the default geometry, or one absurd torque.
fn inputs(rng: &mut Rng) -> InputSet {
    let load: f64 = rng.pick(&[0.0, 100.0, 300.0, 500.0, 700.0]);
    let f = load * 1e3 * 0.15;
    let mut values = vec![f * 0.298_816_9, f * 0.366_482_5];
    let wild = rng.chance(0.3);
    if wild {
        values[rng.below(2)] = rng.pick(&WILD);
    }
    InputSet {
        names: vec!["T1", "T2"],
        values,
        wild,
    }
}

/// GearMesh as the harness sees it: its variable table and GUID, the torques as inputs;
/// steps never warn and may be discarded at the work limit.
fn target() -> Target {
    Target {
        name: "GearMesh",
        env: "GEARMESH",
        guid: GUID,
        vars: VARIABLES,
        params: params_of(VARIABLES),
        inputs,
        ramped: &["T1", "T2"],
        slopes: &[0.0, 1e5, -1e5, f64::NAN],
        warn_above: None,
        may_discard: true,
        calls_spread: 50,
        restart_bias: 0.0,
        derivatives_may_fail_wild: false,
        corners: false,
        envelope: None,
    }
}

fn library() -> PathBuf {
    target().library(
        Path::new(env!("CARGO_MANIFEST_DIR")),
        "gearmesh",
        "libgearmesh.so",
    )
}

fmi2_testkit::fuzz_tests! {
    target: target(),
    library: library(),
    sequences: 600,
}
