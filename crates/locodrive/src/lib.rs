//! LocoDrive: the physics of one driven axle of a locomotive around GearMesh's gear pair, in
//! plain Rust and SI units (docs/LOCODRIVE.md).
//!
//! Chain: traction motor (inertia, torque–speed characteristic, tractive-effort or speed
//! controller) — elastic damped motor shaft — [pinion | GearMesh | gear wheel] — elastic
//! damped quill shaft — wheelset on the rail (Polach's creep–adhesion law) — the train's mass
//! share of this axle with a Davis running resistance.
//!
//! The gear pair is not part of this crate: [`Drive`] takes the pinion and wheel motion
//! (φ1, ω1, φ2, ω2, GearMesh's outputs) and returns the shaft torques on them (T1, T2,
//! GearMesh's inputs). [`RigidGearTrain`] closes the loop with a rigid gear for standalone
//! runs and the tests.

pub mod adhesion;
pub mod bounds;
pub mod drive;
pub mod envelope;
pub mod ledger;
pub mod limits;
pub mod motor;
pub mod params;
pub mod resistance;

pub use drive::{Drive, DriveState, Ports, RigidGearTrain, Torques};
pub use params::{Control, LocoParams};
