//! The bodies of the FMI 2.0 Co-Simulation functions, generic over the model: each turns
//! the C arguments into safe Rust and calls the instance under the guard (`super::guard`).
//! They are plain Rust (`fmi2DoStep::<M>`); `fmi2_exports!` makes them the C symbols of one
//! model's binary, and each function's documentation is written there, once.
//!
//! # Safety
//! Every `unsafe fn` here takes its arguments as the FMI 2.0 standard requires (valid
//! pointers to the stated number of elements, instances and FMU states of this library).

#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::ffi::{c_str, kind_name, log_sink, slice, slice_mut};
use super::guard::{checked, guarded, with_instance};
use crate::instance::{Instance, Status, allowed};
use crate::model::Model;
use crate::snapshot::Snapshot;
use crate::vars::VarKind;
use fmi_sys::fmi2::*;
use std::ffi::c_char;
use std::ptr;

pub fn fmi2GetTypesPlatform<M: Model>() -> *const c_char {
    fmi2TypesPlatform.as_ptr().cast()
}

pub fn fmi2GetVersion<M: Model>() -> *const c_char {
    fmi2Version.as_ptr().cast()
}

pub unsafe fn fmi2SetDebugLogging<M: Model>(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with_instance::<M>(c, |inst| {
        // SAFETY: the standard passes nCategories valid strings.
        let Some(cats) = (unsafe { slice(categories, nCategories) }) else {
            return inst.error("fmi2SetDebugLogging: categories is NULL");
        };
        // SAFETY: each entry is a NUL-terminated string.
        let cats: Vec<String> = cats.iter().filter_map(|s| unsafe { c_str(*s) }).collect();
        inst.set_debug_logging(loggingOn != 0, &cats)
    })
}

pub unsafe fn fmi2Instantiate<M: Model>(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let r = guarded(|| {
        if functions.is_null() {
            return ptr::null_mut();
        }
        // SAFETY: functions points to a valid struct; it is copied, as the standard allows the
        // environment to free it after this call.
        let cb = unsafe { *functions };
        // SAFETY: NUL-terminated strings or NULL.
        let name = unsafe { c_str(instanceName) }.unwrap_or_default();
        let sink = log_sink(&name, cb.logger, cb.componentEnvironment);
        let inst = Box::new(Instance::<M>::new(sink, loggingOn != 0));
        if name.is_empty() {
            inst.error("fmi2Instantiate: instanceName must not be empty");
            return ptr::null_mut();
        }
        if fmuType != fmi2Type_fmi2CoSimulation {
            inst.error(&format!(
                "fmi2Instantiate: {} is a Co-Simulation FMU; Model Exchange is not provided",
                M::NAME
            ));
            return ptr::null_mut();
        }
        // SAFETY: NUL-terminated string or NULL.
        let guid = unsafe { c_str(fmuGUID) }.unwrap_or_default();
        if guid != M::GUID {
            inst.error(&format!(
                "fmi2Instantiate: GUID {guid} does not match this binary ({}); the modelDescription.xml belongs to another build",
                M::GUID
            ));
            return ptr::null_mut();
        }
        Box::into_raw(inst) as fmi2Component
    });
    r.unwrap_or(ptr::null_mut())
}

pub unsafe fn fmi2FreeInstance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = guarded(|| {
        // SAFETY: c came from Box::into_raw in fmi2Instantiate and is freed once.
        drop(unsafe { Box::from_raw(c as *mut Instance<M>) });
    });
}

pub unsafe fn fmi2SetupExperiment<M: Model>(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    checked::<M>(c, "fmi2SetupExperiment", allowed::INSTANTIATED, |inst| {
        inst.setup_experiment(startTime, (stopTimeDefined != 0).then_some(stopTime))
    })
}

pub unsafe fn fmi2EnterInitializationMode<M: Model>(c: fmi2Component) -> fmi2Status {
    checked::<M>(
        c,
        "fmi2EnterInitializationMode",
        allowed::INSTANTIATED,
        |inst| inst.enter_initialization_mode(),
    )
}

pub unsafe fn fmi2ExitInitializationMode<M: Model>(c: fmi2Component) -> fmi2Status {
    checked::<M>(c, "fmi2ExitInitializationMode", allowed::INIT, |inst| {
        inst.exit_initialization_mode()
    })
}

pub unsafe fn fmi2Terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    checked::<M>(c, "fmi2Terminate", allowed::TERMINATE, |inst| {
        inst.terminate()
    })
}

pub unsafe fn fmi2Reset<M: Model>(c: fmi2Component) -> fmi2Status {
    checked::<M>(c, "fmi2Reset", allowed::ANY, |inst| inst.reset())
}

/// Shared body of the typed getters: `convert` turns the stored f64 into the C type.
///
/// # Safety
/// `vr` and `out` point to nvr elements.
unsafe fn get_values<M: Model, T: Copy>(
    c: fmi2Component,
    func: &str,
    kind: VarKind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    out: *mut T,
    convert: impl Fn(f64) -> T,
) -> fmi2Status {
    checked::<M>(c, func, allowed::GET, |inst| {
        // SAFETY: the caller passes arrays of nvr elements.
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(out, nvr) })
        else {
            return inst.error(&format!("{func}: NULL array for {nvr} values"));
        };
        let mut tmp = vec![0.0; nvr];
        let s = inst.get(func, kind, vrs, &mut tmp);
        if s == Status::Ok {
            for (o, v) in out.iter_mut().zip(tmp) {
                *o = convert(v);
            }
        }
        s
    })
}

/// Shared body of the typed setters: `convert` turns the C value into the stored f64.
///
/// # Safety
/// `vr` and `vals` point to nvr elements.
unsafe fn set_values<M: Model, T: Copy>(
    c: fmi2Component,
    func: &str,
    kind: VarKind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    vals: *const T,
    convert: impl Fn(T) -> f64,
) -> fmi2Status {
    checked::<M>(c, func, allowed::SET, |inst| {
        // SAFETY: the caller passes arrays of nvr elements.
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice(vals, nvr) })
        else {
            return inst.error(&format!("{func}: NULL array for {nvr} values"));
        };
        let tmp: Vec<f64> = vals.iter().map(|v| convert(*v)).collect();
        inst.set(func, kind, vrs, &tmp)
    })
}

/// The typed getter and setter of one FMI base type, from its C type, the access type of
/// its variables and the conversions to and from the stored f64.
macro_rules! typed_get_set {
    ($get:ident, $set:ident, $c_type:ty, $kind:expr, $to_c:expr, $from_c:expr) => {
        pub unsafe fn $get<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $c_type,
        ) -> fmi2Status {
            // SAFETY: forwarded from the caller.
            unsafe { get_values::<M, _>(c, stringify!($get), $kind, vr, nvr, value, $to_c) }
        }

        pub unsafe fn $set<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $c_type,
        ) -> fmi2Status {
            // SAFETY: forwarded from the caller.
            unsafe { set_values::<M, _>(c, stringify!($set), $kind, vr, nvr, value, $from_c) }
        }
    };
}

typed_get_set!(
    fmi2GetReal,
    fmi2SetReal,
    fmi2Real,
    VarKind::Real,
    |v| v,
    |v| v
);
typed_get_set!(
    fmi2GetInteger,
    fmi2SetInteger,
    fmi2Integer,
    VarKind::Integer,
    |v| v as fmi2Integer,
    |v| v as f64
);
typed_get_set!(
    fmi2GetBoolean,
    fmi2SetBoolean,
    fmi2Boolean,
    VarKind::Boolean,
    |v| (v != 0.0) as fmi2Boolean,
    |v| if v != 0 { 1.0 } else { 0.0 }
);

/// The body of fmi2GetString and fmi2SetString: the models have no String variables, so
/// any value reference is unknown.
///
/// # Safety
/// `vr` points to nvr elements.
unsafe fn no_strings<M: Model>(
    c: fmi2Component,
    func: &str,
    mask: u32,
    vr: *const fmi2ValueReference,
    nvr: usize,
) -> fmi2Status {
    checked::<M>(c, func, mask, |inst| {
        // SAFETY: vr points to nvr elements.
        match unsafe { slice(vr, nvr) } {
            Some([]) => Status::Ok,
            Some(v) => inst.error(&format!(
                "{func}: no String variable has value reference {}",
                v[0]
            )),
            None => inst.error(&format!("{func}: vr is NULL")),
        }
    })
}

pub unsafe fn fmi2GetString<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded from the caller.
    unsafe { no_strings::<M>(c, "fmi2GetString", allowed::GET, vr, nvr) }
}

pub unsafe fn fmi2SetString<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded from the caller.
    unsafe { no_strings::<M>(c, "fmi2SetString", allowed::SET, vr, nvr) }
}

pub unsafe fn fmi2GetFMUstate<M: Model>(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    checked::<M>(c, "fmi2GetFMUstate", allowed::ANY, |inst| {
        if FMUstate.is_null() {
            return inst.error("fmi2GetFMUstate: FMUstate is NULL");
        }
        // SAFETY: FMUstate points to a writable fmi2FMUstate, which is NULL or one returned
        // by this function before and not freed.
        unsafe {
            let old = *FMUstate;
            if old.is_null() {
                *FMUstate = Box::into_raw(Box::new(inst.data.clone())) as fmi2FMUstate;
            } else {
                *(old as *mut Snapshot<M>) = inst.data.clone();
            }
        }
        Status::Ok
    })
}

pub unsafe fn fmi2SetFMUstate<M: Model>(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    checked::<M>(c, "fmi2SetFMUstate", allowed::ANY, |inst| {
        if FMUstate.is_null() {
            return inst.error("fmi2SetFMUstate: FMUstate is NULL");
        }
        // SAFETY: a non-null FMUstate was returned by fmi2GetFMUstate or
        // fmi2DeSerializeFMUstate of this library and not freed.
        let snap = unsafe { &*(FMUstate as *const Snapshot<M>) };
        inst.restore(snap);
        Status::Ok
    })
}

pub unsafe fn fmi2FreeFMUstate<M: Model>(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    checked::<M>(c, "fmi2FreeFMUstate", allowed::ANY, |_inst| {
        if FMUstate.is_null() {
            return Status::Ok;
        }
        // SAFETY: *FMUstate is NULL or a Box<Snapshot> from this library, freed once.
        unsafe {
            if !(*FMUstate).is_null() {
                drop(Box::from_raw(*FMUstate as *mut Snapshot<M>));
                *FMUstate = ptr::null_mut();
            }
        }
        Status::Ok
    })
}

pub unsafe fn fmi2SerializedFMUstateSize<M: Model>(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    checked::<M>(c, "fmi2SerializedFMUstateSize", allowed::ANY, |inst| {
        if FMUstate.is_null() || size.is_null() {
            return inst.error("fmi2SerializedFMUstateSize: NULL argument");
        }
        // SAFETY: FMUstate is a live Snapshot of this library; size is writable.
        unsafe { *size = Instance::<M>::serialized_size(&*(FMUstate as *const Snapshot<M>)) };
        Status::Ok
    })
}

pub unsafe fn fmi2SerializeFMUstate<M: Model>(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    checked::<M>(c, "fmi2SerializeFMUstate", allowed::ANY, |inst| {
        if FMUstate.is_null() || serializedState.is_null() {
            return inst.error("fmi2SerializeFMUstate: NULL argument");
        }
        // SAFETY: FMUstate is a live Snapshot of this library.
        let bytes =
            Instance::<M>::serialize_snapshot(unsafe { &*(FMUstate as *const Snapshot<M>) });
        if bytes.len() != size {
            return inst.error(&format!(
                "fmi2SerializeFMUstate: size {size} differs from fmi2SerializedFMUstateSize ({})",
                bytes.len()
            ));
        }
        // SAFETY: serializedState has room for size bytes.
        unsafe { ptr::copy_nonoverlapping(bytes.as_ptr(), serializedState as *mut u8, size) };
        Status::Ok
    })
}

pub unsafe fn fmi2DeSerializeFMUstate<M: Model>(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    checked::<M>(c, "fmi2DeSerializeFMUstate", allowed::ANY, |inst| {
        if FMUstate.is_null() {
            return inst.error("fmi2DeSerializeFMUstate: FMUstate is NULL");
        }
        // SAFETY: serializedState holds size bytes.
        let Some(bytes) = (unsafe { slice(serializedState as *const u8, size) }) else {
            return inst.error("fmi2DeSerializeFMUstate: serializedState is NULL");
        };
        match inst.deserialize_snapshot(bytes) {
            Ok(snap) => {
                // SAFETY: FMUstate is writable; an old non-null value is a Snapshot of ours.
                unsafe {
                    if !(*FMUstate).is_null() {
                        drop(Box::from_raw(*FMUstate as *mut Snapshot<M>));
                    }
                    *FMUstate = Box::into_raw(Box::new(snap)) as fmi2FMUstate;
                }
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

pub unsafe fn fmi2GetDirectionalDerivative<M: Model>(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    with_instance::<M>(c, |inst| {
        inst.error(
            "fmi2GetDirectionalDerivative is not provided (providesDirectionalDerivative = false)",
        )
    })
}

pub unsafe fn fmi2SetRealInputDerivatives<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    checked::<M>(c, "fmi2SetRealInputDerivatives", allowed::SET, |inst| {
        // SAFETY: the caller passes arrays of nvr elements.
        let (Some(vrs), Some(ord), Some(vals)) =
            (unsafe { (slice(vr, nvr), slice(order, nvr), slice(value, nvr)) })
        else {
            return inst.error("fmi2SetRealInputDerivatives: NULL array");
        };
        inst.set_input_derivatives(vrs, ord, vals)
    })
}

pub unsafe fn fmi2GetRealOutputDerivatives<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    checked::<M>(
        c,
        "fmi2GetRealOutputDerivatives",
        allowed::OUTPUT_DERIVATIVES,
        |inst| {
            // SAFETY: the caller passes arrays of nvr elements.
            let (Some(vrs), Some(ord), Some(out)) =
                (unsafe { (slice(vr, nvr), slice(order, nvr), slice_mut(value, nvr)) })
            else {
                return inst.error("fmi2GetRealOutputDerivatives: NULL array");
            };
            inst.get_output_derivatives(vrs, ord, out)
        },
    )
}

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
