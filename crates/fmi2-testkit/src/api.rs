//! The FMI 2.0 functions the tests call, as one table ([`Api`]): loaded from a model's
//! shared library with dlopen, or taken from the functions linked into the test binary
//! ([`in_process_api!`](crate::in_process_api)); and where the shared library under test is ([`library`]).

#![allow(non_snake_case)]

use fmi2_shell::sys::*;
use std::ffi::c_char;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The list of the FMI functions of [`Api`], written once: calls `$then!` with `($args)`
/// and the `name: TYPE` pairs.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_functions {
    ($then:ident ($($args:tt)*)) => {
        $crate::$then! { ($($args)*)
            fmi2Instantiate: fmi2InstantiateTYPE,
            fmi2FreeInstance: fmi2FreeInstanceTYPE,
            fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
            fmi2SetupExperiment: fmi2SetupExperimentTYPE,
            fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
            fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
            fmi2Terminate: fmi2TerminateTYPE,
            fmi2Reset: fmi2ResetTYPE,
            fmi2GetReal: fmi2GetRealTYPE,
            fmi2SetReal: fmi2SetRealTYPE,
            fmi2GetInteger: fmi2GetIntegerTYPE,
            fmi2SetInteger: fmi2SetIntegerTYPE,
            fmi2GetFMUstate: fmi2GetFMUstateTYPE,
            fmi2SetFMUstate: fmi2SetFMUstateTYPE,
            fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
            fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
            fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
            fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
            fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
            fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
            fmi2DoStep: fmi2DoStepTYPE,
            fmi2CancelStep: fmi2CancelStepTYPE,
            fmi2GetStatus: fmi2GetStatusTYPE,
            fmi2GetRealStatus: fmi2GetRealStatusTYPE,
            fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
        }
    };
}

/// Defines [`Api`] from the list of `__fmi2_functions!`.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_api_struct {
    (() $($name:ident: $ty:ident),* $(,)?) => {
        /// The FMI functions of a loaded library or of the test binary (each `Some`).
        pub struct Api {
            /// The library they come from; `None` for the functions of the test binary.
            pub lib: Option<libloading::Library>,
            $(
                #[doc = concat!("`", stringify!($name), "`.")]
                pub $name: $ty,
            )*
        }

        impl Api {
            /// Loads the shared library at `path` and looks up every function; panics if one
            /// is missing.
            pub fn load(path: &Path) -> Api {
                // SAFETY: loading an FMU library of this repository runs no initializer with
                // preconditions; each symbol has the type of the FMI 2.0 header.
                unsafe {
                    let lib = libloading::Library::new(path).expect("load the library");
                    $(let $name: $ty = *lib.get::<$ty>(stringify!($name).as_bytes()).expect(stringify!($name));)*
                    Api { lib: Some(lib), $($name,)* }
                }
            }
        }
    };
}

/// Builds an [`Api`] from the exported functions of module `path` linked into the test
/// binary (`gearmesh::fmi2::exports`, or `crate` where the test itself invokes
/// `fmi2_exports!`). A constant expression: it can initialize a `static`.
#[macro_export]
macro_rules! in_process_api {
    ($($path:ident)::+) => {
        $crate::__fmi2_functions!(__fmi2_api_in_process ($($path)::+))
    };
}

/// The body of `in_process_api!`.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_api_in_process {
    (($($path:tt)*) $($name:ident: $ty:ident),* $(,)?) => {{
        #[allow(unused_imports)]
        use $($path)*::*;
        $crate::api::Api { lib: None, $($name: Some($name),)* }
    }};
}

crate::__fmi2_functions!(__fmi2_api_struct());

/// The FMU-state calls that come in pairs or need a buffer, for [`crate::Instance`] and the
/// fuzz alike.
impl Api {
    /// fmi2SerializedFMUstateSize of state `st` of instance `c`: the status and the size.
    ///
    /// # Safety
    /// `c` is a live instance of this library and `st` a state of it.
    pub unsafe fn serialized_size(
        &self,
        c: fmi2Component,
        st: fmi2FMUstate,
    ) -> (fmi2Status, usize) {
        let mut n = 0usize;
        // SAFETY: as the caller promises, and a writable size.
        let s = unsafe { (self.fmi2SerializedFMUstateSize.unwrap())(c, st, &mut n) };
        (s, n)
    }

    /// fmi2SerializeFMUstate of state `st` of instance `c` into `n` bytes: the status and
    /// the bytes.
    ///
    /// # Safety
    /// `c` is a live instance of this library and `st` a state of it.
    pub unsafe fn serialize(
        &self,
        c: fmi2Component,
        st: fmi2FMUstate,
        n: usize,
    ) -> (fmi2Status, Vec<u8>) {
        let mut buf = vec![0u8; n];
        // SAFETY: as the caller promises, and n writable bytes.
        let s = unsafe {
            (self.fmi2SerializeFMUstate.unwrap())(c, st, buf.as_mut_ptr() as *mut c_char, n)
        };
        (s, buf)
    }

    /// fmi2DeSerializeFMUstate of `bytes` for instance `c`: the status and the new state
    /// (NULL when refused).
    ///
    /// # Safety
    /// `c` is a live instance of this library.
    pub unsafe fn deserialize(&self, c: fmi2Component, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: as the caller promises; bytes.len() readable bytes and a writable state
        // pointer.
        let s = unsafe {
            (self.fmi2DeSerializeFMUstate.unwrap())(
                c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut st,
            )
        };
        (s, st)
    }
}

/// The shared library to test: `<PREFIX>_SO` if set (tests/run_all.sh sets the shipped
/// binaries), else the release build of `package` in the workspace at `root`, built here
/// when missing or older than the sources; `file` is its name in target/release.
pub fn library(env_prefix: &str, root: &Path, package: &str, file: &str) -> PathBuf {
    if let Some(p) = std::env::var_os(format!("{env_prefix}_SO")) {
        return PathBuf::from(p);
    }
    let status = Command::new(env!("CARGO"))
        .args(["build", "--release", "--lib", "--quiet", "-p", package])
        .current_dir(root)
        .status()
        .expect("cargo build --release --lib");
    assert!(status.success());
    root.join("target/release").join(file)
}

/// The variable table and GUID of the model of the package being tested, generated by its
/// build.rs from its modelDescription.xml (the same the library was built with), as module
/// `$name` (`GUID`, `VARIABLES`, and the types of the shell's table).
#[macro_export]
macro_rules! variable_table {
    ($name:ident) => {
        /// The model's variable table and GUID, generated by its build.rs from
        /// modelDescription.xml (the same the library was built with).
        mod $name {
            #![allow(dead_code, non_upper_case_globals)]
            pub use $crate::__shell::vars::{Causality, VarInfo, VarKind, Variability};
            include!(concat!(env!("OUT_DIR"), "/variables.rs"));
        }
    };
}
