//! Tests of the tabulated functions.

use super::*;

/// The monomial form reproduces the Hermite cubic of the cell: value and slope at the
/// nodes are the node values and PCHIP slopes, and a cubic is reproduced exactly inside.
#[test]
fn cells_interpolate_nodes_values_and_slopes() {
    let f = |g: f64| 1e-6 * (3.0 * g * g - 2.0 * g + 0.5);
    let t = RollTable::from_fn(0.0, 1.0, 11, f);
    for i in 0..11 {
        let g = i as f64 / 10.0;
        let (v, d) = t.eval(g).unwrap();
        assert!((v - t.values[i]).abs() < 1e-18, "value at node {i}");
        assert!(
            (d - t.slopes[i]).abs() < 1e-15 * t.slopes[i].abs().max(1e-6),
            "slope {i}"
        );
    }
    assert!(t.eval(-1e-9).is_none() && t.eval(1.0 + 1e-9).is_none());
    assert!(t.eval(f64::NAN).is_none() && t.eval_clamped(f64::NAN).0.is_nan());
    assert_eq!(t.eval_clamped(2.0), t.eval(1.0).unwrap());
    assert_eq!(t.value(0.37), t.eval(0.37).map(|v| v.0));
    // A serialization round trip rebuilds the same table.
    let back: RollTable = bincode::deserialize(&bincode::serialize(&t).unwrap()).unwrap();
    assert_eq!(back, t);
}

/// A kink inside a cell (the start of a linear relief) is represented exactly, each side
/// continued smoothly across it on its own piece; a hint without a kink bounds a piece.
#[test]
fn a_kink_inside_a_cell_is_exact_and_its_pieces_continue_smoothly() {
    let gk = 0.4137;
    let f = |g: f64| 2e-3 * (gk - g).max(0.0) + 1e-4 * g;
    let vals: Vec<f64> = (0..=100).map(|i| f(i as f64 / 100.0)).collect();
    let t = RollTable::with_kinks(0.0, 1.0, vals.clone(), &[gk, 0.8]);
    let kinks: Vec<f64> = t.kinks().collect();
    assert_eq!(kinks.len(), 2, "{kinks:?}");
    assert!((kinks[0] - gk).abs() < 1e-12, "{kinks:?}");
    // The hint without a kink bounds a piece at the hint.
    assert!((kinks[1] - 0.8).abs() < 1e-12, "{kinks:?}");
    for k in 0..=1000 {
        let g = k as f64 / 1000.0;
        let (v, d) = t.eval(g).unwrap();
        assert!((v - f(g)).abs() < 1e-15, "value at {g}");
        let slope = if g < gk { -2e-3 + 1e-4 } else { 1e-4 };
        assert!((d - slope).abs() < 1e-12, "slope at {g}: {d}");
        assert_eq!(
            t.piece(g),
            u8::from(g >= kinks[0]) + u8::from(g >= kinks[1])
        );
        // Each piece is one straight line, across the kink too.
        let (v0, d0) = t.eval_in_piece(g, 0);
        assert!((v0 - (2e-3 * (gk - g) + 1e-4 * g)).abs() < 1e-15 && (d0 + 1.9e-3).abs() < 1e-12);
        let (v1, d1) = t.eval_in_piece(g, 1);
        assert!((v1 - 1e-4 * g).abs() < 1e-15 && (d1 - 1e-4).abs() < 1e-12);
    }
    // Without the hint the kink is rounded over its cell.
    let round = RollTable::new(0.0, 1.0, vals);
    assert!(round.kinks().next().is_none());
    assert!((round.eval(gk).unwrap().0 - f(gk)).abs() > 1e-6);
    let back: RollTable = bincode::deserialize(&bincode::serialize(&t).unwrap()).unwrap();
    assert_eq!(back, t);
}

#[test]
fn a_linear_function_is_exact_between_nodes() {
    let t = RollTable::from_fn(-0.2, 0.3, 6, |g| 2.0 * g + 1.0);
    for k in 0..50 {
        let g = -0.2 + 0.5 * k as f64 / 49.0;
        let (v, d) = t.eval(g).unwrap();
        assert!(
            (v - (2.0 * g + 1.0)).abs() < 1e-14 && (d - 2.0).abs() < 1e-12,
            "{g}"
        );
    }
}

/// The lower bound over an interval is below every value the table takes there (kinks
/// included) and not below the least over the blocks it touches, +∞ outside the window.
#[test]
fn lower_bounds_hold_and_are_tight() {
    let gk = 0.4137;
    let f = |g: f64| 2e-3 * (gk - g).max(0.0) + 1e-4 * (20.0 * g).sin() + 1e-3 * g * g;
    let n = 2001;
    let vals: Vec<f64> = (0..n).map(|i| f(i as f64 / (n - 1) as f64)).collect();
    let t = RollTable::with_kinks(0.0, 1.0, vals, &[gk]);
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let block = bounds::BLOCK_CELLS as f64 / (n - 1) as f64;
    for _ in 0..300 {
        let (a, b) = (rnd(), rnd());
        let (a, b) = (a.min(b), a.max(b));
        let lb = t.lower_bound(a, b);
        let least = (0..=400)
            .map(|i| t.eval(a + (b - a) * i as f64 / 400.0).unwrap().0)
            .fold(f64::INFINITY, f64::min);
        assert!(lb <= least, "[{a}, {b}]: bound {lb} above {least}");
        // The blocks the interval touches reach at most one block beyond it on each side.
        let wider = (0..=400)
            .map(|i| (a - block + (b - a + 2.0 * block) * i as f64 / 400.0).clamp(0.0, 1.0))
            .map(|g| t.eval(g).unwrap().0)
            .fold(f64::INFINITY, f64::min);
        // A kink cell's bound continues each side's cubic over the whole cell: at most the
        // slope change (2e-3) times a cell (5e-4) lower.
        assert!(
            lb >= wider - 1.5e-6,
            "[{a}, {b}]: bound {lb} far below {wider}"
        );
    }
    assert_eq!(t.lower_bound(1.5, 2.0), f64::INFINITY);
    assert_eq!(t.lower_bound(-2.0, -1.0), f64::INFINITY);
    assert!(t.lower_bound(-1.0, 0.0).is_finite());
}
