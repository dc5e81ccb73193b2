//! FMU states from C: get, set and free a copy of the instance's snapshot, and its
//! serialized form (`crate::snapshot`).

use super::*;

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
