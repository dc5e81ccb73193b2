//! The test kit of the FMUs of this repository (GearMesh, LocoDrive and the shell's toy
//! model): what their integration tests share, so that no test file includes another
//! crate's file by path.
//!
//! - [`log`]: a logger callback that keeps every message of an instance, and the statuses;
//! - [`api`]: the FMI 2.0 functions as one table, loaded from a shared library
//!   ([`Api::load`], [`library`]) or taken from the test binary ([`in_process_api!`]);
//! - [`instance`]: one instance driven by variable name through such a table;
//! - [`fuzz`]: the randomized call-sequence harness (seeded sequences, an oracle of the FMI
//!   state machine, child processes under a watchdog, the load/unload memory check).
//!
//! Only the FMI types and the variable table of the generic shell are used: nothing here
//! knows a particular model.

#![warn(missing_docs)]

pub mod api;
pub mod child;
pub mod fuzz;
pub mod instance;
pub mod log;

pub use api::{Api, library};
pub use instance::Instance;
pub use log::{DISCARD, ERR, Log, OK, WARNING, callbacks, logger, new_log, number_after};

#[doc(hidden)]
pub use fmi2_shell as __shell;
