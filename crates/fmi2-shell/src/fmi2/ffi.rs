//! The raw side of the FMI 2.0 front end: C strings and arrays as Rust, the instance's
//! `Status` as fmi2Status, and the log sink that calls the environment's fmi2CallbackLogger.

use crate::instance::{LogSink, Status};
use fmi_sys::fmi2::*;
use std::ffi::{CStr, CString};

/// The fmi2Status of an instance's `Status`.
pub fn status(s: Status) -> fmi2Status {
    match s {
        Status::Ok => fmi2Status_fmi2OK,
        Status::Warning => fmi2Status_fmi2Warning,
        Status::Discard => fmi2Status_fmi2Discard,
        Status::Error => fmi2Status_fmi2Error,
    }
}

/// C string to Rust, None for NULL.
///
/// # Safety
/// `s` is NULL or a valid NUL-terminated string.
pub unsafe fn c_str(s: fmi2String) -> Option<String> {
    if s.is_null() {
        None
    } else {
        // SAFETY: guaranteed by the caller.
        Some(unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
    }
}

/// A C array as a slice; empty for n = 0 (the pointer may then be NULL).
///
/// # Safety
/// For n > 0, `p` points to n valid elements.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: guaranteed by the caller.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A mutable C array as a slice.
///
/// # Safety
/// For n > 0, `p` points to n valid, writable elements.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: guaranteed by the caller.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The log sink of an instance named `name`: the environment's `logger` (none: nothing is
/// logged), called with `env`.
pub(crate) fn log_sink(
    name: &str,
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
) -> LogSink {
    let logger = logger?;
    let name = CString::new(name.replace('\0', "")).unwrap_or_default();
    Some(Box::new(move |s: Status, category: &str, msg: &str| {
        // The message goes in as the format string itself, '%' escaped and no varargs:
        // loggers that format (printf semantics) and loggers that print the format string as
        // it is (fmpy's default, ctypes cannot see varargs) both show the message.
        let fmt = CString::new(msg.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
        let cat = CString::new(category).unwrap_or_default();
        // SAFETY: the logger comes from the environment's fmi2CallbackFunctions; every string
        // passed is a valid NUL-terminated C string that outlives the call, and the format
        // string has no conversion specification left, so no vararg is read.
        unsafe { logger(env, name.as_ptr(), status(s), cat.as_ptr(), fmt.as_ptr()) };
    }))
}

/// The name of a status kind, for messages.
pub fn kind_name(s: fmi2StatusKind) -> String {
    let names = [
        (fmi2StatusKind_fmi2DoStepStatus, "fmi2DoStepStatus"),
        (fmi2StatusKind_fmi2PendingStatus, "fmi2PendingStatus"),
        (
            fmi2StatusKind_fmi2LastSuccessfulTime,
            "fmi2LastSuccessfulTime",
        ),
        (fmi2StatusKind_fmi2Terminated, "fmi2Terminated"),
    ];
    names
        .iter()
        .find(|(k, _)| *k == s)
        .map_or_else(|| format!("{s} (unknown)"), |(_, n)| n.to_string())
}
