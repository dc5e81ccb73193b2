//! The non-linear (`wb_nonlinear`) pair law precomputed (docs/NUMERICS.md, "The non-linear
//! pair law precomputed"; docs/DECISIONS.md, "Issue 22").
//!
//! The law w f = p q(g) + (p/π)(A(g) − k ln p) (p = P/b, f = C_M C_R) has one shape for every
//! roll length. With c(g) = q + A/π, λ(g) = exp(π c/k), u = p/λ and V = −ln u it reads
//! V e^(−V) = z with z = w s(g), s(g) = (π f/k) exp(−π c(g)/k) (1/m), so that
//!
//!   P = b (π f/k) w R(z),   dP/dw = b (π f/k) R/(1 − R),   R = 1/V,
//!
//! R(z) = 1/V(z) being one function of one variable (V = −W₋₁(−z), the lower branch of
//! Lambert's W). Precomputed: s(g) as a C² spline on eight times the grid of the stiffness
//! tables (s falls by four orders of magnitude from the pitch point to A and E), and R(z)
//! as quintic Hermite cells (value, first and second derivative exact at the nodes, so C²
//! across them) on 8 cells per binade of z, the cell found from the bits of z (exponent and
//! three mantissa bits: no logarithm, no search). An evaluation is one spline cell for s, one
//! quintic and two divisions, instead of a Newton iteration with a logarithm per step.
//!
//! Below the compression `W_CONTINUED` (0.1 µm), where the law's derivatives grow without
//! bound (its stiffness falls to zero like 1/ln(1/w) as w → 0, which the step-size control
//! of the integrator resolves with many small steps at every contact entry and exit), R is
//! continued by its second-order Taylor polynomial there: the force is C² at `W_CONTINUED`
//! and its stiffness finite at w = 0; for w ≤ 0 the force is continued linearly with the
//! stiffness at w = 0 (the frozen-mode continuation). Where the table ends (z ≥ 2^−3,
//! compressions of metres) the caller solves the law.

use super::table::RollTable;
use std::f64::consts::PI;

/// Mantissa bits that index the cells of R within a binade of z (2³ = 8 cells per binade).
const CELL_BITS: u32 = 3;
/// Shift from the bits of z to its cell index (exponent and the top `CELL_BITS` mantissa
/// bits).
const SHIFT: u32 = 52 - CELL_BITS;
/// The mantissa bits below the cell index: the position inside the cell.
const MASK: u64 = (1 << SHIFT) - 1;
/// Binary exponent of the start of the table of R: z = 2^−80, far below where the law is
/// not continued (z = s(g) · 0.1 µm ≥ 5e-14 ≈ 2^−44 on the locomotive's path of contact;
/// beyond the table the continuation takes over, `force_with`).
pub const Z_LO_EXP: i32 = -80;
/// Binary exponent of the end of the table of R (z < 1/e always; 2^−3 is metres of
/// compression).
pub const Z_HI_EXP: i32 = -3;
/// Compression below which the force is the continuation of the law, not the law, m
/// (docs/DECISIONS.md, "Issue 22": where the law's unbounded derivatives cost steps).
pub const W_CONTINUED: f64 = 1e-7;
/// Cells of the table of s(g) per cell of the stiffness tables (s varies by four orders of
/// magnitude over A..E).
pub const S_REFINE: usize = 8;

/// The precomputed non-linear pair law (module doc).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NonlinearTable {
    /// s(g) (1/m) over A..E, as a C² spline.
    s: Option<RollTable>,
    /// ln s(g): beyond A and E, s continued as exp of its end cubic.
    ln_s: Option<RollTable>,
    /// π f/k, N/m²: p = (π f/k) w R.
    scale: f64,
    /// Per cell of z, R(z) = Σ a_n t^n with t ∈ [0, 1) the position in the cell.
    cells: Vec<[f64; 6]>,
    /// Cell index of z_lo (its bits shifted by `SHIFT`).
    base: u64,
    /// Start and end of the table in z.
    z_lo: f64,
    z_hi: f64,
}

/// V > 1 with V e^(−V) = z for 0 < z < 1/e (V = −W₋₁(−z)) by Newton's method on
/// V − ln V + ln z = 0 (convex and increasing: from above the root the iterates fall
/// monotonically onto it), and its first two derivatives d/dz.
fn v_of_z(z: f64) -> (f64, f64, f64) {
    let lz = z.ln();
    let mut v = -lz + (-lz).ln().max(0.0) + 1.0;
    for _ in 0..100 {
        let f = v - v.ln() + lz;
        let next = (v - f / (1.0 - 1.0 / v)).max(0.5 * (1.0 + v));
        let done = (next - v).abs() <= 1e-15 * v;
        v = next;
        if done {
            break;
        }
    }
    // z = V e^(−V): dz/dV = z (1 − V)/V.
    let d = z * (1.0 - v);
    let v1 = v / d;
    let d1 = (1.0 - v) - z * v1;
    let v2 = (v1 * d - v * d1) / (d * d);
    (v, v1, v2)
}

/// R = 1/V and its first two derivatives d/dz at z (0 < z < 1/e).
pub fn r_of_z(z: f64) -> (f64, f64, f64) {
    let (v, v1, v2) = v_of_z(z);
    let r = 1.0 / v;
    (r, -v1 * r * r, -v2 * r * r + 2.0 * v1 * v1 * r * r * r)
}

/// The quintic on t ∈ [0, 1] with values y, first derivatives d and second derivatives s
/// (per unit t) at both ends, as coefficients of t⁰ … t⁵.
fn quintic(y0: f64, d0: f64, s0: f64, y1: f64, d1: f64, s1: f64) -> [f64; 6] {
    let (a0, a1, a2) = (y0, d0, 0.5 * s0);
    let a = y1 - (a0 + a1 + a2);
    let b = d1 - (a1 + 2.0 * a2);
    let c = s1 - 2.0 * a2;
    [
        a0,
        a1,
        a2,
        10.0 * a - 4.0 * b + 0.5 * c,
        -15.0 * a + 7.0 * b - c,
        6.0 * a - 3.0 * b + 0.5 * c,
    ]
}

impl NonlinearTable {
    /// Precomputes the law of tooth compliance `qt` (m²/N) and Hertz constant `hertz_a`
    /// (1/Pa) over the roll length (tables on one grid), Hertz constant k (1/Pa) and
    /// stiffness factor C_M C_R: s(g) on `S_REFINE` times their grid from their values,
    /// ln s(g) from their node values (a linear combination: the same function as theirs),
    /// R(z) over 2^Z_LO_EXP ≤ z < 2^Z_HI_EXP.
    pub fn new(qt: &RollTable, hertz_a: &RollTable, k: f64, factor: f64) -> Self {
        let scale = PI * factor / k;
        let ln_s_of = |q: f64, a: f64| scale.ln() - (PI * q + a) / k;
        let ln_s: Vec<f64> = qt
            .values
            .iter()
            .zip(&hertz_a.values)
            .map(|(&q, &a)| ln_s_of(q, a))
            .collect();
        let n_s = (qt.values.len() - 1) * S_REFINE;
        let dg = (qt.g_hi - qt.g_lo) / n_s as f64;
        let s = (0..=n_s)
            .map(|i| {
                let g = qt.g_lo + i as f64 * dg;
                ln_s_of(qt.value_clamped(g), hertz_a.value_clamped(g)).exp()
            })
            .collect();
        let z_lo = 2f64.powi(Z_LO_EXP);
        let z_hi = 2f64.powi(Z_HI_EXP);
        let base = z_lo.to_bits() >> SHIFT;
        let n = ((z_hi.to_bits() >> SHIFT) - base) as usize;
        let node = |i: usize| f64::from_bits((base + i as u64) << SHIFT);
        let cells = (0..n)
            .map(|i| {
                let (z0, z1) = (node(i), node(i + 1));
                let h = z1 - z0;
                let (r0, d0, s0) = r_of_z(z0);
                let (r1, d1, s1) = r_of_z(z1);
                quintic(r0, d0 * h, s0 * h * h, r1, d1 * h, s1 * h * h)
            })
            .collect();
        Self {
            s: Some(RollTable::new_spline(qt.g_lo, qt.g_hi, s)),
            ln_s: Some(RollTable::new_spline(qt.g_lo, qt.g_hi, ln_s)),
            scale,
            cells,
            base,
            z_lo,
            z_hi,
        }
    }

    /// Whether the law is precomputed (a default, e.g. deserialized, table is not: the
    /// caller solves the law).
    pub fn is_ready(&self) -> bool {
        self.s.is_some()
    }

    /// The table of s(g) (1/m) over A..E; None when not precomputed.
    pub fn s_table(&self) -> Option<&RollTable> {
        self.s.as_ref()
    }

    /// s(g) (1/m) at roll length g (m): beyond A and E held at its end value, or with
    /// `extrapolate` continued smoothly (exp of the end cubic of ln s, as the solved law
    /// continues its tables); NaN when not precomputed.
    #[inline(always)]
    pub fn s_at(&self, g: f64, extrapolate: bool) -> f64 {
        match &self.s {
            Some(s) if extrapolate => self.s_of(s, g),
            Some(s) => s.value_clamped(g),
            None => f64::NAN,
        }
    }

    /// s(g) (1/m) from `s_table` (this table's `s_table`) at roll length g (m), continued
    /// beyond A and E as `s_at` with `extrapolate`.
    #[inline(always)]
    pub fn s_of(&self, s_table: &RollTable, g: f64) -> f64 {
        if g >= s_table.g_lo && g <= s_table.g_hi {
            // Inside the window: no clamping needed.
            s_table.value_at(g, true)
        } else {
            self.s_beyond(g)
        }
    }

    /// s beyond A and E (or NaN), continued.
    #[inline(never)]
    fn s_beyond(&self, g: f64) -> f64 {
        self.ln_s
            .as_ref()
            .map_or(f64::NAN, |t| t.value_at(g, true).exp())
    }

    /// The cell of z in the table of R and the position t ∈ [0, 1) in it (z_lo ≤ z < z_hi).
    #[inline(always)]
    fn r_cell(&self, z: f64) -> (&[f64; 6], f64) {
        let bits = z.to_bits();
        let a = &self.cells[((bits >> SHIFT) - self.base) as usize];
        // Through i64: one conversion instruction (that from u64 is several).
        (
            a,
            (bits & MASK) as i64 as f64 * (1.0 / (1u64 << SHIFT) as f64),
        )
    }

    /// Elastic force P (N) and tangent stiffness dP/dw (N/m) at compression w (m, any sign:
    /// continued for w < `W_CONTINUED`) for s = `s_at` (1/m) and face width b (m); `solve()`
    /// where the table ends (compressions of metres), the law solved.
    #[inline(always)]
    pub fn force_with(
        &self,
        s: f64,
        w: f64,
        b: f64,
        solve: impl FnOnce() -> (f64, f64),
    ) -> (f64, f64) {
        if w >= W_CONTINUED {
            let z = w * s;
            if z >= self.z_lo {
                if z >= self.z_hi {
                    return solve();
                }
                let (a, t) = self.r_cell(z);
                let r = a[0] + t * (a[1] + t * (a[2] + t * (a[3] + t * (a[4] + t * a[5]))));
                let c = self.scale * b;
                return (c * w * r, c * r / (1.0 - r));
            }
        }
        // Below W_CONTINUED, or s beyond the table's reach (far beyond A or E), or NaN.
        self.continued(s, w, b)
    }

    /// `force_with` below `W_CONTINUED`: R continued from z_c = s · W_CONTINUED by its
    /// Taylor polynomial of second order there (the table's quintic: C² at z_c), so that
    /// P = (π f/k) b w R is a cubic in w; for w ≤ 0 (and NaN) P = k₀ w with its stiffness
    /// k₀ at w = 0.
    #[inline(never)]
    fn continued(&self, s: f64, w: f64, b: f64) -> (f64, f64) {
        // Kept inside the table: for s far out of range the continuation starts elsewhere.
        let zc = (s * W_CONTINUED).clamp(self.z_lo, 0.5 * self.z_hi);
        if zc.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        let (a, t) = self.r_cell(zc);
        let bits = zc.to_bits() >> SHIFT;
        let h = f64::from_bits((bits + 1) << SHIFT) - f64::from_bits(bits << SHIFT);
        let r = a[0] + t * (a[1] + t * (a[2] + t * (a[3] + t * (a[4] + t * a[5]))));
        let r1 =
            (a[1] + t * (2.0 * a[2] + t * (3.0 * a[3] + t * (4.0 * a[4] + t * 5.0 * a[5])))) / h;
        let r2 = (2.0 * a[2] + t * (6.0 * a[3] + t * (12.0 * a[4] + t * 20.0 * a[5]))) / (h * h);
        let c = self.scale * b;
        if w > 0.0 {
            let z = w * s;
            let d = z - zc;
            let rr = r + d * (r1 + 0.5 * d * r2);
            let zr = z * (r1 + d * r2);
            (c * w * rr, c * (rr + zr))
        } else {
            let k0 = c * (r - zc * (r1 - 0.5 * zc * r2));
            (k0 * w, k0)
        }
    }

    /// `force_with` at roll length g (m), s continued as in `s_at`; None when not
    /// precomputed or where the table ends.
    #[inline(always)]
    pub fn force(&self, g: f64, w: f64, b: f64, extrapolate: bool) -> Option<(f64, f64)> {
        if !self.is_ready() {
            return None;
        }
        let mut beyond = false;
        let f = self.force_with(self.s_at(g, extrapolate), w, b, || {
            beyond = true;
            (f64::NAN, f64::NAN)
        });
        (!beyond).then_some(f)
    }
}

#[cfg(test)]
#[path = "pair_law_tests.rs"]
mod tests;
