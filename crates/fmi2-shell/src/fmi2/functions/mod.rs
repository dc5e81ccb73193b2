//! The bodies of the FMI 2.0 Co-Simulation functions, generic over the model: each turns
//! the C arguments into safe Rust and calls the instance under the guard (`super::guard`).
//! They are plain Rust (`fmi2DoStep::<M>`); `fmi2_exports!` makes them the C symbols of one
//! model's binary, and each function's documentation is written there, once.
//!
//! # Safety
//! Every `unsafe fn` here takes its arguments as the FMI 2.0 standard requires (valid
//! pointers to the stated number of elements, instances and FMU states of this library).

#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::fmi2::ffi::{c_str, kind_name, log_sink, slice, slice_mut};
use crate::fmi2::guard::{checked, guarded, with_instance};
use crate::instance::{Instance, Status, allowed};
use crate::model::Model;
use crate::snapshot::Snapshot;
use crate::vars::VarKind;
use fmi_sys::fmi2::*;
use std::ffi::c_char;
use std::ptr;

mod fmu_state;
mod lifecycle;
mod step;
mod values;

pub use fmu_state::*;
pub use lifecycle::*;
pub use step::*;
pub use values::*;
