//! Randomized FMI call sequences against the shared library (seeded, reproducible): right and
//! wrong order, good and absurd arguments, FMU states saved, restored, serialized and
//! corrupted. Each batch runs in a child process under a watchdog; for every call the child
//! asserts the status the standard (and docs/ROBUSTNESS.md) prescribes, and that no Real read
//! with fmi2OK is non-finite. A crash, a hang or a wrong status fails the test with the seed.
//!
//! Short form (normal suite): 600 sequences. Long form:
//!     GEARMESH_FUZZ_SEQUENCES=5000 cargo nextest run --test fuzz_fmi
//! One sequence again: GEARMESH_FUZZ_FIRST=<seed> GEARMESH_FUZZ_SEQUENCES=1.
//! The library is GEARMESH_SO if set, else target/release/libgearmesh.so (built here when
//! missing or older than the sources). tests/valgrind.sh runs a short form under valgrind.

#![allow(non_snake_case)]

mod common;

use common::{DISCARD, ERR, Log, OK, WARNING, logger};
use fmi_sys::fmi2::*;
use gearmesh::interface::variables::{Causality, GUID, VARIABLES, VarKind};
use gearmesh::physics::ranges::RANGES;
use std::ffi::{CString, c_char};
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::ptr;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// xorshift64* generator: the sequences depend on the seed only.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len())]
    }
}

macro_rules! api {
    ($($name:ident: $ty:ident),* $(,)?) => {
        /// The FMI functions of the loaded library.
        #[allow(non_snake_case)]
        struct Api { _lib: libloading::Library, $($name: $ty,)* }
        impl Api {
            fn load(path: &std::path::Path) -> Api {
                // SAFETY: loading the GearMesh shared library runs no initializer with
                // preconditions; each symbol has the type of the FMI 2.0 header.
                unsafe {
                    let lib = libloading::Library::new(path).expect("load the library");
                    $(let $name: $ty = *lib.get::<$ty>(stringify!($name).as_bytes()).expect(stringify!($name));)*
                    Api { _lib: lib, $($name,)* }
                }
            }
        }
    };
}

api! {
    fmi2Instantiate: fmi2InstantiateTYPE,
    fmi2FreeInstance: fmi2FreeInstanceTYPE,
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
    fmi2SetupExperiment: fmi2SetupExperimentTYPE,
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
    fmi2Terminate: fmi2TerminateTYPE,
    fmi2Reset: fmi2ResetTYPE,
    fmi2GetReal: fmi2GetRealTYPE,
    fmi2SetReal: fmi2SetRealTYPE,
    fmi2GetInteger: fmi2GetIntegerTYPE,
    fmi2SetInteger: fmi2SetIntegerTYPE,
    fmi2GetFMUstate: fmi2GetFMUstateTYPE,
    fmi2SetFMUstate: fmi2SetFMUstateTYPE,
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
    fmi2DoStep: fmi2DoStepTYPE,
    fmi2CancelStep: fmi2CancelStepTYPE,
    fmi2GetStatus: fmi2GetStatusTYPE,
    fmi2GetRealStatus: fmi2GetRealStatusTYPE,
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
}

/// The oracle's model of the instance.
#[derive(Clone, Copy, Debug, PartialEq)]
enum St {
    Instantiated,
    Init,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

/// What the oracle knows about the parameters and inputs set so far.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Params {
    /// Start values or values that are valid in any combination.
    Good,
    /// In their declared ranges, but the combination may be refused.
    Maybe,
    /// At least one outside its declared range: initialization must fail.
    Bad,
}

#[derive(Clone, Copy, Debug)]
struct Model {
    st: St,
    /// Good, or Maybe once a parameter was set inside its range.
    params: Params,
    /// Parameters (bits: index in RANGES) that hold a value outside their declared range.
    bad: u64,
    /// Inputs that may make initialization or a step fail (huge torques).
    wild_inputs: bool,
    time: f64,
    stop: Option<f64>,
    start: f64,
    /// Initialization completed (the instance has a simulation).
    sim: bool,
}

impl Model {
    /// What initialization must do with the parameters as set now.
    fn level(&self) -> Params {
        if self.bad != 0 {
            Params::Bad
        } else {
            self.params
        }
    }

    /// Records parameter `ri` of RANGES set to a value of kind `kind`.
    fn set_param(&mut self, ri: usize, kind: Params) {
        if kind == Params::Bad {
            self.bad |= 1 << ri;
        } else {
            self.bad &= !(1u64 << ri);
            self.params = worse(self.params, kind);
        }
    }

    fn new() -> Self {
        Model {
            st: St::Instantiated,
            params: Params::Good,
            bad: 0,
            wild_inputs: false,
            time: 0.0,
            stop: None,
            start: 0.0,
            sim: false,
        }
    }
}

fn vr(name: &str) -> u32 {
    VARIABLES
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("{name}"))
        .vr
}

/// Runs sequence `seed`; panics with the call that went wrong.
fn run_sequence(api: &Api, seed: u64) {
    let mut rng = Rng::new(seed);
    let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
    let cb = fmi2CallbackFunctions {
        logger: logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: &*log as *const Log as *mut _,
    };
    let name = CString::new(format!("fuzz{seed}")).unwrap();
    let guid = CString::new(GUID).unwrap();
    // SAFETY (all calls below): the functions of the FMI 2.0 API with valid arguments of
    // the types the header prescribes: live instance and state pointers, arrays of the
    // lengths passed, writable outputs.
    unsafe {
        // Instantiation that must fail.
        let bad_guid = c"{00000000-0000-0000-0000-000000000000}";
        for (n, ty, g) in [
            (name.as_ptr(), fmi2Type_fmi2CoSimulation, bad_guid.as_ptr()),
            (name.as_ptr(), fmi2Type_fmi2ModelExchange, guid.as_ptr()),
            (c"".as_ptr(), fmi2Type_fmi2CoSimulation, guid.as_ptr()),
        ] {
            if rng.chance(0.1) {
                let c = (api.fmi2Instantiate.unwrap())(n, ty, g, c"".as_ptr(), &cb, 0, 0);
                assert!(c.is_null(), "seed {seed}: instantiate must fail");
            }
        }
        let c = (api.fmi2Instantiate.unwrap())(
            name.as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            c"".as_ptr(),
            &cb,
            0,
            rng.chance(0.2) as fmi2Boolean,
        );
        assert!(!c.is_null(), "seed {seed}: instantiate");
        let mut m = Model::new();
        let mut states: Vec<(fmi2FMUstate, Model)> = Vec::new();
        let outputs: Vec<u32> = VARIABLES
            .iter()
            .filter(|v| v.kind == VarKind::Real && v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect();
        let reals: Vec<u32> = VARIABLES
            .iter()
            .filter(|v| v.kind == VarKind::Real)
            .map(|v| v.vr)
            .collect();
        let n_calls = 10 + rng.below(50);
        // Mostly sensible sequences: bias the first calls towards a normal start.
        for k in 0..n_calls {
            let what = if k < 3 && rng.chance(0.7) {
                [0usize, 1, 2][k]
            } else {
                rng.below(23)
            };
            let before = m;
            let ctx = |s: &str| {
                format!(
                    "seed {seed}, call {k}: {s}; model before {before:?}; last message {:?}",
                    log.lock().unwrap().last()
                )
            };
            let settable = matches!(m.st, St::Instantiated | St::Init | St::StepComplete);
            match what {
                0 => {
                    let start = rng.pick(&[0.0, 0.0, 0.0, 2.5, f64::NAN, -1e300]);
                    let stop_def = rng.chance(0.3);
                    let stop = start + rng.pick(&[0.01, 1.0, -1.0, f64::NAN]);
                    let s = (api.fmi2SetupExperiment.unwrap())(
                        c,
                        0,
                        0.0,
                        start,
                        stop_def as fmi2Boolean,
                        stop,
                    );
                    let args_ok =
                        start.is_finite() && (!stop_def || (!stop.is_nan() && stop >= start));
                    if m.st == St::Instantiated && args_ok {
                        assert_eq!(s, OK, "{}", ctx("setup"));
                        m.start = start;
                        m.time = start;
                        m.stop = stop_def.then_some(stop);
                    } else {
                        assert_eq!(s, ERR, "{}", ctx("setup"));
                    }
                }
                1 => {
                    let s = (api.fmi2EnterInitializationMode.unwrap())(c);
                    if m.st != St::Instantiated {
                        assert_eq!(s, ERR, "{}", ctx("enter"));
                    } else {
                        match m.level() {
                            Params::Good => assert_eq!(s, OK, "{}", ctx("enter")),
                            Params::Bad => assert_eq!(s, ERR, "{}", ctx("enter")),
                            Params::Maybe => assert!(s == OK || s == ERR, "{}", ctx("enter")),
                        }
                        m.st = if s == OK { St::Init } else { St::Error };
                    }
                }
                2 => {
                    let s = (api.fmi2ExitInitializationMode.unwrap())(c);
                    if m.st != St::Init {
                        assert_eq!(s, ERR, "{}", ctx("exit"));
                    } else {
                        match (m.level(), m.wild_inputs) {
                            (Params::Bad, _) => assert_eq!(s, ERR, "{}", ctx("exit")),
                            (Params::Good, false) => {
                                assert!(s == OK || s == WARNING, "{}", ctx("exit"))
                            }
                            _ => assert!(s == OK || s == WARNING || s == ERR, "{}", ctx("exit")),
                        }
                        m.st = if s == ERR {
                            St::Error
                        } else {
                            St::StepComplete
                        };
                        m.sim = s != ERR;
                    }
                }
                3..=5 => {
                    // A step: mostly right, sometimes absurd.
                    let h = if rng.chance(0.8) {
                        rng.pick(&[1e-5, 1e-4, 1e-4, 1e-3, 1e-3, 1e-2])
                    } else {
                        rng.pick(&[0.0, -1e-3, f64::NAN, f64::INFINITY, 1e-300, 0.5])
                    };
                    let t = if rng.chance(0.9) {
                        m.time
                    } else {
                        rng.pick(&[f64::NAN, m.time + 1.0, f64::NEG_INFINITY])
                    };
                    let t0 = Instant::now();
                    let s = (api.fmi2DoStep.unwrap())(c, t, h, 1);
                    let args_ok = t == m.time
                        && h > 0.0
                        && h.is_finite()
                        && m.time + h > m.time
                        && m.stop
                            .is_none_or(|stop| m.time + h <= stop + 1e-9 * stop.abs().max(1.0));
                    if m.st != St::StepComplete || !args_ok {
                        assert_eq!(s, ERR, "{}", ctx(&format!("step t = {t}, h = {h}")));
                    } else {
                        let allowed: &[fmi2Status] = if m.wild_inputs || m.level() != Params::Good {
                            &[OK, DISCARD, ERR]
                        } else {
                            &[OK, DISCARD]
                        };
                        assert!(
                            allowed.contains(&s),
                            "{}",
                            ctx(&format!("step t = {t}, h = {h} returned {s}"))
                        );
                        match s {
                            OK => m.time += h,
                            DISCARD => m.st = St::StepFailed,
                            _ => m.st = St::Error,
                        }
                    }
                    // A generous bound: the watchdog catches hangs, this catches calls that
                    // cost far more than the work limit allows.
                    assert!(
                        t0.elapsed() < Duration::from_secs(20),
                        "{}",
                        ctx("a step took more than 20 s")
                    );
                }
                6 | 7 => {
                    // Balanced torques for a specific load at the default geometry, or one
                    // absurd torque.
                    let load: f64 = rng.pick(&[0.0, 100.0, 300.0, 500.0, 700.0]);
                    let f = load * 1e3 * 0.15;
                    let mut v = [f * 0.298_816_9, f * 0.366_482_5];
                    let wild = rng.chance(0.3);
                    if wild {
                        v[rng.below(2)] =
                            rng.pick(&[1e12, 1e300, 5e-324, f64::NAN, f64::INFINITY, -1e300, 3e4]);
                    }
                    let vrs = [vr("T1"), vr("T2")];
                    let s = (api.fmi2SetReal.unwrap())(c, vrs.as_ptr(), 2, v.as_ptr());
                    if settable && v.iter().all(|x| x.is_finite()) {
                        assert_eq!(s, OK, "{}", ctx("set input"));
                        m.wild_inputs |= wild;
                    } else {
                        // Refused at the first bad value: the values before it may be set.
                        assert_eq!(s, ERR, "{}", ctx(&format!("set input {v:?}")));
                        m.wild_inputs |= settable;
                    }
                }
                8 => {
                    // A parameter: inside its range (maybe a bad combination), outside, or
                    // not finite.
                    let ri = rng.below(RANGES.len());
                    let r = RANGES[ri];
                    let (v, kind) = match rng.below(4) {
                        0 => (r.lo + (r.hi - r.lo) * rng.unit(), Params::Maybe),
                        1 => (rng.pick(&[r.lo, r.hi]), Params::Maybe),
                        2 => (r.hi + (r.hi.abs() * 0.5).max(1.0), Params::Bad),
                        _ => (f64::NAN, Params::Bad),
                    };
                    let var = VARIABLES.iter().find(|x| x.name == r.name).unwrap();
                    let s = if r.integer {
                        let iv = if v.is_finite() { v.round() as i32 } else { -5 };
                        let kind = if (iv as f64) < r.lo || (iv as f64) > r.hi {
                            Params::Bad
                        } else {
                            Params::Maybe
                        };
                        let s = (api.fmi2SetInteger.unwrap())(c, &var.vr, 1, &iv);
                        if s == OK {
                            m.set_param(ri, kind);
                        }
                        s
                    } else {
                        let s = (api.fmi2SetReal.unwrap())(c, &var.vr, 1, &v);
                        if s == OK {
                            m.set_param(ri, kind);
                        }
                        s
                    };
                    // Fixed parameters: before the end of initialization only.
                    if matches!(m.st, St::Instantiated | St::Init) {
                        assert_eq!(s, OK, "{}", ctx(&format!("set {} = {v}", r.name)));
                    } else {
                        assert_eq!(s, ERR, "{}", ctx(&format!("set {} = {v}", r.name)));
                    }
                }
                9 | 10 => {
                    let n = 1 + rng.below(4);
                    let mut vrs: Vec<u32> = (0..n).map(|_| rng.pick(&reals)).collect();
                    let invalid = rng.chance(0.05);
                    if invalid {
                        vrs[0] = 9999;
                    }
                    let mut out = vec![0.0; n];
                    let s = (api.fmi2GetReal.unwrap())(c, vrs.as_ptr(), n, out.as_mut_ptr());
                    if m.st == St::Instantiated || invalid {
                        assert_eq!(s, ERR, "{}", ctx("get"));
                    } else if m.st == St::Init && (m.level() != Params::Good || m.wild_inputs) {
                        assert!(s == OK || s == ERR, "{}", ctx("get in init"));
                    } else {
                        assert_eq!(s, OK, "{}", ctx("get"));
                    }
                    if s == OK {
                        // Outputs and calculated parameters always; parameters once they have
                        // passed initialization (before, a read returns what was set).
                        let initialized =
                            matches!(m.st, St::StepComplete | St::StepFailed | St::Terminated);
                        for (v, x) in vrs.iter().zip(&out) {
                            let var = VARIABLES
                                .iter()
                                .find(|x| x.vr == *v && x.kind == VarKind::Real)
                                .unwrap();
                            if initialized || var.causality != Causality::Parameter {
                                assert!(
                                    x.is_finite(),
                                    "{}",
                                    ctx(&format!("{} = {x} with OK", var.name))
                                );
                            }
                        }
                    }
                }
                11 => {
                    let o = rng.pick(&outputs);
                    let order: fmi2Integer = if rng.chance(0.9) { 1 } else { 2 };
                    let mut x = f64::NAN;
                    let s = (api.fmi2GetRealOutputDerivatives.unwrap())(c, &o, 1, &order, &mut x);
                    let state_ok = m.sim
                        && matches!(
                            m.st,
                            St::StepComplete | St::StepFailed | St::Terminated | St::Error
                        );
                    if state_ok && order == 1 {
                        assert_eq!(s, OK, "{}", ctx(&format!("output derivative of vr {o}")));
                        assert!(x.is_finite(), "{}", ctx("output derivative finite"));
                    } else if state_ok {
                        assert_eq!(s, ERR, "{}", ctx("output derivative order 2"));
                    } else {
                        // Error state before initialization (no simulation): refused.
                        assert_eq!(s, ERR, "{}", ctx("output derivative state"));
                    }
                }
                12 => {
                    let which = vr(rng.pick(&["T1", "T2"]));
                    let d = rng.pick(&[0.0, 1e5, -1e5, f64::NAN]);
                    let s = (api.fmi2SetRealInputDerivatives.unwrap())(c, &which, 1, &1, &d);
                    if settable && d.is_finite() {
                        assert_eq!(s, OK, "{}", ctx("input derivative"));
                        m.wild_inputs |= d != 0.0;
                    } else {
                        assert_eq!(s, ERR, "{}", ctx("input derivative"));
                    }
                }
                13 => {
                    let mut st: fmi2FMUstate = ptr::null_mut();
                    let reuse = !states.is_empty() && rng.chance(0.3);
                    if reuse {
                        st = states[0].0;
                    }
                    let s = (api.fmi2GetFMUstate.unwrap())(c, &mut st);
                    assert_eq!(s, OK, "{}", ctx("get state"));
                    if reuse {
                        states[0].1 = m;
                    } else if states.len() < 4 {
                        states.push((st, m));
                    } else {
                        let mut st = st;
                        assert_eq!((api.fmi2FreeFMUstate.unwrap())(c, &mut st), OK);
                    }
                }
                14 | 15 if !states.is_empty() => {
                    let i = rng.below(states.len());
                    let s = (api.fmi2SetFMUstate.unwrap())(c, states[i].0);
                    assert_eq!(s, OK, "{}", ctx("set state"));
                    m = states[i].1;
                }
                16 if !states.is_empty() => {
                    // Serialize, corrupt (or not), deserialize.
                    let i = rng.below(states.len());
                    let mut n = 0usize;
                    assert_eq!(
                        (api.fmi2SerializedFMUstateSize.unwrap())(c, states[i].0, &mut n),
                        OK
                    );
                    let mut buf = vec![0u8; n];
                    assert_eq!(
                        (api.fmi2SerializeFMUstate.unwrap())(
                            c,
                            states[i].0,
                            buf.as_mut_ptr() as *mut c_char,
                            n
                        ),
                        OK,
                        "{}",
                        ctx("serialize")
                    );
                    let corrupt = rng.below(4);
                    match corrupt {
                        0 => {}
                        1 => {
                            let bit = rng.below(n * 8);
                            buf[bit / 8] ^= 1 << (bit % 8);
                        }
                        2 => {
                            for _ in 0..1 + rng.below(8) {
                                let at = rng.below(n);
                                buf[at] ^= rng.next() as u8 | 1;
                            }
                        }
                        _ => buf.truncate(rng.below(n)),
                    }
                    let mut intact = vec![0u8; n];
                    assert_eq!(
                        (api.fmi2SerializeFMUstate.unwrap())(
                            c,
                            states[i].0,
                            intact.as_mut_ptr() as *mut c_char,
                            n
                        ),
                        OK
                    );
                    let changed = buf != intact;
                    let mut st: fmi2FMUstate = ptr::null_mut();
                    let s = (api.fmi2DeSerializeFMUstate.unwrap())(
                        c,
                        buf.as_ptr() as *const c_char,
                        buf.len(),
                        &mut st,
                    );
                    if changed {
                        assert_eq!(s, ERR, "{}", ctx(&format!("corrupted state {corrupt}")));
                        assert!(st.is_null());
                    } else {
                        assert_eq!(s, OK, "{}", ctx("deserialize"));
                        let saved = states[i].1;
                        assert_eq!((api.fmi2SetFMUstate.unwrap())(c, st), OK);
                        m = saved;
                        assert_eq!((api.fmi2FreeFMUstate.unwrap())(c, &mut st), OK);
                    }
                }
                17 => {
                    let s = (api.fmi2Terminate.unwrap())(c);
                    if matches!(m.st, St::StepComplete | St::StepFailed) {
                        assert_eq!(s, OK, "{}", ctx("terminate"));
                        m.st = St::Terminated;
                    } else {
                        assert_eq!(s, ERR, "{}", ctx("terminate"));
                    }
                }
                18 if rng.chance(0.5) => {
                    assert_eq!((api.fmi2Reset.unwrap())(c), OK, "{}", ctx("reset"));
                    m = Model::new();
                }
                19 => {
                    let status_state =
                        matches!(m.st, St::StepComplete | St::StepFailed | St::Terminated);
                    let mut st: fmi2Status = 0;
                    let s =
                        (api.fmi2GetStatus.unwrap())(c, fmi2StatusKind_fmi2DoStepStatus, &mut st);
                    assert_eq!(
                        s,
                        if status_state { DISCARD } else { ERR },
                        "{}",
                        ctx("status")
                    );
                    let mut t = f64::NAN;
                    let s = (api.fmi2GetRealStatus.unwrap())(
                        c,
                        fmi2StatusKind_fmi2LastSuccessfulTime,
                        &mut t,
                    );
                    if status_state {
                        assert_eq!(s, OK, "{}", ctx("last successful time"));
                        assert_eq!(t, m.time, "{}", ctx("last successful time"));
                    } else {
                        assert_eq!(s, ERR, "{}", ctx("real status"));
                    }
                    let mut b: fmi2Boolean = 3;
                    let s = (api.fmi2GetBooleanStatus.unwrap())(
                        c,
                        fmi2StatusKind_fmi2Terminated,
                        &mut b,
                    );
                    assert_eq!(
                        s,
                        if status_state { OK } else { ERR },
                        "{}",
                        ctx("bool status")
                    );
                }
                20 => {
                    assert_eq!((api.fmi2CancelStep.unwrap())(c), ERR, "{}", ctx("cancel"));
                    let cats = [c"logEvents".as_ptr(), c"noSuchCategory".as_ptr()];
                    let n = rng.below(3);
                    let s = (api.fmi2SetDebugLogging.unwrap())(c, 1, n, cats.as_ptr());
                    assert_eq!(s, if n == 2 { ERR } else { OK }, "{}", ctx("debug logging"));
                }
                21 => {
                    let (sv, mut iv) = (vr("z1"), 0);
                    let s = (api.fmi2GetInteger.unwrap())(c, &sv, 1, &mut iv);
                    if m.st == St::Instantiated {
                        assert_eq!(s, ERR, "{}", ctx("get integer"));
                    } else if s == OK && m.sim {
                        // Before initialization a read returns what was set.
                        assert!(iv >= 6, "{}", ctx("z1"));
                    }
                }
                22 => {
                    // NULL arrays and pointers where the standard requires valid ones.
                    let s = (api.fmi2GetReal.unwrap())(c, ptr::null(), 2, ptr::null_mut());
                    assert_eq!(s, ERR, "{}", ctx("get with NULL arrays"));
                    let s = (api.fmi2SetReal.unwrap())(c, ptr::null(), 1, ptr::null());
                    assert_eq!(s, ERR, "{}", ctx("set with NULL arrays"));
                    let s = (api.fmi2GetFMUstate.unwrap())(c, ptr::null_mut());
                    assert_eq!(s, ERR, "{}", ctx("get state into NULL"));
                    let mut st: fmi2FMUstate = ptr::null_mut();
                    let s = (api.fmi2DeSerializeFMUstate.unwrap())(c, ptr::null(), 10, &mut st);
                    assert_eq!(s, ERR, "{}", ctx("deserialize NULL"));
                    assert!(st.is_null());
                    // Zero values with NULL arrays are allowed (nothing to read).
                    let s = (api.fmi2GetReal.unwrap())(c, ptr::null(), 0, ptr::null_mut());
                    let expect = if m.st == St::Instantiated { ERR } else { OK };
                    if !(m.st == St::Init && (m.level() != Params::Good || m.wild_inputs)) {
                        assert_eq!(s, expect, "{}", ctx("get nothing"));
                    }
                }
                _ => {}
            }
        }
        for (mut st, _) in states {
            assert_eq!((api.fmi2FreeFMUstate.unwrap())(c, &mut st), OK);
        }
        (api.fmi2FreeInstance.unwrap())(c);
    }
}

fn worse(a: Params, b: Params) -> Params {
    match (a, b) {
        (Params::Bad, _) | (_, Params::Bad) => Params::Bad,
        (Params::Maybe, _) | (_, Params::Maybe) => Params::Maybe,
        _ => Params::Good,
    }
}

/// The shared library to test, built in release when missing or older than the sources.
fn library() -> PathBuf {
    if let Some(p) = std::env::var_os("GEARMESH_SO") {
        return PathBuf::from(p);
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(env!("CARGO"))
        .args(["build", "--release", "--lib", "--quiet"])
        .current_dir(&root)
        .status()
        .expect("cargo build --release --lib");
    assert!(status.success());
    root.join("target/release/libgearmesh.so")
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// Child: runs the sequences [FIRST, FIRST + COUNT) of GEARMESH_FUZZ_CHILD's library,
/// printing each seed before it starts (the parent names the seed that hangs or crashes).
#[test]
fn fuzz_child() {
    let Some(so) = std::env::var_os("GEARMESH_FUZZ_CHILD") else {
        return;
    };
    let api = Api::load(std::path::Path::new(&so));
    let first = env_u64("GEARMESH_FUZZ_FIRST", 0);
    let count = env_u64("GEARMESH_FUZZ_COUNT", 10);
    let mut out = std::io::stdout();
    for seed in first..first + count {
        writeln!(out, "seed {seed}").unwrap();
        out.flush().unwrap();
        run_sequence(&api, seed);
    }
    writeln!(out, "batch done").unwrap();
}

/// Parent: batches of sequences in child processes, each under a watchdog.
#[test]
fn fuzz_fmi_call_sequences() {
    let so = library();
    let total = env_u64("GEARMESH_FUZZ_SEQUENCES", 600);
    let first = env_u64("GEARMESH_FUZZ_FIRST", 1);
    let batch = 40u64.min(total);
    let timeout = Duration::from_secs(env_u64("GEARMESH_FUZZ_TIMEOUT_S", 180));
    let mut start = first;
    while start < first + total {
        let count = batch.min(first + total - start);
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "fuzz_child", "--nocapture", "--test-threads=1"])
            .env("GEARMESH_FUZZ_CHILD", &so)
            .env("GEARMESH_FUZZ_FIRST", start.to_string())
            .env("GEARMESH_FUZZ_COUNT", count.to_string())
            .env("RUST_BACKTRACE", "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let stdout = child.stdout.take().unwrap();
        let last = std::sync::Arc::new(Mutex::new(String::new()));
        let reader = {
            let last = last.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                    // libtest prints "test fuzz_child ... " before the first line.
                    if let Some(i) = line.find("seed ").or_else(|| line.find("batch done")) {
                        *last.lock().unwrap() = line[i..].to_string();
                    }
                }
            })
        };
        let t0 = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if t0.elapsed() > timeout {
                let _ = child.kill();
                let _ = child.wait();
                panic!(
                    "hang: batch from seed {start} did not finish in {timeout:?}; last: {}",
                    last.lock().unwrap()
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        reader.join().unwrap();
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        let last = last.lock().unwrap().clone();
        assert!(
            status.success() && last == "batch done",
            "batch from seed {start}: {status}, last line {last:?}\n{err}"
        );
        start += count;
    }
}

/// Resident memory of this process, kB.
fn rss_kb() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    s.lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap()
}

/// Whether the library is mapped into this process.
fn mapped(so: &std::path::Path) -> bool {
    let name = so.file_name().unwrap().to_string_lossy().into_owned();
    std::fs::read_to_string("/proc/self/maps")
        .unwrap()
        .contains(&name)
}

/// Child of `memory_is_constant_over_load_unload_cycles`: CYCLES times load the library,
/// run an instance (with a state serialized and a refused call logged), unload it; prints
/// the resident memory after each cycle.
#[test]
fn load_unload_child() {
    let Some(so) = std::env::var_os("GEARMESH_LOAD_CHILD") else {
        return;
    };
    let so = PathBuf::from(so);
    let cycles = env_u64("GEARMESH_LOAD_CYCLES", 60);
    for k in 0..cycles {
        let api = Api::load(&so);
        run_sequence(&api, 1_000_000 + k % 7);
        drop(api);
        println!("cycle {k} rss_kb {} mapped {}", rss_kb(), mapped(&so));
    }
}

/// The library loaded and unloaded many times (RUST_BACKTRACE=1 set, as on the machine of
/// the issue) keeps the process's memory constant: the growth from cycle 10 to the last is
/// below 2 MB. The figures go to docs/ROBUSTNESS.md.
#[test]
fn memory_is_constant_over_load_unload_cycles() {
    let so = library();
    let cycles = env_u64("GEARMESH_LOAD_CYCLES", 60);
    let out = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "load_unload_child",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("GEARMESH_LOAD_CHILD", &so)
        .env("GEARMESH_LOAD_CYCLES", cycles.to_string())
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rss: Vec<(u64, bool)> = text
        .lines()
        .filter_map(|l| {
            let i = l.find("cycle ")?;
            let w: Vec<&str> = l[i..].split_whitespace().collect();
            Some((w[3].parse().ok()?, w[5] == "true"))
        })
        .collect();
    assert_eq!(rss.len() as u64, cycles, "{text}");
    let (at10, last) = (rss[10].0, rss[rss.len() - 1].0);
    println!(
        "RSS after cycle 10: {at10} kB, after cycle {}: {last} kB; library still mapped after unload: {}",
        cycles - 1,
        rss[rss.len() - 1].1
    );
    assert!(
        last < at10 + 2048,
        "memory grows over load/unload: {at10} kB -> {last} kB"
    );
    // No message from the library on stderr in all those cycles.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains("gearmesh") && !err.contains("panicked"),
        "{err}"
    );
}
