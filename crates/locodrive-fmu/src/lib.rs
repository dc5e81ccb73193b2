//! LocoDrive as an FMI 2.0 Co-Simulation FMU: the drivetrain of crate `locodrive` (one
//! driven axle of a locomotive: motor, motor shaft, quill shaft, wheelset on the rail, the
//! train's mass share) behind the generic shell of crate `fmi2_shell` (docs/LOCODRIVE.md).
//!
//! Ports as GearMesh's, in the other causality: the inputs are the pinion and wheel motion
//! (phi1, w1, phi2, w2, GearMesh's outputs), the outputs the shaft torques T1, T2 (GearMesh's
//! inputs) with the energy ledger and diagnostics. `variables`: the table generated from
//! this crate's modelDescription.xml; `params`: the value store to the drive's parameters;
//! `model`: the shell's contract; `exports`: the C functions, from `fmi2_exports!`.

pub mod coupling;
pub mod model;
pub mod params;
pub mod variables;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_trust;

/// The exported FMI 2.0 functions of the LocoDrive binary.
mod exports {
    // Also brings the FMI types used by the generated functions into scope.
    fmi2_shell::fmi2_exports!(crate::model::LocoDrive);
}
