//! Event location (docs/NUMERICS.md, "Switching events"): an internal step is taken in the
//! contact mode frozen at its start; when the mode at its end differs, or a pair switches
//! inside it that its ends do not show (`contact_scan`), the first switch is located on the
//! dense output and the step is cut there.

use super::super::integrator::{DenseStep, State};
use super::super::mesh::{Contact, Flank, MAX_PAIRS, Mode};
use super::super::roots::Bracket;
use super::cycle::samples_in_step;
use super::motion::FrozenMode;
use super::simulation::Simulation;

/// Bisection steps that locate a switching event inside a step (2^-60 of the step) when
/// the switching function does not bracket it (a discontinuous change of the mode).
const EVENT_BISECTIONS: usize = 60;
/// A switching point is located to this fraction of the step by the root finder.
const EVENT_TIME_RESOLUTION: f64 = 1e-9;
/// Regula falsi iterations of the root finder before it continues by bisection.
const EVENT_ITERATIONS: usize = 60;

/// How an internal step taken in the frozen mode ends.
pub(super) enum StepEnd {
    /// No switch: the step is kept whole; the mode at its end.
    Smooth(Mode),
    /// A switch located at the step's end: the step is kept whole; the mode at its end.
    SwitchAtEnd(Mode),
    /// A switch inside the step: the step is kept up to time t (s), where the state is y and
    /// the mode after the switch is `mode`.
    Cut {
        /// Time of the cut, s.
        t: f64,
        /// State there.
        y: State,
        /// The mode after the switch.
        mode: Mode,
    },
}

impl StepEnd {
    /// The contact mode after the step.
    pub(super) fn mode(&self) -> Mode {
        match self {
            Self::Smooth(m) | Self::SwitchAtEnd(m) => *m,
            Self::Cut { mode, .. } => *mode,
        }
    }
}

impl Simulation {
    /// How the internal step `d`, taken in `self.mode` and ending in state `y1`, ends: if the
    /// mode at its end differs (but for pairs leaving a clipped contact with the same forces)
    /// or a pair switches inside it, the first switch located by regula falsi on a
    /// continuous switching function (`locate_switch`), else by bisection on the mode itself.
    pub(super) fn step_end(&self, d: &DenseStep, y1: &State, frozen: &FrozenMode) -> StepEnd {
        let forces = self.forces();
        let end_mode = forces.mode(y1);
        // A switch inside the step that its ends do not show (a contact that begins and ends
        // within it): the first interior sample whose touching pairs differ ends the search
        // interval instead of the step's end.
        let scan = self.interior_switch(d, y1, frozen);
        if scan.is_none()
            && (end_mode == self.mode || end_mode.same_forces_leaving_clipped(&self.mode))
        {
            return StepEnd::Smooth(end_mode);
        }
        let (t_chk, chk_mode) = match scan {
            Some(ts) => (ts, forces.mode(&d.eval(ts))),
            None => (d.t_end, end_mode),
        };
        let mut dc = d.clone();
        dc.t_end = t_chk;
        let located = self.locate_switch(&dc, &chk_mode);
        let hi = match located {
            Some((t, _)) => t,
            None => self.bisect_switch(d, t_chk),
        };
        if hi >= d.t_end {
            return StepEnd::SwitchAtEnd(end_mode);
        }
        let y = d.eval(hi);
        let mode = match located {
            Some((_, m)) => m,
            None => forces.mode(&y),
        };
        StepEnd::Cut { t: hi, y, mode }
    }

    /// The first time after which the mode on the dense output of `d` differs from
    /// `self.mode`, by bisection on [d.t0, t_hi] (a switch the switching function does not
    /// bracket).
    fn bisect_switch(&self, d: &DenseStep, t_hi: f64) -> f64 {
        let forces = self.forces();
        let (mut lo, mut hi) = (d.t0, t_hi);
        for _ in 0..EVENT_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if forces.mode(&d.eval(mid)) == self.mode {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }

    /// The first of the evenly spaced interior points of the step `d` (as many as its V_Σ
    /// samples), ending in state `y1`, at which a pair that `Mesh::switch_suspects` names has
    /// switched, if any.
    fn interior_switch(&self, d: &DenseStep, y1: &State, frozen: &FrozenMode) -> Option<f64> {
        let least = |f: Flank, j: i64| frozen.least_compression(f, j);
        let (suspects, n) = self
            .mesh
            .switch_suspects(&self.mode, &d.r[0], y1, d.h, least);
        if n == 0 {
            return None;
        }
        let k = samples_in_step(d.h, self.integrator.h_max);
        (1..k)
            .map(|i| d.t0 + (i as f64 / k as f64) * d.h)
            .take_while(|&ts| ts < d.t_end)
            .find(|&ts| {
                let (phi1, dsigma) = (d.component(ts, 0), d.component(ts, 2));
                self.mesh.suspect_switched(&suspects[..n], phi1, dsigma)
            })
    }

    /// Locates the first switch from the frozen mode `self.mode` to another inside the step
    /// `d` whose end is in `end_mode`, by regula falsi (Illinois) on a continuous switching
    /// function on the dense output: the smallest, over the pairs whose status differs, of a
    /// function that is positive exactly while the pair keeps its frozen-mode status (built
    /// from w, the distance inside the contact window, Δσ on the flank's side and P + D).
    /// Returns the time just after the switch (its mode differs from the frozen one) and the
    /// mode there, or None when the switching function does not bracket the switch (a
    /// discontinuous change), for the bisection on the mode itself.
    fn locate_switch(&self, d: &DenseStep, end_mode: &Mode) -> Option<(f64, Mode)> {
        let m = &*self.mesh;
        let status = |mode: &Mode, flank: Flank, j: i64| {
            mode.pairs()
                .iter()
                .zip(mode.pieces())
                .find(|(p, _)| p.0 == flank && p.1 == j)
                .map(|(p, &piece)| (p.2, piece))
        };
        // Pairs whose status or contact-function piece differs between the ends, with their
        // status in the frozen mode and, when the piece differs, the frozen piece.
        type Diff = (Flank, i64, Option<Contact>, Option<u8>, bool);
        let mut diff: [Diff; 2 * MAX_PAIRS] = [(Flank::Drive, 0, None, None, false); 2 * MAX_PAIRS];
        let mut nd = 0;
        for &(flank, j, _) in self.mode.pairs().iter().chain(end_mode.pairs()) {
            if diff[..nd].iter().any(|x| x.0 == flank && x.1 == j) {
                continue;
            }
            let (s0, s1) = (status(&self.mode, flank, j), status(end_mode, flank, j));
            let (c0, c1) = (s0.map(|s| s.0), s1.map(|s| s.0));
            let piece_changed = matches!((s0, s1), (Some(a), Some(b)) if a.1 != b.1);
            if c0 != c1 || piece_changed {
                diff[nd] = (flank, j, c0, s0.map(|s| s.1), c0 != c1);
                nd += 1;
            }
        }
        if nd == 0 {
            return None;
        }
        let cf = &m.contact_function;
        let (lo_g, hi_g) = (cf.g_lo, cf.g_hi);
        let kinks: [f64; 8] = {
            let mut k = [f64::NAN; 8];
            for (x, g) in k.iter_mut().zip(cf.kinks()) {
                *x = g;
            }
            k
        };
        // Positive exactly while every differing pair keeps its frozen-mode status: touching
        // is min(w, distance inside the window, Δσ on the flank's side) > 0, pushing is
        // touching with P + D > 0, clipped touching with P + D ≤ 0; and, for a pair whose
        // piece differs, while its roll length stays between the kinks of its frozen piece.
        let switching = |t: f64| -> f64 {
            let y = d.eval(t);
            let mut s = f64::INFINITY;
            for &(flank, j, s0, piece, status_changed) in &diff[..nd] {
                let g = m.pair_roll_length(flank, j, y[0]);
                if let Some(p) = piece {
                    let p = p as usize;
                    let below = if p == 0 {
                        f64::INFINITY
                    } else {
                        g - kinks[p - 1]
                    };
                    let above = kinks.get(p).map_or(f64::INFINITY, |k| k - g);
                    let inside = below.min(if above.is_nan() { f64::INFINITY } else { above });
                    s = s.min(inside);
                }
                if !status_changed {
                    continue;
                }
                let e = match piece {
                    Some(p) => m.pair_eval_in_piece(self.damping, flank, j, g, p, &y),
                    None => m.pair_eval(self.damping, flank, j, g, &y),
                };
                let side = match flank {
                    Flank::Drive => y[2],
                    Flank::Coast => -y[2] - m.backlash.unwrap_or(f64::INFINITY),
                };
                let touch = e.w.min(g - lo_g).min(hi_g - g).min(side);
                // P + D in metres of compression (divided by the tangent stiffness), the unit
                // of the touching terms: the regula falsi then sees one smooth scale.
                let push = e.elastic + e.damping;
                let push = if e.stiffness > 0.0 {
                    push / e.stiffness
                } else {
                    push
                };
                let v = match s0 {
                    Some(Contact::Pushing) => touch.min(push),
                    Some(Contact::Clipped) => touch.min(-push),
                    None => -touch,
                };
                s = s.min(v);
            }
            s
        };
        let (t0, t1) = (d.t0, d.t_end);
        let (f0, f1) = (switching(t0), switching(t1));
        if !(f0 > 0.0 && f1 < 0.0) {
            return None;
        }
        // The resolution, but not below a few rounding units of the time itself.
        let width = (EVENT_TIME_RESOLUTION * (t1 - t0)).max(8.0 * f64::EPSILON * t1.abs());
        let bracket = Bracket {
            a: t0,
            fa: f0,
            b: t1,
            fb: f1,
        };
        let (_, b) = bracket.illinois_after(switching, width, EVENT_ITERATIONS);
        let yb = d.eval(b);
        let mode_b = self.forces().mode(&yb);
        (mode_b != self.mode).then_some((b, mode_b))
    }
}
