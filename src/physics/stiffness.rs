//! Single tooth pair stiffness. Here: the ISO 6336-1 single stiffness c' used by the
//! `constant` model (docs/MODEL.md, "Single tooth pair stiffness") and the rim/web factor C_R.

use super::geometry::GearPairGeometry;
use super::pair_law::NonlinearTable;
use super::table::RollTable;
use serde::{Deserialize, Serialize};

/// One N/(mm·µm) in N/m² (stiffness per face width).
pub const N_PER_MM_UM: f64 = 1e9;

/// ISO 6336-1 theoretical single stiffness c_th' = 1/q' of solid spur gears, N/m².
/// q' in mm·µm/N from the tooth numbers (z_n = z for spur gears) and profile shifts.
pub fn iso_theoretical_single_stiffness(z1: f64, z2: f64, x1: f64, x2: f64) -> f64 {
    let q = 0.04723 + 0.15551 / z1 + 0.25791 / z2
        - 0.00635 * x1
        - 0.11654 * x1 / z1
        - 0.00193 * x2
        - 0.24188 * x2 / z2
        + 0.00529 * x1 * x1
        + 0.00182 * x2 * x2;
    N_PER_MM_UM / q
}

/// ISO 6336-1 basic rack factor C_B = [1 + 0.5 (1.2 − h_fP/m_n)] [1 − 0.02 (20° − α_n)].
pub fn iso_basic_rack_factor(h_fp_over_mn: f64, alpha_n_rad: f64) -> f64 {
    (1.0 + 0.5 * (1.2 - h_fp_over_mn)) * (1.0 - 0.02 * (20.0 - alpha_n_rad.to_degrees()))
}

/// ISO 6336-1 gear blank factor C_R = 1 + ln(b_s/b) / (5 exp(s_R/(5 m_n))) for a wheel with
/// web thickness b_s and rim thickness s_R; 1 for a solid gear (b_s or s_R equal to 0).
pub fn iso_rim_factor(b_s: f64, s_r: f64, b: f64, m_n: f64) -> f64 {
    if b_s <= 0.0 || s_r <= 0.0 {
        return 1.0;
    }
    // ISO limits the formula to 0.2 ≤ b_s/b ≤ 1.2 and s_R/m_n ≥ 1.
    let ratio = (b_s / b).clamp(0.2, 1.2);
    let srm = (s_r / m_n).max(1.0);
    1.0 + ratio.ln() / (5.0 * (srm / 5.0).exp())
}

/// ISO 6336-1 single stiffness c' = c_th' C_M C_R C_B with C_M = 0.8, N/m².
pub fn iso_single_stiffness(geo: &GearPairGeometry, b_s: f64, s_r: f64) -> f64 {
    let i = &geo.input;
    let c_th = iso_theoretical_single_stiffness(i.z1 as f64, i.z2 as f64, i.x1, i.x2);
    c_th * 0.8 * iso_rim_factor(b_s, s_r, i.b, i.m_n) * iso_basic_rack_factor(i.h_fp, i.alpha_n)
}

/// The force law of one tooth pair as a function of roll length g and compression w.
/// In corner contact (g outside A..E) the stiffness at the nearest end of the path is used.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum PairLaw {
    /// P = c(g) b w with c per face width (N/m²) tabulated over A..E.
    Linear {
        /// Single-pair stiffness per face width, N/m².
        c: RollTable,
    },
    /// w = (p q_t(g) + (p/π)(A(g) − k ln p)) / f with p = P/b: tooth compliance q_t linear,
    /// Hertzian flattening kept non-linear (progressive), f = C_M C_R.
    Nonlinear {
        /// Linear tooth compliance q_t1 + q_t2 per face width, m²/N.
        qt: RollTable,
        /// Hertz constant A(g), 1/Pa.
        hertz_a: RollTable,
        /// Hertz constant k = Σ (1 − ν²)/E, 1/Pa.
        k: f64,
        /// Stiffness factor C_M C_R.
        factor: f64,
        /// The law precomputed from the fields above (`pair_law.rs`), which `force_at` and
        /// `force_continued_at` evaluate; not serialized (a deserialized law is solved).
        #[serde(skip)]
        table: Box<NonlinearTable>,
    },
}

impl PairLaw {
    /// Elastic force P (N) and tangent stiffness dP/dw (N/m) at roll length g (m) for
    /// compression w > 0 (m) and face width b (m).
    #[inline]
    pub fn force(&self, g: f64, w: f64, b: f64) -> (f64, f64) {
        self.force_at(g, w, b, false)
    }

    /// As `force`; with `extrapolate` the tables are continued beyond A and E by the
    /// polynomials of their end cells instead of being held at their end values (a pair on
    /// a piece of the contact function inside A..E, frozen over a step that takes it a little
    /// beyond: the force stays smooth).
    #[inline]
    pub fn force_at(&self, g: f64, w: f64, b: f64, extrapolate: bool) -> (f64, f64) {
        match self {
            PairLaw::Linear { c } => {
                let k = c.value_at(g, extrapolate) * b;
                (k * w, k)
            }
            PairLaw::Nonlinear { .. } => self.nonlinear_force_at(g, w, b, extrapolate),
        }
    }

    /// `force_at` of the non-linear law: precomputed, or solved where it is not (out of
    /// line, as the Newton iteration was: the callers of the linear laws stay small).
    #[inline(never)]
    fn nonlinear_force_at(&self, g: f64, w: f64, b: f64, extrapolate: bool) -> (f64, f64) {
        match self {
            PairLaw::Nonlinear { table, .. } if table.is_ready() => {
                let solve = || self.solved_force_at(g, w, b, extrapolate);
                table.force_with(table.s_at(g, extrapolate), w, b, solve)
            }
            _ => self.solved_force_at(g, w, b, extrapolate),
        }
    }

    /// The non-linear pair law of the stiffness model.
    pub fn nonlinear(qt: RollTable, hertz_a: RollTable, k: f64, factor: f64) -> Self {
        let table = Box::new(NonlinearTable::new(&qt, &hertz_a, k, factor));
        PairLaw::Nonlinear {
            qt,
            hertz_a,
            k,
            factor,
            table,
        }
    }

    /// As `force_at` for w > 0, the non-linear law solved (Newton's method) instead of
    /// precomputed: the reference that docs/NUMERICS.md measures the precomputed law against,
    /// and the law where its table ends.
    pub fn solved_force_at(&self, g: f64, w: f64, b: f64, extrapolate: bool) -> (f64, f64) {
        match self {
            PairLaw::Linear { .. } => self.force_at(g, w, b, extrapolate),
            PairLaw::Nonlinear {
                qt,
                hertz_a,
                k,
                factor,
                ..
            } => nonlinear_force(
                qt.value_at(g, extrapolate),
                hertz_a.value_at(g, extrapolate),
                *k,
                *factor,
                w,
                b,
            ),
        }
    }
}

/// P and dP/dw of the non-linear law for tooth compliance q and Hertz constant a at the
/// pair's roll length (out of line: the Newton iteration is not inlined into the right-hand
/// side of the linear laws).
#[inline(never)]
fn nonlinear_force(q: f64, a: f64, k: f64, factor: f64, w: f64, b: f64) -> (f64, f64) {
    let (p, dwdp) = solve_nonlinear(w * factor, q, a, k);
    (p * b, b * factor / dwdp)
}

impl PairLaw {
    /// As `force` for w > 0; for w ≤ 0 the continuation of the contact branch (P = k₀ w with
    /// the tangent stiffness k₀ at w → 0+; for the precomputed non-linear law its own, docs
    /// of `pair_law.rs`), used while a contact mode is frozen over a step.
    #[inline]
    pub fn force_continued(&self, g: f64, w: f64, b: f64) -> (f64, f64) {
        self.force_continued_at(g, w, b, false)
    }

    /// `force_continued` with the tables continued beyond A and E as in `force_at`.
    #[inline]
    pub fn force_continued_at(&self, g: f64, w: f64, b: f64, extrapolate: bool) -> (f64, f64) {
        match self {
            // The linear law is its own continuation.
            PairLaw::Linear { .. } => self.force_at(g, w, b, extrapolate),
            // The precomputed law carries its own continuation.
            PairLaw::Nonlinear { table, .. } if table.is_ready() => {
                self.force_at(g, w, b, extrapolate)
            }
            _ if w > 0.0 => self.force_at(g, w, b, extrapolate),
            _ => {
                let (_, k0) = self.force_at(g, 1e-12, b, extrapolate);
                (k0 * w, k0)
            }
        }
    }
}

/// Solves w = p q + (p/π)(A − k ln p) for the specific load p > 0 (N/m) by Newton's method;
/// the right side is increasing and concave in p, so the iteration converges monotonically
/// once below the root. Returns p and dw/dp (m²/N) there.
fn solve_nonlinear(w: f64, q: f64, a: f64, k: f64) -> (f64, f64) {
    use std::f64::consts::PI;
    let wp = |p: f64| p * q + p / PI * (a - k * p.ln());
    let dw = |p: f64| q + (a - k - k * p.ln()) / PI;
    // Start below the root: the secant compliance at 1e8 N/m is the smallest in use.
    let mut p = w / (q + (a - k * 1e8f64.ln()).max(0.0) / PI).max(q);
    for _ in 0..60 {
        let f = wp(p) - w;
        let d = dw(p);
        let next = p - f / d;
        let next = if next > 0.0 { next } else { 0.5 * p };
        if (next - p).abs() <= 1e-14 * p {
            p = next;
            break;
        }
        p = next;
    }
    (p, dw(p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::geometry::GearPairInput;

    #[test]
    fn locomotive_iso_single_stiffness() {
        // q' = 0.04723 + 0.15551/53 + 0.25791/65 = 0.0541320 mm·µm/N → c_th' = 18.4735;
        // C_B = 1 + 0.5 (1.2 − 1.25) = 0.975 → c' = 18.4735 · 0.8 · 0.975 = 14.4093 N/(mm·µm).
        let g = GearPairGeometry::new(&GearPairInput::locomotive()).unwrap();
        let c = iso_single_stiffness(&g, 0.0, 0.0) / N_PER_MM_UM;
        assert!((c - 14.4093).abs() < 2e-3, "c' = {c}");
    }

    #[test]
    fn shifted_pair_and_rim_factor() {
        // z = 17/40, x = 0.4/−0.1: q' = 0.04723 + 0.0091476 + 0.0064478 − 0.00254 − 0.0027421
        // + 0.000193 + 0.0006047 + 0.0008464 + 0.0000182 = 0.0592056 → c_th' = 16.8903.
        let c = iso_theoretical_single_stiffness(17.0, 40.0, 0.4, -0.1) / N_PER_MM_UM;
        assert!((c - 16.8903).abs() < 2e-3, "c_th' = {c}");
        assert_eq!(iso_rim_factor(0.0, 0.0, 0.15, 0.012), 1.0);
        // b_s/b = 0.5, s_R = 3 m_n: C_R = 1 + ln 0.5 / (5 e^0.6) = 0.92392.
        let cr = iso_rim_factor(0.075, 0.036, 0.15, 0.012);
        assert!((cr - 0.92392).abs() < 1e-4, "C_R = {cr}");
    }

    #[test]
    fn nonlinear_pair_law_inverts_its_deflection_formula() {
        use std::f64::consts::PI;
        let (q, a, k) = (4.0e-11, 1.2e-10, 8.8e-12);
        for p in [1e2, 1e4, 3e5, 1e6, 5e6] {
            let w = p * q + p / PI * (a - k * f64::ln(p));
            let (p2, d) = solve_nonlinear(w, q, a, k);
            assert!((p2 / p - 1.0).abs() < 1e-12, "{p} -> {p2}");
            // Progressive: the tangent compliance falls with load.
            assert!(d > 0.0);
        }
        let (_, d_low) = solve_nonlinear(1e-7, q, a, k);
        let (_, d_high) = solve_nonlinear(5e-5, q, a, k);
        assert!(d_low > d_high);
    }
}
