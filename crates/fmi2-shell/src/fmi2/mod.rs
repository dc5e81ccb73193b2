//! The FMI 2.0 Co-Simulation front end: the guard of every call (`guard`: panic hook,
//! instance access, state check), the raw C side (`ffi`), the function bodies
//! (`functions`: life cycle, values, FMU states, step and status) and the `fmi2_exports!`
//! macro that makes them one model's C symbols (`exports`). It owns everything that has an fmi2 type; the instance, its state machine
//! and the snapshot below it do not, so an FMI 3.0 front end can sit beside this one.

mod exports;
pub mod ffi;
pub mod functions;
pub mod guard;
