//! One FMU instance of any model (`Model`), independent of the FMI version: its state in
//! the state machine (`crate::state`), logging (`log`), the life cycle from setup to the steps (`lifecycle`),
//! the value store's get and set (`values`), the ramped inputs with their save and rollback
//! (`inputs`), and the snapshot it holds (`crate::snapshot`). Safe Rust without FMI types:
//! a front end (`crate::fmi2`) turns C arguments into these calls and `Status` into its own
//! status type; the function names in messages are the FMI 2.0 ones.

mod inputs;
mod lifecycle;
mod log;
mod values;

pub use crate::state::{ModelState, allowed, bit};
pub use log::{LOG_CATEGORIES, Log, LogSink, Status};

use crate::model::Model;
use crate::snapshot::Snapshot;

/// An FMU instance of model `M`. Its methods assume the state-machine check
/// (`check_state`) that the front end makes before calling them.
pub struct Instance<M: Model> {
    log: Log,
    /// The state that FMU states copy.
    pub data: Snapshot<M>,
    /// Initialization-mode values of outputs and calculated parameters are stale.
    init_dirty: bool,
}

impl<M: Model> Instance<M> {
    /// A new instance in state Instantiated, logging to `sink`.
    pub fn new(sink: LogSink, logging_on: bool) -> Self {
        Self {
            log: Log::new(sink, logging_on),
            data: Snapshot::new(),
            init_dirty: true,
        }
    }

    /// Sends a message to the environment (see `Log::log`).
    pub fn log(&self, status: Status, category: &str, msg: &str) {
        self.log.log(status, category, msg);
    }

    /// Logs an error and returns `Status::Error`.
    pub fn error(&self, msg: &str) -> Status {
        self.log.error(msg)
    }

    /// Logs a warning and returns `Status::Warning`.
    pub fn warning(&self, msg: &str) -> Status {
        self.log.warning(msg)
    }

    /// Logs why a call is discarded and returns `Status::Discard`.
    pub fn discard(&self, msg: &str) -> Status {
        self.log.discard(msg)
    }

    /// Logs an event message at status OK (debug logging only).
    pub fn event(&self, msg: &str) {
        self.log.event(msg);
    }

    /// fmi2SetDebugLogging.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        self.log
            .set_debug_logging("fmi2SetDebugLogging", on, categories)
    }

    /// Checks the state machine; logs and returns `Status::Error` if `func` is not allowed
    /// now (`mask`: the states of `allowed` in which it is).
    pub fn check_state(&self, func: &str, mask: u32) -> Result<(), Status> {
        if mask & bit(self.data.state) != 0 {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{func} may not be called in state {:?}",
                self.data.state
            )))
        }
    }

    /// Current communication time, s.
    pub fn time(&self) -> f64 {
        self.data.sim.as_ref().map_or(self.data.start_time, M::time)
    }

    /// Size of the serialized form of `s` (`Snapshot::serialized_size`).
    pub fn serialized_size(s: &Snapshot<M>) -> usize {
        s.serialized_size()
    }

    /// The serialized form of `s` (`Snapshot::serialize`).
    pub fn serialize_snapshot(s: &Snapshot<M>) -> Vec<u8> {
        s.serialize()
    }

    /// Reads a serialized state of this model (`Snapshot::deserialize`); a refused one is
    /// logged as an error.
    pub fn deserialize_snapshot(&self, bytes: &[u8]) -> Result<Snapshot<M>, Status> {
        Snapshot::deserialize(bytes).map_err(|why| {
            self.error(&format!(
                "fmi2DeSerializeFMUstate: {why}; the state is refused"
            ))
        })
    }

    /// Restores a snapshot (fmi2SetFMUstate).
    pub fn restore(&mut self, s: &Snapshot<M>) {
        self.data = s.clone();
        self.init_dirty = true;
    }
}
