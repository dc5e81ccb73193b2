//! What LocoDrive represents: the range of its port inputs (refused when set outside it)
//! and the validity envelope of its state and outputs after a step (a step that would leave
//! it fails and the drive stays at its last communication point), as GearMesh's envelope
//! (docs/NUMERICS.md, "Validity envelope"; docs/LOCODRIVE.md, "The FMU").

use crate::drive::{Drive, Ports};
use crate::limits::BLOW_UP_FACTOR;

pub use crate::bounds::{PHI_PORT_MAX, V_ENVELOPE, W_ENVELOPE, W_PORT_MAX};

/// `x` within `max` in magnitude (false for NaN).
fn within(x: f64, max: f64) -> bool {
    x.abs() <= max
}

/// `x` for a message: at most five significant digits, in exponent form when large (as
/// the crate's other messages: `{:.4e}`), plain when it is an everyday number.
fn s(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        let t = format!("{x:.4}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{x:.4e}")
    }
}

/// Checks a port input (`name`: phi1, w1, phi2 or w2) against the range LocoDrive
/// represents; the error names the input, its value and the range.
pub fn check_port(name: &str, value: f64) -> Result<(), String> {
    let (max, unit) = if name.starts_with("phi") {
        (PHI_PORT_MAX, "rad")
    } else {
        (W_PORT_MAX, "rad/s")
    };
    if value.abs() <= max {
        return Ok(());
    }
    Err(format!(
        "input {name} = {} {unit} is outside the range LocoDrive represents [{}, {}] {unit}",
        s(value),
        s(-max),
        s(max)
    ))
}

/// Why the drive at ports `ports` is outside the validity envelope, if it is: a motor or
/// wheelset speed beyond `W_ENVELOPE`, a train speed beyond `V_ENVELOPE`, a shaft torque
/// (T1, T2 with their dampers) beyond `BLOW_UP_FACTOR` times what the shaft carries
/// statically, or an output (energies, creep force, creepage) that is not finite. The
/// energies are then bounded too: kinetic and strain energy by the speeds and torques, the
/// works and dissipations by the powers those allow over the time run.
pub fn outside(drive: &Drive, ports: &Ports) -> Option<String> {
    let p = &drive.params;
    let st = &drive.state;
    if let Some(why) = speeds_outside(drive) {
        return Some(why);
    }
    let tq = drive.torques(ports);
    let lim_1 = BLOW_UP_FACTOR * p.t_max;
    let lim_2 = BLOW_UP_FACTOR * p.mu0 * p.axle_load * p.r_w;
    if !within(tq.t1, lim_1) {
        return Some(format!(
            "the motor shaft torque T1 would be {} N.m, more than {BLOW_UP_FACTOR} times the motor's t_max = {} N.m",
            s(tq.t1),
            s(p.t_max)
        ));
    }
    if !within(tq.t2, lim_2) {
        return Some(format!(
            "the quill shaft torque T2 would be {} N.m, more than {BLOW_UP_FACTOR} times the adhesion limit mu0 axle_load r_w = {} N.m",
            s(tq.t2),
            s(p.mu0 * p.axle_load * p.r_w)
        ));
    }
    let c = drive.contact(st);
    let energies = [
        ("E_motor", st.work_motor),
        ("E_damp", st.diss_shafts),
        ("E_creep", st.diss_creep),
        ("E_resist", st.work_resistance),
        ("E_kin", drive.kinetic_energy()),
        ("E_strain", drive.strain_energy(ports)),
        ("F_x", c.f_x),
        ("T_m", c.t_m),
        ("creepage", c.creepage),
        ("x", st.x),
        ("e_int", st.e_int),
    ];
    energies
        .iter()
        .find(|(_, x)| !x.is_finite())
        .map(|(name, x)| format!("{name} would be {x}: not finite"))
}

/// Why the speeds of the drive (motor, wheelset, train) are outside the envelope, if they
/// are: the part of `outside` that no state of a completed step can violate (the shaft
/// torques can: a port angle set anew twists a shaft at once, before the step that judges
/// it).
pub fn speeds_outside(drive: &Drive) -> Option<String> {
    let st = &drive.state;
    for (name, w) in [("motor speed w_m", st.w_m), ("wheelset speed w_w", st.w_w)] {
        if !within(w, W_ENVELOPE) {
            return Some(format!(
                "the {name} would be {} rad/s, beyond the envelope of {} rad/s (ten times the port speed range)",
                s(w),
                s(W_ENVELOPE)
            ));
        }
    }
    if !within(st.v, V_ENVELOPE) {
        return Some(format!(
            "the train speed v would be {} m/s, beyond the envelope of {} m/s",
            s(st.v),
            s(V_ENVELOPE)
        ));
    }
    None
}
