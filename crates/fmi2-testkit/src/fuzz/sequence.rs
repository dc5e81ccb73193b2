//! One sequence from its seed: the instantiations, the calls drawn one by one and checked
//! by the oracle, the clean-up and the check of the log.

use super::Target;
use super::action::Action;
use super::context::Seq;
use super::oracle::{Model, St};
use super::rng::Rng;
use super::stats::Stats;
use crate::api::Api;
use crate::log::{ERR, Log, OK, callbacks, new_log};
use fmi2_shell::sys::*;
use fmi2_shell::vars::{Causality, VarKind};
use std::ffi::CString;

impl Target {
    /// Runs sequence `seed`; panics with the call that went wrong. Returns what it did.
    pub fn run_sequence(&self, api: &Api, seed: u64) -> Stats {
        let t = self;
        let mut rng = Rng::new(seed);
        let log: Box<Log> = new_log();
        let cb = callbacks(&log);
        let name = CString::new(format!("fuzz{seed}")).unwrap();
        let guid = CString::new(t.guid).unwrap();
        let outputs: Vec<u32> = t
            .vars
            .iter()
            .filter(|v| v.kind == VarKind::Real && v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect();
        let reals: Vec<u32> = t
            .vars
            .iter()
            .filter(|v| v.kind == VarKind::Real)
            .map(|v| v.vr)
            .collect();
        let ints: Vec<usize> = (0..t.params.len())
            .filter(|&i| t.params[i].integer)
            .collect();
        // SAFETY (the calls here and in the actions): the functions of the FMI 2.0 API with
        // valid arguments of the types the header prescribes: live instance and state
        // pointers, arrays of the lengths passed, writable outputs.
        let c = unsafe {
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
            (api.fmi2Instantiate.unwrap())(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                c"".as_ptr(),
                &cb,
                0,
                rng.chance(0.2) as fmi2Boolean,
            )
        };
        assert!(!c.is_null(), "seed {seed}: instantiate");
        let corners = t.corners.then(|| corner_values(t, &mut rng));
        let n_calls = 10 + rng.below(t.calls_spread);
        let mut s = Seq {
            t,
            api,
            c,
            log: &log,
            rng,
            seed,
            k: 0,
            phase: 0,
            m: Model::new(),
            before: Model::new(),
            states: Vec::new(),
            stats: Stats::default(),
            trace: std::env::var_os(t.env_name("FUZZ_TRACE")).is_some(),
            outputs,
            reals,
            ints,
        };
        if let Some(values) = corners {
            s.set_corners(&values);
        }
        for k in 0..n_calls {
            s.k = k;
            let action = s.draw();
            s.before = s.m;
            s.stats.calls += 1;
            if s.trace {
                eprintln!("call {k}: action {action:?}, model {:?}", s.m);
            }
            action.run(&mut s);
        }
        // SAFETY: states of this instance, each freed once; then the instance.
        unsafe {
            for (mut st, _) in std::mem::take(&mut s.states) {
                assert_eq!((api.fmi2FreeFMUstate.unwrap())(c, &mut st), OK);
            }
            (api.fmi2FreeInstance.unwrap())(c);
        }
        let mut stats = s.stats;
        let log = log.lock().unwrap();
        // A panic inside the library is caught at the C boundary and logged as an internal
        // error: none may occur.
        if let Some((_, msg)) = log.iter().find(|(_, m)| m.contains("internal error")) {
            panic!("{} seed {seed}: {msg}", t.name);
        }
        stats.errors_logged = log.iter().filter(|(st, _)| *st == ERR).count() as u64;
        stats
    }
}

impl Seq<'_> {
    /// The next action: mostly sensible sequences, with the first calls after a (re)start
    /// biased towards a normal start, and (targets with a restart bias) a reset out of the
    /// Error and Terminated states.
    fn draw(&mut self) -> Action {
        let j = self.k - self.phase;
        if self.t.restart_bias > 0.0
            && matches!(self.m.st, St::Error | St::Terminated)
            && self.rng.chance(self.t.restart_bias)
        {
            Action::Reset
        } else if j < 3 && self.rng.chance(0.7) {
            [Action::Setup, Action::Enter, Action::Exit][j]
        } else {
            Action::DRAWS[self.rng.below(Action::DRAWS.len())]
        }
    }
}

/// A corner of the parameter space: for each parameter its minimum, its maximum or `None`
/// (left at its start value), one third each.
fn corner_values(t: &Target, rng: &mut Rng) -> Vec<Option<f64>> {
    t.params
        .iter()
        .map(|p| match rng.below(3) {
            0 => Some(p.lo),
            1 => Some(p.hi),
            _ => None,
        })
        .collect()
}

impl Seq<'_> {
    /// Sets the corner `values` (instantiated: every value is taken; the oracle then knows
    /// the parameters are in their ranges, the combination maybe beyond the model).
    fn set_corners(&mut self, values: &[Option<f64>]) {
        for (ri, v) in values.iter().enumerate() {
            let Some(x) = *v else { continue };
            let p = self.t.params[ri];
            let vr = self.t.vr(p.name);
            // SAFETY: one value reference and one value, a live instance.
            let r = unsafe {
                if p.integer {
                    (self.api.fmi2SetInteger.unwrap())(self.c, &vr, 1, &(x as i32))
                } else {
                    (self.api.fmi2SetReal.unwrap())(self.c, &vr, 1, &x)
                }
            };
            assert_eq!(r, OK, "{}", self.ctx(&format!("corner {} = {x}", p.name)));
            self.m.set_param(ri, super::oracle::Params::Maybe);
            if self.trace {
                eprintln!("  corner {} = {x}", p.name);
            }
        }
    }
}
