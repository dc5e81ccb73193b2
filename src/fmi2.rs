//! GearMesh's export site: the FMI 2.0 Co-Simulation functions of the GearMesh binary, made
//! by the shell's `fmi2_exports!` for the model `crate::interface::model::GearMesh`, and the
//! names of its instance and FMU-state types. Everything else of FMI is the shell's (crate
//! `fmi2_shell`).

use crate::interface::model::GearMesh;

/// A GearMesh FMU instance.
pub type Instance = fmi2_shell::instance::Instance<GearMesh>;

/// What a GearMesh FMU state holds.
pub type Snapshot = fmi2_shell::snapshot::Snapshot<GearMesh>;

/// GearMesh's exported C functions (the linker version script exports.map keeps the
/// binary's exports to these).
pub mod exports {
    use super::{GearMesh, Instance};
    use fmi2_shell::instance::Status;

    // Also brings the FMI types used below into scope.
    fmi2_shell::fmi2_exports!(GearMesh);

    /// Runs `f` on the GearMesh instance behind `c` under the panic guard (the instance goes
    /// to the Error state and the panic's message to its logger). Public for the tests of
    /// the panic guard only (not a C symbol).
    #[doc(hidden)]
    pub fn with_instance(c: fmi2Component, f: impl FnOnce(&mut Instance) -> Status) -> fmi2Status {
        fmi2_shell::fmi2::guard::with_instance::<GearMesh>(c, f)
    }
}
