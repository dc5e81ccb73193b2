//! The actions on values and time: steps, inputs and their derivatives, parameters, reads
//! of Reals, Integers and output derivatives.

use super::InputSet;
use super::context::Seq;
use super::oracle::{Params, St};
use crate::log::{DISCARD, ERR, OK, WARNING};
use fmi2_shell::sys::*;
use fmi2_shell::vars::{Causality, VarKind};
use std::time::{Duration, Instant};

/// fmi2DoStep, mostly right, sometimes absurd: refused in the wrong state or with wrong
/// arguments; with the start values and good inputs it completes and warns exactly when
/// it is above the warning step and larger than every step warned of before.
pub(crate) fn step(s: &mut Seq) {
    let t = s.t;
    let h = if s.rng.chance(0.8) {
        s.rng.pick(&[1e-5, 1e-4, 1e-4, 1e-3, 1e-3, 1e-2])
    } else {
        s.rng
            .pick(&[0.0, -1e-3, f64::NAN, f64::INFINITY, 1e-300, 0.5])
    };
    let m = s.m;
    let tc = if s.rng.chance(0.9) {
        m.time
    } else {
        s.rng.pick(&[f64::NAN, m.time + 1.0, f64::NEG_INFINITY])
    };
    let t0 = Instant::now();
    if s.trace {
        eprintln!("  step t = {tc}, h = {h}");
    }
    // SAFETY: a live instance.
    let r = unsafe { (s.api.fmi2DoStep.unwrap())(s.c, tc, h, 1) };
    let args_ok = tc == m.time
        && h > 0.0
        && h.is_finite()
        && m.time + h > m.time
        && m.stop
            .is_none_or(|stop| m.time + h <= stop + 1e-9 * stop.abs().max(1.0));
    let what = format!("step t = {tc}, h = {h} returned {r}");
    let warns = t
        .warn_above
        .is_some_and(|w| h > w && h > m.warned * (1.0 + 1e-6));
    if m.st != St::StepComplete || !args_ok {
        assert_eq!(r, ERR, "{}", s.ctx(&what));
    } else if m.wild_inputs || m.level() != Params::Good {
        let allowed = [OK, WARNING, DISCARD, ERR];
        let allowed = if t.warn_above.is_some() {
            &allowed[..]
        } else {
            &[OK, DISCARD, ERR][..]
        };
        assert!(allowed.contains(&r), "{}", s.ctx(&what));
    } else {
        let expect = if warns { WARNING } else { OK };
        assert!(
            r == expect || (t.may_discard && r == DISCARD),
            "{}",
            s.ctx(&format!("{what}, expected {expect}"))
        );
    }
    s.stats.count_step(r);
    if r == ERR
        && args_ok
        && m.st == St::StepComplete
        && !m.wild_inputs
        && m.level() == Params::Maybe
    {
        // A failed step with every parameter inside its range and good inputs (allowed:
        // the combination may be out of the model's reach).
        s.stats.steps_error_in_range += 1;
        if s.trace {
            eprintln!(
                "  error with parameters in range: {:?}",
                s.log.lock().unwrap().last()
            );
        }
    }
    if s.trace {
        let mut out = vec![0.0; s.outputs.len()];
        // SAFETY: as many value references as values.
        let g = unsafe {
            (s.api.fmi2GetReal.unwrap())(s.c, s.outputs.as_ptr(), s.outputs.len(), out.as_mut_ptr())
        };
        eprintln!("  -> {r}; outputs ({g}): {out:?}");
    }
    if let Some(envelope) = t.envelope
        && m.st == St::StepComplete
        && args_ok
        && (r == OK || r == WARNING)
    {
        check_envelope(s, envelope, &what);
    }
    if m.st == St::StepComplete && args_ok {
        if warns {
            s.m.warned = h;
        }
        match r {
            OK | WARNING => s.m.time += h,
            DISCARD => s.m.st = St::StepFailed,
            _ => s.m.st = St::Error,
        }
    }
    // A generous bound: the watchdog catches hangs, this catches calls that cost far more
    // than a work limit allows.
    assert!(
        t0.elapsed() < Duration::from_secs(20),
        "{}",
        s.ctx("a step took more than 20 s")
    );
}

/// Every Real output after a completed step: finite and inside the target's envelope.
fn check_envelope(s: &Seq, envelope: fn(&str, f64) -> Option<String>, what: &str) {
    let mut out = vec![0.0; s.outputs.len()];
    // SAFETY: as many value references as values.
    let g = unsafe {
        (s.api.fmi2GetReal.unwrap())(s.c, s.outputs.as_ptr(), s.outputs.len(), out.as_mut_ptr())
    };
    assert_eq!(g, OK, "{}", s.ctx(&format!("{what}: outputs")));
    for (vr, x) in s.outputs.iter().zip(&out) {
        let var =
            s.t.vars
                .iter()
                .find(|v| v.vr == *vr && v.kind == VarKind::Real)
                .unwrap();
        let why = if x.is_finite() {
            envelope(var.name, *x)
        } else {
            Some("not finite".to_string())
        };
        if let Some(why) = why {
            panic!(
                "{}",
                s.ctx(&format!(
                    "{what}: output {} = {x:e} after the step: {why}",
                    var.name
                ))
            );
        }
    }
}

/// fmi2SetReal of inputs, sensible or absurd or abrupt: taken when settable and finite (a
/// finite but absurd input that would make an output non-finite, or that the model does not
/// represent, may be refused; the inputs stay); refused otherwise, and then none of the
/// values is taken.
pub(crate) fn set_inputs(s: &mut Seq) {
    let InputSet {
        names,
        values: v,
        wild,
    } = (s.t.inputs)(&mut s.rng);
    let vrs: Vec<u32> = names.iter().map(|n| s.t.vr(n)).collect();
    // SAFETY: as many value references as values.
    let r = unsafe { (s.api.fmi2SetReal.unwrap())(s.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) };
    let settable = s.m.settable();
    if settable && v.iter().all(|x| x.is_finite()) {
        if !(wild && r == ERR) {
            assert_eq!(r, OK, "{}", s.ctx(&format!("set input {v:?}")));
        }
        s.m.wild_inputs |= wild;
    } else {
        assert_eq!(r, ERR, "{}", s.ctx(&format!("set input {v:?}")));
        s.m.wild_inputs |= settable;
    }
}

/// A parameter inside its range (maybe a bad combination), at a bound, outside, or not
/// finite; an Enumeration: an item or not. Before the end of initialization anything is
/// taken (checked at Enter/ExitInitializationMode); between steps a tunable parameter is
/// taken when valid and refused otherwise; a fixed one is refused.
pub(crate) fn set_parameter(s: &mut Seq) {
    let t = s.t;
    let ri = s.rng.below(t.params.len());
    let p = t.params[ri];
    let v = if !p.items.is_empty() {
        if s.rng.chance(0.7) {
            s.rng.pick(p.items).1 as f64
        } else {
            s.rng.pick(&[0.0, p.hi + 1.0, -7.0])
        }
    } else {
        match s.rng.below(4) {
            0 => p.lo + (p.hi - p.lo) * s.rng.unit(),
            1 => s.rng.pick(&[p.lo, p.hi]),
            2 => p.hi + (p.hi.abs() * 0.5).max(1.0),
            _ => f64::NAN,
        }
    };
    let var = t.vars.iter().find(|x| x.name == p.name).unwrap();
    // SAFETY: one value reference and one value.
    let (r, shown) = unsafe {
        if p.integer {
            let iv = if v.is_finite() { v.round() as i32 } else { -5 };
            (
                (s.api.fmi2SetInteger.unwrap())(s.c, &var.vr, 1, &iv),
                iv as f64,
            )
        } else {
            ((s.api.fmi2SetReal.unwrap())(s.c, &var.vr, 1, &v), v)
        }
    };
    let valid = p.valid(shown);
    if s.trace {
        eprintln!("  {} = {shown}: {r}", p.name);
    }
    let what = format!("set {} = {shown}", p.name);
    match s.m.st {
        St::Instantiated | St::Init => {
            assert_eq!(r, OK, "{}", s.ctx(&what));
            s.m.set_param(ri, if valid { Params::Maybe } else { Params::Bad });
        }
        St::StepComplete if p.tunable => {
            assert_eq!(r, if valid { OK } else { ERR }, "{}", s.ctx(&what));
        }
        _ => assert_eq!(r, ERR, "{}", s.ctx(&what)),
    }
}

/// fmi2GetReal of one to four Real variables (sometimes an unknown value reference):
/// refused before initialization; with fmi2OK, outputs and calculated parameters are
/// always finite, parameters once they have passed initialization (before, a read returns
/// what was set).
pub(crate) fn get_reals(s: &mut Seq) {
    let n = 1 + s.rng.below(4);
    let mut vrs: Vec<u32> = (0..n).map(|_| s.rng.pick(&s.reals)).collect();
    let invalid = s.rng.chance(0.05);
    if invalid {
        vrs[0] = 9999;
    }
    let mut out = vec![0.0; n];
    // SAFETY: n value references and room for n values.
    let r = unsafe { (s.api.fmi2GetReal.unwrap())(s.c, vrs.as_ptr(), n, out.as_mut_ptr()) };
    if s.m.st == St::Instantiated || invalid {
        assert_eq!(r, ERR, "{}", s.ctx("get"));
    } else if s.m.init_may_fail() {
        assert!(r == OK || r == ERR, "{}", s.ctx("get in init"));
    } else {
        assert_eq!(r, OK, "{}", s.ctx("get"));
    }
    if r == OK {
        let initialized = s.m.initialized();
        for (v, x) in vrs.iter().zip(&out) {
            let var =
                s.t.vars
                    .iter()
                    .find(|x| x.vr == *v && x.kind == VarKind::Real)
                    .unwrap();
            if initialized || var.causality != Causality::Parameter {
                assert!(
                    x.is_finite(),
                    "{}",
                    s.ctx(&format!("{} = {x} with OK", var.name))
                );
            }
        }
    }
}

/// fmi2GetRealOutputDerivatives of an output: order 1 answered (finite) once there is a
/// simulation (after wild inputs it may be refused where the target says so); order 2
/// refused; before initialization refused.
pub(crate) fn get_output_derivative(s: &mut Seq) {
    let o = s.rng.pick(&s.outputs);
    let order: fmi2Integer = if s.rng.chance(0.9) { 1 } else { 2 };
    let mut x = f64::NAN;
    // SAFETY: one value reference, one order, room for one value.
    let r = unsafe { (s.api.fmi2GetRealOutputDerivatives.unwrap())(s.c, &o, 1, &order, &mut x) };
    let state_ok = s.m.sim
        && matches!(
            s.m.st,
            St::StepComplete | St::StepFailed | St::Terminated | St::Error
        );
    if state_ok && order == 1 {
        if !(s.t.derivatives_may_fail_wild && s.m.wild_inputs && r == ERR) {
            assert_eq!(r, OK, "{}", s.ctx(&format!("output derivative of vr {o}")));
            assert!(x.is_finite(), "{}", s.ctx("output derivative finite"));
        }
    } else if state_ok {
        assert_eq!(r, ERR, "{}", s.ctx("output derivative order 2"));
    } else {
        // Error state before initialization (no simulation): refused.
        assert_eq!(r, ERR, "{}", s.ctx("output derivative state"));
    }
}

/// fmi2SetRealInputDerivatives of a ramped input: a finite slope is taken when values are
/// settable (a non-zero one makes the inputs wild); otherwise refused.
pub(crate) fn set_input_derivative(s: &mut Seq) {
    let which = s.t.vr(s.rng.pick(s.t.ramped));
    let d = s.rng.pick(s.t.slopes);
    // SAFETY: one value reference, one order, one value.
    let r = unsafe { (s.api.fmi2SetRealInputDerivatives.unwrap())(s.c, &which, 1, &1, &d) };
    if s.m.settable() && d.is_finite() {
        assert_eq!(r, OK, "{}", s.ctx("input derivative"));
        s.m.wild_inputs |= d != 0.0;
    } else {
        assert_eq!(r, ERR, "{}", s.ctx("input derivative"));
    }
}

/// fmi2GetInteger of an Integer parameter (targets that have one): refused before
/// initialization; once there is a simulation the value read is valid (before, a read
/// returns what was set).
pub(crate) fn get_integer(s: &mut Seq) {
    if s.ints.is_empty() {
        return;
    }
    let p = s.t.params[s.rng.pick(&s.ints)];
    let (sv, mut iv) = (s.t.vr(p.name), 0);
    // SAFETY: one value reference and room for one value.
    let r = unsafe { (s.api.fmi2GetInteger.unwrap())(s.c, &sv, 1, &mut iv) };
    if s.m.st == St::Instantiated {
        assert_eq!(r, ERR, "{}", s.ctx("get integer"));
    } else if r == OK && s.m.sim {
        assert!(
            p.valid(iv as f64),
            "{}",
            s.ctx(&format!("{} = {iv}", p.name))
        );
    }
}
