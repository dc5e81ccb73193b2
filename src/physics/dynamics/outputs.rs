//! The outputs at the communication point and their first time derivatives
//! (docs/NUMERICS.md, "Outputs" and "Output derivatives").

use super::super::integrator::State;
use super::super::mesh::{Contact, Flank, MAX_PAIRS, Mode};
use super::signals::{OutputDerivatives, Outputs};
use super::simulation::Simulation;
use std::f64::consts::PI;

/// The drive-flank pairs (index, force in N) in the three output slots, slot 0 the pair that
/// entered last (the highest index); sorts `drive` by that order. Also the index of slot 0.
fn drive_slots(drive: &mut [(i64, f64)]) -> ([f64; 3], Option<i64>) {
    drive.sort_by_key(|p| std::cmp::Reverse(p.0));
    let mut f_pair = [0.0; 3];
    for (k, (_, fj)) in drive.iter().take(3).enumerate() {
        f_pair[k] = *fj;
    }
    (f_pair, drive.first().map(|p| p.0))
}

impl Simulation {
    /// The outputs at the communication time for the state y there.
    pub(super) fn outputs_at(&self, y: &State) -> Outputs {
        let g = &self.mesh.geo;
        let (f, n) = self.forces().force(y);
        let evals = self.mesh.pair_evals(self.damping, y);
        let c_mesh = evals
            .iter()
            .filter(|e| e.force() > 0.0)
            .map(|e| e.stiffness)
            .sum::<f64>()
            / self.mesh.b;
        let mut drive: Vec<(i64, f64)> = evals
            .iter()
            .filter(|e| e.flank == Flank::Drive)
            .map(|e| (e.index, e.force()))
            .collect();
        let (f_pair, slot0) = drive_slots(&mut drive);
        let z1 = self.params.pair.z1 as i64;
        Outputs {
            phi1: y[0],
            phi2: (g.r_b1 * y[0] - y[2]) / g.r_b2,
            w1: y[1],
            w2: (g.r_b1 * y[1] - y[3]) / g.r_b2,
            dsigma: y[2],
            f_mesh: f,
            v_sigma: self.v_sigma(self.time, f),
            v_sigma_max: self.tracker.v_sigma_max(),
            n_contact: n,
            f_pair,
            tooth_1: slot0.map_or(-1, |j| j.rem_euclid(z1) as i32),
            f_mean: self.tracker.f_mean(self.params.j1, g.r_b1, f),
            separated: n == 0,
            c_mesh,
        }
    }

    /// F_N, the three drive-pair slots and c_mesh at state y with the contact mode frozen
    /// (pushing pairs on their smooth branch): smooth in y, for the output derivatives.
    fn frozen_force_outputs(&self, mode: &Mode, y: &State) -> (f64, [f64; 3], f64) {
        let m = &self.mesh;
        let mut f = 0.0;
        let mut c = 0.0;
        let mut drive: [(i64, f64); MAX_PAIRS] = [(i64::MIN, 0.0); MAX_PAIRS];
        let mut nd = 0;
        for &(flank, j, contact) in mode.pairs() {
            let g = m.pair_roll_length(flank, j, y[0]);
            let e = m.pair_eval(self.damping, flank, j, g, y);
            let fj = if contact == Contact::Pushing {
                c += m.law.force(g, e.w, m.b).1;
                e.elastic + e.damping
            } else {
                0.0
            };
            if flank == Flank::Drive {
                f += fj;
                drive[nd] = (j, fj);
                nd += 1;
            } else {
                f -= fj;
            }
        }
        let (f_pair, _) = drive_slots(&mut drive[..nd]);
        (f, f_pair, c / m.b)
    }

    /// First time derivatives of the outputs at the communication point. Kinematic outputs
    /// from the equations of motion; F_N, V_Σ, F_pair and c_mesh by the chain rule along the
    /// trajectory in the current contact mode (d/dt F(y) = ∇F·ẏ, evaluated as a central
    /// difference of the mode-frozen force law along ẏ over ±1e-6 of the mesh natural
    /// period); 0 for the piecewise constant outputs.
    pub fn output_derivatives(&self) -> OutputDerivatives {
        let y = self.state_at_time();
        let mode = self.forces().mode(&y);
        let (f, _, _) = self.frozen_force_outputs(&mode, &y);
        let yd = self.motion(f, &y);
        let eps = 1e-6 * 2.0 * PI / self.derived.omega_s;
        let (fp, pp, cp) = self.frozen_force_outputs(&mode, &(y + yd * eps));
        let (fm, pm, cm) = self.frozen_force_outputs(&mode, &(y - yd * eps));
        let df = (fp - fm) / (2.0 * eps);
        let fnom = self.nominal_force(self.time);
        let dfnom = if self.params.f_nom > 0.0 {
            0.0
        } else {
            self.inputs.dt2 / self.mesh.geo.r_b2
        };
        let dv = if fnom.abs() >= self.nominal_force_floor() {
            df / fnom - f * dfnom / (fnom * fnom)
        } else {
            0.0
        };
        let (rb1, rb2) = (self.mesh.geo.r_b1, self.mesh.geo.r_b2);
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        OutputDerivatives {
            phi1: finite(y[1]),
            phi2: finite((rb1 * y[1] - y[3]) / rb2),
            w1: finite(yd[1]),
            w2: finite((rb1 * yd[1] - yd[3]) / rb2),
            dsigma: finite(y[3]),
            f_mesh: finite(df),
            v_sigma: finite(dv),
            v_sigma_max: 0.0,
            n_contact: 0.0,
            f_pair: [0, 1, 2].map(|k| finite((pp[k] - pm[k]) / (2.0 * eps))),
            tooth_1: 0.0,
            f_mean: 0.0,
            separated: 0.0,
            c_mesh: finite((cp - cm) / (2.0 * eps)),
        }
    }

    /// Time derivatives at the communication point of [φ1, ω1, Δσ, Δσ̇]: speeds and
    /// accelerations (rad/s, rad/s², m/s, m/s²).
    pub fn state_derivative(&self) -> State {
        let y = self.state_at_time();
        let (f, _) = self.forces().force(&y);
        self.motion(f, &y)
    }
}
