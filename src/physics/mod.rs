//! The physics of the gear mesh, free of FMI types, in the order of the model: geometry →
//! relief → contact function → tooth stiffness → mesh → dynamics, with the numerical tools
//! they share.

// Parameters, their ranges and the error of a refused set.
pub mod error;

// Geometry and profile modification.
pub mod geometry;
pub mod params;
pub mod ranges;
pub mod relief;

// Contact function (rigid contact analysis).
pub mod contact;

// Tooth pair stiffness: Weber–Banaschek compliances and the pair force laws.
pub mod pair_law;
pub mod stiffness;
pub mod validation;
pub mod wb;

// The mesh: tables, the pair force model, static analyses, shared tables.
pub mod contact_scan;
pub mod frozen;
pub mod mesh;
pub mod mesh_cache;
pub mod pair;
pub mod static_analysis;

// Dynamics and its integrator.
pub mod dop853;
pub mod dynamics;
pub mod integrator;

// Numerical tools.
pub mod roots;
pub mod table;
