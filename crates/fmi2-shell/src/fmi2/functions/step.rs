//! The step and its status: fmi2DoStep (synchronous), fmi2CancelStep, and the
//! fmi2Get*Status functions (one body).

use super::*;

pub unsafe fn fmi2DoStep<M: Model>(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    checked::<M>(c, "fmi2DoStep", allowed::STEP, |inst| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

pub unsafe fn fmi2CancelStep<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, |inst| {
        inst.error(
            "fmi2CancelStep: no asynchronous step is pending (canRunAsynchronuously = false)",
        )
    })
}

/// The body of the fmi2Get*Status functions: the status kind `provided` is written to
/// `value` by `read`; any other is discarded, the message ending in `why`.
///
/// # Safety
/// `value` is NULL or writable.
#[allow(clippy::too_many_arguments)]
unsafe fn status_value<M: Model, T>(
    c: fmi2Component,
    func: &str,
    s: fmi2StatusKind,
    provided: Option<fmi2StatusKind>,
    why: &str,
    value: *mut T,
    read: impl FnOnce(&Instance<M>) -> T,
) -> fmi2Status {
    checked::<M>(c, func, allowed::STATUS, |inst| {
        if provided != Some(s) {
            return inst.discard(&format!(
                "{func}: status kind {} is not provided{why}",
                kind_name(s)
            ));
        }
        if value.is_null() {
            return inst.error(&format!("{func}: value is NULL"));
        }
        // SAFETY: value is writable.
        unsafe { *value = read(inst) };
        Status::Ok
    })
}

/// A status function: of a kind never provided (`$why` ends the message), or providing
/// the kind `$kind` with the value `$read` of the instance.
macro_rules! status_function {
    ($name:ident, $c_type:ty, $why:literal) => {
        status_function!(@ $name, $c_type, None, $why, |_| unreachable!("not provided"));
    };
    ($name:ident, $c_type:ty, $kind:ident, $why:literal, $read:expr) => {
        status_function!(@ $name, $c_type, Some($kind), $why, $read);
    };
    (@ $name:ident, $c_type:ty, $provided:expr, $why:literal, $read:expr) => {
        pub unsafe fn $name<M: Model>(
            c: fmi2Component,
            s: fmi2StatusKind,
            value: *mut $c_type,
        ) -> fmi2Status {
            let read: fn(&Instance<M>) -> $c_type = $read;
            // SAFETY: forwarded from the caller.
            unsafe { status_value::<M, _>(c, stringify!($name), s, $provided, $why, value, read) }
        }
    };
}

status_function!(
    fmi2GetStatus,
    fmi2Status,
    ": steps are synchronous, fmi2DoStep never returns fmi2Pending"
);
status_function!(fmi2GetIntegerStatus, fmi2Integer, "");
status_function!(fmi2GetStringStatus, fmi2String, "");
status_function!(
    fmi2GetRealStatus,
    fmi2Real,
    fmi2StatusKind_fmi2LastSuccessfulTime,
    " (only fmi2LastSuccessfulTime)",
    |inst| inst.time()
);
// The FMU never asks to stop early.
status_function!(
    fmi2GetBooleanStatus,
    fmi2Boolean,
    fmi2StatusKind_fmi2Terminated,
    " (only fmi2Terminated)",
    |_| fmi2False as fmi2Boolean
);
