//! The contact function δ(g) (docs/MODEL.md, "Contact function") by rigid tooth contact analysis of the real,
//! modified profiles with their tip corners.
//!
//! δ is the rotation the wheel must lag behind its kinematic position (times r_b2) before the
//! pair at roll position g touches. Three ways of touching are examined and the first to
//! close wins:
//! - flank on flank, on the line of action inside A..E: δ = C_1(ρ1) + C_2(ρ2);
//! - the wheel's tip corner on the pinion flank (before A and near it);
//! - the pinion's tip corner on the wheel flank (after E and near it).
//!
//! Frames: O1 at the origin, O2 at (a_w, 0); the pinion turns counter-clockwise, the wheel
//! clockwise; the drive line of action runs from T1 = r_b1 (cos α_w, −sin α_w) in direction
//! u = (sin α_w, cos α_w). A flank is an involute whose base-tangent point has polar angle β;
//! a relief C(ρ) turns the flank point at roll length ρ back by C/r_b, which moves it by C
//! along its normal.

use super::geometry::GearPairGeometry;
use super::relief::Relief;
use super::roots::Bracket;
use super::table::RollTable;
use std::f64::consts::PI;

/// δ stored where a pair cannot touch within the window, m.
pub const NO_CONTACT: f64 = 1.0;
/// Gaps larger than this (m) end the contact window: no deflection reaches them.
pub const WINDOW_CAP: f64 = 0.5e-3;

type V2 = (f64, f64);

fn angle_of(v: V2) -> f64 {
    v.1.atan2(v.0)
}

fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    }
    if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// The rigid contact geometry of one tooth pair.
pub struct ContactGeometry<'a> {
    geo: &'a GearPairGeometry,
    relief1: Relief,
    relief2: Relief,
    rho_ff: [f64; 2],
    rho_a: [f64; 2],
    /// Tip edge radii of pinion and wheel, m.
    r_k: [f64; 2],
    /// Roll length where each flank ends: the tip, or the tangent point of the edge rounding.
    rho_t: [f64; 2],
    corner_contact: bool,
}

/// A root of f on [lo, hi] where f changes sign, to 2^-55 of the bracket (below 1e-17 m for a
/// tooth height); None without a sign change.
fn bisect(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> Option<f64> {
    let (flo, fhi) = (f(lo), f(hi));
    if flo.signum() == fhi.signum() {
        return None;
    }
    if flo == 0.0 || fhi == 0.0 {
        return Some(if flo == 0.0 { lo } else { hi });
    }
    let bracket = Bracket {
        a: lo,
        fa: flo,
        b: hi,
        fb: fhi,
    };
    let (a, b) = bracket.illinois(f, (hi - lo).abs() * 2f64.powi(-55), 60);
    Some(0.5 * (a + b))
}

fn dist(a: V2, b: V2) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

impl<'a> ContactGeometry<'a> {
    /// The pair with the given reliefs and sharp tip corners; `corner_contact` false keeps
    /// contact on A..E only.
    pub fn new(
        geo: &'a GearPairGeometry,
        relief1: Relief,
        relief2: Relief,
        corner_contact: bool,
    ) -> Self {
        Self::with_edge_radii(geo, relief1, relief2, corner_contact, [0.0, 0.0])
    }

    /// As `new`, with tip edges rounded by radii r_k (pinion, wheel; m): the rounding is a
    /// circular arc tangent to the flank and to the tip circle.
    pub fn with_edge_radii(
        geo: &'a GearPairGeometry,
        relief1: Relief,
        relief2: Relief,
        corner_contact: bool,
        r_k: [f64; 2],
    ) -> Self {
        let mut c = Self {
            geo,
            relief1,
            relief2,
            rho_ff: [geo.form_roll_length(1), geo.form_roll_length(2)],
            rho_a: [geo.tip_roll_length(1), geo.tip_roll_length(2)],
            r_k,
            rho_t: [geo.tip_roll_length(1), geo.tip_roll_length(2)],
            corner_contact,
        };
        // The arc's centre lies r_k inside the flank and r_k inside the tip circle.
        let o2 = (geo.a_w, 0.0);
        if r_k[0] > 0.0 {
            let f = |rho: f64| {
                dist(c.pinion_offset(0.0, rho, -r_k[0]), (0.0, 0.0)) - (geo.r_a1 - r_k[0])
            };
            c.rho_t[0] = bisect(f, c.rho_ff[0], c.rho_a[0]).unwrap_or(c.rho_a[0]);
        }
        if r_k[1] > 0.0 {
            let f = |rho: f64| dist(c.wheel_offset(0.0, rho, -r_k[1]), o2) - (geo.r_a2 - r_k[1]);
            c.rho_t[1] = bisect(f, c.rho_ff[1], c.rho_a[1]).unwrap_or(c.rho_a[1]);
        }
        c
    }

    /// Pinion flank point offset by r (m) along its outward normal (towards the wheel).
    fn pinion_offset(&self, phi1: f64, rho: f64, r: f64) -> V2 {
        let (p, beta) = self.pinion_flank_beta(phi1, rho);
        (p.0 - r * beta.sin(), p.1 + r * beta.cos())
    }

    /// Wheel flank point offset by r (m) along its outward normal (towards the pinion).
    fn wheel_offset(&self, phi2: f64, rho: f64, r: f64) -> V2 {
        let (q, beta) = self.wheel_flank_beta(phi2, rho);
        (q.0 - r * beta.sin(), q.1 + r * beta.cos())
    }

    fn rho_c(&self) -> f64 {
        self.geo.t1a + self.geo.g_c
    }

    /// Pinion angle that puts pair 0 at roll position g, and the wheel's kinematic angle.
    fn angles(&self, g: f64) -> (f64, f64) {
        let phi1 = (g - self.geo.g_c) / self.geo.r_b1;
        (phi1, self.geo.r_b1 * phi1 / self.geo.r_b2)
    }

    /// Point of the modified pinion drive flank of pair 0 at roll length ρ, pinion angle φ1,
    /// and the polar angle β of its base-tangent point.
    fn pinion_flank_beta(&self, phi1: f64, rho: f64) -> (V2, f64) {
        let rb = self.geo.r_b1;
        let beta =
            self.rho_c() / rb - self.geo.alpha_w + phi1 - rho / rb - self.relief1.at(rho) / rb;
        let (s, c) = beta.sin_cos();
        ((rb * c - rho * s, rb * s + rho * c), beta)
    }

    /// Point of the modified wheel flank of pair 0 at roll length ρ, wheel angle φ2, and β.
    fn wheel_flank_beta(&self, phi2: f64, rho: f64) -> (V2, f64) {
        let g = self.geo;
        let rb = g.r_b2;
        let rho2c = g.t1t2 - self.rho_c();
        let beta = rho2c / rb + PI - g.alpha_w - phi2 - rho / rb - self.relief2.at(rho) / rb;
        let (s, c) = beta.sin_cos();
        ((g.a_w + rb * c - rho * s, rb * s + rho * c), beta)
    }

    /// Flank-on-flank gap on the line of action, if both flanks exist there.
    fn flank_gap(&self, g: f64) -> Option<f64> {
        let rho1 = self.geo.t1a + g;
        let rho2 = self.geo.t1t2 - self.geo.t1a - g;
        let ok = |r: f64, i: usize| r >= self.rho_ff[i] - 1e-12 && r <= self.rho_t[i] + 1e-12;
        (ok(rho1, 0) && ok(rho2, 1)).then(|| self.relief1.at(rho1) + self.relief2.at(rho2))
    }

    /// Gap of the wheel's tip edge (corner, or the centre of its rounding) against the
    /// pinion flank: the edge moves on its circle about O2 until it meets the pinion flank
    /// (offset by the edge radius).
    fn wheel_corner_gap(&self, g: f64) -> Option<f64> {
        let (phi1, phi2) = self.angles(g);
        let wheel = |rho: f64, r: f64| self.wheel_offset(phi2, rho, r);
        let pinion = |rho: f64, r: f64| self.pinion_offset(phi1, rho, r);
        self.corner_gap(1, wheel, pinion)
    }

    /// Gap of the pinion's tip edge against the wheel flank: the wheel turns back until its
    /// flank (offset by the edge radius) passes through the edge.
    fn pinion_corner_gap(&self, g: f64) -> Option<f64> {
        let (phi1, phi2) = self.angles(g);
        let wheel = |rho: f64, r: f64| self.wheel_offset(phi2, rho, r);
        let pinion = |rho: f64, r: f64| self.pinion_offset(phi1, rho, r);
        self.corner_gap(0, pinion, wheel)
    }

    /// Gap of the tip edge of gear `edge` (0 pinion, 1 wheel; its profile offset by
    /// `edge_offset(ρ, r)`) against the other gear's flank (`flank_offset`): the wheel's turn
    /// about O2 (times r_b2) between the flank's point at the edge's radius about O2 and the
    /// edge, the pinion's point minus the wheel's in angle.
    fn corner_gap(
        &self,
        edge: usize,
        edge_offset: impl Fn(f64, f64) -> V2,
        flank_offset: impl Fn(f64, f64) -> V2,
    ) -> Option<f64> {
        let o2 = (self.geo.a_w, 0.0);
        let flank = 1 - edge;
        let rk = self.r_k[edge];
        let k = edge_offset(self.rho_t[edge], -rk);
        let r = dist(k, o2);
        let f = |rho: f64| dist(flank_offset(rho, rk), o2) - r;
        let rho = bisect(f, self.rho_ff[flank], self.rho_t[flank])?;
        let x = flank_offset(rho, rk);
        let (on_pinion, on_wheel) = if edge == 1 { (x, k) } else { (k, x) };
        let theta = wrap(
            angle_of((on_pinion.0 - o2.0, on_pinion.1)) - angle_of((on_wheel.0 - o2.0, on_wheel.1)),
        );
        Some(self.geo.r_b2 * theta)
    }

    /// The contact function δ(g) in m, None where the pair cannot touch.
    pub fn contact_function(&self, g: f64) -> Option<f64> {
        let mut best = self.flank_gap(g);
        if self.corner_contact {
            for c in [self.wheel_corner_gap(g), self.pinion_corner_gap(g)]
                .into_iter()
                .flatten()
            {
                best = Some(best.map_or(c, |b: f64| b.min(c)));
            }
        }
        best
    }

    /// δ tabulated with `cells` intervals over A..E (A and E are nodes, where δ has kinks),
    /// extended over the window where it stays below WINDOW_CAP (at most half a base pitch
    /// beyond A and E); without corner contact the window is A..E.
    pub fn tabulate(&self, cells: usize) -> RollTable {
        let geo = self.geo;
        // The kinks of δ: the starts of the reliefs and, with corner contact, A and E where
        // the tip corners take over from the flanks.
        let mut kinks = Vec::new();
        if self.relief1.amount != 0.0 {
            kinks.push(self.relief1.rho_start - geo.t1a);
        }
        if self.relief2.amount != 0.0 {
            kinks.push(geo.t1t2 - geo.t1a - self.relief2.rho_start);
        }
        if !self.corner_contact {
            let f = |g: f64| self.flank_gap(g).unwrap_or(NO_CONTACT);
            let dg = geo.g_alpha / cells as f64;
            let vals = (0..=cells).map(|i| f(i as f64 * dg)).collect();
            return RollTable::smooth_with_kinks(0.0, geo.g_alpha, vals, &kinks);
        }
        // A and E, and where the rounded tip edges (edge radius r_k) take over from the
        // flanks (A and E for sharp corners).
        kinks.extend([
            0.0,
            geo.g_alpha,
            self.rho_t[0] - geo.t1a,
            geo.t1t2 - geo.t1a - self.rho_t[1],
        ]);
        let dg = geo.g_alpha / cells as f64;
        let extra = (0.5 * geo.p_b / dg).ceil() as usize;
        let n = cells + 1 + 2 * extra;
        let lo = -(extra as f64) * dg;
        let vals: Vec<f64> = (0..n)
            .map(|i| {
                self.contact_function(lo + i as f64 * dg)
                    .unwrap_or(NO_CONTACT)
            })
            .collect();
        // Trim to the span where δ is within the cap, keeping one node beyond on each side.
        let first = vals.iter().position(|v| *v <= WINDOW_CAP).unwrap_or(0);
        let last = vals.iter().rposition(|v| *v <= WINDOW_CAP).unwrap_or(n - 1);
        let (i0, i1) = (first.saturating_sub(1), (last + 1).min(n - 1));
        RollTable::smooth_with_kinks(
            lo + i0 as f64 * dg,
            lo + i1 as f64 * dg,
            vals[i0..=i1].to_vec(),
            &kinks,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::geometry::GearPairInput;
    use crate::physics::relief::{ReliefShape, ReliefSpec, ReliefStart};

    fn reliefs(geo: &GearPairGeometry, amount: f64, shape: ReliefShape) -> (Relief, Relief) {
        let spec = ReliefSpec {
            amount,
            start: ReliefStart::Long,
            d_ca: 0.0,
            shape,
        };
        (
            Relief::resolve(&spec, geo, 1).unwrap(),
            Relief::resolve(&spec, geo, 2).unwrap(),
        )
    }

    #[test]
    fn ideal_profiles_touch_on_a_to_e_and_open_outside() {
        let geo = GearPairGeometry::new(&GearPairInput::locomotive()).unwrap();
        let (r1, r2) = reliefs(&geo, 0.0, ReliefShape::Linear);
        let c = ContactGeometry::new(&geo, r1, r2, true);
        for i in 0..=100 {
            let g = geo.g_alpha * i as f64 / 100.0;
            let d = c.contact_function(g).unwrap();
            assert!(d.abs() < 1e-12, "δ({g}) = {d}");
            // The corners are never closer than the flanks inside A..E.
            for cand in [c.wheel_corner_gap(g), c.pinion_corner_gap(g)]
                .into_iter()
                .flatten()
            {
                assert!(cand > -1e-12, "corner candidate {cand} at {g}");
            }
        }
        // Outside, the gap opens continuously and grows with the distance from A and E.
        let (mut prev_a, mut prev_e) = (0.0, 0.0);
        for k in 1..=40 {
            let s = k as f64 * 1e-4;
            let da = c.contact_function(-s).unwrap();
            let de = c.contact_function(geo.g_alpha + s).unwrap();
            assert!(da > prev_a && de > prev_e, "{s}: {da} {de}");
            (prev_a, prev_e) = (da, de);
        }
        assert!(
            prev_a < 100e-6 && prev_e < 100e-6,
            "4 mm beyond A/E: {prev_a} {prev_e}"
        );
    }

    #[test]
    fn relief_inside_a_to_e_is_the_sum_of_the_modifications() {
        let geo = GearPairGeometry::new(&GearPairInput::locomotive()).unwrap();
        for shape in [ReliefShape::Linear, ReliefShape::Parabolic] {
            let (r1, r2) = reliefs(&geo, 50e-6, shape);
            let c = ContactGeometry::new(&geo, r1, r2, true);
            let t = c.tabulate(8000);
            for i in 0..=200 {
                let g = geo.g_alpha * i as f64 / 200.0;
                let expect = r1.at(geo.t1a + g) + r2.at(geo.t1t2 - geo.t1a - g);
                let (d, _) = t.eval(g).unwrap();
                assert!(
                    (d - expect).abs() < 0.01e-6,
                    "{shape:?} g = {g}: {d} vs {expect}"
                );
            }
            // Continuous at A: the wheel corner carries the full wheel relief.
            let da = c.contact_function(-1e-7).unwrap();
            assert!((da - 50e-6).abs() < 0.05e-6, "δ just before A = {da}");
        }
    }

    #[test]
    fn rounded_tip_edges_open_the_gap_near_a_and_e_only() {
        let geo = GearPairGeometry::new(&GearPairInput::locomotive()).unwrap();
        let (r1, r2) = reliefs(&geo, 0.0, ReliefShape::Linear);
        let sharp = ContactGeometry::new(&geo, r1, r2, true);
        let round = ContactGeometry::with_edge_radii(&geo, r1, r2, true, [2e-3, 2e-3]);
        // The middle of the path is untouched, the ends of contact open up.
        for g in [10e-3, 31.8e-3, 50e-3] {
            assert!(
                (round.contact_function(g).unwrap() - sharp.contact_function(g).unwrap()).abs()
                    < 1e-12
            );
        }
        for g in [-1e-3, 0.0, geo.g_alpha, geo.g_alpha + 1e-3] {
            let (s, r) = (
                sharp.contact_function(g).unwrap(),
                round.contact_function(g).unwrap(),
            );
            assert!(r > s + 0.1e-6, "g = {g}: rounded {r} vs sharp {s}");
        }
        // Continuous where the flank hands over to the rounding (wheel near A, pinion near E).
        let g_wheel = geo.t1t2 - geo.t1a - round.rho_t[1];
        let g_pinion = round.rho_t[0] - geo.t1a;
        assert!(g_wheel > 0.0 && g_pinion < geo.g_alpha);
        for gt in [g_wheel, g_pinion] {
            let (a, b) = (
                round.contact_function(gt - 1e-7).unwrap(),
                round.contact_function(gt + 1e-7).unwrap(),
            );
            assert!(
                (a - b).abs() < 1e-9,
                "step {} at the tangent point {gt}",
                (a - b).abs()
            );
        }
    }

    #[test]
    fn table_interpolation_error_is_far_below_0_1_um() {
        let geo = GearPairGeometry::new(&GearPairInput::locomotive()).unwrap();
        let (r1, r2) = reliefs(&geo, 50e-6, ReliefShape::Linear);
        let c = ContactGeometry::new(&geo, r1, r2, true);
        let t = c.tabulate(8000);
        let dg = t.spacing();
        let mut worst: f64 = 0.0;
        for i in 0..t.values.len() - 1 {
            let g = t.g_lo + (i as f64 + 0.5) * dg;
            if let (Some(exact), Some((d, _))) = (c.contact_function(g), t.eval(g))
                && exact < 200e-6
            {
                worst = worst.max((exact - d).abs());
            }
        }
        assert!(worst < 0.01e-6, "worst interpolation error {worst}");
    }
}
