//! The physics of the gear mesh, free of FMI types: geometry, stiffness, mesh, dynamics.

pub mod contact;
pub mod dynamics;
pub mod geometry;
pub mod integrator;
pub mod mesh;
pub mod mesh_cache;
pub mod params;
pub mod ranges;
pub mod relief;
pub mod stiffness;
pub mod validation;
pub mod wb;
