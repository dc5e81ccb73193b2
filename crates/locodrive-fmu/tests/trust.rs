//! Issue 21 ("Trust, third part") through LocoDrive's C API: the reproductions of the issue
//! answered as docs/ROBUSTNESS.md says (the library: LOCODRIVE_SO, else the release build).

fmi2_testkit::variable_table!(table);

use fmi2_testkit::{Api, ERR, Instance, OK, instance_type};
use std::path::Path;
use std::sync::OnceLock;
use table::VARIABLES;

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
        Inst(Instance::new(api(), table::GUID, VARIABLES, "trust"))
    }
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
    for k in 0..10 {
        assert_eq!(i.step(k as f64 * 1e-4, 1e-4), OK);
        assert_eq!(twin.step(k as f64 * 1e-4, 1e-4), OK);
    }
    for out in ["T1", "w_m", "E_motor"] {
        assert_eq!(
            i.get(out).1.to_bits(),
            twin.get(out).1.to_bits(),
            "{out}: a refused call changed the run"
        );
    }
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
