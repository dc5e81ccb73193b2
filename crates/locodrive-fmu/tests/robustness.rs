//! LocoDrive's answers to bad input and misuse through its C API, message by message (the
//! randomized tests/fuzz_fmi.rs checks the statuses of random sequences; this checks what
//! the user reads): every parameter outside its declared range refused at
//! fmi2EnterInitializationMode naming it and its range, a costly setting naming what would
//! do, a tunable parameter refused between steps, the work limit, calls in the wrong state,
//! a failed instance freed, and every single-bit corruption of a serialized state refused
//! (docs/ROBUSTNESS.md, "LocoDrive"). The library: LOCODRIVE_SO, else the release build.

fmi2_testkit::variable_table!(table);

use fmi2_shell::sys::*;
use fmi2_testkit::{Api, DISCARD, ERR, Instance, OK, WARNING, instance_type};
use std::path::Path;
use std::ptr;
use std::sync::OnceLock;
use table::{Causality, VARIABLES, VarKind};

/// The library, loaded once for all tests of this binary.
fn api() -> &'static Api {
    static API: OnceLock<Api> = OnceLock::new();
    API.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        Api::load(&fmi2_testkit::library(
            "LOCODRIVE",
            &root,
            "locodrive-fmu",
            "liblocodrive_fmu.so",
        ))
    })
}

instance_type! {
    /// One instance with a logger that keeps every message (the kit's [`Instance`]).
    Inst
}

impl Inst {
    fn new() -> Inst {
        Inst(Instance::new(api(), table::GUID, VARIABLES, "robust"))
    }
    /// Setup, enter, port speeds of a pinion at `w1` rad/s in the gear ratio, exit.
    fn start(&self, w1: f64) -> fmi2Status {
        assert_eq!(self.setup(), OK);
        let s = self.enter();
        if s != OK {
            return s;
        }
        assert_eq!(self.set("w1", w1), OK);
        assert_eq!(self.set("w2", w1 * 53.0 / 65.0), OK);
        self.exit()
    }
}

/// A bound as the messages write it.
fn shown(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e7 || x.abs() < 1e-3) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Every Real and Integer parameter above its maximum, below its minimum and as NaN is
/// refused at fmi2EnterInitializationMode with fmi2Error and a message naming it and its
/// declared range; the instance is then in the Error state, can be reset and started with
/// the defaults, and freed.
#[test]
fn every_parameter_outside_its_range_is_refused_by_name_and_range() {
    let mut n = 0;
    for v in VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        let (lo, hi) = (v.min.unwrap(), v.max.unwrap());
        let mut cases = vec![hi + hi.abs().max(1.0), lo - lo.abs().max(1.0)];
        if v.kind == VarKind::Real {
            cases.push(f64::NAN);
        }
        for x in cases {
            let i = Inst::new();
            let s = if v.kind == VarKind::Integer {
                i.set_int(v.name, x as i32)
            } else {
                i.set(v.name, x)
            };
            assert_eq!(s, OK, "{} = {x} is taken before initialization", v.name);
            assert_eq!(i.setup(), OK);
            assert_eq!(i.enter(), ERR, "{} = {x}", v.name);
            let expect = format!(
                "fmi2EnterInitializationMode: parameter {} = {} is outside its valid range [{}, {}]",
                v.name,
                if v.kind == VarKind::Integer {
                    (x as i32).to_string()
                } else {
                    x.to_string()
                },
                shown(lo),
                shown(hi)
            );
            assert_eq!(i.last(), expect);
            // Wrong state now: a step is refused, the instance resets and starts.
            assert_eq!(i.step(0.0, 1e-3), ERR);
            // SAFETY: a live instance.
            assert_eq!(unsafe { (api().fmi2Reset.unwrap())(i.c) }, OK);
            assert_eq!(i.start(0.0), OK);
            assert_eq!(i.step(0.0, 1e-4), OK);
            n += 1;
        }
    }
    assert_eq!(n, 2 * 28 + 26, "cases: 28 parameters, 26 of them Real");
}

/// A value inside its range set between EnterInitializationMode and Exit is checked at
/// fmi2ExitInitializationMode the same way; a setting whose cost is beyond reason (j_w at
/// its declared minimum: the creep force's time constant on the wheelset is 1.5e-13 s) is
/// refused naming the parameter and the value that would do.
#[test]
fn bad_values_set_in_initialization_mode_are_refused_at_exit() {
    let i = Inst::new();
    assert_eq!(i.setup(), OK);
    assert_eq!(i.enter(), OK);
    assert_eq!(i.set("k_q", -5.0), OK);
    assert_eq!(i.exit(), ERR);
    assert_eq!(
        i.last(),
        "fmi2ExitInitializationMode: parameter k_q = -5 is outside its valid range [1, 1e12]"
    );
    let i = Inst::new();
    assert_eq!(i.set("j_w", 1e-6), OK);
    assert_eq!(i.setup(), OK);
    assert_eq!(i.enter(), ERR);
    let m = i.last();
    assert!(
        m.starts_with("fmi2EnterInitializationMode: parameter j_w = 0.000001 kg.m2 is invalid with f11 = 11865600 N, v_creep_min = 1 m/s, polach_ka + polach_ks = 1.4, r_w = 0.625 m")
            && m.contains("more than the limit of 1e7")
            && m.ends_with("valid is j_w >= 1.2978e0 kg.m2"),
        "{m}"
    );
    // The value named as valid is accepted.
    let i = Inst::new();
    assert_eq!(i.set("j_w", 1.3), OK);
    assert_eq!(i.start(10.0), OK);
    assert_eq!(i.step(0.0, 1e-3), WARNING);
    assert_eq!(i.step(1e-3, 1e-4), OK);
}

/// The tunable command and set speed: taken between steps when inside their ranges,
/// refused with fmi2Error naming the range otherwise (the value is not taken and the
/// simulation goes on); a fixed parameter is refused between steps.
#[test]
fn tunable_parameters_between_steps() {
    let i = Inst::new();
    assert_eq!(i.start(30.0), OK);
    assert_eq!(i.step(0.0, 1e-4), OK);
    for (name, bad, lo, hi) in [
        ("command", 1.5, "-1", "1"),
        ("command", f64::NAN, "-1", "1"),
        ("v_set", 200.0, "-150", "150"),
        ("v_set", f64::INFINITY, "-150", "150"),
    ] {
        let before = i.get(name).1;
        assert_eq!(i.set(name, bad), ERR, "{name} = {bad}");
        assert_eq!(
            i.last(),
            format!(
                "fmi2SetReal: parameter {name} = {bad} is outside its valid range [{lo}, {hi}]; the value is not taken"
            )
        );
        assert_eq!(i.get(name), (OK, before));
    }
    assert_eq!(i.set("command", -0.5), OK);
    assert_eq!(i.step(1e-4, 1e-4), OK);
    assert_eq!(i.get("T_m"), (OK, -0.5 * 15000.0));
    assert_eq!(i.set("k_ms", 1e6), ERR);
    assert_eq!(
        i.last(),
        "fmi2SetReal: k_ms (Parameter, Fixed) cannot be set in state StepComplete"
    );
    // A state of an instance that was refused a bad value serializes and restores.
    let st = i.get_state();
    let bytes = i.serialize(st);
    let (s, back) = i.deserialize(&bytes);
    assert_eq!(s, OK, "{}", i.last());
    assert_eq!(i.set_state(back), OK);
    i.free_state(back);
    i.free_state(st);
    assert_eq!(i.step(2e-4, 1e-4), OK);
}

/// A communication step beyond the work limit (1e7 internal steps) is discarded before it
/// starts: fmi2Discard, the FMU stays at its last communication point, an earlier state
/// restores and a smaller step runs.
#[test]
fn a_step_beyond_the_work_limit_is_discarded() {
    let i = Inst::new();
    assert_eq!(i.start(30.0), OK);
    let st = i.get_state();
    assert_eq!(i.step(0.0, 1e3), DISCARD);
    let m = i.last();
    assert!(
        m.starts_with("fmi2DoStep from t = 0 s over 1000 s: work limit: the step needs 2.596e7 internal steps of 3.853e-5 s, more than the limit of 1e7 per communication step"),
        "{m}"
    );
    let mut t = f64::NAN;
    // SAFETY: a live instance and a writable value.
    let s = unsafe {
        (api().fmi2GetRealStatus.unwrap())(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t)
    };
    assert_eq!((s, t), (OK, 0.0));
    assert_eq!(i.step(0.0, 1e-4), ERR, "StepFailed: no further step");
    assert_eq!(i.set_state(st), OK);
    assert_eq!(i.step(0.0, 1e-4), OK);
    i.free_state(st);
}

/// Calls in the wrong state are refused with fmi2Error and do nothing; the inputs must be
/// finite; an input that would make an output non-finite is refused and left as it was.
#[test]
fn wrong_state_calls_and_bad_inputs() {
    let i = Inst::new();
    assert_eq!(i.step(0.0, 1e-3), ERR);
    assert_eq!(
        i.last(),
        "fmi2DoStep may not be called in state Instantiated"
    );
    assert_eq!(i.get("T1").0, ERR);
    assert_eq!(i.exit(), ERR);
    assert_eq!(i.start(0.0), OK);
    assert_eq!(i.set("w1", f64::NAN), ERR);
    assert_eq!(i.last(), "fmi2SetReal: input w1 = NaN is not finite");
    assert_eq!(i.set("w1", 1e308), ERR);
    assert!(
        i.last().contains("the inputs are left as they were"),
        "{}",
        i.last()
    );
    assert_eq!(i.get("w1"), (OK, 0.0));
    assert_eq!(i.step(0.0, 1e-4), OK);
    for out in ["T1", "T2", "E_kin", "creepage"] {
        let (s, x) = i.get(out);
        assert!(s == OK && x.is_finite(), "{out} = {x}");
    }
}

/// A blow-up (a port angle set 1e3 rad away: the motor shaft carries far more than
/// 100 t_max) fails the step with fmi2Error naming the shaft; the last values stay readable
/// and finite, and the failed instance is freed.
#[test]
fn a_blown_up_instance_still_reads_and_frees() {
    let i = Inst::new();
    assert_eq!(i.start(30.0), OK);
    assert_eq!(i.step(0.0, 1e-4), OK);
    let before = i.get("w_m").1;
    assert_eq!(i.set("phi1", 1e3), OK);
    assert_eq!(i.step(1e-4, 1e-4), ERR);
    assert!(
        i.last()
            .starts_with("fmi2DoStep from t = 0.0001 s: motor shaft twist -9.99")
            && i.last()
                .contains("more than 100 times the motor's t_max = 15000 N.m"),
        "{}",
        i.last()
    );
    assert_eq!(i.get("w_m"), (OK, before));
    assert_eq!(i.step(1e-4, 1e-4), ERR);
    drop(i);
}

/// Every single-bit flip of a serialized state is refused with fmi2Error and no state is
/// created; truncated and extended states are refused; the intact one restores and
/// continues bit-identically.
#[test]
fn every_bit_flip_of_a_serialized_state_is_refused() {
    let i = Inst::new();
    assert_eq!(i.start(30.0), OK);
    for k in 0..10 {
        assert_eq!(i.step(k as f64 * 1e-4, 1e-4), OK);
    }
    let st = i.get_state();
    let bytes = i.serialize(st);
    for bit in 0..bytes.len() * 8 {
        let mut b = bytes.clone();
        b[bit / 8] ^= 1 << (bit % 8);
        let (s, back) = i.deserialize(&b);
        assert!(s == ERR && back.is_null(), "bit {bit} of {}", bytes.len());
    }
    for b in [
        &bytes[..bytes.len() - 1],
        &[bytes.clone(), vec![0]].concat()[..],
        &[],
    ] {
        let (s, back) = i.deserialize(b);
        assert!(s == ERR && back.is_null(), "{} bytes", b.len());
    }
    let (s, back) = i.deserialize(&bytes);
    assert_eq!(s, OK);
    assert_eq!(i.step(1e-3, 1e-4), OK);
    let live = i.get("T1").1;
    assert_eq!(i.set_state(back), OK);
    assert_eq!(i.step(1e-3, 1e-4), OK);
    assert_eq!(i.get("T1").1.to_bits(), live.to_bits());
    i.free_state(back);
    i.free_state(st);
    println!(
        "LocoDrive: all {} bit flips of a {}-byte state refused",
        bytes.len() * 8,
        bytes.len()
    );
}

/// Child of `a_panic_of_the_host_after_unload_is_the_hosts`: loads the library, makes a
/// call (which installs the shell's panic hook), unloads it, then panics in the host.
#[test]
fn unload_then_panic_child() {
    if std::env::var_os("LOCODRIVE_UNLOAD_CHILD").is_none() {
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let so = std::env::var_os("LOCODRIVE_SO")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root.join("target/release/liblocodrive_fmu.so"));
    let api = Api::load(&so);
    // SAFETY: NULL is refused by every FMI function of the shell.
    assert_eq!(
        unsafe { (api.fmi2Terminate.unwrap())(ptr::null_mut()) },
        ERR
    );
    drop(api);
    fmi2_testkit::child::host_panic_then("the host's own panic", "host panic handled after unload");
}

/// The library keeps its panic hook to its own copy of std: a panic of the host after the
/// library was used and unloaded goes to the host's hook, and the process ends normally.
#[test]
fn a_panic_of_the_host_after_unload_is_the_hosts() {
    let so = {
        let _ = api();
        std::env::var_os("LOCODRIVE_SO")
    };
    let mut cmd = std::process::Command::new(std::env::current_exe().unwrap());
    cmd.args(["--exact", "unload_then_panic_child", "--nocapture"])
        .env("LOCODRIVE_UNLOAD_CHILD", "1");
    if let Some(so) = so {
        cmd.env("LOCODRIVE_SO", so);
    }
    let out = cmd.output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("host panic handled after unload"),
        "{}: {text}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("the host's own panic"));
}

/// Issue 21 ("Trust, third part") through LocoDrive's C API: the reproductions of the issue
/// answered as docs/ROBUSTNESS.md says.
mod trust {
    use super::*;

    impl Inst {
        /// Setup, enter, the parameters `set`, port speeds `w1`, `w2`, exit.
        fn start_with(&self, set: &[(&str, f64)], w1: f64, w2: f64) -> fmi2_shell::sys::fmi2Status {
            assert_eq!(self.setup(), OK);
            for (name, x) in set {
                assert_eq!(self.set(name, *x), OK, "{name}");
            }
            let s = self.enter();
            if s != OK {
                return s;
            }
            assert_eq!(self.set("w1", w1), OK);
            assert_eq!(self.set("w2", w2), OK);
            self.exit()
        }
    }

    /// Item 1: davis_b = 1e6 N.s/m, m_train = 1 kg, f11 = 1 N, w2 = 8 rad/s, steps of 1e-4 s:
    /// the train was at 8.8e83 m/s after the second step with fmi2OK. Now every step is
    /// fmi2OK with the train slowing down, or fails; never an absurd value under fmi2OK.
    #[test]
    fn a_corner_parameter_set_never_reports_an_absurd_train_speed() {
        let i = Inst::new();
        let set = [("davis_b", 1e6), ("m_train", 1.0), ("f11", 1.0)];
        assert_eq!(i.start_with(&set, 0.0, 8.0), OK);
        for k in 0..10 {
            let s = i.step(k as f64 * 1e-4, 1e-4);
            assert!(s == OK || s == ERR, "{s}");
            if s != OK {
                break;
            }
            for (out, max) in [("v", 1e3), ("w_m", 1e5), ("w_w", 1e5), ("E_kin", 1e17)] {
                let (st, x) = i.get(out);
                assert!(st == OK && x.abs() <= max, "step {k}: {out} = {x:e}");
            }
        }
    }

    /// Item 2: fmi2SetReal([w1, 9999], [50, 0]) is refused and w1 stays as it was.
    #[test]
    fn a_refused_vector_call_applies_nothing() {
        let i = Inst::new();
        assert_eq!(i.start_with(&[], 30.0, 30.0 * 53.0 / 65.0), OK);
        let vrs = [i.vr("w1"), 9999];
        // SAFETY: arrays of two elements.
        let r = unsafe { (api().fmi2SetReal.unwrap())(i.c, vrs.as_ptr(), 2, [50.0, 0.0].as_ptr()) };
        assert_eq!(r, ERR);
        assert_eq!(i.get("w1"), (OK, 30.0));
        let vrs = [i.vr("w1"), i.vr("T1")];
        // SAFETY: arrays of two elements.
        let r = unsafe {
            (api().fmi2SetRealInputDerivatives.unwrap())(
                i.c,
                vrs.as_ptr(),
                2,
                [1, 1].as_ptr(),
                [100.0, 0.0].as_ptr(),
            )
        };
        assert_eq!(r, ERR);
        assert_eq!(i.last(), "fmi2SetRealInputDerivatives: T1 is not an input");
        // The same run without the refused calls: bit-identical.
        let twin = Inst::new();
        assert_eq!(twin.start_with(&[], 30.0, 30.0 * 53.0 / 65.0), OK);
        i.assert_same_run(&twin, 10, 1e-4, &["T1", "w_m", "E_motor"]);
    }

    /// Item 3: phi1 = 1e150 is refused when it is set, with the range; the port stays.
    #[test]
    fn an_angle_beyond_the_range_is_refused_when_set() {
        let i = Inst::new();
        assert_eq!(i.start_with(&[], 0.0, 0.0), OK);
        assert_eq!(i.set("phi1", 1e150), ERR);
        assert_eq!(
            i.last(),
            "fmi2SetReal: input phi1 = 1.0000e150 rad is outside the range LocoDrive represents [-1.0000e9, 1.0000e9] rad; the inputs are left as they were"
        );
        assert_eq!(i.get("phi1"), (OK, 0.0));
        assert_eq!(i.step(0.0, 1e-4), OK);
        let (s, t1) = i.get("T1");
        assert!(s == OK && t1.abs() < 1e3, "T1 = {t1:e}");
    }

    /// Item 4: a state with 32 bytes appended (length field and CRC-32 made to match) is
    /// refused by name.
    #[test]
    fn a_state_with_bytes_appended_is_refused() {
        let i = Inst::new();
        assert_eq!(i.start_with(&[], 30.0, 30.0 * 53.0 / 65.0), OK);
        let st = i.get_state();
        let bytes = i.serialize(st);
        let mut long = bytes[..bytes.len() - 4].to_vec();
        long.extend_from_slice(&[0x5A; 32]);
        let len = (long.len() - 58) as u64;
        long[50..58].copy_from_slice(&len.to_le_bytes());
        let crc = fmi2_shell::snapshot::crc32(&long);
        long.extend_from_slice(&crc.to_le_bytes());
        let (s, back) = i.deserialize(&long);
        assert!(s == ERR && back.is_null());
        assert!(
            i.last().contains("32 bytes after the end of the payload"),
            "{}",
            i.last()
        );
        i.free_state(st);
    }
}
