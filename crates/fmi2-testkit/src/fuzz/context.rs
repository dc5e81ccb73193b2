//! The context the actions of one randomized sequence share (`Seq`): the target and its
//! library, the instance, the generator, the oracle's model and the FMU states taken. Its own
//! room, so that the actions (`action`, `lifecycle`, `values`, `states`) and the sequence
//! that draws them (`sequence`) both depend on it and not on each other.

use super::Target;
use super::oracle::Model;
use super::rng::Rng;
use super::stats::Stats;
use crate::api::Api;
use crate::log::Log;
use fmi2_shell::sys::*;

/// What the actions of one sequence work on: the target and its library, the instance,
/// the generator, the oracle's model and the FMU states taken (each with the model it was
/// taken in).
pub(crate) struct Seq<'a> {
    pub t: &'a Target,
    pub api: &'a Api,
    pub c: fmi2Component,
    pub log: &'a Log,
    pub rng: Rng,
    pub seed: u64,
    /// Index of the call being made, and of the call that (re)started the instance.
    pub k: usize,
    pub phase: usize,
    pub m: Model,
    /// The model before the current call (for the messages).
    pub before: Model,
    pub states: Vec<(fmi2FMUstate, Model)>,
    pub stats: Stats,
    /// PREFIX_FUZZ_TRACE=1: every call on stderr (to read what a seed does).
    pub trace: bool,
    /// Value references of the Real outputs, of every Real; indices of the Integer
    /// parameters in the target's params.
    pub outputs: Vec<u32>,
    pub reals: Vec<u32>,
    pub ints: Vec<usize>,
}

impl Seq<'_> {
    /// The context of a failed check: target, seed, call, what, the model before the call
    /// and the last message logged.
    pub fn ctx(&self, s: &str) -> String {
        format!(
            "{} seed {}, call {}: {s}; model before {:?}; last message {:?}",
            self.t.name,
            self.seed,
            self.k,
            self.before,
            self.log.lock().unwrap().last()
        )
    }
}
