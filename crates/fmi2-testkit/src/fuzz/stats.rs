//! What sequences did, counted, and passed from a child process to the parent as one line.

use crate::log::{DISCARD, OK, WARNING};
use fmi2_shell::sys::fmi2Status;

/// What sequences did: calls made, fmi2DoStep calls by status, error messages logged.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// FMI calls made (actions drawn).
    pub calls: u64,
    /// fmi2DoStep that returned fmi2OK.
    pub steps_ok: u64,
    /// fmi2DoStep that returned fmi2Warning.
    pub steps_warning: u64,
    /// fmi2DoStep that returned fmi2Discard.
    pub steps_discard: u64,
    /// fmi2DoStep that returned fmi2Error (or anything else).
    pub steps_error: u64,
    /// fmi2Error of a valid step with every parameter inside its range and good inputs.
    pub steps_error_in_range: u64,
    /// Messages logged with fmi2Error.
    pub errors_logged: u64,
    /// Serialized states changed (checksum recomputed) that passed every field check.
    pub changed_states_accepted: u64,
}

impl Stats {
    pub(crate) fn count_step(&mut self, s: fmi2Status) {
        match s {
            OK => self.steps_ok += 1,
            WARNING => self.steps_warning += 1,
            DISCARD => self.steps_discard += 1,
            _ => self.steps_error += 1,
        }
    }
    fn fields(&mut self) -> [&mut u64; 8] {
        [
            &mut self.calls,
            &mut self.steps_ok,
            &mut self.steps_warning,
            &mut self.steps_discard,
            &mut self.steps_error,
            &mut self.steps_error_in_range,
            &mut self.errors_logged,
            &mut self.changed_states_accepted,
        ]
    }
    pub(crate) fn add(&mut self, o: &Stats) {
        let mut o = *o;
        for (a, b) in self.fields().into_iter().zip(o.fields()) {
            *a += *b;
        }
    }
    pub(crate) fn to_line(mut self) -> String {
        self.fields().map(|x| x.to_string()).join(" ")
    }
    pub(crate) fn from_line(l: &str) -> Stats {
        let mut s = Stats::default();
        for (a, b) in s.fields().into_iter().zip(l.split_whitespace()) {
            *a = b.parse().unwrap_or(0);
        }
        s
    }
}

impl std::fmt::Display for Stats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} calls; fmi2DoStep: {} fmi2OK, {} fmi2Warning, {} fmi2Discard, {} fmi2Error ({} of them valid steps with every parameter in range and good inputs); {} errors logged; {} changed states (checksum recomputed) accepted",
            self.calls,
            self.steps_ok,
            self.steps_warning,
            self.steps_discard,
            self.steps_error,
            self.steps_error_in_range,
            self.errors_logged,
            self.changed_states_accepted
        )
    }
}
