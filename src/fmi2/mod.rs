//! GearMesh's FMI 2.0 Co-Simulation layer: the generic shell of the crate `fmi2_shell`
//! (state machine, checks, logging, panic guard, FMU-state format) for the GearMesh model
//! (`crate::interface::model::GearMesh`). `instance` names GearMesh's `Instance`/`Snapshot`
//! types; `exports` holds its exported symbols, made by `fmi2_exports!`.

pub mod exports;
pub mod instance;

pub use fmi2_shell::{capi, model, shell, sys, vars};
