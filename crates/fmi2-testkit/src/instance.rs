//! One FMU instance driven through an [`Api`] by variable name, with a [`Log`] that keeps
//! every message: the calls the hand-written tests of every model make.

use crate::api::Api;
use crate::log::{Log, OK, callbacks, new_log};
use fmi2_shell::sys::*;
use fmi2_shell::vars::VarInfo;
use std::ffi::{CStr, CString};
use std::ptr;

/// A Co-Simulation instance of the model whose functions are `api` and whose variables are
/// `vars`; freed on drop.
pub struct Instance<'a> {
    /// The functions it is called through.
    pub api: &'a Api,
    /// The instance.
    pub c: fmi2Component,
    /// Every message it logged.
    pub log: Box<Log>,
    vars: &'static [VarInfo],
}

impl<'a> Instance<'a> {
    /// Instantiates `name` (with an empty resource location, no debug logging); panics if
    /// the instance is refused.
    pub fn new(api: &'a Api, guid: &str, vars: &'static [VarInfo], name: &str) -> Self {
        Self::with_resources(api, guid, vars, name, Some(c""))
    }

    /// As [`Instance::new`], with the resource location given (`None`: NULL).
    pub fn with_resources(
        api: &'a Api,
        guid: &str,
        vars: &'static [VarInfo],
        name: &str,
        resources: Option<&CStr>,
    ) -> Self {
        let log = new_log();
        let cb = callbacks(&log);
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let resources = resources.map_or(ptr::null(), CStr::as_ptr);
        // SAFETY: valid strings and callbacks for the duration of the call; the log lives
        // as long as the instance.
        let c = unsafe {
            (api.fmi2Instantiate.unwrap())(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                resources,
                &cb,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        Instance { api, c, log, vars }
    }

    /// Value reference of the variable `name`; panics naming it if there is none.
    pub fn vr(&self, name: &str) -> u32 {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{name}"))
            .vr
    }

    /// fmi2SetReal of one value by value reference.
    pub fn set_vr(&self, vr: u32, v: f64) -> fmi2Status {
        // SAFETY: one value reference and one value.
        unsafe { (self.api.fmi2SetReal.unwrap())(self.c, &vr, 1, &v) }
    }

    /// fmi2GetReal of one value by value reference: the status and the value (NaN unless
    /// written).
    pub fn get_vr(&self, vr: u32) -> (fmi2Status, f64) {
        self.read_vr(vr, f64::NAN)
    }

    /// fmi2GetReal of one value by value reference into a value that holds `unwritten`
    /// before the call: the status and the value (still `unwritten` if the FMU wrote none).
    pub fn read_vr(&self, vr: u32, unwritten: f64) -> (fmi2Status, f64) {
        let mut v = unwritten;
        // SAFETY: one value reference and one writable value.
        let s = unsafe { (self.api.fmi2GetReal.unwrap())(self.c, &vr, 1, &mut v) };
        (s, v)
    }

    /// fmi2SetReal of the variable `name`.
    pub fn set(&self, name: &str, v: f64) -> fmi2Status {
        self.set_vr(self.vr(name), v)
    }

    /// fmi2SetInteger of the variable `name`.
    pub fn set_int(&self, name: &str, v: i32) -> fmi2Status {
        // SAFETY: one value reference and one value.
        unsafe { (self.api.fmi2SetInteger.unwrap())(self.c, &self.vr(name), 1, &v) }
    }

    /// fmi2GetReal of the variable `name`: the status and the value.
    pub fn get(&self, name: &str) -> (fmi2Status, f64) {
        self.get_vr(self.vr(name))
    }

    /// fmi2SetupExperiment from t = 0, no tolerance, no stop time.
    pub fn setup(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2SetupExperiment.unwrap())(self.c, 0, 0.0, 0.0, 0, 0.0) }
    }

    /// fmi2EnterInitializationMode.
    pub fn enter(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2EnterInitializationMode.unwrap())(self.c) }
    }

    /// fmi2ExitInitializationMode.
    pub fn exit(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2ExitInitializationMode.unwrap())(self.c) }
    }

    /// Steps this instance and `twin` alike, `n` steps of h s from t = 0 (each fmi2OK), and
    /// asserts the `outputs` bit-identical: the check that calls made on this one only (and
    /// refused) changed nothing.
    pub fn assert_same_run(&self, twin: &Instance, n: usize, h: f64, outputs: &[&str]) {
        for k in 0..n {
            assert_eq!(self.step(k as f64 * h, h), OK);
            assert_eq!(twin.step(k as f64 * h, h), OK);
        }
        for out in outputs {
            assert_eq!(
                self.get(out).1.to_bits(),
                twin.get(out).1.to_bits(),
                "{out}: a refused call changed the run"
            );
        }
    }

    /// fmi2DoStep from `t` over `h` (a new communication point).
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2DoStep.unwrap())(self.c, t, h, 1) }
    }

    /// fmi2Reset.
    pub fn reset(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2Reset.unwrap())(self.c) }
    }

    /// The last message logged ("" if none).
    pub fn last(&self) -> String {
        self.log
            .lock()
            .unwrap()
            .last()
            .map(|m| m.1.clone())
            .unwrap_or_default()
    }

    /// fmi2GetFMUstate into a new state; asserts fmi2OK.
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut st: fmi2FMUstate = ptr::null_mut();
        // SAFETY: a live instance and a writable state pointer.
        assert_eq!(
            unsafe { (self.api.fmi2GetFMUstate.unwrap())(self.c, &mut st) },
            OK
        );
        st
    }

    /// The serialized bytes of state `st`; asserts fmi2OK of both calls.
    // A state is the FMU's opaque handle, passed on unchanged: the tests pass states that
    // their instance gave them.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn serialize(&self, st: fmi2FMUstate) -> Vec<u8> {
        // SAFETY: a live instance and a state of it (the callers' states are).
        unsafe {
            let (s, n) = self.api.serialized_size(self.c, st);
            assert_eq!(s, OK);
            let (s, buf) = self.api.serialize(self.c, st, n);
            assert_eq!(s, OK);
            buf
        }
    }

    /// Deserializes `bytes`: the status and the state (NULL when refused).
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        // SAFETY: a live instance.
        unsafe { self.api.deserialize(self.c, bytes) }
    }

    /// fmi2SetFMUstate.
    // A state is the FMU's opaque handle, passed on unchanged: the tests pass states that
    // their instance gave them.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn set_state(&self, st: fmi2FMUstate) -> fmi2Status {
        // SAFETY: a state of this library.
        unsafe { (self.api.fmi2SetFMUstate.unwrap())(self.c, st) }
    }

    /// fmi2FreeFMUstate; asserts fmi2OK.
    pub fn free_state(&self, mut st: fmi2FMUstate) {
        // SAFETY: a state of this instance, freed once.
        assert_eq!(
            unsafe { (self.api.fmi2FreeFMUstate.unwrap())(self.c, &mut st) },
            OK
        );
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: instantiated in `with_resources`, freed once.
        unsafe { (self.api.fmi2FreeInstance.unwrap())(self.c) };
    }
}

/// Declares `$name`, a model's instance type in a test: a newtype of
/// `Instance<'static>` that derefs to it, so that the test adds its own constructor and
/// model-specific helpers (`impl $name { fn new ... fn start ... }`).
#[macro_export]
macro_rules! instance_type {
    ($(#[$attr:meta])* $vis:vis $name:ident) => {
        $(#[$attr])*
        $vis struct $name($crate::Instance<'static>);

        impl ::std::ops::Deref for $name {
            type Target = $crate::Instance<'static>;
            fn deref(&self) -> &$crate::Instance<'static> {
                &self.0
            }
        }
    };
}
