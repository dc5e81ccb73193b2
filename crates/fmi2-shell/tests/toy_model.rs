//! A second model on the shell: a point mass pushed by an input force, with a closed-form
//! step. It is not GearMesh, so these tests show that the shell, the trait and the macro are
//! generic: state machine, argument checks, input ramps, output derivatives, step failures,
//! the panic guard and FMU states all work for a model that only implements `Model`.

use fmi2_shell::model::{InputRamps, Model, StepFailure};
use fmi2_shell::sys::*;
use fmi2_shell::vars::{Causality, Values, VarInfo, VarKind, VarTable, Variability};
use fmi2_testkit::{Api, ERR, Instance, OK, in_process_api, instance_type};
use serde::{Deserialize, Serialize};
use std::ptr;

/// A point mass m (kg) under the input force F (N); outputs position x (m) and speed v (m/s).
/// `panic_at` (s): a step that starts at or after it panics (a model bug, for the guard).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Mass;

const fn var(
    name: &'static str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    start: Option<f64>,
) -> VarInfo {
    VarInfo {
        name,
        vr,
        kind: VarKind::Real,
        causality,
        variability,
        start,
        min: None,
        max: None,
        items: &[],
    }
}

const VARS: &[VarInfo] = &[
    var("m", 1, Causality::Parameter, Variability::Fixed, Some(2.0)),
    var("F", 2, Causality::Input, Variability::Continuous, Some(0.0)),
    var("x", 3, Causality::Output, Variability::Continuous, None),
    var("v", 4, Causality::Output, Variability::Continuous, None),
    var(
        "panic_at",
        5,
        Causality::Parameter,
        Variability::Fixed,
        Some(-1.0),
    ),
];
const M: usize = 0;
const F: usize = 1;
const X: usize = 2;
const V: usize = 3;
const PANIC_AT: usize = 4;

impl VarTable for Mass {
    const VARIABLES: &'static [VarInfo] = VARS;
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct MassSim {
    m: f64,
    t: f64,
    x: f64,
    v: f64,
    /// Force at `t`, N, and its slope, N/s.
    f: f64,
    df: f64,
    panic_at: f64,
}

impl Model for Mass {
    const NAME: &'static str = "Mass";
    const GUID: &'static str = "{00000000-0000-0000-0000-00000000a55e}";
    const STATE_MAGIC: [u8; 8] = *b"TOYMASS!";
    const STATE_FORMAT_VERSION: u32 = 1;
    type Sim = MassSim;

    fn check_parameters(values: &Values<Self>) -> Result<(), String> {
        let m = values.get(M);
        if m.is_finite() && m > 0.0 {
            Ok(())
        } else {
            Err(format!(
                "m = {m} kg is not valid: it must be finite and > 0"
            ))
        }
    }

    fn initialize(start_time: f64, u: InputRamps<'_, Self>) -> Result<MassSim, String> {
        Self::check_parameters(u.values)?;
        let mut sim = MassSim {
            m: u.values.get(M),
            t: start_time,
            x: 0.0,
            v: 0.0,
            f: 0.0,
            df: 0.0,
            panic_at: u.values.get(PANIC_AT),
        };
        Self::set_inputs(&mut sim, u);
        Ok(sim)
    }

    fn time(sim: &MassSim) -> f64 {
        sim.t
    }

    fn check_input(var: usize, value: f64) -> Result<(), String> {
        if var == F && value.abs() > 1e6 {
            return Err(format!(
                "input F = {} N is outside the toy's range [-1e6, 1e6] N",
                fmi2_shell::fmt::short(value)
            ));
        }
        Ok(())
    }

    fn set_inputs(sim: &mut MassSim, u: InputRamps<'_, Self>) {
        sim.f = u.values.get(F) + u.slope[0] * (sim.t - u.set_at[0]);
        sim.df = u.slope[0];
    }

    fn do_step(sim: &mut MassSim, h: f64) -> Result<(), StepFailure> {
        if sim.panic_at >= 0.0 && sim.t >= sim.panic_at {
            panic!("toy model bug at t = {}", sim.t);
        }
        if h > 1.0 {
            return Err(StepFailure {
                message: format!("h = {h} s is above the toy's 1 s"),
                recoverable: true,
            });
        }
        // F(t) = f + df·τ: closed-form integration over the step.
        let (f, df, m) = (sim.f, sim.df, sim.m);
        sim.x += sim.v * h + (f * h * h / 2.0 + df * h * h * h / 6.0) / m;
        sim.v += (f * h + df * h * h / 2.0) / m;
        sim.f += df * h;
        sim.t += h;
        Ok(())
    }

    fn write_outputs(sim: &MassSim, values: &mut Values<Self>) {
        values.set(X, sim.x);
        values.set(V, sim.v);
    }

    fn output_derivative(sim: &MassSim, var: usize) -> Option<f64> {
        match var {
            X => Some(sim.v),
            V => Some(sim.f / sim.m),
            _ => None,
        }
    }

    fn check_restored(values: &Values<Self>, sim: &mut MassSim) -> Result<(), String> {
        if sim.m != values.get(M) {
            return Err("the simulation's mass differs from the parameter m".into());
        }
        Ok(())
    }
}

fmi2_shell::fmi2_exports!(Mass);

/// The toy's exported functions, called in-process.
static API: Api = in_process_api!(crate);

instance_type! {
    /// A toy instance (the kit's [`Instance`]), its variables set and read by value
    /// reference.
    Toy
}

impl Toy {
    fn new() -> Self {
        Toy(Instance::with_resources(
            &API,
            Mass::GUID,
            VARS,
            "toy",
            None,
        ))
    }

    fn set(&self, vr: u32, x: f64) -> fmi2Status {
        self.set_vr(vr, x)
    }

    fn get(&self, vr: u32) -> (fmi2Status, f64) {
        self.get_vr(vr)
    }

    fn init(&self) -> fmi2Status {
        assert_eq!(self.setup(), fmi2Status_fmi2OK);
        let s = self.enter();
        if s != fmi2Status_fmi2OK {
            return s;
        }
        self.exit()
    }
}

/// A constant force, then a ramp: position and speed follow the closed form
/// x = F t²/(2m) (+ the ramp's t³ term), v = F t/m, through the shell's input ramps.
#[test]
fn toy_mass_follows_the_closed_form_through_the_shell() {
    let t = Toy::new();
    assert_eq!(t.set(2, 4.0), OK);
    assert_eq!(t.init(), OK);
    for k in 0..10 {
        assert_eq!(t.step(k as f64 * 0.1, 0.1), OK);
    }
    // m = 2 kg, F = 4 N for 1 s: x = 1 m, v = 2 m/s.
    assert!((t.get(3).1 - 1.0).abs() < 1e-12, "{}", t.get(3).1);
    assert!((t.get(4).1 - 2.0).abs() < 1e-12);
    // dF/dt = 2 N/s from t = 1 s, over 0.5 s: v gains (4·0.5 + 2·0.25/2)/2 = 1.125 m/s.
    let (vr, order, slope) = (2u32, 1i32, 2.0f64);
    // SAFETY: arrays of one element.
    assert_eq!(
        unsafe { fmi2SetRealInputDerivatives(t.c, &vr, 1, &order, &slope) },
        OK
    );
    assert_eq!(t.step(1.0, 0.5), OK);
    assert!((t.get(4).1 - 3.125).abs() < 1e-12, "{}", t.get(4).1);
    // dv/dt = F/m with F = 4 + 2·0.5 = 5 N.
    let (vr, mut d) = (4u32, 0.0);
    // SAFETY: arrays of one element.
    assert_eq!(
        unsafe { fmi2GetRealOutputDerivatives(t.c, &vr, 1, &order, &mut d) },
        OK
    );
    assert!((d - 2.5).abs() < 1e-12, "{d}");
}

/// The shell's refusals, with the model's own words where the model is asked.
#[test]
fn toy_mass_gets_the_shells_checks() {
    let t = Toy::new();
    // Wrong state: no step before initialization.
    assert_eq!(t.step(0.0, 0.1), ERR);
    assert!(
        t.last()
            .contains("fmi2DoStep may not be called in state Instantiated")
    );
    // Invalid parameter: refused at EnterInitializationMode by the model's check.
    assert_eq!(t.set(1, -1.0), OK);
    assert_eq!(t.init(), ERR);
    assert!(t.last().contains("m = -1 kg"), "{}", t.last());
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2Reset(t.c) }, OK);
    assert_eq!(t.init(), OK);
    // Unknown value reference, and a non-finite input.
    assert_eq!(t.get(99).0, ERR);
    assert!(t.last().contains("no Real variable has value reference 99"));
    assert_eq!(t.set(2, f64::NAN), ERR);
    // A recoverable step failure is a discard at the last completed point.
    assert_eq!(t.step(0.0, 2.0), fmi2Status_fmi2Discard);
    assert!(t.last().contains("above the toy's 1 s"), "{}", t.last());
    let mut last = f64::NAN;
    // SAFETY: a live instance, one value.
    let s = unsafe { fmi2GetRealStatus(t.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut last) };
    assert_eq!((s, last), (OK, 0.0));
}

/// A panic inside the model becomes fmi2Error with its message; the instance can be
/// reset and freed.
#[test]
fn toy_mass_panic_is_caught() {
    let t = Toy::new();
    assert_eq!(t.set(5, 0.0), OK);
    assert_eq!(t.init(), OK);
    assert_eq!(t.step(0.0, 0.1), ERR);
    assert!(t.last().contains("toy model bug at t = 0"), "{}", t.last());
    assert_eq!(t.step(0.0, 0.1), ERR);
    assert!(t.last().contains("state Error"));
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2Reset(t.c) }, OK);
}

/// The toy's current FMU state, serialized (the state taken, sized, written and freed, each
/// call answering fmi2OK).
fn serialized(t: &Toy) -> Vec<u8> {
    let mut st: fmi2FMUstate = ptr::null_mut();
    let mut n = 0usize;
    // SAFETY: a live instance; the buffers have the sizes given.
    unsafe {
        assert_eq!(fmi2GetFMUstate(t.c, &mut st), OK);
        assert_eq!(fmi2SerializedFMUstateSize(t.c, st, &mut n), OK);
    }
    let mut bytes = vec![0u8; n];
    // SAFETY: bytes has n bytes.
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(t.c, st, bytes.as_mut_ptr().cast(), n),
            OK
        );
        assert_eq!(fmi2FreeFMUstate(t.c, &mut st), OK);
    }
    bytes
}

/// FMU states: a serialized state of the toy restores its continuation exactly, and a
/// flipped bit or another model's magic is refused.
#[test]
fn toy_mass_state_round_trip() {
    let t = Toy::new();
    assert_eq!(t.set(2, 1.0), OK);
    assert_eq!(t.init(), OK);
    assert_eq!(t.step(0.0, 0.3), OK);
    let bytes = serialized(&t);
    let n = bytes.len();
    assert_eq!(&bytes[..8], b"TOYMASS!");
    assert_eq!(t.step(0.3, 0.3), OK);
    let x_after = t.get(3).1;
    let mut restored: fmi2FMUstate = ptr::null_mut();
    // SAFETY: bytes holds a serialized state of n bytes.
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(t.c, bytes.as_ptr().cast(), n, &mut restored),
            OK
        );
        assert_eq!(fmi2SetFMUstate(t.c, restored), OK);
    }
    assert_eq!(t.step(0.3, 0.3), OK);
    assert_eq!(t.get(3).1, x_after);
    let mut bad = bytes.clone();
    bad[n / 2] ^= 1;
    let mut other = bytes.clone();
    other[..8].copy_from_slice(b"GEARMESH");
    let mut s2: fmi2FMUstate = ptr::null_mut();
    // SAFETY: buffers of n bytes.
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(t.c, bad.as_ptr().cast(), n, &mut s2),
            ERR
        );
        assert!(t.last().contains("checksum mismatch"), "{}", t.last());
        assert_eq!(
            fmi2DeSerializeFMUstate(t.c, other.as_ptr().cast(), n, &mut s2),
            ERR
        );
        assert!(t.last().contains("not a serialized Mass FMU state"));
        assert_eq!(fmi2FreeFMUstate(t.c, &mut restored), OK);
    }
}

/// A vector call that fails applies none of its values: an unknown value reference, an
/// output, a value outside the model's input range or a bad derivative order anywhere in
/// the call leaves every variable and slope as it was (issue 21, item 2).
#[test]
fn a_refused_vector_call_applies_nothing() {
    let t = Toy::new();
    let set = |vrs: &[u32], vals: &[f64]| {
        // SAFETY: arrays of vrs.len() elements.
        unsafe { fmi2SetReal(t.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    };
    // Before initialization: the parameter m is not taken with an unknown reference after it.
    assert_eq!(set(&[1, 99], &[5.0, 0.0]), ERR);
    assert!(t.last().contains("value reference 99"), "{}", t.last());
    assert_eq!(t.init(), OK);
    assert_eq!(t.get(1).1, 2.0);
    // Between steps: the input F is not taken with an unknown reference, an output, a
    // fixed parameter or an out-of-range F after it.
    for (vrs, vals) in [
        (&[2u32, 99][..], &[50.0, 0.0][..]),
        (&[2, 3], &[50.0, 0.0]),
        (&[2, 1], &[50.0, 3.0]),
        (&[2, 2], &[50.0, 1e300]),
        (&[2, 2], &[50.0, f64::NAN]),
    ] {
        assert_eq!(set(vrs, vals), ERR, "{vrs:?}");
        assert_eq!(t.get(2).1, 0.0, "{vrs:?}: {}", t.last());
    }
    assert!(
        t.last().contains("input F = NaN is not finite"),
        "{}",
        t.last()
    );
    assert_eq!(set(&[2, 2], &[50.0, 1e300]), ERR);
    assert!(
        t.last()
            .contains("input F = 1e300 N is outside the toy's range [-1e6, 1e6] N; the inputs are left as they were"),
        "{}",
        t.last()
    );
    assert_eq!(t.step(0.0, 1.0), OK);
    assert_eq!(t.get(4).1, 0.0, "no force was applied");
    // Derivatives: the slope of F is not taken with a bad order or an output after it.
    for (vrs, orders, vals) in [
        (&[2u32, 2][..], &[1i32, 2][..], &[3.0, 0.0][..]),
        (&[2, 4], &[1, 1], &[3.0, 0.0]),
        (&[2, 2], &[1, 1], &[3.0, f64::INFINITY]),
    ] {
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe {
            fmi2SetRealInputDerivatives(
                t.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                vals.as_ptr(),
            )
        };
        assert_eq!(s, ERR, "{vrs:?} {orders:?}");
    }
    assert_eq!(t.step(1.0, 1.0), OK);
    assert_eq!(t.get(4).1, 0.0, "no slope was applied: {}", t.last());
    // A whole valid call is taken.
    assert_eq!(set(&[2, 1], &[4.0, 2.0]), ERR, "m is fixed between steps");
    assert_eq!(set(&[2], &[4.0]), OK);
    assert_eq!(t.get(2).1, 4.0);
}

/// A serialized state with bytes appended after its payload (the length field and the
/// CRC-32 made to match) is refused by name: the payload must be read to its last byte
/// (issue 21, item 4).
#[test]
fn a_state_with_trailing_bytes_is_refused() {
    let t = Toy::new();
    assert_eq!(t.init(), OK);
    let bytes = serialized(&t);
    let n = bytes.len();
    let mut long = bytes[..n - 4].to_vec();
    long.extend_from_slice(&[0xA5; 32]);
    let len = (long.len() - 58) as u64;
    long[50..58].copy_from_slice(&len.to_le_bytes());
    let crc = fmi2_shell::snapshot::crc32(&long);
    long.extend_from_slice(&crc.to_le_bytes());
    let mut s2: fmi2FMUstate = ptr::null_mut();
    // SAFETY: a buffer of long.len() bytes.
    let r = unsafe { fmi2DeSerializeFMUstate(t.c, long.as_ptr().cast(), long.len(), &mut s2) };
    assert_eq!(r, ERR);
    assert!(s2.is_null());
    assert!(
        t.last().contains("32 bytes after the end of the payload"),
        "{}",
        t.last()
    );
}
