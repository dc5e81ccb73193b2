//! Parameters of one driven axle and its share of the train, SI units. Every default says
//! where it comes from or that it is an assumption (docs/LOCODRIVE.md, "Parameters").

use serde::{Deserialize, Serialize};

/// Standard gravity, m/s².
pub const G: f64 = 9.806_65;

/// How the motor torque is demanded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Control {
    /// Tractive-effort control: the demand is `command` (−1 … 1) times the torque limit of the
    /// characteristic at the present motor speed.
    TractiveEffort {
        /// Fraction of the available torque, −1 … 1.
        command: f64,
    },
    /// Speed control: PI on the train speed, the output clamped to the characteristic
    /// (integration stops while it is clamped: anti-windup).
    Speed {
        /// Set speed of the train, m/s.
        v_set: f64,
        /// Proportional gain, N·m per m/s.
        kp: f64,
        /// Integral gain, N·m per m.
        ki: f64,
    },
}

/// Parameters of the drive (one axle) and of the train share it moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocoParams {
    /// Motor rotor inertia, kg·m².
    pub j_m: f64,
    /// Largest motor torque (constant-torque range), N·m.
    pub t_max: f64,
    /// Largest motor power (constant-power range), W.
    pub p_max: f64,
    /// Controller.
    pub control: Control,
    /// Torsional stiffness of the motor shaft (motor to pinion), N·m/rad.
    pub k_ms: f64,
    /// Torsional damping of the motor shaft, N·m·s/rad.
    pub d_ms: f64,
    /// Torsional stiffness of the quill shaft (gear wheel to wheelset), N·m/rad.
    pub k_q: f64,
    /// Torsional damping of the quill shaft, N·m·s/rad.
    pub d_q: f64,
    /// Wheelset inertia about its axle (without the gear wheel), kg·m².
    pub j_w: f64,
    /// Wheel rolling radius, m.
    pub r_w: f64,
    /// Static axle load (both wheels), N.
    pub axle_load: f64,
    /// Kalker's linear creep coefficient f11 = G·a·b·c11 of one wheel, N.
    pub f11: f64,
    /// Polach's reduction factor in the area of adhesion, k_A.
    pub polach_ka: f64,
    /// Polach's reduction factor in the area of slip, k_S.
    pub polach_ks: f64,
    /// Friction coefficient at zero slip velocity, μ0.
    pub mu0: f64,
    /// Polach's ratio of the friction at infinite slip velocity to μ0, A.
    pub polach_a: f64,
    /// Polach's exponential decrease of friction with slip velocity, B, s/m.
    pub polach_b: f64,
    /// Smallest rolling speed in the creepage's denominator, m/s.
    pub v_creep_min: f64,
    /// Mass of the whole train (locomotive and trailing load), kg.
    pub m_train: f64,
    /// Number of driven axles sharing the train (all alike).
    pub n_axles: u32,
    /// Davis constant term of the whole train, N.
    pub davis_a: f64,
    /// Davis linear term, N·s/m.
    pub davis_b: f64,
    /// Davis quadratic term, N·s²/m².
    pub davis_c: f64,
    /// Speed below which the Davis constant term is faded out, m/s.
    pub v_eps: f64,
}

impl Default for LocoParams {
    /// A six-axle locomotive with GearMesh's gear pair (z1 = 53, z2 = 65): see
    /// docs/LOCODRIVE.md for the source or assumption of each number.
    fn default() -> Self {
        Self {
            j_m: 10.0,
            t_max: 15_000.0,
            p_max: 1.0e6,
            control: Control::TractiveEffort { command: 1.0 },
            k_ms: 2.0e6,
            d_ms: 330.0,
            k_q: 1.0e6,
            d_q: 510.0,
            j_w: 500.0,
            r_w: 0.625,
            axle_load: 20_000.0 * G,
            f11: 8.0e10 * 6.0e-3 * 6.0e-3 * 4.12,
            polach_ka: 1.0,
            polach_ks: 0.4,
            mu0: 0.55,
            polach_a: 0.4,
            polach_b: 0.6,
            v_creep_min: 1.0,
            m_train: 600_000.0,
            n_axles: 6,
            davis_a: 0.0015 * 600_000.0 * G,
            davis_b: 60.0,
            davis_c: 8.0,
            v_eps: 0.01,
        }
    }
}

impl LocoParams {
    /// Load of one wheel, N.
    pub fn wheel_load(&self) -> f64 {
        0.5 * self.axle_load
    }

    /// Train mass carried by this axle, kg.
    pub fn m_axle(&self) -> f64 {
        self.m_train / self.n_axles as f64
    }

    /// Checks every parameter; the error names it and its valid range.
    pub fn validate(&self) -> Result<(), String> {
        // Each parameter with its sign rule: positive (P) or not negative (N); the first
        // that fails is named.
        const P: Rule = (|x| x > 0.0, "> 0");
        const N: Rule = (|x| x >= 0.0, ">= 0");
        #[rustfmt::skip]
        let rules = [
            ("j_m", self.j_m, P), ("t_max", self.t_max, P), ("p_max", self.p_max, P),
            ("k_ms", self.k_ms, P), ("k_q", self.k_q, P), ("j_w", self.j_w, P),
            ("r_w", self.r_w, P), ("axle_load", self.axle_load, P), ("f11", self.f11, P),
            ("polach_ka", self.polach_ka, P), ("polach_ks", self.polach_ks, P),
            ("mu0", self.mu0, P), ("v_creep_min", self.v_creep_min, P),
            ("m_train", self.m_train, P), ("v_eps", self.v_eps, P),
            ("d_ms", self.d_ms, N), ("d_q", self.d_q, N), ("polach_b", self.polach_b, N),
            ("davis_a", self.davis_a, N), ("davis_b", self.davis_b, N),
            ("davis_c", self.davis_c, N),
        ];
        require(&rules)?;
        if !(self.polach_a > 0.0 && self.polach_a <= 1.0) {
            return Err(format!("polach_a = {} must be in (0, 1]", self.polach_a));
        }
        if self.n_axles == 0 {
            return Err("n_axles = 0 must be at least 1".into());
        }
        match self.control {
            Control::TractiveEffort { command } if !(-1.0..=1.0).contains(&command) => {
                Err(format!("command = {command} must be in [-1, 1]"))
            }
            Control::Speed { v_set, kp, ki }
                if !(v_set.is_finite()
                    && kp >= 0.0
                    && ki >= 0.0
                    && kp.is_finite()
                    && ki.is_finite()) =>
            {
                Err(format!(
                    "speed control v_set = {v_set} m/s, kp = {kp}, ki = {ki}: v_set finite, gains finite and >= 0"
                ))
            }
            _ => Ok(()),
        }
    }
}

/// The first of `values` (name, value) that is not finite or fails `ok`, as the error
/// "name = value must be finite and `what`".
/// A sign rule of a parameter: the test and its text.
type Rule = (fn(f64) -> bool, &'static str);

/// The first (name, value, rule) whose value is not finite or breaks its rule, as an error
/// naming it.
fn require(rules: &[(&str, f64, Rule)]) -> Result<(), String> {
    match rules
        .iter()
        .find(|(_, x, (ok, _))| !(x.is_finite() && ok(*x)))
    {
        Some((name, x, (_, what))) => Err(format!("{name} = {x} must be finite and {what}")),
        None => Ok(()),
    }
}
