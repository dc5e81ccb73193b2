//! The physics of the gear mesh, free of FMI types: geometry, stiffness, mesh, dynamics.

pub mod contact;
pub mod dynamics;
pub mod geometry;
pub mod integrator;
pub mod mesh;
pub mod mesh_cache;
pub mod params;
pub mod relief;
pub mod roots;
pub mod stiffness;
pub mod table;
pub mod wb;
