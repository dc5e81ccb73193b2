//! Instantiation to reset: the functions that create, set up, initialize, terminate and
//! free an instance, and debug logging.

use super::*;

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
