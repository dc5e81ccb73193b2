//! GearMesh's FMU instance: the shell's generic instance and FMU state for the GearMesh model
//! (`crate::interface::model::GearMesh`).

pub use super::shell::{ModelState, Status, allowed, crc32};
use crate::interface::model::GearMesh;

/// A GearMesh FMU instance.
pub type Instance = super::shell::Instance<GearMesh>;

/// What a GearMesh FMU state holds.
pub type Snapshot = super::shell::Snapshot<GearMesh>;
