//! The value store from C: typed get/set (one macro for Real, Integer and Boolean), the
//! String functions (no String variables), and the input and output derivatives.

use super::*;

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
