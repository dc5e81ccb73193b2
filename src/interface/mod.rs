//! The FMU's variable interface without FMI types: the variable table generated from
//! modelDescription.xml and the mapping between variable values and the physics. Shared by
//! the FMI shell (`fmi2`) and the command line (`bin/gearmesh`).

pub mod model;
pub mod params;
pub mod variables;
