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

/// A status function of a kind that is never provided (`why` ends the message).
macro_rules! status_not_provided {
    ($name:ident, $c_type:ty, $why:literal) => {
        pub unsafe fn $name<M: Model>(
            c: fmi2Component,
            s: fmi2StatusKind,
            value: *mut $c_type,
        ) -> fmi2Status {
            // SAFETY: forwarded from the caller.
            unsafe {
                status_value::<M, _>(c, stringify!($name), s, None, $why, value, |_| {
                    unreachable!("no status kind is provided")
                })
            }
        }
    };
}

status_not_provided!(
    fmi2GetStatus,
    fmi2Status,
    ": steps are synchronous, fmi2DoStep never returns fmi2Pending"
);
status_not_provided!(fmi2GetIntegerStatus, fmi2Integer, "");
status_not_provided!(fmi2GetStringStatus, fmi2String, "");

pub unsafe fn fmi2GetRealStatus<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let only = Some(fmi2StatusKind_fmi2LastSuccessfulTime);
    let why = " (only fmi2LastSuccessfulTime)";
    // SAFETY: forwarded from the caller.
    unsafe { status_value::<M, _>(c, "fmi2GetRealStatus", s, only, why, value, |i| i.time()) }
}

pub unsafe fn fmi2GetBooleanStatus<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let only = Some(fmi2StatusKind_fmi2Terminated);
    let why = " (only fmi2Terminated)";
    // The FMU never asks to stop early.
    let no = |_: &Instance<M>| fmi2False as fmi2Boolean;
    // SAFETY: forwarded from the caller.
    unsafe { status_value::<M, _>(c, "fmi2GetBooleanStatus", s, only, why, value, no) }
}
