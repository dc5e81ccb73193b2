//! The exports of the FMI 2.0 front end: `fmi2_exports!` makes the C symbols of one model's
//! binary, each forwarding to its body in `super::functions`, held to the header's function
//! type and documented here once.

/// One exported FMI function of `fmi2_exports!`: a `#[no_mangle] extern "C"` function that
/// forwards its arguments to the shell's generic body of the same name in
/// `fmi2::functions`, checked
/// against the header's function type. Not for use on its own.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_forward {
    ($model:ty, $name:ident, $ty:ident, $doc:literal, ($($arg:ident: $aty:ty),* $(,)?) $(-> $ret:ty)?) => {
        #[allow(non_snake_case)]
        #[unsafe(no_mangle)]
        #[doc = $doc]
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        pub unsafe extern "C" fn $name($($arg: $aty),*) $(-> $ret)? {
            // SAFETY: forwarded from the caller.
            unsafe { $crate::fmi2::functions::$name::<$model>($($arg),*) }
        }
        const _: $crate::sys::$ty = Some($name);
    };
}

/// Generates the exported FMI 2.0 Co-Simulation functions of one model: one
/// `#[no_mangle] extern "C"` function per FMI function, each forwarding to the shell's
/// generic body in `fmi2::functions` and checked against the header's signature. Invoke it once, in a
/// module of its own, of the crate that builds the model's FMU binary (the exports of an rlib
/// reach every cdylib linking it, so the shell itself exports nothing). Also registers the
/// model's `unload` to run when the shared library is unloaded.
#[macro_export]
macro_rules! fmi2_exports {
    ($model:ty) => {
        #[allow(unused_imports)]
        use $crate::sys::{
            fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Integer,
            fmi2Real, fmi2Status, fmi2StatusKind, fmi2String, fmi2Type, fmi2ValueReference,
        };

        #[allow(non_snake_case)]
        #[unsafe(no_mangle)]
        /// fmi2GetTypesPlatform: "default".
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::fmi2::functions::fmi2GetTypesPlatform::<$model>()
        }
        const _: $crate::sys::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);

        #[allow(non_snake_case)]
        #[unsafe(no_mangle)]
        /// fmi2GetVersion: "2.0".
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::fmi2::functions::fmi2GetVersion::<$model>()
        }
        const _: $crate::sys::fmi2GetVersionTYPE = Some(fmi2GetVersion);

        $crate::__fmi2_forward!(
            $model, fmi2SetDebugLogging, fmi2SetDebugLoggingTYPE,
            "fmi2SetDebugLogging.",
            (
                c: fmi2Component,
                loggingOn: fmi2Boolean,
                nCategories: usize,
                categories: *const fmi2String
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2Instantiate, fmi2InstantiateTYPE,
            "fmi2Instantiate: Co-Simulation only; the GUID must match this binary.",
            (
                instanceName: fmi2String,
                fmuType: fmi2Type,
                fmuGUID: fmi2String,
                _fmuResourceLocation: fmi2String,
                functions: *const fmi2CallbackFunctions,
                _visible: fmi2Boolean,
                loggingOn: fmi2Boolean
            ) -> fmi2Component
        );

        $crate::__fmi2_forward!(
            $model, fmi2FreeInstance, fmi2FreeInstanceTYPE,
            "fmi2FreeInstance.",
            (
                c: fmi2Component
            )
        );

        $crate::__fmi2_forward!(
            $model, fmi2SetupExperiment, fmi2SetupExperimentTYPE,
            "fmi2SetupExperiment (the tolerance is set with the parameter `tol`).",
            (
                c: fmi2Component,
                _toleranceDefined: fmi2Boolean,
                _tolerance: fmi2Real,
                startTime: fmi2Real,
                stopTimeDefined: fmi2Boolean,
                stopTime: fmi2Real
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2EnterInitializationMode, fmi2EnterInitializationModeTYPE,
            "fmi2EnterInitializationMode.",
            (
                c: fmi2Component
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2ExitInitializationMode, fmi2ExitInitializationModeTYPE,
            "fmi2ExitInitializationMode.",
            (
                c: fmi2Component
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2Terminate, fmi2TerminateTYPE,
            "fmi2Terminate.",
            (
                c: fmi2Component
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2Reset, fmi2ResetTYPE,
            "fmi2Reset.",
            (
                c: fmi2Component
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetReal, fmi2GetRealTYPE,
            "fmi2GetReal.",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Real
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetInteger, fmi2GetIntegerTYPE,
            "fmi2GetInteger (also Enumeration variables).",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Integer
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetBoolean, fmi2GetBooleanTYPE,
            "fmi2GetBoolean.",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Boolean
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetString, fmi2GetStringTYPE,
            "fmi2GetString: the model has no String variables.",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                _value: *mut fmi2String
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2SetReal, fmi2SetRealTYPE,
            "fmi2SetReal.",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Real
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2SetInteger, fmi2SetIntegerTYPE,
            "fmi2SetInteger (also Enumeration variables).",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Integer
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2SetBoolean, fmi2SetBooleanTYPE,
            "fmi2SetBoolean.",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Boolean
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2SetString, fmi2SetStringTYPE,
            "fmi2SetString: the model has no String variables.",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                _value: *const fmi2String
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetFMUstate, fmi2GetFMUstateTYPE,
            "fmi2GetFMUstate: copies the instance's state (reusing *FMUstate when given).",
            (
                c: fmi2Component,
                FMUstate: *mut fmi2FMUstate
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2SetFMUstate, fmi2SetFMUstateTYPE,
            "fmi2SetFMUstate.",
            (
                c: fmi2Component,
                FMUstate: fmi2FMUstate
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2FreeFMUstate, fmi2FreeFMUstateTYPE,
            "fmi2FreeFMUstate.",
            (
                c: fmi2Component,
                FMUstate: *mut fmi2FMUstate
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2SerializedFMUstateSize, fmi2SerializedFMUstateSizeTYPE,
            "fmi2SerializedFMUstateSize.",
            (
                c: fmi2Component,
                FMUstate: fmi2FMUstate,
                size: *mut usize
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2SerializeFMUstate, fmi2SerializeFMUstateTYPE,
            "fmi2SerializeFMUstate.",
            (
                c: fmi2Component,
                FMUstate: fmi2FMUstate,
                serializedState: *mut fmi2Byte,
                size: usize
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2DeSerializeFMUstate, fmi2DeSerializeFMUstateTYPE,
            "fmi2DeSerializeFMUstate.",
            (
                c: fmi2Component,
                serializedState: *const fmi2Byte,
                size: usize,
                FMUstate: *mut fmi2FMUstate
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetDirectionalDerivative, fmi2GetDirectionalDerivativeTYPE,
            "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative = false).",
            (
                c: fmi2Component,
                _vUnknown_ref: *const fmi2ValueReference,
                _nUnknown: usize,
                _vKnown_ref: *const fmi2ValueReference,
                _nKnown: usize,
                _dvKnown: *const fmi2Real,
                _dvUnknown: *mut fmi2Real
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2SetRealInputDerivatives, fmi2SetRealInputDerivativesTYPE,
            "fmi2SetRealInputDerivatives: first-order derivatives of Real inputs; the inputs then \
             ramp linearly inside the steps (canInterpolateInputs = true).",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                order: *const fmi2Integer,
                value: *const fmi2Real
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetRealOutputDerivatives, fmi2GetRealOutputDerivativesTYPE,
            "fmi2GetRealOutputDerivatives: first derivatives of the Real outputs the model \
             provides (maxOutputDerivativeOrder = 1).",
            (
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                order: *const fmi2Integer,
                value: *mut fmi2Real
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2DoStep, fmi2DoStepTYPE,
            "fmi2DoStep: integrates synchronously to currentCommunicationPoint + \
             communicationStepSize.",
            (
                c: fmi2Component,
                currentCommunicationPoint: fmi2Real,
                communicationStepSize: fmi2Real,
                _noSetFMUStatePriorToCurrentPoint: fmi2Boolean
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2CancelStep, fmi2CancelStepTYPE,
            "fmi2CancelStep: steps are synchronous, so there is never a step to cancel.",
            (
                c: fmi2Component
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetStatus, fmi2GetStatusTYPE,
            "fmi2GetStatus: steps are synchronous (never fmi2Pending), so no status kind is \
             provided: fmi2Discard, as the standard says for a status that is not available.",
            (
                c: fmi2Component,
                s: fmi2StatusKind,
                _value: *mut fmi2Status
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetRealStatus, fmi2GetRealStatusTYPE,
            "fmi2GetRealStatus: fmi2LastSuccessfulTime.",
            (
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Real
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetIntegerStatus, fmi2GetIntegerStatusTYPE,
            "fmi2GetIntegerStatus: no integer status is provided.",
            (
                c: fmi2Component,
                s: fmi2StatusKind,
                _value: *mut fmi2Integer
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetBooleanStatus, fmi2GetBooleanStatusTYPE,
            "fmi2GetBooleanStatus: fmi2Terminated (the FMU never asks to stop early: false).",
            (
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Boolean
            ) -> fmi2Status
        );

        $crate::__fmi2_forward!(
            $model, fmi2GetStringStatus, fmi2GetStringStatusTYPE,
            "fmi2GetStringStatus: no string status is provided.",
            (
                c: fmi2Component,
                s: fmi2StatusKind,
                _value: *mut fmi2String
            ) -> fmi2Status
        );

        /// Runs when the shared library is unloaded (dlclose) and at process exit.
        extern "C" fn fmi2_shell_unload() {
            $crate::fmi2::guard::unload::<$model>();
        }

        #[cfg(target_os = "linux")]
        #[used]
        #[unsafe(link_section = ".fini_array")]
        static FMI2_SHELL_UNLOAD: extern "C" fn() = fmi2_shell_unload;
    };
}
