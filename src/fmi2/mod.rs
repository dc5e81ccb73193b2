//! The generic FMI 2.0 Co-Simulation shell and GearMesh's instance of it.
//!
//! Any model of this repository plugs into the shell through `model::Model` (its variable
//! table from its own modelDescription.xml through build.rs, a plain-Rust simulation and a few
//! operations); the shell provides the state machine (`shell`), argument checks, logging, the
//! panic guard and the FMU-state format, and the C functions (`capi`), which the macro
//! `fmi2_exports!` exports from the model's own binary. `instance` and `exports` are
//! GearMesh's: its `Instance`/`Snapshot` types and its exported symbols.

pub mod capi;
pub mod exports;
pub mod instance;
pub mod model;
pub mod shell;
pub mod vars;

/// The FMI 2.0 C types and constants (for `fmi2_exports!` and model crates).
pub use fmi_sys::fmi2 as sys;
