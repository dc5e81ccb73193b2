//! What the drive's state means at its ports: the shaft twists, the energy ledger (kinetic
//! and strain energy beside the integrated works and dissipations of `DriveState`), the
//! wheel–rail and motor forces, and the time derivatives of each (docs/LOCODRIVE.md,
//! "Energy ledger").

use crate::adhesion::creepage;
use crate::drive::{Drive, DriveState, Ports};

/// The wheel–rail and motor quantities that are not plain state functions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Creep force on the rail, N.
    pub f_x: f64,
    /// Motor torque, N·m.
    pub t_m: f64,
    /// Creepage (slip velocity over rolling speed).
    pub creepage: f64,
}

impl Drive {
    /// The motor shaft twist φ_m − φ1 and the quill shaft twist φ2 − φ_w at ports `g`, rad.
    pub fn twists(&self, g: &Ports) -> (f64, f64) {
        (self.state.phi_m - g.phi1, g.phi2 - self.state.phi_w)
    }

    /// Time derivatives of the twists at ports `g`, rad/s.
    pub fn twist_rates(&self, g: &Ports) -> (f64, f64) {
        (self.state.w_m - g.w1, g.w2 - self.state.w_w)
    }

    /// Kinetic energy of motor, wheelset and the axle's train share, J.
    pub fn kinetic_energy(&self) -> f64 {
        let (p, s) = (&self.params, &self.state);
        0.5 * (p.j_m * s.w_m * s.w_m + p.j_w * s.w_w * s.w_w + p.m_axle() * s.v * s.v)
    }

    /// Its time derivative at state rate `r` (`Drive::rate`), W.
    pub fn kinetic_energy_rate(&self, r: &DriveState) -> f64 {
        let (p, s) = (&self.params, &self.state);
        p.j_m * s.w_m * r.w_m + p.j_w * s.w_w * r.w_w + p.m_axle() * s.v * r.v
    }

    /// Strain energy of the two shafts at ports `g`, J.
    pub fn strain_energy(&self, g: &Ports) -> f64 {
        let p = &self.params;
        let (tw_ms, tw_q) = self.twists(g);
        0.5 * (p.k_ms * tw_ms * tw_ms + p.k_q * tw_q * tw_q)
    }

    /// Its time derivative at ports `g`, W.
    pub fn strain_energy_rate(&self, g: &Ports) -> f64 {
        let p = &self.params;
        let (tw_ms, tw_q) = self.twists(g);
        let (dtw_ms, dtw_q) = self.twist_rates(g);
        p.k_ms * tw_ms * dtw_ms + p.k_q * tw_q * dtw_q
    }

    /// Time derivatives of the shaft torques (T1, T2) at ports `g` moving with port
    /// accelerations `a` = [dω1/dt, dω2/dt] and state rate `r`, N·m/s.
    pub fn torque_rates(&self, g: &Ports, a: [f64; 2], r: &DriveState) -> (f64, f64) {
        let p = &self.params;
        let (dtw_ms, dtw_q) = self.twist_rates(g);
        (
            p.k_ms * dtw_ms + p.d_ms * (r.w_m - a[0]),
            p.k_q * dtw_q + p.d_q * (a[1] - r.w_w),
        )
    }

    /// Creep force, motor torque and creepage at state `s`.
    pub fn contact(&self, s: &DriveState) -> Contact {
        let p = &self.params;
        let slip = s.w_w * p.r_w - s.v;
        Contact {
            f_x: self.creep_force(s),
            t_m: self.motor_torque(s),
            creepage: creepage(p, slip, s.v),
        }
    }

    /// Time derivatives of `contact` along the trajectory at ports `g`, by central
    /// difference (the creep law and the motor's characteristic have no closed-form
    /// derivative here).
    pub fn contact_rate(&self, g: &Ports) -> Contact {
        let s = &self.state;
        let r = self.rate(s, g);
        let dt = 1e-3 * self.max_substep();
        let along = |tau: f64| {
            let mut x = *s;
            x.w_m += tau * r.w_m;
            x.w_w += tau * r.w_w;
            x.v += tau * r.v;
            x.e_int += tau * r.e_int;
            self.contact(&x)
        };
        let (hi, lo) = (along(dt), along(-dt));
        Contact {
            f_x: (hi.f_x - lo.f_x) / (2.0 * dt),
            t_m: (hi.t_m - lo.t_m) / (2.0 * dt),
            creepage: (hi.creepage - lo.creepage) / (2.0 * dt),
        }
    }
}
