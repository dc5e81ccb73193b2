//! Bad input and misuse through the exported C API, in-process (docs/ROBUSTNESS.md lists
//! each case with the FMU's answer and message).

mod common;

use common::*;
use fmi_sys::fmi2::*;
use gearmesh::fmi2::exports::*;

/// The refusals of the trust issue, at fmi2EnterInitializationMode: each names the parameter
/// the user set, its value and what would be valid, in display units.
#[test]
fn refusals_name_the_parameter_the_user_set() {
    let cases: [(&str, f64, &str); 5] = [
        (
            "m_n",
            f64::NAN,
            "parameter m_n = NaN mm is invalid: valid is 0.1 to 200 mm",
        ),
        ("x2", -1.0, "parameter x2 = -1 is invalid: valid is x2 -0."),
        (
            "alpha_n",
            10f64.to_radians(),
            "parameter alpha_n = 10 deg is invalid: valid is alpha_n ",
        ),
        (
            "a_w",
            1e30,
            "parameter a_w = 1e33 mm is invalid: valid is 0 to 20000 mm",
        ),
        (
            "d_Ca1",
            f64::NAN,
            "parameter d_Ca1 = NaN mm is invalid: valid is 0 to 20000 mm",
        ),
    ];
    for (name, value, expect) in cases {
        let i = Inst::new("refusal");
        assert_eq!(i.setup(), OK);
        assert_eq!(i.set(name, value), OK, "set {name}");
        assert_eq!(i.enter(), ERR, "{name} = {value}");
        let msg = i.last();
        assert!(
            msg.starts_with(&format!("fmi2EnterInitializationMode: {expect}")),
            "{name}: {msg}"
        );
        // The failed instance can be reset and used again.
        // SAFETY: valid instance.
        assert_eq!(unsafe { fmi2Reset(i.c) }, OK);
        assert_eq!(i.setup(), OK);
        assert_eq!(i.enter(), OK);
    }
}

#[test]
fn do_step_refuses_non_finite_and_inconsistent_arguments() {
    let i = Inst::new("step args");
    assert_eq!(i.start(200.0, 60.0), OK);
    let bad = [
        (
            f64::NAN,
            1e-3,
            "currentCommunicationPoint = NaN s is not finite",
        ),
        (
            f64::INFINITY,
            1e-3,
            "currentCommunicationPoint = inf s is not finite",
        ),
        (
            0.0,
            f64::NAN,
            "communicationStepSize = NaN s must be finite and > 0",
        ),
        (
            0.0,
            f64::INFINITY,
            "communicationStepSize = inf s must be finite and > 0",
        ),
        (
            0.0,
            0.0,
            "communicationStepSize = 0 s must be finite and > 0",
        ),
        (0.0, -1e-3, "must be finite and > 0"),
        (
            1.0,
            1e-3,
            "currentCommunicationPoint = 1 s but the FMU is at 0 s",
        ),
    ];
    for (t, h, expect) in bad {
        assert_eq!(i.step(t, h), ERR, "t = {t}, h = {h}");
        assert!(i.last().contains(expect), "{}", i.last());
    }
    // The refusals leave the instance where it was.
    assert_eq!(i.step(0.0, 1e-3), OK);
    assert_eq!(i.step(1e-3, 1e-3), OK);
    let t = 1.0e3;
    let j = Inst::new("tiny step");
    assert_eq!(j.setup(), OK);
    // SAFETY: valid instance.
    unsafe { fmi2Reset(j.c) };
    // SAFETY: valid instance.
    assert_eq!(unsafe { fmi2SetupExperiment(j.c, 0, 0.0, t, 0, 0.0) }, OK);
    assert_eq!(j.enter(), OK);
    assert_eq!(j.exit(), OK);
    assert_eq!(j.step(t, 1e-20), ERR);
    assert!(
        j.last().contains("below the time resolution"),
        "{}",
        j.last()
    );
}

/// fmi2Discard for the status kinds that are not provided (as the standard and the
/// Reference FMUs), the provided ones answered, NULL outputs refused.
#[test]
fn status_functions_follow_the_standard() {
    let i = Inst::new("status");
    assert_eq!(i.start(200.0, 60.0), OK);
    assert_eq!(i.step(0.0, 1e-3), OK);
    let mut st: fmi2Status = 99;
    let mut r = -1.0;
    let mut b: fmi2Boolean = 7;
    let mut n: fmi2Integer = 0;
    let mut s: fmi2String = std::ptr::null();
    // SAFETY: valid instance and writable outputs.
    unsafe {
        assert_eq!(
            fmi2GetStatus(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut st),
            DISCARD
        );
        assert!(i.last().contains("fmi2GetStatus"), "{}", i.last());
        assert_eq!(
            fmi2GetStatus(i.c, fmi2StatusKind_fmi2PendingStatus, &mut st),
            DISCARD
        );
        assert_eq!(
            fmi2GetRealStatus(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut r),
            OK
        );
        assert_eq!(r, 1e-3);
        assert_eq!(
            fmi2GetRealStatus(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut r),
            DISCARD
        );
        assert_eq!(
            fmi2GetBooleanStatus(i.c, fmi2StatusKind_fmi2Terminated, &mut b),
            OK
        );
        assert_eq!(b, 0);
        assert_eq!(
            fmi2GetBooleanStatus(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut b),
            DISCARD
        );
        assert_eq!(
            fmi2GetIntegerStatus(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut n),
            DISCARD
        );
        assert_eq!(
            fmi2GetStringStatus(i.c, fmi2StatusKind_fmi2PendingStatus, &mut s),
            DISCARD
        );
        assert_eq!(
            fmi2GetRealStatus(
                i.c,
                fmi2StatusKind_fmi2LastSuccessfulTime,
                std::ptr::null_mut()
            ),
            ERR
        );
    }
    // Before initialization the status functions are in the wrong state.
    let j = Inst::new("status early");
    // SAFETY: valid instance.
    assert_eq!(
        unsafe { fmi2GetRealStatus(j.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut r) },
        ERR
    );
}

/// The declared minimum inertias (J1 = J2 = 1e-9 kg·m²) would cost 1e9 internal steps per
/// simulated second: refused at fmi2ExitInitializationMode with the cost and the inertias that
/// would do; inertias that cost 10 to 100 times the defaults are accepted with a warning.
#[test]
fn tiny_inertias_are_refused_or_warned_with_the_cost() {
    let i = Inst::new("light");
    assert_eq!(i.set("J1", 1e-9), OK);
    assert_eq!(i.set("J2", 1e-9), OK);
    assert_eq!(i.start(200.0, 0.0), ERR);
    let msg = i.last();
    assert!(msg.contains("internal steps"), "{msg}");
    assert!(msg.contains("J1 >= "), "{msg}");
    // The advice is right: the inertias it names are accepted (at the warning level).
    let j1 = fmi2_testkit::number_after(&msg, "J1 >= ");
    let j = Inst::new("advised");
    assert_eq!(j.set("J1", j1 * 1.01), OK);
    assert_eq!(j.set("J2", j1 * 1.01), OK);
    assert_eq!(j.start(200.0, 0.0), WARNING, "{}", j.last());
    assert!(
        j.last().contains("times the cost at the default inertias"),
        "{}",
        j.last()
    );
    // At the defaults there is no warning.
    let k = Inst::new("default");
    assert_eq!(k.start(200.0, 0.0), OK);
}

/// Re-setting an input to the value it has changes nothing: the trajectory is the same
/// whether the importer sets the torques every step or once.
#[test]
fn inputs_compare_by_value() {
    let run = |every_step: bool| {
        let i = Inst::new("inputs");
        assert_eq!(i.start(500.0, 62.8), OK);
        let (t1, t2) = (i.get("T1").1, i.get("T2").1);
        let mut t = 0.0;
        for _ in 0..200 {
            if every_step {
                assert_eq!(i.set("T1", t1), OK);
                assert_eq!(i.set("T2", t2), OK);
            }
            assert_eq!(i.step(t, 1e-4), OK);
            t += 1e-4;
        }
        i.get("dsigma").1
    };
    assert_eq!(run(true).to_bits(), run(false).to_bits());
}

/// A serialized state: format version and CRC-32, refused after any single-bit flip, and
/// restored exactly when intact.
#[test]
fn corrupted_states_are_refused() {
    let i = Inst::new("states");
    assert_eq!(i.start(300.0, 62.8), OK);
    for k in 0..20 {
        assert_eq!(i.step(k as f64 * 1e-4, 1e-4), OK);
    }
    let st = i.get_state();
    let bytes = i.serialize(st);
    let mut t_saved = 0.0;
    // SAFETY: valid instance.
    unsafe { fmi2GetRealStatus(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t_saved) };
    // Flips over the whole state, all of its bits when it is small, else a seeded sample.
    let bits = bytes.len() * 8;
    let mut rng = 0x9E37_79B9_7F4A_7C15u64;
    let picks: Vec<usize> = if bits <= 60_000 {
        (0..bits).collect()
    } else {
        (0..6000)
            .map(|_| {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                (rng % bits as u64) as usize
            })
            .collect()
    };
    let mut refused = 0;
    for &bit in &picks {
        let mut b = bytes.clone();
        b[bit / 8] ^= 1 << (bit % 8);
        let (s, st2) = i.deserialize(&b);
        assert_eq!(s, ERR, "flip of bit {bit} accepted");
        assert!(st2.is_null());
        refused += 1;
    }
    assert_eq!(refused, picks.len());
    // Truncated and extended states are refused too.
    for b in [&bytes[..bytes.len() - 1], &bytes[..10], &[][..]] {
        assert_eq!(i.deserialize(b).0, ERR);
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(i.deserialize(&longer).0, ERR);
    // Intact: restores exactly, and the continuation is the same.
    for k in 20..40 {
        assert_eq!(i.step(k as f64 * 1e-4, 1e-4), OK);
    }
    let after = i.get("dsigma").1;
    let (s, st2) = i.deserialize(&bytes);
    assert_eq!(s, OK, "{}", i.last());
    // SAFETY: a state of this instance.
    assert_eq!(unsafe { fmi2SetFMUstate(i.c, st2) }, OK);
    let mut r = 0.0;
    // SAFETY: valid instance.
    unsafe { fmi2GetRealStatus(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut r) };
    assert_eq!(r, t_saved);
    for k in 20..40 {
        assert_eq!(i.step(k as f64 * 1e-4, 1e-4), OK);
    }
    assert_eq!(i.get("dsigma").1.to_bits(), after.to_bits());
    i.free_state(st);
    i.free_state(st2);
}

/// A state with a valid checksum but an inconsistent field is refused by the field checks.
#[test]
fn states_with_bad_fields_are_refused_by_name() {
    use gearmesh::fmi2::Instance;
    use gearmesh::interface::variables::by_name;
    let i = Inst::new("fields");
    assert_eq!(i.start(300.0, 62.8), OK);
    let st = i.get_state();
    // SAFETY: a live state of this library is a Snapshot.
    let snap = unsafe { &*(st as *const gearmesh::fmi2::Snapshot) }.clone();
    type Mutation = Box<dyn Fn(&mut gearmesh::fmi2::Snapshot)>;
    let cases: Vec<(Mutation, &str)> = vec![
        (
            Box::new(|s| s.values.0[by_name("tol").unwrap()] = f64::NAN),
            "variable tol = NaN",
        ),
        (
            Box::new(|s| s.values.0[by_name("zeta").unwrap()] = 2.0),
            "parameter zeta = 2 is invalid",
        ),
        (
            Box::new(|s| s.values.0.pop().map(|_| ()).unwrap()),
            "values for",
        ),
        (Box::new(|s| s.start_time = f64::INFINITY), "start time"),
        (Box::new(|s| s.input_slope[1] = f64::NAN), "input T2"),
        (Box::new(|s| s.sim = None), "without a simulation"),
        (
            Box::new(|s| s.sim.as_mut().unwrap().params.w1_start = 1.0),
            "parameters differ",
        ),
        (
            // The integrator's tolerance no longer the parameter's: refused on decoding.
            Box::new(|s| s.sim.as_mut().unwrap().params.tol *= 10.0),
            "tolerance does not match",
        ),
    ];
    for (mutate, expect) in cases {
        let mut bad = snap.clone();
        mutate(&mut bad);
        let bytes = Instance::serialize_snapshot(&bad);
        assert_eq!(i.deserialize(&bytes).0, ERR, "{expect}");
        assert!(i.last().contains(expect), "{expect}: {}", i.last());
    }
    // The size is counted without serializing, and equals the serialized length.
    let mut n = 0;
    // SAFETY: a live state of this instance.
    assert_eq!(unsafe { fmi2SerializedFMUstateSize(i.c, st, &mut n) }, OK);
    assert_eq!(n, Instance::serialize_snapshot(&snap).len());
    i.free_state(st);
}

/// Child part of `panics_go_to_the_logger_not_to_stderr` (runs only when the parent sets
/// GEARMESH_PANIC_CHILD): a panic inside a GearMesh call, then one outside.
#[test]
fn panic_child() {
    if std::env::var_os("GEARMESH_PANIC_CHILD").is_none() {
        return;
    }
    let i = Inst::new("panics");
    let s = gearmesh::fmi2::exports::with_instance(i.c, |_| panic!("boom inside"));
    assert_eq!(s, ERR);
    let msg = i.last();
    assert!(
        msg.starts_with("internal error (please report): boom inside at tests/"),
        "{msg}"
    );
    // The instance is in the Error state: reset and free work.
    assert_eq!(i.step(0.0, 1e-3), ERR);
    // SAFETY: valid instance.
    assert_eq!(unsafe { fmi2Reset(i.c) }, OK);
    drop(i);
    // A panic that is not inside a GearMesh call goes to the previous hook (here the test
    // harness's, which prints it).
    fmi2_testkit::child::host_panic_then("boom outside", "CHILD DONE");
}

#[test]
fn panics_go_to_the_logger_not_to_stderr() {
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "panic_child", "--nocapture", "--test-threads=1"])
        .env("GEARMESH_PANIC_CHILD", "1")
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("CHILD DONE"), "{stdout}");
    assert!(!stderr.contains("boom inside"), "{stderr}");
    assert!(!stdout.contains("boom inside"), "{stdout}");
    assert!(stderr.contains("boom outside"), "{stderr}");
}

/// The hangs and silent nonsense of the trust issue: each ends at once with a message.
#[test]
fn absurd_torques_end_the_step_with_a_message() {
    for (t1, t2) in [(1e12, None), (1e300, None), (0.0, Some(1e12))] {
        let i = Inst::new("absurd");
        assert_eq!(i.start(500.0, 62.83), OK);
        assert_eq!(i.set("T1", t1), OK);
        if let Some(t2) = t2 {
            // The load torque changes V_Sigma at once; a huge one leaves the envelope.
            let _ = i.set("T2", t2);
        }
        let mut statuses = Vec::new();
        let mut t = 0.0;
        for _ in 0..10 {
            let s = i.step(t, 1e-3);
            statuses.push(s);
            if s != OK {
                break;
            }
            t += 1e-3;
        }
        let last = *statuses.last().unwrap();
        assert!(last == ERR || last == DISCARD, "T1 = {t1}: {statuses:?}");
        let msg = i.last();
        assert!(msg.starts_with("fmi2DoStep from t = "), "{msg}");
        // Whatever was read with fmi2OK before is finite.
        let (s, w1) = i.get("w1");
        assert_eq!(s, OK);
        assert!(w1.is_finite() && w1.abs() < 1e5, "w1 = {w1}");
    }
}

/// V_Sigma depends directly on T2: a new T2 shows before the next step.
#[test]
fn v_sigma_follows_t2_at_once() {
    let i = Inst::new("v_sigma");
    assert_eq!(i.start(300.0, 62.83), OK);
    assert_eq!(i.step(0.0, 1e-4), OK);
    let (v0, t2) = (i.get("V_Sigma").1, i.get("T2").1);
    assert_eq!(i.set("T2", 2.0 * t2), OK);
    let v1 = i.get("V_Sigma").1;
    assert!((v1 / v0 - 0.5).abs() < 1e-9, "{v0} -> {v1}");
}

/// A tiny load torque (5e-324 N·m) gives V_Sigma = 0 by definition, not inf.
#[test]
fn a_vanishing_load_gives_v_sigma_zero() {
    let i = Inst::new("tiny load");
    assert_eq!(i.setup(), OK);
    assert_eq!(i.enter(), OK);
    assert_eq!(i.set("T2", 5e-324), OK);
    assert_eq!(i.exit(), OK);
    for k in 0..5 {
        assert_eq!(i.step(k as f64 * 1e-4, 1e-4), OK);
    }
    assert_eq!(i.get("V_Sigma").1, 0.0);
    assert_eq!(i.get("V_Sigma_max").1, 0.0);
}

/// The constant model without a static equilibrium is refused at initialization, naming
/// c_prime.
#[test]
fn no_static_equilibrium_is_refused_naming_c_prime() {
    let i = Inst::new("c_prime");
    assert_eq!(i.setup(), OK);
    assert_eq!(i.set_int("stiffness_model", 1), OK);
    assert_eq!(i.set("c_prime", 1e3), OK);
    assert_eq!(i.start(500.0, 0.0), ERR);
    assert!(i.last().contains("c_prime"), "{}", i.last());
}

/// The work limit of one call answers fmi2Discard (recoverable) and leaves the FMU at the
/// last completed communication point; a restored state with smaller steps continues. The
/// stiffest parameter set the FMU accepts (inertias of 1.3e-3 kg·m²: a mesh natural period,
/// and so a largest internal step, about a hundred times shorter than the locomotive's) at
/// the tightest tolerance needs more internal steps in a long communication step than the
/// bound per simulated second allows (docs/NUMERICS.md, "Work limit").
#[test]
fn work_limit_is_a_discard_at_the_last_completed_point() {
    let i = Inst::new("fast");
    assert_eq!(i.set("tol", 1e-13), OK);
    assert_eq!(i.set("J1", 1.3e-3), OK);
    assert_eq!(i.set("J2", 1.3e-3), OK);
    // Accepted with a warning about the cost of such a stiff mesh.
    assert_eq!(
        i.start(200.0, 4300.0 * std::f64::consts::PI / 30.0),
        WARNING,
        "{}",
        i.last()
    );
    let st = i.get_state();
    let s = i.step(0.0, 0.01);
    assert_eq!(s, DISCARD, "{}", i.last());
    assert!(
        i.last().contains("smaller communication step"),
        "{}",
        i.last()
    );
    let mut t = f64::NAN;
    // SAFETY: valid instance, writable output.
    unsafe { fmi2GetRealStatus(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) };
    assert_eq!(t, 0.0);
    assert_eq!(i.step(0.0, 1e-4), ERR, "no step in StepFailed");
    // SAFETY: a state of this instance.
    assert_eq!(unsafe { fmi2SetFMUstate(i.c, st) }, OK);
    assert_eq!(i.step(0.0, 1e-6), OK, "{}", i.last());
    i.free_state(st);
}

/// A vector call that fails applies none of its values (issue 21, item 2): with an unknown
/// value reference after it, the torque T1 is not taken by fmi2SetReal nor its slope by
/// fmi2SetRealInputDerivatives, and the run goes on from the torques set before.
#[test]
fn a_refused_vector_call_changes_no_input() {
    let i = Inst::new("vector");
    assert_eq!(i.start(200.0, 60.0), OK);
    let t1 = i.get("T1").1;
    let vrs = [Inst::vr("T1"), 9999];
    // SAFETY: arrays of two elements.
    let r = unsafe { fmi2SetReal(i.c, vrs.as_ptr(), 2, [50.0, 0.0].as_ptr()) };
    assert_eq!(r, ERR);
    assert!(i.last().contains("value reference 9999"), "{}", i.last());
    assert_eq!(i.get("T1"), (OK, t1));
    let vrs = [Inst::vr("T1"), Inst::vr("F_mesh")];
    // SAFETY: arrays of two elements.
    let r = unsafe {
        fmi2SetRealInputDerivatives(i.c, vrs.as_ptr(), 2, [1, 1].as_ptr(), [1e9, 0.0].as_ptr())
    };
    assert_eq!(r, ERR);
    // The same run without the refused calls: bit-identical.
    let twin = Inst::new("twin");
    assert_eq!(twin.start(200.0, 60.0), OK);
    i.assert_same_run(&twin, 5, 1e-3, &["F_mesh", "w1", "phi2"]);
}
