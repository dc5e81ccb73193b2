//! Lower bounds of a table over a roll-length interval without evaluating it: per block of
//! `BLOCK_CELLS` cells, the least value any of its cubics takes on its cell (both sides of a
//! kink), and the minima over runs of 2^k blocks (a sparse table: any run of blocks is
//! covered by two of them, so a bound costs two lookups whatever the interval's length). The end-of-step contact scan (`Mesh::switch_suspects`) uses them to clear, without
//! a table evaluation, a pair whose contact function stays above the travel error over the
//! whole step.

use super::super::roots::quadratic_roots;
use super::{Kink, RollTable};

/// Cells per block of `RollTable::lower_bound`.
pub(super) const BLOCK_CELLS: usize = 16;

/// The least value of the cubic c0 + c1 t + c2 t² + c3 t³ over t ∈ [0, 1]: at an end or at
/// an interior root of its derivative.
fn cubic_min(c: &[f64; 4]) -> f64 {
    let p = |t: f64| c[0] + t * (c[1] + t * (c[2] + t * c[3]));
    let mut m = p(0.0).min(p(1.0));
    // p'(t) = 3 c3 t² + 2 c2 t + c1.
    let (a, b, k) = (3.0 * c[3], 2.0 * c[2], c[1]);
    for t in quadratic_roots(a, b, k, a == 0.0) {
        if t > 0.0 && t < 1.0 {
            m = m.min(p(t));
        }
    }
    m
}

/// Level k, entry b: a lower bound of the table over blocks b .. b + 2^k of `BLOCK_CELLS`
/// cells each (level 0: the least of the block's cells' cubic minima, for a kink cell of both
/// sides' cubics over the whole cell, less a rounding allowance).
pub(super) fn block_minima(coeffs: &[[f64; 4]], kinks: &[Kink]) -> Vec<Vec<f64>> {
    let base: Vec<f64> = coeffs
        .chunks(BLOCK_CELLS)
        .enumerate()
        .map(|(b, cells)| {
            let first = b * BLOCK_CELLS;
            let m = cells
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let own = cubic_min(c);
                    kinks
                        .iter()
                        .filter(|k| k.cell == first + i)
                        .fold(own, |m, k| m.min(cubic_min(&k.right)))
                })
                .fold(f64::INFINITY, f64::min);
            m - 1e-12 * m.abs()
        })
        .collect();
    let mut levels = vec![base];
    while let Some(prev) = levels.last().filter(|l| l.len() > 1) {
        let half = 1 << (levels.len() - 1);
        let next: Vec<f64> = (0..prev.len().saturating_sub(half))
            .map(|b| prev[b].min(prev[b + half]))
            .collect();
        if next.is_empty() {
            break;
        }
        levels.push(next);
    }
    levels
}

impl RollTable {
    /// A lower bound of the table's value over [g_a, g_b] ∩ [g_lo, g_hi] (m), +∞ when they
    /// do not meet (or for a NaN bound): the least of the block minima the interval touches.
    #[inline]
    pub fn lower_bound(&self, g_a: f64, g_b: f64) -> f64 {
        let (a, b) = (g_a.max(self.g_lo), g_b.min(self.g_hi));
        if a > b || a.is_nan() || b.is_nan() {
            return f64::INFINITY;
        }
        let cells = self.coeffs.len();
        let ia = super::cell_index((a - self.g_lo) * self.inv_dg, cells) / BLOCK_CELLS;
        let ib = super::cell_index((b - self.g_lo) * self.inv_dg, cells) / BLOCK_CELLS;
        // Two runs of 2^k blocks, k = ⌊log2(ib − ia + 1)⌋, cover ia ..= ib.
        let k = (usize::BITS - 1 - (ib - ia + 1).leading_zeros()) as usize;
        let level = &self.block_min[k];
        let (x, y) = (level[ia], level[ib + 1 - (1 << k)]);
        if x < y { x } else { y }
    }
}
