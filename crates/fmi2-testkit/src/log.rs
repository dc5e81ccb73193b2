//! A logger for FMI instances that keeps every message, and the status constants.

use fmi2_shell::sys::*;
use std::ffi::CStr;
use std::sync::Mutex;

/// fmi2OK.
pub const OK: fmi2Status = fmi2Status_fmi2OK;
/// fmi2Warning.
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
/// fmi2Discard.
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
/// fmi2Error.
pub const ERR: fmi2Status = fmi2Status_fmi2Error;

/// Messages logged by one instance: (status, message).
pub type Log = Mutex<Vec<(fmi2Status, String)>>;

/// An empty log, boxed so that its address (the instance's environment) stays put.
pub fn new_log() -> Box<Log> {
    Box::new(Mutex::new(Vec::new()))
}

/// The callbacks of an instance whose messages go to `log` (no memory callbacks, no
/// asynchronous steps). `log` must outlive the instance.
pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut _,
    }
}

/// The logger: the message arrives as the format string with no conversion left (the FMU
/// escapes '%'), so the variadic part is never read and a five-argument function receives
/// the named arguments as the C calling convention passes them.
unsafe extern "C" fn record(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
    status: fmi2Status,
    _category: fmi2String,
    message: fmi2String,
) {
    // SAFETY: env is the Log given to `callbacks`, alive while the instance is; message is
    // a NUL-terminated string.
    let (log, msg) = unsafe { (&*(env as *const Log), CStr::from_ptr(message)) };
    let msg = msg.to_string_lossy().replace("%%", "%");
    log.lock().unwrap().push((status, msg));
}

/// The logger callback that appends each message to the instance's [`Log`] (its
/// environment), with "%%" read back as "%".
pub fn logger() -> fmi2CallbackLogger {
    type Five = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
    );
    // SAFETY: see `record`; on the C calling conventions of the supported platforms a
    // variadic call passes the named arguments as a non-variadic call does.
    Some(unsafe {
        std::mem::transmute::<
            Five,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(record)
    })
}

/// The number written in `text` right after `marker`, up to the next space (a value a
/// message names, such as "J1 >= 0.05 kg.m2"); panics, naming both, if there is none.
pub fn number_after(text: &str, marker: &str) -> f64 {
    let (_, rest) = text
        .split_once(marker)
        .unwrap_or_else(|| panic!("no {marker:?} in {text:?}"));
    let word = rest.split(' ').next().unwrap_or_default();
    word.parse()
        .unwrap_or_else(|e| panic!("{word:?} after {marker:?} in {text:?}: {e}"))
}
