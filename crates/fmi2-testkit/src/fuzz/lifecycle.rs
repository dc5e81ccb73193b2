//! The actions of the instance's life cycle: set-up, initialization, termination, reset,
//! the status queries, cancel and debug logging, and calls with NULL arguments.

use super::context::Seq;
use super::oracle::{Model, Params, St};
use crate::log::{DISCARD, ERR, OK, WARNING};
use fmi2_shell::sys::*;
use std::ptr;

/// fmi2SetupExperiment: taken once, in Instantiated, with a finite start and a stop time
/// (if defined) not before it.
pub(crate) fn setup(s: &mut Seq) {
    let start = s.rng.pick(&[0.0, 0.0, 0.0, 2.5, f64::NAN, -1e300]);
    let stop_def = s.rng.chance(0.3);
    let stop = start + s.rng.pick(&[0.01, 1.0, -1.0, f64::NAN]);
    // SAFETY: a live instance.
    let r = unsafe {
        (s.api.fmi2SetupExperiment.unwrap())(s.c, 0, 0.0, start, stop_def as fmi2Boolean, stop)
    };
    let args_ok = start.is_finite() && (!stop_def || (!stop.is_nan() && stop >= start));
    if s.m.st == St::Instantiated && args_ok {
        assert_eq!(r, OK, "{}", s.ctx("setup"));
        s.m.start = start;
        s.m.time = start;
        s.m.stop = stop_def.then_some(stop);
    } else {
        assert_eq!(r, ERR, "{}", s.ctx("setup"));
    }
}

/// fmi2EnterInitializationMode: only in Instantiated; fails when a parameter is outside
/// its range, may fail on a combination.
pub(crate) fn enter(s: &mut Seq) {
    // SAFETY: a live instance.
    let r = unsafe { (s.api.fmi2EnterInitializationMode.unwrap())(s.c) };
    if s.m.st != St::Instantiated {
        assert_eq!(r, ERR, "{}", s.ctx("enter"));
    } else {
        match s.m.level() {
            Params::Good => assert_eq!(r, OK, "{}", s.ctx("enter")),
            Params::Bad => assert_eq!(r, ERR, "{}", s.ctx("enter")),
            Params::Maybe => assert!(r == OK || r == ERR, "{}", s.ctx("enter")),
        }
        s.m.st = if r == OK { St::Init } else { St::Error };
    }
}

/// fmi2ExitInitializationMode: only in Init; with the start values and good inputs it
/// succeeds (perhaps warning).
pub(crate) fn exit(s: &mut Seq) {
    // SAFETY: a live instance.
    let r = unsafe { (s.api.fmi2ExitInitializationMode.unwrap())(s.c) };
    if s.m.st != St::Init {
        assert_eq!(r, ERR, "{}", s.ctx("exit"));
    } else {
        match (s.m.level(), s.m.wild_inputs) {
            (Params::Bad, _) => assert_eq!(r, ERR, "{}", s.ctx("exit")),
            (Params::Good, false) => {
                assert!(r == OK || r == WARNING, "{}", s.ctx("exit"))
            }
            _ => assert!(r == OK || r == WARNING || r == ERR, "{}", s.ctx("exit")),
        }
        s.m.st = if r == ERR {
            St::Error
        } else {
            St::StepComplete
        };
        s.m.sim = r != ERR;
    }
}

/// fmi2Terminate: after initialization, unless failed.
pub(crate) fn terminate(s: &mut Seq) {
    // SAFETY: a live instance.
    let r = unsafe { (s.api.fmi2Terminate.unwrap())(s.c) };
    if matches!(s.m.st, St::StepComplete | St::StepFailed) {
        assert_eq!(r, OK, "{}", s.ctx("terminate"));
        s.m.st = St::Terminated;
    } else {
        assert_eq!(r, ERR, "{}", s.ctx("terminate"));
    }
}

/// fmi2Reset, half of the times drawn: always taken, back to Instantiated with the start
/// values (and, with a restart bias, a normal start drawn next).
pub(crate) fn reset(s: &mut Seq) {
    if !s.rng.chance(0.5) {
        return;
    }
    // SAFETY: a live instance.
    assert_eq!(
        unsafe { (s.api.fmi2Reset.unwrap())(s.c) },
        OK,
        "{}",
        s.ctx("reset")
    );
    s.m = Model::new();
    if s.t.restart_bias > 0.0 {
        s.phase = s.k + 1;
    }
}

/// The status queries: answered after initialization (the step status: none pending, so
/// fmi2Discard; the last successful time: the model's), refused before.
pub(crate) fn statuses(s: &mut Seq) {
    let status_state = s.m.initialized();
    let mut st: fmi2Status = 0;
    // SAFETY: a live instance and a writable status.
    let r =
        unsafe { (s.api.fmi2GetStatus.unwrap())(s.c, fmi2StatusKind_fmi2DoStepStatus, &mut st) };
    assert_eq!(
        r,
        if status_state { DISCARD } else { ERR },
        "{}",
        s.ctx("status")
    );
    let mut tl = f64::NAN;
    // SAFETY: a live instance and a writable value.
    let r = unsafe {
        (s.api.fmi2GetRealStatus.unwrap())(s.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut tl)
    };
    if status_state {
        assert_eq!(r, OK, "{}", s.ctx("last successful time"));
        assert_eq!(tl, s.m.time, "{}", s.ctx("last successful time"));
    } else {
        assert_eq!(r, ERR, "{}", s.ctx("real status"));
    }
    let mut b: fmi2Boolean = 3;
    // SAFETY: a live instance and a writable value.
    let r = unsafe {
        (s.api.fmi2GetBooleanStatus.unwrap())(s.c, fmi2StatusKind_fmi2Terminated, &mut b)
    };
    assert_eq!(
        r,
        if status_state { OK } else { ERR },
        "{}",
        s.ctx("bool status")
    );
}

/// fmi2CancelStep (no asynchronous step: refused) and fmi2SetDebugLogging with none, one
/// or an unknown category.
pub(crate) fn cancel_and_logging(s: &mut Seq) {
    // SAFETY: a live instance.
    let r = unsafe { (s.api.fmi2CancelStep.unwrap())(s.c) };
    assert_eq!(r, ERR, "{}", s.ctx("cancel"));
    let cats = [c"logEvents".as_ptr(), c"noSuchCategory".as_ptr()];
    let n = s.rng.below(3);
    // SAFETY: n of the two category strings.
    let r = unsafe { (s.api.fmi2SetDebugLogging.unwrap())(s.c, 1, n, cats.as_ptr()) };
    assert_eq!(
        r,
        if n == 2 { ERR } else { OK },
        "{}",
        s.ctx("debug logging")
    );
}

/// NULL arrays and pointers where the standard requires valid ones are refused; zero
/// values with NULL arrays are allowed (nothing to read).
pub(crate) fn null_arguments(s: &mut Seq) {
    let api = s.api;
    // SAFETY: the functions must check their pointers before use; st is writable.
    unsafe {
        let r = (api.fmi2GetReal.unwrap())(s.c, ptr::null(), 2, ptr::null_mut());
        assert_eq!(r, ERR, "{}", s.ctx("get with NULL arrays"));
        let r = (api.fmi2SetReal.unwrap())(s.c, ptr::null(), 1, ptr::null());
        assert_eq!(r, ERR, "{}", s.ctx("set with NULL arrays"));
        let r = (api.fmi2GetFMUstate.unwrap())(s.c, ptr::null_mut());
        assert_eq!(r, ERR, "{}", s.ctx("get state into NULL"));
        let mut st: fmi2FMUstate = ptr::null_mut();
        let r = (api.fmi2DeSerializeFMUstate.unwrap())(s.c, ptr::null(), 10, &mut st);
        assert_eq!(r, ERR, "{}", s.ctx("deserialize NULL"));
        assert!(st.is_null());
        let r = (api.fmi2GetReal.unwrap())(s.c, ptr::null(), 0, ptr::null_mut());
        let expect = if s.m.st == St::Instantiated { ERR } else { OK };
        if !s.m.init_may_fail() {
            assert_eq!(r, expect, "{}", s.ctx("get nothing"));
        }
    }
}
