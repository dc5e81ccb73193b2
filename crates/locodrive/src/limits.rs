//! The limits of a LocoDrive run: the communication step against the shafts' periods (the
//! recommended `h_max`, the warning above `h_warn`), the work of one step and of a simulated
//! second, and the blow-up of the coupling (docs/LOCODRIVE.md, "The FMU"). The FMU adapter
//! turns their verdicts into warnings and step failures.

use crate::drive::{Drive, DriveState, Ports};
use crate::params::LocoParams;
use std::f64::consts::PI;

/// Fraction of the stiffer shaft's period recommended as the largest communication step
/// (calculated parameter `h_max`). Coupled to GearMesh's default pinion the motor shaft's
/// mode is 1.35 times faster than against the rotor alone and the fixed-step coupling became
/// unstable between 1/11 and 1/9 of the period (docs/COUPLING-MASTERS.md).
pub const H_MAX_FRACTION: f64 = 1.0 / 50.0;
/// Fraction of the stiffer shaft's period above which a communication step is warned of
/// (`h_warn`): half the step at which the default coupled system went unstable.
pub const H_WARN_FRACTION: f64 = 1.0 / 20.0;
/// A shaft torque this many times the largest static torque it can carry (the motor's
/// t_max for the motor shaft, the adhesion limit μ0·axle_load·r_w for the quill shaft) is
/// taken as a blow-up of the coupling: the step fails (fmi2Error in the FMU).
pub const BLOW_UP_FACTOR: f64 = 100.0;
/// Settings whose internal step (`Drive::max_substep`) would make a simulated second cost
/// more internal steps than this are refused at initialization: 385 times the defaults'
/// 2.6e4, about 3 s of CPU per simulated second at the 0.29 µs an internal step was
/// measured to cost (docs/ROBUSTNESS.md, "LocoDrive").
pub const MAX_STEPS_PER_SECOND: f64 = 1e7;
/// Work limit of one communication step, internal steps (about 3 s of CPU): a longer step
/// is discarded (fmi2Discard in the FMU) before it starts; a smaller one may succeed.
pub const WORK_LIMIT_STEPS: f64 = 1e7;

/// Shaft frequencies and step limits of a parameter set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Motor shaft against the motor inertia (pinion held), rad/s.
    pub omega_ms: f64,
    /// Quill shaft against the wheelset inertia (wheel held), rad/s.
    pub omega_q: f64,
    /// Recommended largest communication step, s.
    pub h_max: f64,
    /// Step above which a communication step is warned of, s.
    pub h_warn: f64,
}

impl Limits {
    /// Limits of parameter set `p`.
    pub fn of(p: &LocoParams) -> Self {
        let omega_ms = (p.k_ms / p.j_m).sqrt();
        let omega_q = (p.k_q / p.j_w).sqrt();
        let period = 2.0 * PI / omega_ms.max(omega_q);
        Self {
            omega_ms,
            omega_q,
            h_max: H_MAX_FRACTION * period,
            h_warn: H_WARN_FRACTION * period,
        }
    }

    /// Name and frequency of the stiffer shaft.
    pub fn stiffer(&self) -> (&'static str, f64) {
        if self.omega_ms >= self.omega_q {
            ("motor shaft (omega_ms = sqrt(k_ms / j_m))", self.omega_ms)
        } else {
            ("quill shaft (omega_q = sqrt(k_q / j_w))", self.omega_q)
        }
    }

    /// The warning for a communication step of `h` seconds above `h_warn`, unless a step
    /// as large was already warned of (`warned_h`, s; 0: none): then `None`. A master's
    /// steps carry round-off (libcosim's are whole nanoseconds converted to seconds): a
    /// step within 1e-6 of one already warned of is the same step.
    pub fn step_warning(&self, h: f64, warned_h: f64) -> Option<String> {
        let l = self;
        if h <= l.h_warn || h <= warned_h * (1.0 + 1e-6) {
            return None;
        }
        let (name, w) = l.stiffer();
        Some(format!(
            "communication step h = {h:e} s is {:.2} of the period {:.4e} s of the stiffer shaft, the {name}; above 1/20 of it the explicit coupling of the shafts to the gear is inaccurate and may become unstable; recommended h <= h_max = {:.3e} s (warned once per larger step)",
            h * w / (2.0 * PI),
            2.0 * PI / w,
            l.h_max
        ))
    }

    /// The work limit of one communication step of `h` seconds: `Err` names the internal
    /// steps it would take when more than `WORK_LIMIT_STEPS` (a smaller step may succeed).
    pub fn check_work(drive: &Drive, h: f64) -> Result<(), String> {
        let steps = (h / drive.max_substep()).ceil();
        if steps > WORK_LIMIT_STEPS {
            return Err(format!(
                "work limit: the step needs {steps:.3e} internal steps of {:.3e} s, more than the limit of {WORK_LIMIT_STEPS:e} per communication step (about 3 s of CPU); a smaller communication step may succeed",
                drive.max_substep()
            ));
        }
        Ok(())
    }
}

/// Refuses a parameter set whose internal step would make a simulated second cost more than
/// `MAX_STEPS_PER_SECOND` internal steps; the error names the parameters of the term that
/// sets the step (`Drive::max_substep`) and the value that would do with the others as set,
/// where that value lies in the parameter's declared range (`declared(name, value)`).
pub fn check_cost(p: &LocoParams, declared: impl Fn(&str, f64) -> bool) -> Result<(), String> {
    let drive = Drive {
        params: p.clone(),
        state: DriveState::default(),
        time: 0.0,
    };
    let per_second = 1.0 / drive.max_substep();
    if per_second <= MAX_STEPS_PER_SECOND {
        return Ok(());
    }
    let dt_min = 1.0 / MAX_STEPS_PER_SECOND;
    let cost = format!(
        "needs {per_second:.3e} internal steps per simulated second, more than the limit of {MAX_STEPS_PER_SECOND:e} (the defaults need 2.6e4)"
    );
    // The other parameter's value that would do, where it lies in its declared range.
    let or = |name: &str, x: f64, unit: &str, rel: &str| {
        if declared(name, x) {
            format!(" (or {name} {rel} {x:.4e} {unit})")
        } else {
            String::new()
        }
    };
    // The terms of `Drive::max_substep`: (internal step, why and what would do).
    let w_max = 0.1 * 2.0 * PI / dt_min;
    let (w_ms, w_q) = ((p.k_ms / p.j_m).sqrt(), (p.k_q / p.j_w).sqrt());
    let slope = (p.polach_ka + p.polach_ks) * p.f11 / p.v_creep_min;
    let j_wheel = p.j_w / (p.r_w * p.r_w);
    let tau_creep = j_wheel.min(p.m_axle()) / slope;
    let tau_min = 2.0 * dt_min;
    // A shaft's natural frequency on its inertia, and a damper's time constant on it.
    let shaft = |shaft: &str, (j_n, j): (&str, f64), (k_n, k): (&str, f64), w: f64| {
        format!(
            "parameter {j_n} = {j} kg.m2 is invalid with {k_n} = {k} N.m/rad: the {shaft}'s natural frequency sqrt({k_n} / {j_n}) = {w:.4e} rad/s {cost}; valid is {j_n} >= {:.4e} kg.m2{}",
            k / (w_max * w_max),
            or(k_n, j * w_max * w_max, "N.m/rad", "<=")
        )
    };
    let damper = |shaft: &str, (d_n, d): (&str, f64), (j_n, j): (&str, f64)| {
        format!(
            "parameter {d_n} = {d} N.m.s/rad is invalid with {j_n} = {j} kg.m2: the {shaft} damper's time constant {j_n} / {d_n} = {:.4e} s {cost}; valid is {d_n} <= {:.4e} N.m.s/rad{}",
            j / d,
            j / tau_min,
            or(j_n, tau_min * d, "kg.m2", ">=")
        )
    };
    let (j_m, k_ms, d_ms) = (("j_m", p.j_m), ("k_ms", p.k_ms), ("d_ms", p.d_ms));
    let (j_w, k_q, d_q) = (("j_w", p.j_w), ("k_q", p.k_q), ("d_q", p.d_q));
    let tau_r = crate::drive::tau_resistance(p);
    let tau_p = crate::drive::tau_motor(p);
    let terms: [(f64, Box<dyn Fn() -> String>); 7] = [
        (
            0.5 * tau_r,
            Box::new(|| {
                format!(
                    "parameter m_train = {} kg is invalid with davis_a = {} N, v_eps = {} m/s, davis_b = {} N.s/m, davis_c = {} N.s2/m2: the running resistance's time constant on the train mass m_train / (davis_a / v_eps + davis_b + 2 davis_c v_max) at v_max = {} m/s = {tau_r:.4e} s {cost}; valid is m_train >= {:.4e} kg",
                    p.m_train,
                    p.davis_a,
                    p.v_eps,
                    p.davis_b,
                    p.davis_c,
                    crate::bounds::V_ENVELOPE,
                    tau_min * p.m_train / tau_r
                )
            }),
        ),
        (
            0.5 * tau_p,
            Box::new(|| {
                format!(
                    "parameter j_m = {} kg.m2 is invalid with t_max = {} N.m, p_max = {} W: the time constant of the motor's constant-power branch at its base speed j_m p_max / t_max^2 = {tau_p:.4e} s {cost}; valid is j_m >= {:.4e} kg.m2{}",
                    p.j_m,
                    p.t_max,
                    p.p_max,
                    tau_min * p.t_max * p.t_max / p.p_max,
                    or("p_max", tau_min * p.t_max * p.t_max / p.j_m, "W", ">=")
                )
            }),
        ),
        (
            0.1 * 2.0 * PI / w_ms,
            Box::new(|| shaft("motor shaft", j_m, k_ms, w_ms)),
        ),
        (
            0.1 * 2.0 * PI / w_q,
            Box::new(|| shaft("quill shaft", j_w, k_q, w_q)),
        ),
        (
            0.5 * p.j_m / p.d_ms,
            Box::new(|| damper("motor shaft", d_ms, j_m)),
        ),
        (
            0.5 * p.j_w / p.d_q,
            Box::new(|| damper("quill shaft", d_q, j_w)),
        ),
        (
            0.5 * tau_creep,
            Box::new(|| {
                let common = format!(
                    "f11 = {} N, v_creep_min = {} m/s, polach_ka + polach_ks = {}",
                    p.f11,
                    p.v_creep_min,
                    p.polach_ka + p.polach_ks
                );
                if j_wheel <= p.m_axle() {
                    format!(
                        "parameter j_w = {} kg.m2 is invalid with {common}, r_w = {} m: the creep force's time constant on the wheelset j_w v_creep_min / (r_w^2 (polach_ka + polach_ks) f11) = {tau_creep:.4e} s {cost}; valid is j_w >= {:.4e} kg.m2{}",
                        p.j_w,
                        p.r_w,
                        tau_min * p.r_w * p.r_w * slope,
                        or(
                            "v_creep_min",
                            p.v_creep_min * tau_min / tau_creep,
                            "m/s",
                            ">="
                        )
                    )
                } else {
                    format!(
                        "parameter m_train = {} kg is invalid with n_axles = {}, {common}: the creep force's time constant on the axle's train mass m_train v_creep_min / (n_axles (polach_ka + polach_ks) f11) = {tau_creep:.4e} s {cost}; valid is m_train >= {:.4e} kg{}",
                        p.m_train,
                        p.n_axles,
                        tau_min * slope * p.n_axles as f64,
                        or(
                            "v_creep_min",
                            p.v_creep_min * tau_min / tau_creep,
                            "m/s",
                            ">="
                        )
                    )
                }
            }),
        ),
    ];
    let (_, why) = terms
        .iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .expect("seven terms");
    Err(why())
}

/// Why the state of `drive` at ports `ports` after a communication step of `h` seconds is
/// a blow-up of the coupling, if it is one: a state that is no longer finite, or a shaft
/// torque above `BLOW_UP_FACTOR` times the largest static torque the shaft can carry.
pub fn blow_up(drive: &Drive, ports: &Ports, h: f64) -> Option<String> {
    let p = &drive.params;
    let s = &drive.state;
    let finite = [s.phi_m, s.w_m, s.phi_w, s.w_w, s.x, s.v, s.e_int]
        .iter()
        .all(|x| x.is_finite());
    let advice = advice(drive, h);
    if !finite {
        return Some(format!("the drive state is no longer finite; {advice}"));
    }
    let (tw_ms, tw_q) = drive.twists(ports);
    let t_ms = p.k_ms * tw_ms;
    let t_q = p.k_q * tw_q;
    let lim_ms = BLOW_UP_FACTOR * p.t_max;
    let lim_q = BLOW_UP_FACTOR * p.mu0 * p.axle_load * p.r_w;
    if t_ms.abs() > lim_ms {
        return Some(format!(
            "motor shaft twist {tw_ms:.4e} rad carries {t_ms:.3e} N.m, more than {BLOW_UP_FACTOR} times the motor's t_max = {} N.m; {advice}",
            p.t_max
        ));
    }
    if t_q.abs() > lim_q {
        return Some(format!(
            "quill shaft twist {tw_q:.4e} rad carries {t_q:.3e} N.m, more than {BLOW_UP_FACTOR} times the adhesion limit mu0 axle_load r_w = {:.3e} N.m; {advice}",
            p.mu0 * p.axle_load * p.r_w
        ));
    }
    None
}

/// What a blow-up after a communication step of `h` seconds most likely means: above
/// `h_max` an unstable coupling (restart with a smaller step), within it inputs or
/// parameters beyond the model's range.
pub fn advice(drive: &Drive, h: f64) -> String {
    let lim = Limits::of(&drive.params);
    if h > lim.h_max {
        format!(
            "the communication step h = {h:e} s is {:.2} times the recommended h_max = {:.3e} s (1/50 of the period of the stiffer shaft); the coupled system is likely unstable at this step: restart with h <= h_max",
            h / lim.h_max,
            lim.h_max
        )
    } else {
        format!(
            "the communication step h = {h:e} s is within the recommended h_max = {:.3e} s: the inputs or the parameters drive the shafts beyond the model's range (a port motion the shafts cannot follow, or shafts far stiffer than the drive they connect)",
            lim.h_max
        )
    }
}
