//! One driven axle as a system of ordinary differential equations, and a rigid stand-in for
//! the gear pair (docs/LOCODRIVE.md, "Equations").

use crate::adhesion::creep_force;
use crate::motor::{clamp_to_limit, torque_limit};
use crate::params::{Control, LocoParams};
use crate::resistance::davis;
use serde::{Deserialize, Serialize};

/// Motion of the gear pair at the ports (GearMesh's outputs): pinion and wheel angle (rad)
/// and speed (rad/s), both positive in the driving sense.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Ports {
    /// Pinion angle, rad.
    pub phi1: f64,
    /// Pinion speed, rad/s.
    pub w1: f64,
    /// Wheel angle, rad.
    pub phi2: f64,
    /// Wheel speed, rad/s.
    pub w2: f64,
}

impl Ports {
    /// The ports `tau` seconds later at constant speeds.
    pub fn advanced(&self, tau: f64) -> Ports {
        self.accelerated(tau, [0.0; 2])
    }

    /// The ports `tau` seconds later with constant accelerations `a` = [dω1/dt, dω2/dt]
    /// (rad/s²): speeds ramp, angles follow them (ω τ + ½ a τ²).
    pub fn accelerated(&self, tau: f64, a: [f64; 2]) -> Ports {
        Ports {
            phi1: self.phi1 + (self.w1 + 0.5 * a[0] * tau) * tau,
            w1: self.w1 + a[0] * tau,
            phi2: self.phi2 + (self.w2 + 0.5 * a[1] * tau) * tau,
            w2: self.w2 + a[1] * tau,
        }
    }
}

/// Torques on the gear pair (GearMesh's inputs), N·m: `t1` drives the pinion, `t2` loads
/// the wheel (positive against its driving rotation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Torques {
    /// Motor-shaft torque on the pinion, N·m.
    pub t1: f64,
    /// Quill-shaft torque against the wheel, N·m.
    pub t2: f64,
}

/// State of the drive, with the energy ledger (J) integrated alongside.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DriveState {
    /// Motor angle, rad.
    pub phi_m: f64,
    /// Motor speed, rad/s.
    pub w_m: f64,
    /// Wheelset angle, rad.
    pub phi_w: f64,
    /// Wheelset speed, rad/s.
    pub w_w: f64,
    /// Train position, m.
    pub x: f64,
    /// Train speed, m/s.
    pub v: f64,
    /// Integral of the speed error of the speed controller, m.
    pub e_int: f64,
    /// Work of the motor torque, J.
    pub work_motor: f64,
    /// Energy dissipated in the shaft dampers, J.
    pub diss_shafts: f64,
    /// Energy dissipated by creep in the wheel–rail contact, J.
    pub diss_creep: f64,
    /// Work against the running resistance (this axle's share), J.
    pub work_resistance: f64,
}

const N: usize = 11;

impl DriveState {
    fn to_array(self) -> [f64; N] {
        [
            self.phi_m,
            self.w_m,
            self.phi_w,
            self.w_w,
            self.x,
            self.v,
            self.e_int,
            self.work_motor,
            self.diss_shafts,
            self.diss_creep,
            self.work_resistance,
        ]
    }

    fn from_array(a: [f64; N]) -> Self {
        Self {
            phi_m: a[0],
            w_m: a[1],
            phi_w: a[2],
            w_w: a[3],
            x: a[4],
            v: a[5],
            e_int: a[6],
            work_motor: a[7],
            diss_shafts: a[8],
            diss_creep: a[9],
            work_resistance: a[10],
        }
    }
}

/// One driven axle: motor, shafts, wheelset, train share. The gear pair is outside, seen
/// through its ports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Drive {
    /// Parameters.
    pub params: LocoParams,
    /// State.
    pub state: DriveState,
    /// Time, s.
    pub time: f64,
}

impl Drive {
    /// The drive at rest relative to the gear: motor at the pinion's angle and speed,
    /// wheelset at the wheel's, train rolling without creep, shafts untwisted.
    pub fn new(params: LocoParams, t_start: f64, ports: Ports) -> Result<Self, String> {
        params.validate()?;
        let state = DriveState {
            phi_m: ports.phi1,
            w_m: ports.w1,
            phi_w: ports.phi2,
            w_w: ports.w2,
            v: ports.w2 * params.r_w,
            ..Default::default()
        };
        Ok(Self {
            params,
            state,
            time: t_start,
        })
    }

    /// Motor torque of the controller at state `s`, N·m.
    pub fn motor_torque(&self, s: &DriveState) -> f64 {
        let p = &self.params;
        match p.control {
            Control::TractiveEffort { command } => command * torque_limit(p, s.w_m),
            Control::Speed { v_set, kp, ki } => {
                clamp_to_limit(p, kp * (v_set - s.v) + ki * s.e_int, s.w_m)
            }
        }
    }

    /// Shaft torques on the gear pair at state `s` and port motion `g`.
    pub fn torques_at(&self, s: &DriveState, g: &Ports) -> Torques {
        let p = &self.params;
        Torques {
            t1: p.k_ms * (s.phi_m - g.phi1) + p.d_ms * (s.w_m - g.w1),
            t2: p.k_q * (g.phi2 - s.phi_w) + p.d_q * (g.w2 - s.w_w),
        }
    }

    /// Shaft torques on the gear pair now.
    pub fn torques(&self, g: &Ports) -> Torques {
        self.torques_at(&self.state, g)
    }

    /// Creep force of the wheelset at state `s`, N.
    pub fn creep_force(&self, s: &DriveState) -> f64 {
        creep_force(&self.params, s.w_w * self.params.r_w - s.v, s.v)
    }

    fn derivative(&self, s: &DriveState, g: &Ports) -> DriveState {
        let p = &self.params;
        let tq = self.torques_at(s, g);
        let t_m = self.motor_torque(s);
        let slip = s.w_w * p.r_w - s.v;
        let f_x = creep_force(p, slip, s.v);
        let r = davis(p, s.v) / p.n_axles as f64;
        let e_dot = match p.control {
            Control::Speed { v_set, kp, ki } => {
                let demand = kp * (v_set - s.v) + ki * s.e_int;
                let lim = torque_limit(p, s.w_m);
                let err = v_set - s.v;
                // Anti-windup: no integration that would drive the demand further past the limit.
                if demand.abs() >= lim && err * demand > 0.0 {
                    0.0
                } else {
                    err
                }
            }
            Control::TractiveEffort { .. } => 0.0,
        };
        DriveState {
            phi_m: s.w_m,
            w_m: (t_m - tq.t1) / p.j_m,
            phi_w: s.w_w,
            w_w: (tq.t2 - f_x * p.r_w) / p.j_w,
            x: s.v,
            v: (f_x - r) / p.m_axle(),
            e_int: e_dot,
            work_motor: t_m * s.w_m,
            diss_shafts: p.d_ms * (s.w_m - g.w1).powi(2) + p.d_q * (g.w2 - s.w_w).powi(2),
            diss_creep: f_x * slip,
            work_resistance: r * s.v,
        }
    }

    /// Largest internal step, s: a tenth of the period of the stiffer shaft on the lighter
    /// inertia, half the time constant of each shaft's damper on its own inertia (j_m/d_ms,
    /// j_w/d_q: the fast mode of an overdamped shaft), half the time constant of the
    /// creep force at the smallest rolling speed of the creepage on the lighter of the
    /// wheelset (j_w/r_w²) and the axle's train mass, half that of the running resistance
    /// on the train mass (`tau_resistance`) and half that of the motor's constant-power
    /// branch on the rotor (`tau_motor`): every term the step integrates (explicit
    /// Runge–Kutta stays stable and accurate below it; a stiff damper, a light train mass
    /// or a large Davis term made it diverge before).
    pub fn max_substep(&self) -> f64 {
        let p = &self.params;
        let w_ms = (p.k_ms / p.j_m).sqrt();
        let w_q = (p.k_q / p.j_w).sqrt();
        let w_shaft = w_ms.max(w_q);
        let slope = (p.polach_ka + p.polach_ks) * p.f11 / p.v_creep_min; // N per m/s, axle
        let tau_creep = (p.j_w / (p.r_w * p.r_w)).min(p.m_axle()) / slope;
        // j/d is +inf for an undamped shaft.
        let (tau_ms, tau_q) = (p.j_m / p.d_ms, p.j_w / p.d_q);
        (0.1 * 2.0 * std::f64::consts::PI / w_shaft)
            .min(0.5 * tau_creep)
            .min(0.5 * tau_ms)
            .min(0.5 * tau_q)
            .min(0.5 * tau_resistance(p))
            .min(0.5 * tau_motor(p))
    }

    /// Advances the drive by `h` seconds with the ports moving at constant speed from `g`
    /// (classical Runge–Kutta, internal steps below `max_substep`).
    pub fn step(&mut self, h: f64, g: Ports) {
        self.step_accelerated(h, g, [0.0; 2]);
    }

    /// Advances the drive by `h` seconds with the port speeds ramping from `g` at constant
    /// accelerations `a` = [dω1/dt, dω2/dt] (rad/s²) and the angles following them.
    pub fn step_accelerated(&mut self, h: f64, g: Ports, a: [f64; 2]) {
        let n = (h / self.max_substep()).ceil().max(1.0) as usize;
        let dt = h / n as f64;
        for k in 0..n {
            let g0 = g.accelerated(k as f64 * dt, a);
            self.state = rk4(self.state, dt, |s, tau| {
                self.derivative(s, &g0.accelerated(tau, a))
            });
        }
        self.time += h;
    }

    /// Time derivative of the state at state `s` and port motion `g` (the right-hand side
    /// that `step` integrates), in the units of each state per second.
    pub fn rate(&self, s: &DriveState, g: &Ports) -> DriveState {
        self.derivative(s, g)
    }

    /// Kinetic energy of motor, wheelset and train share plus the shafts' strain energy, J
    /// (the gear pair's inertias are not included).
    pub fn energy(&self, g: &Ports) -> f64 {
        let p = &self.params;
        let s = &self.state;
        0.5 * p.j_m * s.w_m * s.w_m
            + 0.5 * p.j_w * s.w_w * s.w_w
            + 0.5 * p.m_axle() * s.v * s.v
            + 0.5 * p.k_ms * (s.phi_m - g.phi1).powi(2)
            + 0.5 * p.k_q * (g.phi2 - s.phi_w).powi(2)
    }
}

/// Time constant of the running resistance on the train mass, s: m_train over the largest
/// slope dR/dv of the Davis resistance in the envelope, davis_a/v_eps (the regularized
/// constant term at rest) + davis_b + 2 davis_c V_ENVELOPE (`crate::bounds`); +inf
/// without resistance.
pub fn tau_resistance(p: &LocoParams) -> f64 {
    let slope = p.davis_a / p.v_eps + p.davis_b + 2.0 * p.davis_c * crate::bounds::V_ENVELOPE;
    p.m_train / slope
}

/// Time constant of the motor's constant-power branch on the rotor, s: the torque
/// p_max/|ω| falls with the speed at the slope p_max/ω², steepest at the base speed
/// ω_b = p_max/t_max, so j_m ω_b²/p_max = j_m p_max/t_max².
pub fn tau_motor(p: &LocoParams) -> f64 {
    p.j_m * p.p_max / (p.t_max * p.t_max)
}

/// One classical Runge–Kutta step of `f(state, τ)` from τ = 0 to τ = dt.
fn rk4(s: DriveState, dt: f64, f: impl Fn(&DriveState, f64) -> DriveState) -> DriveState {
    let add = |a: &DriveState, b: &DriveState, c: f64| {
        let (x, y) = (a.to_array(), b.to_array());
        let mut z = [0.0; N];
        for i in 0..N {
            z[i] = x[i] + c * y[i];
        }
        DriveState::from_array(z)
    };
    let k1 = f(&s, 0.0);
    let k2 = f(&add(&s, &k1, dt / 2.0), dt / 2.0);
    let k3 = f(&add(&s, &k2, dt / 2.0), dt / 2.0);
    let k4 = f(&add(&s, &k3, dt), dt);
    let (x, a, b, c, d) = (
        s.to_array(),
        k1.to_array(),
        k2.to_array(),
        k3.to_array(),
        k4.to_array(),
    );
    let mut z = [0.0; N];
    for i in 0..N {
        z[i] = x[i] + dt / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]);
    }
    DriveState::from_array(z)
}

/// The drive closed with a rigid gear pair (ratio i = z2/z1, pinion and wheel inertias) in
/// place of GearMesh: for standalone runs and the checks against closed forms. The gear
/// is advanced with the drive's torques frozen over each internal step of the drive
/// (first-order splitting, the internal step being small against every period).
#[derive(Clone, Debug, PartialEq)]
pub struct RigidGearTrain {
    /// The drive.
    pub drive: Drive,
    /// Gear ratio z2/z1.
    pub ratio: f64,
    /// Pinion-side inertia of the gear, kg·m².
    pub j1: f64,
    /// Wheel-side inertia of the gear, kg·m².
    pub j2: f64,
    /// Pinion angle, rad.
    pub phi1: f64,
    /// Pinion speed, rad/s.
    pub w1: f64,
}

impl RigidGearTrain {
    /// GearMesh's default pair (z1 = 53, z2 = 65, J1 = 12.10 kg·m², J2 = 27.39 kg·m²) at
    /// pinion speed `w1` (rad/s), the drive in kinematic equilibrium with it.
    pub fn new(params: LocoParams, w1: f64) -> Result<Self, String> {
        let ratio = 65.0 / 53.0;
        let g = Ports {
            phi1: 0.0,
            w1,
            phi2: 0.0,
            w2: w1 / ratio,
        };
        Ok(Self {
            drive: Drive::new(params, 0.0, g)?,
            ratio,
            j1: 12.10,
            j2: 27.39,
            phi1: 0.0,
            w1,
        })
    }

    /// The ports of the rigid gear.
    pub fn ports(&self) -> Ports {
        Ports {
            phi1: self.phi1,
            w1: self.w1,
            phi2: self.phi1 / self.ratio,
            w2: self.w1 / self.ratio,
        }
    }

    /// Advances by `h` seconds.
    pub fn step(&mut self, h: f64) {
        let n = (h / self.drive.max_substep()).ceil().max(1.0) as usize;
        let dt = h / n as f64;
        let j_eq = self.j1 + self.j2 / (self.ratio * self.ratio);
        for _ in 0..n {
            // Midpoint coupling: the gear moves with the torques at the start and end of the
            // drive's step averaged (trapezoidal), which keeps the energy ledger closed.
            let g0 = self.ports();
            let t0 = self.drive.torques(&g0);
            let a0 = (t0.t1 - t0.t2 / self.ratio) / j_eq;
            let w_pred = self.w1 + a0 * dt;
            let mut g = g0;
            g.w1 = 0.5 * (self.w1 + w_pred);
            g.w2 = g.w1 / self.ratio;
            self.drive.step(dt, g);
            let g1 = Ports {
                phi1: g0.phi1 + g.w1 * dt,
                w1: w_pred,
                phi2: (g0.phi1 + g.w1 * dt) / self.ratio,
                w2: w_pred / self.ratio,
            };
            let t1 = self.drive.torques(&g1);
            let a1 = (t1.t1 - t1.t2 / self.ratio) / j_eq;
            let w_new = self.w1 + 0.5 * (a0 + a1) * dt;
            self.phi1 += 0.5 * (self.w1 + w_new) * dt;
            self.w1 = w_new;
        }
    }

    /// Total mechanical energy: the drive's plus the gear's kinetic energy, J.
    pub fn energy(&self) -> f64 {
        let g = self.ports();
        self.drive.energy(&g) + 0.5 * self.j1 * g.w1 * g.w1 + 0.5 * self.j2 * g.w2 * g.w2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::resistance::davis;

    /// Undamped motor shaft against a pinion held still, no motor torque: the motor swings
    /// as θ0·cos(√(k/J_m)·t), and its energy ½J_m ω² + ½k θ² stays constant.
    #[test]
    fn undamped_motor_shaft_against_a_fixed_pinion() {
        let p = LocoParams {
            d_ms: 0.0,
            control: Control::TractiveEffort { command: 0.0 },
            ..LocoParams::default()
        };
        let g = Ports::default();
        let mut d = Drive::new(p.clone(), 0.0, g).unwrap();
        let theta0 = 1e-3;
        d.state.phi_m = theta0;
        let e0 = d.energy(&g);
        let wn = (p.k_ms / p.j_m).sqrt();
        for k in 1..=200 {
            d.step(1e-3, g);
            let t = k as f64 * 1e-3;
            let expect = theta0 * (wn * t).cos();
            assert!((d.state.phi_m - expect).abs() < 1e-6 * theta0, "t = {t}");
        }
        // The motor's energy is conserved up to classical Runge–Kutta's own numerical
        // damping of an oscillator, |R(iωh)|² = 1 − (ωh)⁶/72 + O((ωh)⁸) per step; bound it
        // by twice that over the steps taken.
        let e = 0.5 * p.j_m * d.state.w_m.powi(2) + 0.5 * p.k_ms * d.state.phi_m.powi(2);
        let steps = (1e-3 / d.max_substep()).ceil();
        let wh = wn * 1e-3 / steps;
        let bound = 2.0 * 200.0 * steps * wh.powi(6) / 72.0;
        assert!(
            e <= e0 && (e / e0 - 1.0).abs() < bound,
            "{e} vs {e0}, bound {bound:e}"
        );
        assert_eq!(d.state.diss_shafts, 0.0);
        assert_eq!(d.state.work_motor, 0.0);
    }

    /// Steady running under speed control with a rigid gear: the motor torque balances the
    /// running resistance, T_m = R(v)·R_w / (n·i), and the shafts twist by T/k.
    #[test]
    fn static_torque_balance_at_the_set_speed() {
        let v_set = 20.0;
        let p = LocoParams {
            control: Control::Speed {
                v_set,
                kp: 2.0e4,
                ki: 1.0e4,
            },
            ..LocoParams::default()
        };
        let w1 = v_set / p.r_w * 65.0 / 53.0;
        let mut sys = RigidGearTrain::new(p.clone(), w1).unwrap();
        for _ in 0..60 {
            sys.step(1.0);
        }
        let d = &sys.drive;
        let s = d.state;
        let t_expect = davis(&p, s.v) * p.r_w / (p.n_axles as f64 * sys.ratio);
        let t_m = d.motor_torque(&s);
        assert!((s.v - v_set).abs() < 1e-4 * v_set, "v = {}", s.v);
        assert!((t_m / t_expect - 1.0).abs() < 1e-4, "{t_m} vs {t_expect}");
        let g = sys.ports();
        let tq = d.torques(&g);
        assert!(((s.phi_m - g.phi1) * p.k_ms / t_expect - 1.0).abs() < 1e-3);
        assert!(((g.phi2 - s.phi_w) * p.k_q / (t_expect * sys.ratio) - 1.0).abs() < 1e-3);
        assert!((tq.t2 / (tq.t1 * sys.ratio) - 1.0).abs() < 1e-3);
        // Speeds in the ratios: motor = pinion, wheelset = wheel, rolling with creep below 1 %.
        assert!((s.w_m / g.w1 - 1.0).abs() < 1e-6);
        assert!((s.w_w / g.w2 - 1.0).abs() < 1e-6);
        assert!((s.w_w * p.r_w / s.v - 1.0).abs() < 1e-2);
    }

    /// Start from standstill at full tractive effort: motor work = kinetic and strain energy
    /// + damper and creep dissipation + resistance work, within 1e-3 of the motor work.
    #[test]
    fn energy_balance_of_a_start() {
        let p = LocoParams::default();
        let mut sys = RigidGearTrain::new(p, 0.0).unwrap();
        let e0 = sys.energy();
        for _ in 0..50 {
            sys.step(0.1);
        }
        let s = sys.drive.state;
        let lhs = s.work_motor;
        let rhs = sys.energy() - e0 + s.diss_shafts + s.diss_creep + s.work_resistance;
        assert!(s.v > 0.5, "the train moves: v = {}", s.v);
        assert!(
            ((lhs - rhs) / lhs).abs() < 1e-3,
            "motor work {lhs} J, ledger {rhs} J"
        );
        assert!(s.diss_creep > 0.0 && s.work_resistance > 0.0 && s.diss_shafts > 0.0);
    }

    /// Full tractive effort from a start above the corner speed: the motor runs on the
    /// constant-power branch, T_m·ω_m = P_max, and the train accelerates.
    #[test]
    fn full_effort_above_the_corner_is_constant_power() {
        let p = LocoParams::default();
        let wb = crate::motor::base_speed(&p);
        let mut sys = RigidGearTrain::new(p.clone(), 1.5 * wb).unwrap();
        let v0 = sys.drive.state.v;
        for _ in 0..20 {
            sys.step(0.1);
            let s = sys.drive.state;
            let t_m = sys.drive.motor_torque(&s);
            assert!(s.w_m > wb);
            assert!((t_m * s.w_m / p.p_max - 1.0).abs() < 1e-12);
        }
        assert!(sys.drive.state.v > v0);
    }

    /// Invalid parameters are refused with the parameter's name and valid range.
    #[test]
    fn invalid_parameters_are_named() {
        let bad = [
            (
                LocoParams {
                    k_q: -1.0,
                    ..LocoParams::default()
                },
                "k_q = -1",
            ),
            (
                LocoParams {
                    d_ms: f64::NAN,
                    ..LocoParams::default()
                },
                "d_ms = NaN",
            ),
            (
                LocoParams {
                    polach_a: 1.5,
                    ..LocoParams::default()
                },
                "polach_a = 1.5",
            ),
            (
                LocoParams {
                    n_axles: 0,
                    ..LocoParams::default()
                },
                "n_axles = 0",
            ),
            (
                LocoParams {
                    control: Control::TractiveEffort { command: 2.0 },
                    ..LocoParams::default()
                },
                "command = 2",
            ),
        ];
        for (p, what) in bad {
            let e = Drive::new(p, 0.0, Ports::default()).unwrap_err();
            assert!(e.contains(what), "{e}");
        }
        assert!(LocoParams::default().validate().is_ok());
    }
}
