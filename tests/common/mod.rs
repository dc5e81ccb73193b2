//! A GearMesh instance driven through the exported C functions in-process, with a logger
//! that keeps every message (shared by the robustness tests): the kit's instance on the
//! functions linked into the test binary, plus GearMesh's start at a specific load.

#![allow(dead_code)]

use fmi_sys::fmi2::*;
use fmi2_testkit::{Api, Instance, in_process_api, instance_type};
#[allow(unused_imports)]
pub use fmi2_testkit::{DISCARD, ERR, OK, WARNING};
use gearmesh::interface::variables::{GUID, VARIABLES, by_name};

/// GearMesh's exported functions, called in-process.
static API: Api = in_process_api!(gearmesh::fmi2::exports);

instance_type! {
    /// A GearMesh instance (the kit's [`Instance`]: `c`, `set`, `get`, `step`, states ...).
    pub Inst
}

impl Inst {
    pub fn new(name: &str) -> Self {
        Inst(Instance::new(&API, GUID, VARIABLES, name))
    }
    pub fn vr(name: &str) -> u32 {
        VARIABLES[by_name(name).unwrap_or_else(|| panic!("{name}"))].vr
    }
    /// fmi2GetReal of `name`: the status and the value, 0 where the FMU writes none (a
    /// refused read in initialization mode makes `start` set zero torques).
    pub fn get(&self, name: &str) -> (fmi2Status, f64) {
        self.read_vr(Self::vr(name), 0.0)
    }
    /// Setup, enter, the given parameters and torques from a specific load (N/mm), exit.
    pub fn start(&self, load_n_per_mm: f64, w1: f64) -> fmi2Status {
        assert_eq!(self.setup(), OK);
        assert_eq!(self.set("w1_start", w1), OK);
        let s = self.enter();
        if s != OK {
            return s;
        }
        let (rb1, rb2, b) = (self.get("r_b1").1, self.get("r_b2").1, self.get("b").1);
        let f = load_n_per_mm * 1e3 * b;
        assert_eq!(self.set("T1", f * rb1), OK);
        assert_eq!(self.set("T2", f * rb2), OK);
        self.exit()
    }
}
