//! Generates the tables of docs/ROBUSTNESS.md from the FMU itself: every bad input and misuse
//! tried, the status the FMU answers and the message it logs. Each row also asserts the
//! documented status, so the table cannot drift from the code. Run (prints Markdown):
//!     cargo nextest run --test robustness_table --run-ignored only --no-capture

mod common;

use common::*;
use fmi_sys::fmi2::*;
use gearmesh::fmi2::exports::*;
use gearmesh::physics::ranges::{RANGES, show};

fn status_name(s: fmi2Status) -> &'static str {
    match s {
        OK => "fmi2OK",
        WARNING => "fmi2Warning",
        DISCARD => "fmi2Discard",
        ERR => "fmi2Error",
        _ => "other",
    }
}

fn row(case: &str, s: fmi2Status, expect: fmi2Status, msg: &str) {
    assert_eq!(s, expect, "{case}: {msg}");
    let msg = if s == OK {
        String::new()
    } else {
        msg.replace('|', "\\|")
    };
    println!("| {case} | {} | {msg} |", status_name(s));
}

#[test]
#[ignore = "generator of docs/ROBUSTNESS.md; run with --run-ignored only"]
fn robustness_table() {
    println!("### Parameters (fmi2EnterInitializationMode)\n");
    println!("| case | status | message logged |\n|---|---|---|");
    for r in RANGES {
        for (label, v) in [
            ("above its maximum", r.hi + (r.hi.abs() * 0.5).max(1.0)),
            ("NaN", f64::NAN),
        ] {
            if r.integer && v.is_nan() {
                continue;
            }
            let i = Inst::new("p");
            assert_eq!(i.setup(), OK);
            let s = if r.integer {
                i.set_int(r.name, v as i32)
            } else {
                i.set(r.name, v)
            };
            assert_eq!(s, OK);
            let s = i.enter();
            row(
                &format!("`{}` = {} ({label})", r.name, show(r.name, v)),
                s,
                ERR,
                &i.last(),
            );
        }
    }
    for (name, v, what) in [
        ("x2", -1.0, "x2 = −1 (inside its range, a bad combination)"),
        (
            "alpha_n",
            10f64.to_radians(),
            "alpha_n = 10° (its declared minimum)",
        ),
        ("a_w", 5.0, "a_w = 5000 mm (inside its range, ε_α < 1)"),
        ("r_k1", 0.004, "r_k1 = 4 mm (more than 0.25 m_n)"),
    ] {
        let i = Inst::new("p");
        assert_eq!(i.setup(), OK);
        assert_eq!(i.set(name, v), OK);
        let s = i.enter();
        row(what, s, ERR, &i.last());
    }
    for (name, v) in [
        ("stiffness_model", 7),
        ("relief_start1", 0),
        ("damping_model", 3),
    ] {
        let i = Inst::new("p");
        assert_eq!(i.setup(), OK);
        assert_eq!(i.set_int(name, v), OK);
        let s = i.enter();
        row(&format!("`{name}` = {v} (no such item)"), s, ERR, &i.last());
    }
    // Started at a load (N/mm) and w1_start (rad/s) after the Integer, then the Real
    // parameters given are set.
    type Started = (
        &'static [(&'static str, i32)],
        &'static [(&'static str, f64)],
        f64,
        f64,
        &'static str,
        fmi2Status,
    );
    let started: [Started; 4] = [
        (
            &[],
            &[("J1", 1e-9), ("J2", 1e-9)],
            200.0,
            0.0,
            "J1 = J2 = 1e-9 kg·m² (declared minima), 200 N/mm, at fmi2ExitInitializationMode",
            ERR,
        ),
        (
            &[],
            &[("J1", 0.01), ("J2", 0.01)],
            200.0,
            0.0,
            "J1 = J2 = 0.01 kg·m², 200 N/mm",
            WARNING,
        ),
        (
            &[("stiffness_model", 1)],
            &[("c_prime", 1e3)],
            500.0,
            0.0,
            "constant model, c_prime = 1e3 N/m² (1e-6 N/(mm·µm)), 500 N/mm: no static equilibrium",
            ERR,
        ),
        (
            &[],
            &[],
            200.0,
            1e4,
            "w1_start = 1e4 rad/s (its declared maximum), beyond the speed envelope",
            ERR,
        ),
    ];
    for (ints, reals, load, w1, case, expect) in started {
        let i = Inst::new("p");
        for &(name, v) in ints {
            i.set_int(name, v);
        }
        for &(name, v) in reals {
            i.set(name, v);
        }
        let s = i.start(load, w1);
        row(case, s, expect, &i.last());
    }
    let i = Inst::new("p");
    assert_eq!(i.setup(), OK);
    assert_eq!(i.enter(), OK);
    assert_eq!(i.set("T2", 1e12), OK);
    let s = i.exit();
    row(
        "T2 = 1e12 N·m at fmi2ExitInitializationMode",
        s,
        ERR,
        &i.last(),
    );

    println!("\n### Steps that leave what the model represents (fmi2DoStep)\n");
    println!("| case | status | message logged |\n|---|---|---|");
    type Case = (
        &'static str,
        Option<f64>,
        Option<f64>,
        f64,
        usize,
        fmi2Status,
    );
    let cases: [Case; 3] = [
        (
            "T1 = 1e12 N·m after initialization at 500 N/mm, 600 rpm, steps of 1 ms",
            Some(1e12),
            None,
            1e-3,
            10,
            ERR,
        ),
        ("T1 = 1e300 N·m, same", Some(1e300), None, 1e-3, 10, ERR),
        (
            "T2 = 5e-324 N·m (a vanishing load): V_Sigma = 0, V_Sigma_max = 0",
            None,
            Some(5e-324),
            1e-4,
            5,
            OK,
        ),
    ];
    for (what, t1, t2, h, n, expect) in cases {
        let i = Inst::new("s");
        assert_eq!(i.start(500.0, 62.83), OK);
        if let Some(v) = t1 {
            assert_eq!(i.set("T1", v), OK);
        }
        if let Some(v) = t2 {
            assert_eq!(i.set("T2", v), OK);
        }
        let mut s = OK;
        let mut t = 0.0;
        for _ in 0..n {
            s = i.step(t, h);
            if s != OK {
                break;
            }
            t += h;
        }
        row(what, s, expect, &i.last());
    }
    let i = Inst::new("s");
    i.set("tol", 1e-13);
    assert_eq!(i.start(200.0, 4300.0 * std::f64::consts::PI / 30.0), OK);
    let s = i.step(0.0, 0.01);
    row(
        "work limit: tol = 1e-13 at 4300 rpm, 200 N/mm, one step of 10 ms",
        s,
        DISCARD,
        &i.last(),
    );

    println!("\n### Calls in the wrong state, bad arguments\n");
    println!("| case | status | message logged |\n|---|---|---|");
    let i = Inst::new("w");
    row(
        "fmi2DoStep before initialization",
        i.step(0.0, 1e-3),
        ERR,
        &i.last(),
    );
    row(
        "fmi2GetReal before initialization",
        i.get("F_mesh").0,
        ERR,
        &i.last(),
    );
    row(
        "fmi2ExitInitializationMode without Enter",
        i.exit(),
        ERR,
        &i.last(),
    );
    // SAFETY: valid instance.
    row(
        "fmi2Terminate before initialization",
        unsafe { fmi2Terminate(i.c) },
        ERR,
        &i.last(),
    );
    assert_eq!(i.setup(), OK);
    assert_eq!(i.enter(), OK);
    row(
        "fmi2SetupExperiment in initialization mode",
        i.setup(),
        ERR,
        &i.last(),
    );
    let t1 = Inst::vr("T1");
    let nan = f64::NAN;
    // SAFETY: one value each.
    unsafe {
        row(
            "input T1 = NaN",
            fmi2SetReal(i.c, &t1, 1, &nan),
            ERR,
            &i.last(),
        );
        let inf = f64::INFINITY;
        row(
            "input T1 = inf",
            fmi2SetReal(i.c, &t1, 1, &inf),
            ERR,
            &i.last(),
        );
    }
    assert_eq!(i.exit(), OK);
    row(
        "fixed parameter m_n set after initialization",
        i.set("m_n", 0.01),
        ERR,
        &i.last(),
    );
    for (t, h, what) in [
        (
            f64::NAN,
            1e-3,
            "fmi2DoStep, currentCommunicationPoint = NaN",
        ),
        (
            f64::INFINITY,
            1e-3,
            "fmi2DoStep, currentCommunicationPoint = inf",
        ),
        (0.0, f64::NAN, "fmi2DoStep, communicationStepSize = NaN"),
        (0.0, 0.0, "fmi2DoStep, communicationStepSize = 0"),
        (0.0, -1e-3, "fmi2DoStep, communicationStepSize < 0"),
        (0.5, 1e-3, "fmi2DoStep at another time than the FMU's"),
    ] {
        row(what, i.step(t, h), ERR, &i.last());
    }
    let (fm, w1) = (Inst::vr("F_mesh"), Inst::vr("w1"));
    let mut x = 0.0;
    let mut st: fmi2Status = 0;
    // SAFETY: valid instance, one value each, writable outputs.
    unsafe {
        row(
            "fmi2SetRealInputDerivatives order 2",
            fmi2SetRealInputDerivatives(i.c, &t1, 1, &2, &1.0),
            ERR,
            &i.last(),
        );
        row(
            "fmi2SetRealInputDerivatives of an output",
            fmi2SetRealInputDerivatives(i.c, &fm, 1, &1, &1.0),
            ERR,
            &i.last(),
        );
        row(
            "fmi2SetRealInputDerivatives slope NaN",
            fmi2SetRealInputDerivatives(i.c, &t1, 1, &1, &nan),
            ERR,
            &i.last(),
        );
        row(
            "fmi2GetRealOutputDerivatives order 2",
            fmi2GetRealOutputDerivatives(i.c, &w1, 1, &2, &mut x),
            ERR,
            &i.last(),
        );
        let bad = 9999u32;
        row(
            "fmi2GetReal of an unknown value reference",
            fmi2GetReal(i.c, &bad, 1, &mut x),
            ERR,
            &i.last(),
        );
        row(
            "fmi2GetStatus(fmi2DoStepStatus)",
            fmi2GetStatus(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut st),
            DISCARD,
            &i.last(),
        );
        row(
            "fmi2GetRealStatus(fmi2DoStepStatus)",
            fmi2GetRealStatus(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut x),
            DISCARD,
            &i.last(),
        );
        row(
            "fmi2GetRealStatus(fmi2LastSuccessfulTime, NULL)",
            fmi2GetRealStatus(
                i.c,
                fmi2StatusKind_fmi2LastSuccessfulTime,
                std::ptr::null_mut(),
            ),
            ERR,
            &i.last(),
        );
        row("fmi2CancelStep", fmi2CancelStep(i.c), ERR, &i.last());
        let mut d = 0.0;
        row(
            "fmi2GetDirectionalDerivative",
            fmi2GetDirectionalDerivative(i.c, &w1, 1, &t1, 1, &1.0, &mut d),
            ERR,
            &i.last(),
        );
        let cats = [c"noSuchCategory".as_ptr()];
        row(
            "fmi2SetDebugLogging, unknown category",
            fmi2SetDebugLogging(i.c, 1, 1, cats.as_ptr()),
            ERR,
            &i.last(),
        );
    }

    println!("\n### FMU states (fmi2DeSerializeFMUstate)\n");
    println!("| case | status | message logged |\n|---|---|---|");
    let stt = i.get_state();
    let bytes = i.serialize(stt);
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x10;
    row(
        &format!("one bit flipped in the payload ({} bytes)", bytes.len()),
        i.deserialize(&flipped).0,
        ERR,
        &i.last(),
    );
    let mut v = bytes.clone();
    v[8] ^= 1;
    row(
        "format version changed",
        i.deserialize(&v).0,
        ERR,
        &i.last(),
    );
    let mut g = bytes.clone();
    g[14] ^= 1;
    row("GUID changed", i.deserialize(&g).0, ERR, &i.last());
    row(
        "truncated by one byte",
        i.deserialize(&bytes[..bytes.len() - 1]).0,
        ERR,
        &i.last(),
    );
    row("empty", i.deserialize(&[]).0, ERR, &i.last());
    use gearmesh::fmi2::{Instance, Snapshot};
    use gearmesh::interface::variables::by_name;
    // SAFETY: a live state of this library is a Snapshot.
    let snap = unsafe { &*(stt as *const Snapshot) }.clone();
    let mut bad = snap.clone();
    bad.values.0[by_name("tol").unwrap()] = f64::NAN;
    row(
        "valid checksum, tol = NaN",
        i.deserialize(&Instance::serialize_snapshot(&bad)).0,
        ERR,
        &i.last(),
    );
    let mut bad = snap.clone();
    bad.sim.as_mut().unwrap().params.w1_start = 1.0;
    row(
        "valid checksum, simulation parameters differ from the values",
        i.deserialize(&Instance::serialize_snapshot(&bad)).0,
        ERR,
        &i.last(),
    );
    row("intact", i.deserialize(&bytes).0, OK, "");
    i.free_state(stt);
}
