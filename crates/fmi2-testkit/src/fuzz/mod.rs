//! The randomized FMI call-sequence harness, for any FMU of this repository built on the
//! generic shell: seeded sequences of FMI calls (right and wrong order, good and absurd
//! arguments, parameters inside, at and outside their declared ranges, FMU states saved,
//! restored, serialized and corrupted) against the model's shared library loaded with
//! dlopen. An oracle of the FMI state machine asserts the status of every call and that no
//! Real read with fmi2OK is non-finite. Batches run in child processes under a watchdog, so
//! a crash or a hang fails the test with the seed.
//!
//! A model is described by a [`Target`]: its variable table and GUID (the ones its build
//! generated from its modelDescription.xml), the inputs it takes, what its steps may answer,
//! the environment-variable prefix of its knobs and its library. Used by tests/fuzz_fmi.rs
//! (GearMesh) and crates/locodrive-fmu/tests/fuzz_fmi.rs (LocoDrive); docs/ROBUSTNESS.md,
//! "Randomized call sequences".
//!
//! The rooms: [`rng`] (the seeded numbers), `oracle` (the model of the instance),
//! [`action`] (what one call may be, drawn and dispatched), `lifecycle`, `values` and
//! `states` (one function per action), `sequence` (one sequence from its seed),
//! `process` (child processes, watchdog, load/unload), [`stats`].

pub mod action;
mod context;
mod lifecycle;
mod oracle;
mod process;
pub mod rng;
mod sequence;
mod states;
pub mod stats;
mod values;

pub use action::Action;
pub use rng::{Rng, WILD};
pub use stats::Stats;

use fmi2_shell::vars::{Causality, VarInfo, VarKind, Variability};
use std::path::{Path, PathBuf};

/// One parameter as the sequences set it: its declared range, or its valid values.
#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    /// Variable name.
    pub name: &'static str,
    /// Declared minimum (SI); the smallest item of an Enumeration.
    pub lo: f64,
    /// Declared maximum (SI); the largest item of an Enumeration.
    pub hi: f64,
    /// Set with fmi2SetInteger (Integer or Enumeration).
    pub integer: bool,
    /// The valid values of an Enumeration (empty otherwise).
    pub items: &'static [(&'static str, i32)],
    /// Tunable: settable between steps too (refused there when invalid).
    pub tunable: bool,
}

impl ParamSpec {
    /// Whether `x` is a valid value of this parameter on its own.
    fn valid(&self, x: f64) -> bool {
        if !self.items.is_empty() {
            return self.items.iter().any(|(_, v)| *v as f64 == x);
        }
        x.is_finite() && x >= self.lo && x <= self.hi && (!self.integer || x.fract() == 0.0)
    }
}

/// Values for one fmi2SetReal of inputs.
pub struct InputSet {
    /// The inputs set.
    pub names: Vec<&'static str>,
    /// Their values.
    pub values: Vec<f64>,
    /// Absurd or abrupt values: initialization or a step may fail on them.
    pub wild: bool,
}

/// An FMU under test.
pub struct Target {
    /// Model name ("GearMesh"): messages, and a check that nothing of it reaches stderr.
    pub name: &'static str,
    /// Prefix of the environment variables (PREFIX_FUZZ_SEQUENCES, PREFIX_SO, ...).
    pub env: &'static str,
    /// GUID of the model description the library was built from.
    pub guid: &'static str,
    /// The variable table.
    pub vars: &'static [VarInfo],
    /// The parameters the sequences set (`params_of`).
    pub params: Vec<ParamSpec>,
    /// Draws the values of one fmi2SetReal of inputs.
    pub inputs: fn(&mut Rng) -> InputSet,
    /// Inputs given derivatives (a non-zero slope counts as wild).
    pub ramped: &'static [&'static str],
    /// The slopes tried on them.
    pub slopes: &'static [f64],
    /// With the start values, fmi2DoStep returns fmi2Warning for a step above this (once per
    /// larger step); `None`: it never warns.
    pub warn_above: Option<f64>,
    /// With the start values and good inputs a step may return fmi2Discard (work limit).
    pub may_discard: bool,
    /// After wild inputs an output derivative may be refused (not finite).
    pub derivatives_may_fail_wild: bool,
    /// Calls per sequence: 10 + a number below this.
    pub calls_spread: usize,
    /// Chance that a call in the Error or Terminated state is an fmi2Reset followed (mostly)
    /// by a normal start, so that more of a sequence steps (0: never forced).
    pub restart_bias: f64,
    /// Corner-of-range sequences: right after instantiation every parameter is set to its
    /// declared minimum, its maximum or left at its start value (one third each), so that
    /// combinations of extremes are stepped (false: the parameters are only set by the
    /// sequence's own calls).
    pub corners: bool,
    /// The validity envelope of the outputs: after every step that returned fmi2OK or
    /// fmi2Warning, every Real output is read and must be finite and pass this check
    /// (output name, value; `Some(why)` is a violation). `None`: finite only, read when drawn.
    pub envelope: Option<fn(&str, f64) -> Option<String>>,
}

/// The parameters of a variable table as the sequences set them: every Real and Integer
/// parameter with its declared range, every Enumeration with its items.
pub fn params_of(vars: &'static [VarInfo]) -> Vec<ParamSpec> {
    vars.iter()
        .filter(|v| v.causality == Causality::Parameter && v.kind != VarKind::Boolean)
        .map(|v| {
            let (lo, hi) = if v.kind == VarKind::Enumeration {
                let vals = v.items.iter().map(|(_, x)| *x as f64);
                (
                    vals.clone().fold(f64::INFINITY, f64::min),
                    vals.fold(f64::NEG_INFINITY, f64::max),
                )
            } else {
                (
                    v.min.unwrap_or(-1e300).max(-1e300),
                    v.max.unwrap_or(1e300).min(1e300),
                )
            };
            ParamSpec {
                name: v.name,
                lo,
                hi,
                integer: v.kind.access() == VarKind::Integer,
                items: v.items,
                tunable: v.variability == Variability::Tunable,
            }
        })
        .collect()
}

impl Target {
    /// Value reference of the Real, Integer or Enumeration variable `name`.
    pub fn vr(&self, name: &str) -> u32 {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.name))
            .vr
    }

    fn env_name(&self, knob: &str) -> String {
        format!("{}_{knob}", self.env)
    }

    fn env_u64(&self, knob: &str, default: u64) -> u64 {
        std::env::var(self.env_name(knob))
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(default)
    }

    /// The shared library to test: PREFIX_SO if set, else the release build of `package`
    /// in the workspace at `root` (see [`crate::library`]).
    pub fn library(&self, root: &Path, package: &str, file: &str) -> PathBuf {
        crate::api::library(self.env, root, package, file)
    }
}
