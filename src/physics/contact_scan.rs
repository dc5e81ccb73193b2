//! Switches inside an internal step that the comparison of the step's two ends cannot see:
//! a contact that begins and ends within the step, or a pushing pair that lets go and closes
//! again (docs/NUMERICS.md, "Contacts inside a step"). The cheap part runs after every step
//! (`Mesh::switch_suspects`: the compressions and their rates at the step's ends, no force
//! law); only the pairs it names are followed over the step's interior points
//! (`Mesh::suspect_switched`).

use super::integrator::State;
use super::mesh::Mesh;
use super::pair::{BACKLASH_OFF, Contact, Flank, MAX_PAIRS, Mode, fast_ceil, fast_floor};
use super::roots::quadratic_roots;

impl Mesh {
    /// The pairs that may switch inside an internal step although the step's two ends agree
    /// (a contact that begins and ends within the step, or a pushing pair that lets go and
    /// closes again), from the states `y0`, `y1` at its ends and its length h (s): a pair
    /// outside `mode` whose compression w may rise above zero, or a pushing pair of `mode`
    /// whose compression may fall to zero. w over the step is taken as the cubic Hermite
    /// interpolant of w and ẇ at the ends, widened by (4/27) h |ẇ1 − ẇ0| (the most a kink of
    /// the contact function inside the step can add to it; docs/NUMERICS.md, "Contacts
    /// inside a step"). `least_w(flank, j)` is a pushing pair's least compression over the
    /// step's stages where the frozen force recorded it (`FrozenForce::least_compression`).
    /// Returns the suspects (flank, pair index, pushing in `mode`) and their number.
    pub fn switch_suspects(
        &self,
        mode: &Mode,
        y0: &State,
        y1: &State,
        h: f64,
        least_w: impl Fn(Flank, i64) -> Option<f64>,
    ) -> ([(Flank, i64, bool); MAX_PAIRS], usize) {
        let mut out = [(Flank::Drive, 0i64, false); MAX_PAIRS];
        let mut n = 0;
        let cf = &self.contact_function;
        let rb1 = self.geo.r_b1;
        // w and ẇ of a pair at one end of the step, whether it touches there, and its roll
        // length.
        let w_at = |flank: Flank, j: i64, y: &State| {
            let (w, dd, g) = self.gap(flank, j, y[0], y[2]);
            let w_dot = match flank {
                Flank::Drive => y[3] - dd * rb1 * y[1],
                Flank::Coast => -y[3] + dd * rb1 * y[1],
            };
            (w, w_dot, self.touches(flank, w, g, y[2]), g)
        };
        // The interior extremes of w over the step (the Hermite interpolant's local minima
        // and maxima and the end value; not the start, where an entering pair has w = 0),
        // widened by the most a kink of δ between the pair's roll lengths at the ends can add
        // (4/27 h |ẇ1 − ẇ0|), or by a hundredth of it for the interpolation error.
        let range = |a: (f64, f64, bool, f64), b: (f64, f64, bool, f64)| {
            let (lo, hi) = hermite_interior_range(a.0, h * a.1, b.0, h * b.1);
            let (g_lo, g_hi) = (a.3.min(b.3), a.3.max(b.3));
            let kink = cf.kinks().any(|k| k >= g_lo && k <= g_hi);
            let m = if kink { 4.0 / 27.0 } else { 0.01 * 4.0 / 27.0 } * h * (b.1 - a.1).abs();
            (lo - m, hi + m)
        };
        // |Hermite − chord| ≤ (4/27) h (|ẇ0| + |ẇ1|): with the kink widening, a bound that
        // spares most pairs the exact range.
        let reach = |a: (f64, f64, bool, f64), b: (f64, f64, bool, f64)| {
            (4.0 / 27.0) * h * (a.1.abs() + b.1.abs() + (b.1 - a.1).abs())
        };
        let (lo, hi, pb) = (cf.g_lo, cf.g_hi, self.geo.p_b);
        let dv = h * (y1[3] - y0[3]).abs();
        let (u0, u1) = (self.roll_length(y0[0]), self.roll_length(y1[0]));
        let (u_lo, u_hi) = (u0.min(u1), u0.max(u1));
        let drive_js = fast_ceil((u_lo - hi) / pb)..=fast_floor((u_hi - lo) / pb);
        // The coast flank's roll lengths and pair indices, where it is asked for.
        let coast = || {
            let (v0, v1) = (
                self.coast_offset - rb1 * y0[0],
                self.coast_offset - rb1 * y1[0],
            );
            let (v_lo, v_hi) = (v0.min(v1), v0.max(v1));
            (
                v_lo,
                v_hi,
                fast_ceil((lo - v_hi) / pb)..=fast_floor((hi - v_lo) / pb),
            )
        };
        let mut push = |flank: Flank, j: i64, pushing: bool| {
            if n < MAX_PAIRS {
                out[n] = (flank, j, pushing);
                n += 1;
            }
        };
        // The mode's pushing pairs: one whose compression stayed clear of zero at every
        // stage of the step (spaced at most 0.27 h apart: a dip between two of them is at
        // most (0.27 h)²/8 |ẅ|, bounded by 0.15 h |Δσ̇1 − Δσ̇0| with a margin) needs no more;
        // a pair whose status differs at the end is the ends' comparison's to find.
        for &(flank, j, c) in mode.pairs() {
            if c != Contact::Pushing || least_w(flank, j).is_some_and(|w| w > 0.15 * dv) {
                continue;
            }
            let in_window = match flank {
                Flank::Drive => drive_js.contains(&j),
                Flank::Coast => self.backlash.is_some() && coast().2.contains(&j),
            };
            if !in_window {
                continue;
            }
            let (a, b) = (w_at(flank, j, y0), w_at(flank, j, y1));
            if b.2 && a.0.min(b.0) <= reach(a, b) && range(a, b).0 <= 0.0 {
                push(flank, j, true);
            }
        }
        // Pairs outside the mode, on a side the flanks can reach in the step (Δσ over the
        // step: a cheap bound of its Hermite interpolant first, the exact range only where
        // the bound cannot decide).
        let ds_m = (4.0 / 27.0) * h * (y1[3] - y0[3]).abs();
        let ds_reach = (4.0 / 27.0) * h * (y0[3].abs() + y1[3].abs());
        let (ds_up, ds_down) = (
            y0[2].max(y1[2]) + ds_reach + ds_m,
            y0[2].min(y1[2]) - ds_reach - ds_m,
        );
        let exact = || {
            let (l, u) = hermite_interior_range(y0[2], h * y0[3], y1[2], h * y1[3]);
            (l.min(y0[2]) - ds_m, u.max(y0[2]) + ds_m)
        };
        let drive_side = y0[2].max(y1[2]) > 0.0 || (ds_up > 0.0 && exact().1 > 0.0);
        let coast_side = self
            .backlash
            .is_some_and(|j_bn| -ds_down - j_bn > 0.0 && -exact().0 - j_bn > 0.0);
        // The roll lengths the pinion passes in the step: those between the ends where its
        // angle's Hermite interpolant is monotone (both slopes of the chord's sign and at most
        // three times it), else the Hermite bound around them.
        let dphi = y1[0] - y0[0];
        let (s0, s1) = (h * y0[1], h * y1[1]);
        let monotone = s0 * dphi >= 0.0
            && s1 * dphi >= 0.0
            && s0.abs() <= 3.0 * dphi.abs()
            && s1.abs() <= 3.0 * dphi.abs();
        let u_reach = if monotone {
            0.0
        } else {
            rb1 * (4.0 / 27.0) * (s0.abs() + s1.abs())
        };
        // The mode's pairs of a flank as a bit set over the flank's range of pair indices.
        let mode_bits = |flank: Flank, first: i64| {
            mode.pairs()
                .iter()
                .filter(|p| p.0 == flank && (0..64).contains(&(p.1 - first)))
                .fold(0u64, |m, p| m | 1 << (p.1 - first))
        };
        // A pair outside the mode whose contact function stays above the travel error over
        // the step cannot touch in it; else its compression's Hermite range decides.
        let mut outside = |flank: Flank, j: i64| {
            let (a, b) = (w_at(flank, j, y0), w_at(flank, j, y1));
            if !b.2 && a.0.max(b.0) + reach(a, b) > 0.0 && range(a, b).1 > 0.0 {
                push(flank, j, false);
            }
        };
        if drive_side {
            let first = *drive_js.start();
            let bits = mode_bits(Flank::Drive, first);
            for j in drive_js {
                let off = j as f64 * pb;
                let skip = (j - first < 64 && bits >> (j - first) & 1 == 1)
                    || ds_up - cf.lower_bound(u_lo - u_reach - off, u_hi + u_reach - off) <= 0.0;
                if !skip {
                    outside(Flank::Drive, j);
                }
            }
        }
        if let (true, Some(j_bn)) = (coast_side, self.backlash) {
            let (v_lo, v_hi, coast_js) = coast();
            let first = *coast_js.start();
            let bits = mode_bits(Flank::Coast, first);
            let w_up = -ds_down - j_bn;
            for j in coast_js {
                let off = j as f64 * pb;
                let skip = (j - first < 64 && bits >> (j - first) & 1 == 1)
                    || w_up - cf.lower_bound(v_lo - u_reach + off, v_hi + u_reach + off) <= 0.0;
                if !skip {
                    outside(Flank::Coast, j);
                }
            }
        }
        (out, n)
    }

    /// Whether one of the `suspects` of `switch_suspects` has switched at (φ1 in rad, Δσ in
    /// m): a pair outside the mode touches (inside the window, on its flank's side, w > 0),
    /// or a pushing pair of the mode does not.
    pub fn suspect_switched(
        &self,
        suspects: &[(Flank, i64, bool)],
        phi1: f64,
        dsigma: f64,
    ) -> bool {
        suspects.iter().any(|&(flank, j, pushing)| {
            let (w, _, g) = self.gap(flank, j, phi1, dsigma);
            let touches = self.touches(flank, w, g, dsigma);
            touches != pushing
        })
    }

    /// Compression w (m) of pair j of the flank at (φ1 in rad, Δσ in m), the slope dδ/dg of
    /// the contact function there, and the pair's roll length g (m).
    fn gap(&self, flank: Flank, j: i64, phi1: f64, dsigma: f64) -> (f64, f64, f64) {
        let g = self.pair_roll_length(flank, j, phi1);
        let (d, dd) = self.contact_function.eval_clamped(g);
        let w = match flank {
            Flank::Drive => dsigma - d,
            Flank::Coast => -dsigma - self.backlash.unwrap_or(BACKLASH_OFF) - d,
        };
        (w, dd, g)
    }

    /// Whether a pair with compression w (m) at roll length g (m) touches at travel error Δσ
    /// (m): as `mode_at` counts it, inside the window, on its flank's side, w > 0.
    fn touches(&self, flank: Flank, w: f64, g: f64, dsigma: f64) -> bool {
        let cf = &self.contact_function;
        let side = match flank {
            Flank::Drive => dsigma > 0.0,
            Flank::Coast => -dsigma - self.backlash.unwrap_or(BACKLASH_OFF) > 0.0,
        };
        side && w > 0.0 && g >= cf.g_lo && g <= cf.g_hi
    }
}

/// The least and the greatest of the end value p1 and the values at the interior local
/// extremes (θ in (0, 1)) of the cubic Hermite interpolant with values p0, p1 and slopes s0,
/// s1 (per unit θ) at its ends: its range over the step but for the start point.
fn hermite_interior_range(p0: f64, s0: f64, p1: f64, s1: f64) -> (f64, f64) {
    let at = |t: f64| {
        let t2 = t * t;
        let t3 = t2 * t;
        (2.0 * t3 - 3.0 * t2 + 1.0) * p0
            + (t3 - 2.0 * t2 + t) * s0
            + (3.0 * t2 - 2.0 * t3) * p1
            + (t3 - t2) * s1
    };
    let (mut lo, mut hi) = (p1, p1);
    // p'(θ) = a θ² + b θ + c.
    let a = 6.0 * (p0 - p1) + 3.0 * (s0 + s1);
    let b = 6.0 * (p1 - p0) - 4.0 * s0 - 2.0 * s1;
    let c = s0;
    for t in quadratic_roots(a, b, c, a.abs() <= 1e-14 * (b.abs() + c.abs())) {
        if t > 0.0 && t < 1.0 {
            let v = at(t);
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::hermite_interior_range;

    #[test]
    fn the_hermite_range_finds_an_interior_hump_and_ignores_the_start() {
        // w = θ(1 − θ) − 0.1: −0.1 at both ends, +0.15 at θ = 1/2 (slopes ±1).
        let (lo, hi) = hermite_interior_range(-0.1, 1.0, -0.1, -1.0);
        assert!((hi - 0.15).abs() < 1e-12, "{hi}");
        assert_eq!(lo, -0.1);
        // Monotone from 0 (an entering pair): the range is the end value, the start is not
        // taken as a minimum.
        let (lo, hi) = hermite_interior_range(0.0, 1.0, 1.0, 1.0);
        assert_eq!((lo, hi), (1.0, 1.0));
        // A dip below zero between two positive ends.
        let (lo, _) = hermite_interior_range(0.05, -1.0, 0.05, 1.0);
        assert!((lo - (0.05 - 0.25)).abs() < 1e-12, "{lo}");
    }
}
