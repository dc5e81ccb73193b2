//! Functions of the roll length tabulated on a uniform grid and interpolated by
//! shape-preserving cubic Hermite polynomials (docs/NUMERICS.md, "The method").
//!
//! The contact function and the pair stiffness tables are evaluated several times per
//! right-hand side, so the evaluation is the hot path of the integration: the cubic of every
//! cell is stored as four polynomial coefficients in one contiguous array, the cell is found
//! by one multiplication with the inverse node spacing and a truncating cast (the position is
//! known to be ≥ 0 there, so no `floor` and no search), and value and slope come from one
//! Horner scheme.

use serde::{Deserialize, Serialize};

/// A function of roll length tabulated on a uniform grid over [g_lo, g_hi] and interpolated
/// by shape-preserving cubic Hermite polynomials (PCHIP, Fritsch–Carlson slopes): continuous
/// in value and slope, no overshoot at kinks such as the start of a relief. A continuous
/// slope keeps the mesh force smooth between nodes, which the step-size control needs (with
/// linear interpolation every node crossing is a kink in the force). Undefined (None)
/// outside the window.
///
/// Serialized as (g_lo, g_hi, values); slopes and cell coefficients are recomputed.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(from = "TableData", into = "TableData")]
pub struct RollTable {
    /// Start of the window, m (roll length from A).
    pub g_lo: f64,
    /// End of the window, m.
    pub g_hi: f64,
    /// Values at the grid nodes.
    pub values: Vec<f64>,
    /// Slopes d/dg at the grid nodes.
    pub slopes: Vec<f64>,
    /// Per cell i, the cubic v = c0 + c1 t + c2 t² + c3 t³ in the cell coordinate t ∈ [0, 1]
    /// (in a cell with a kink: the piece left of the kink).
    coeffs: Vec<[f64; 4]>,
    /// 1 / node spacing, 1/m.
    inv_dg: f64,
    /// Slope discontinuities inside cells, sorted by roll length.
    kinks: Vec<Kink>,
    /// The roll lengths asked for as kinks (serialized; the kinks are rebuilt from them).
    kink_hints: Vec<f64>,
    /// Node slopes of the not-a-knot cubic spline of each smooth piece (C² between kinks)
    /// instead of the shape-preserving PCHIP slopes.
    spline: bool,
    /// Lower bounds of the table over runs of 2^k blocks of `bounds::BLOCK_CELLS` cells, by
    /// level k (`lower_bound`).
    block_min: Vec<Vec<f64>>,
}

/// The bounds of one smooth piece of a table (`RollTable::piece_view`): below `lo_cell`
/// (inclusive) the cubic `lo_poly` continued, from `hi_cell` on the cubic `hi_poly`
/// continued, in between the cells' own cubics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PieceView {
    lo_cell: isize,
    lo_poly: [f64; 4],
    hi_cell: usize,
    hi_poly: [f64; 4],
}

/// A slope discontinuity of a table (the start of a tip relief, a tip corner taking over):
/// inside `cell` the function is the continuation of the cubic of the cell to its left for
/// t < t, and of the cubic of the cell to its right from t on.
#[derive(Clone, Debug, PartialEq)]
struct Kink {
    /// Roll length of the kink, m.
    g: f64,
    /// Cell holding it.
    cell: usize,
    /// Its cell coordinate, 0 ≤ t ≤ 1.
    t: f64,
    /// The right piece's cubic in the coordinate of `cell`.
    right: [f64; 4],
}

#[derive(Clone, Serialize, Deserialize)]
struct TableData {
    g_lo: f64,
    g_hi: f64,
    values: Vec<f64>,
    kinks: Vec<f64>,
    spline: bool,
}

impl From<TableData> for RollTable {
    fn from(d: TableData) -> Self {
        RollTable::build(d.g_lo, d.g_hi, d.values, &d.kinks, d.spline)
    }
}

impl From<RollTable> for TableData {
    fn from(t: RollTable) -> Self {
        TableData {
            g_lo: t.g_lo,
            g_hi: t.g_hi,
            values: t.values,
            kinks: t.kink_hints,
            spline: t.spline,
        }
    }
}

/// The cell of cell coordinate x among `cells` cells: ⌊x⌋ limited to 0 … cells − 1 (0 for
/// NaN). Through i64, whose conversion is one instruction on x86-64 (that to usize is not).
#[inline(always)]
fn cell_index(x: f64, cells: usize) -> usize {
    (x as i64).clamp(0, cells as i64 - 1) as usize
}

/// The cubic c(t) re-expanded as c(t + s).
fn shifted(c: &[f64; 4], s: f64) -> [f64; 4] {
    [
        c[0] + s * (c[1] + s * (c[2] + s * c[3])),
        c[1] + s * (2.0 * c[2] + 3.0 * s * c[3]),
        c[2] + 3.0 * s * c[3],
        c[3],
    ]
}

#[inline]
fn horner(c: &[f64; 4], t: f64) -> f64 {
    c[0] + t * (c[1] + t * (c[2] + t * c[3]))
}

#[inline]
fn horner_slope(c: &[f64; 4], t: f64) -> f64 {
    c[1] + t * (2.0 * c[2] + t * (3.0 * c[3]))
}

/// One-sided three-point slope at an end node from the secants d0 (adjacent) and d1 (next),
/// limited to keep the end cell monotone.
fn end_slope(d0: f64, d1: f64) -> f64 {
    let m = 1.5 * d0 - 0.5 * d1;
    if m * d0 <= 0.0 {
        0.0
    } else if d0 * d1 <= 0.0 && m.abs() > 3.0 * d0.abs() {
        3.0 * d0
    } else {
        m
    }
}

impl RollTable {
    /// A table of node values over [g_lo, g_hi] (at least two).
    pub fn new(g_lo: f64, g_hi: f64, values: Vec<f64>) -> Self {
        Self::with_kinks(g_lo, g_hi, values, &[])
    }

    /// A table of node values over [g_lo, g_hi] whose function has slope discontinuities
    /// (kinks) near the roll lengths `kinks`: each kink cell is split into the
    /// continuations of its two neighbour cells, which meet at the kink, and the slopes at
    /// the kink cell's nodes are one-sided, so that the function is represented with its
    /// kink instead of being rounded over a cell. A hint without a kink there still bounds
    /// two pieces (at the hint); one too close to an end or to another hint (three cells) is
    /// ignored.
    pub fn with_kinks(g_lo: f64, g_hi: f64, values: Vec<f64>, kinks: &[f64]) -> Self {
        Self::build(g_lo, g_hi, values, kinks, false)
    }

    /// As `with_kinks`, but each smooth piece between the kinks is interpolated by its
    /// not-a-knot cubic spline (C², exact for linear and quadratic pieces) instead of PCHIP:
    /// for functions that are smooth between their kinks, such as the contact function,
    /// whose second derivative a high-order integrator sees.
    pub fn smooth_with_kinks(g_lo: f64, g_hi: f64, values: Vec<f64>, kinks: &[f64]) -> Self {
        Self::build(g_lo, g_hi, values, kinks, true)
    }

    /// A C² table (not-a-knot cubic spline) of smooth node values, without kinks.
    pub fn new_spline(g_lo: f64, g_hi: f64, values: Vec<f64>) -> Self {
        Self::build(g_lo, g_hi, values, &[], true)
    }

    fn build(g_lo: f64, g_hi: f64, values: Vec<f64>, kinks: &[f64], spline: bool) -> Self {
        let n = values.len();
        assert!(n >= 2, "a roll table needs two nodes");
        let h = (g_hi - g_lo) / (n - 1) as f64;
        let d: Vec<f64> = values.windows(2).map(|w| (w[1] - w[0]) / h).collect();
        // Kink cells: at least three cells from the ends and from each other.
        let mut cells: Vec<(usize, f64)> = kinks
            .iter()
            .filter(|g| g.is_finite())
            .map(|&g| (((g - g_lo) / h).floor(), g))
            .filter(|&(x, _)| x >= 3.0 && x + 4.0 <= (n - 1) as f64)
            .map(|(x, g)| (x as usize, g))
            .collect();
        cells.sort_unstable_by_key(|a| a.0);
        let mut kept: Vec<(usize, f64)> = Vec::new();
        for c in cells {
            if kept.last().is_none_or(|l| c.0 >= l.0 + 4) {
                kept.push(c);
            }
        }
        let mut slopes = vec![0.0; n];
        for i in 1..n - 1 {
            // Harmonic mean of the secants where they agree in sign, else a flat node.
            slopes[i] = if d[i - 1] * d[i] > 0.0 {
                2.0 / (1.0 / d[i - 1] + 1.0 / d[i])
            } else {
                0.0
            };
        }
        // One-sided three-point ends, limited to keep the end cells monotone.
        if n == 2 {
            slopes = vec![d[0], d[0]];
        } else {
            slopes[0] = end_slope(d[0], d[1]);
            slopes[n - 1] = end_slope(d[n - 2], d[n - 3]);
        }
        // The nodes of a kink cell take their slopes from their own side only.
        for &(c, _) in &kept {
            slopes[c] = end_slope(d[c - 1], d[c - 2]);
            slopes[c + 1] = end_slope(d[c + 1], d[c + 2]);
        }
        if spline {
            // Node ranges of the smooth pieces: a kink cell c ends one at node c and starts
            // the next at node c + 1.
            let mut start = 0;
            for end in kept.iter().map(|k| k.0).chain(std::iter::once(n - 1)) {
                if end >= start + 3 {
                    let m = spline_slopes(&values[start..=end], h);
                    slopes[start..=end].copy_from_slice(&m);
                }
                start = end + 1;
            }
        }
        // Hermite basis in monomial form: c0 = y0, c1 = m0, c2 = 3Δ − 2m0 − m1,
        // c3 = −2Δ + m0 + m1 with Δ = y1 − y0 and m = slope · h.
        let mut coeffs: Vec<[f64; 4]> = (0..n - 1)
            .map(|i| {
                let (y0, y1) = (values[i], values[i + 1]);
                let (m0, m1) = (slopes[i] * h, slopes[i + 1] * h);
                let dy = y1 - y0;
                [y0, m0, 3.0 * dy - 2.0 * m0 - m1, -2.0 * dy + m0 + m1]
            })
            .collect();
        let mut ks = Vec::new();
        for &(c, hint) in &kept {
            let left = shifted(&coeffs[c - 1], 1.0);
            let right = shifted(&coeffs[c + 1], -1.0);
            let gap = |t: f64| horner(&left, t) - horner(&right, t);
            let (mut a, mut b) = (0.0, 1.0);
            let (fa, fb) = (gap(a), gap(b));
            let t = if fa != 0.0 && fa * fb <= 0.0 {
                // The two sides meet inside the cell: the kink.
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if gap(m) * fa > 0.0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                0.5 * (a + b)
            } else {
                // No kink to find (a smooth function, or sides that touch): the piece
                // boundary stays at the hint, where the sides agree to within the
                // interpolation error.
                ((hint - g_lo) / h - c as f64).clamp(0.0, 1.0)
            };
            coeffs[c] = left;
            ks.push(Kink {
                g: g_lo + (c as f64 + t) * h,
                cell: c,
                t,
                right,
            });
        }
        let block_min = bounds::block_minima(&coeffs, &ks);
        Self {
            g_lo,
            g_hi,
            values,
            slopes,
            coeffs,
            inv_dg: 1.0 / h,
            block_min,
            kinks: ks,
            kink_hints: kinks.to_vec(),
            spline,
        }
    }

    /// Roll lengths of the kinks in use, sorted, m.
    pub fn kinks(&self) -> impl Iterator<Item = f64> + '_ {
        self.kinks.iter().map(|k| k.g)
    }

    /// The cells and cubics that bound piece p, for repeated evaluation on that piece
    /// (`eval_view`; the same values as `eval_in_piece`).
    pub fn piece_view(&self, piece: u8) -> PieceView {
        let p = piece as usize;
        let mut v = PieceView {
            lo_cell: -1,
            lo_poly: [0.0; 4],
            hi_cell: usize::MAX,
            hi_poly: [0.0; 4],
        };
        if let Some(k) = p.checked_sub(1).and_then(|l| self.kinks.get(l)) {
            v.lo_cell = k.cell as isize;
            v.lo_poly = k.right;
        }
        if let Some(k) = self.kinks.get(p) {
            v.hi_cell = k.cell;
            v.hi_poly = self.coeffs[k.cell];
        }
        v
    }

    /// Value and slope at g (clamped into the window) on the piece of `view`, as
    /// `eval_in_piece`.
    #[inline(always)]
    pub fn eval_view(&self, view: &PieceView, g: f64) -> (f64, f64) {
        let x = (g.clamp(self.g_lo, self.g_hi) - self.g_lo) * self.inv_dg;
        let i = cell_index(x, self.coeffs.len());
        let (c, t) = if (i as isize) <= view.lo_cell {
            (&view.lo_poly, x - view.lo_cell as f64)
        } else if i >= view.hi_cell {
            (&view.hi_poly, x - view.hi_cell as f64)
        } else {
            (&self.coeffs[i], x - i as f64)
        };
        (horner(c, t), horner_slope(c, t) * self.inv_dg)
    }

    /// Roll lengths (m) between which piece p lies (±∞ beyond the first and last kink).
    #[inline]
    pub fn piece_bounds(&self, p: u8) -> (f64, f64) {
        let p = p as usize;
        let lo = p
            .checked_sub(1)
            .and_then(|l| self.kinks.get(l))
            .map_or(f64::NEG_INFINITY, |k| k.g);
        let hi = self.kinks.get(p).map_or(f64::INFINITY, |k| k.g);
        (lo, hi)
    }

    /// The piece of g: the number of kinks at or below it (0 ..= number of kinks). Between
    /// two kinks the table is one smooth function.
    #[inline]
    pub fn piece(&self, g: f64) -> u8 {
        self.kinks.iter().take_while(|k| g >= k.g).count() as u8
    }

    /// Value and slope at g (clamped into the window) on the smooth function of `piece`,
    /// continued beyond the piece's kinks (used while a contact mode is frozen over a step).
    #[inline(always)]
    pub fn eval_in_piece(&self, g: f64, piece: u8) -> (f64, f64) {
        if g.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        let x = (g.clamp(self.g_lo, self.g_hi) - self.g_lo) * self.inv_dg;
        let i = cell_index(x, self.coeffs.len());
        let p = piece as usize;
        let (c, t) = match (
            p.checked_sub(1).and_then(|l| self.kinks.get(l)),
            self.kinks.get(p),
        ) {
            (Some(k), _) if i <= k.cell => (&k.right, x - k.cell as f64),
            (_, Some(k)) if i >= k.cell => (&self.coeffs[k.cell], x - k.cell as f64),
            _ => (&self.coeffs[i], x - i as f64),
        };
        (horner(c, t), horner_slope(c, t) * self.inv_dg)
    }

    /// Tabulates f on n ≥ 2 nodes over [g_lo, g_hi].
    pub fn from_fn(g_lo: f64, g_hi: f64, n: usize, f: impl Fn(f64) -> f64) -> Self {
        let n = n.max(2);
        let dg = (g_hi - g_lo) / (n - 1) as f64;
        Self::new(
            g_lo,
            g_hi,
            (0..n).map(|i| f(g_lo + i as f64 * dg)).collect(),
        )
    }

    /// Cell and cell coordinate of g inside the window (g_lo ≤ g ≤ g_hi).
    #[inline(always)]
    fn cell(&self, g: f64) -> (&[f64; 4], f64) {
        let x = (g - self.g_lo) * self.inv_dg;
        // x ≥ 0 here: the cast truncates (= floor), without a libm call.
        let i = cell_index(x, self.coeffs.len());
        let t = x - i as f64;
        if self.kinks.is_empty() {
            return (&self.coeffs[i], t);
        }
        for k in &self.kinks {
            if k.cell == i {
                if t >= k.t {
                    return (&k.right, t);
                }
                break;
            }
        }
        (&self.coeffs[i], t)
    }

    /// The kink inside cell i, if any (roll length, m).
    pub fn kink_in_cell(&self, i: usize) -> Option<f64> {
        self.kinks.iter().find(|k| k.cell == i).map(|k| k.g)
    }

    #[inline]
    fn horner(&self, g: f64) -> (f64, f64) {
        let (c, t) = self.cell(g);
        let v = c[0] + t * (c[1] + t * (c[2] + t * c[3]));
        let dv = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3]));
        (v, dv * self.inv_dg)
    }

    /// Value and slope d/dg at g, or None outside the window.
    #[inline]
    pub fn eval(&self, g: f64) -> Option<(f64, f64)> {
        if !(g >= self.g_lo && g <= self.g_hi) {
            return None;
        }
        Some(self.horner(g))
    }

    /// Value at g, or None outside the window.
    #[inline]
    pub fn value(&self, g: f64) -> Option<f64> {
        if !(g >= self.g_lo && g <= self.g_hi) {
            return None;
        }
        let (c, t) = self.cell(g);
        Some(c[0] + t * (c[1] + t * (c[2] + t * c[3])))
    }

    /// Value and slope at g clamped into the window (the nearest end outside it). A NaN
    /// roll length gives NaN (a diverged state is then caught by the integrator).
    #[inline]
    pub fn eval_clamped(&self, g: f64) -> (f64, f64) {
        if g.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        self.horner(g.clamp(self.g_lo, self.g_hi))
    }

    /// Value at g clamped into the window; NaN for a NaN roll length.
    #[inline(always)]
    pub fn value_clamped(&self, g: f64) -> f64 {
        if g.is_nan() {
            return f64::NAN;
        }
        let (c, t) = self.cell(g.clamp(self.g_lo, self.g_hi));
        c[0] + t * (c[1] + t * (c[2] + t * c[3]))
    }

    /// Value at g: with `extrapolate`, the cubic of the nearest cell continued beyond the
    /// window (smooth across its ends); otherwise as `value_clamped`.
    #[inline(always)]
    pub fn value_at(&self, g: f64, extrapolate: bool) -> f64 {
        if !extrapolate {
            return self.value_clamped(g);
        }
        let x = (g - self.g_lo) * self.inv_dg;
        let i = cell_index(x, self.coeffs.len());
        let t = x - i as f64;
        let c = if self.kinks.is_empty() {
            &self.coeffs[i]
        } else {
            self.cell(g.clamp(self.g_lo, self.g_hi)).0
        };
        horner(c, t)
    }

    /// Node spacing, m.
    pub fn spacing(&self) -> f64 {
        (self.g_hi - self.g_lo) / (self.values.len() - 1) as f64
    }
}

/// The least-squares fit by a polynomial of the given degree (Chebyshev basis over the span)
/// of equally spaced values, evaluated at the same nodes: removes the quadrature noise of
/// tabulated smooth functions (the Weber–Banaschek stiffness has a relative noise of about
/// 1e-7 from node to node, which the step-size control of a high-order method sees as
/// roughness), docs/NUMERICS.md, "The method".
pub fn least_squares_smooth(values: &[f64], degree: usize) -> Vec<f64> {
    use nalgebra::{DMatrix, DVector};
    let n = values.len();
    if n <= degree + 1 {
        return values.to_vec();
    }
    let x = |i: usize| (-1.0 + 2.0 * i as f64 / (n - 1) as f64).clamp(-1.0, 1.0);
    let a = DMatrix::from_fn(n, degree + 1, |i, k| (k as f64 * x(i).acos()).cos());
    let b = DVector::from_column_slice(values);
    match a.clone().svd(true, true).solve(&b, 1e-14) {
        Ok(c) => {
            let fit: Vec<f64> = (a * c).iter().copied().collect();
            if fit.iter().all(|v| v.is_finite()) {
                fit
            } else {
                values.to_vec()
            }
        }
        Err(_) => values.to_vec(),
    }
}

/// Node slopes m of the not-a-knot cubic spline through equally spaced values y (spacing h):
/// m_{i−1} + 4 m_i + m_{i+1} = 3 (y_{i+1} − y_{i−1}) / h inside, and at the ends the third
/// derivative continuous across the second node (m_0 + 2 m_1 = (5 d_0 + d_1) / 2 with the
/// secants d), solved as a tridiagonal system.
fn spline_slopes(y: &[f64], h: f64) -> Vec<f64> {
    let n = y.len();
    let d: Vec<f64> = y.windows(2).map(|w| (w[1] - w[0]) / h).collect();
    let (mut a, mut b, mut c, mut r) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    b[0] = 1.0;
    c[0] = 2.0;
    r[0] = 0.5 * (5.0 * d[0] + d[1]);
    for i in 1..n - 1 {
        a[i] = 1.0;
        b[i] = 4.0;
        c[i] = 1.0;
        r[i] = 3.0 * (d[i - 1] + d[i]);
    }
    a[n - 1] = 2.0;
    b[n - 1] = 1.0;
    r[n - 1] = 0.5 * (5.0 * d[n - 2] + d[n - 3]);
    for i in 1..n {
        let w = a[i] / b[i - 1];
        b[i] -= w * c[i - 1];
        r[i] -= w * r[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = r[n - 1] / b[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (r[i] - c[i] * m[i + 1]) / b[i];
    }
    m
}

/// Three-point Gauss–Legendre integral of f over [a, b].
pub fn gauss3(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
    let x = r * (0.6f64).sqrt();
    r * (5.0 * f(m - x) + 8.0 * f(m) + 5.0 * f(m + x)) / 9.0
}

#[cfg(test)]
mod tests;

mod bounds;
