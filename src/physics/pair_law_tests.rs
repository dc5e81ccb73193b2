use super::*;
use crate::physics::mesh::Mesh;
use crate::physics::params::{ModelParams, StiffnessModel};
use crate::physics::stiffness::PairLaw;

/// The locomotive's non-linear law (its face width b in m and g_α in m).
fn law() -> (PairLaw, f64, f64) {
    let p = ModelParams {
        stiffness_model: StiffnessModel::WbNonlinear,
        ..Default::default()
    };
    let m = Mesh::new(&p).unwrap();
    (m.law, m.b, m.geo.g_alpha)
}

fn table(law: &PairLaw) -> &NonlinearTable {
    match law {
        PairLaw::Nonlinear { table, .. } => table,
        PairLaw::Linear { .. } => panic!("not the non-linear law"),
    }
}

/// Uniform numbers in [0, 1) from a fixed seed (xorshift64*).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut x = seed;
    move || {
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        (x.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The accuracy docs/NUMERICS.md states: where the law is tabulated (compression from
/// W_CONTINUED = 0.1 µm up to 1 mm, any roll length on A..E), force and tangent stiffness
/// within 1e-9 of the solved law (relative; measured 3.8e-10).
#[test]
fn the_precomputed_law_agrees_with_the_solved_law_at_random_points() {
    let (law, b, g_alpha) = law();
    // `PairLaw::force` is the precomputed law.
    assert!(table(&law).is_ready());
    let mut u = uniform(0x5eed_2022);
    let (mut worst_p, mut worst_k) = (0.0f64, 0.0f64);
    for _ in 0..20_000 {
        let g = g_alpha * u();
        let w_lo = W_CONTINUED;
        // Log-uniform from the continuation's end to 1 mm.
        let w = w_lo * (1e-3 / w_lo).powf(u());
        let (p0, k0) = law.solved_force_at(g, w, b, false);
        let (p1, k1) = law.force(g, w, b);
        worst_p = worst_p.max((p1 / p0 - 1.0).abs());
        worst_k = worst_k.max((k1 / k0 - 1.0).abs());
    }
    assert!(worst_p < 1e-9 && worst_k < 1e-9, "{worst_p:e} {worst_k:e}");
}

/// Each cell of R(z) at its midpoint (where interpolation errs most) against R solved there:
/// a cell index off by one, or a wrong position inside the cell, errs by about 1e-2.
#[test]
fn every_cell_of_r_matches_at_its_midpoint() {
    let (law, b, _) = law();
    let t = table(&law);
    let c = t.scale * b;
    let mut z = t.z_lo;
    let mut cells = 0;
    while z < t.z_hi {
        let next = f64::from_bits(((z.to_bits() >> SHIFT) + 1) << SHIFT);
        for frac in [0.5, 0.25, 0.9] {
            let zm = z + frac * (next - z);
            let w = 1e-3;
            let (p, k) = t.force_with(zm / w, w, b, || panic!("in the table"));
            let (r, _, _) = r_of_z(zm);
            assert!(
                (p / (c * w * r) - 1.0).abs() < 1e-9,
                "z {zm:e}: R off by {}",
                p / (c * w * r) - 1.0
            );
            assert!((k / (c * r / (1.0 - r)) - 1.0).abs() < 1e-9, "z {zm:e}");
        }
        z = next;
        cells += 1;
    }
    assert_eq!(cells, t.cells.len());
    assert_eq!(cells, 8 * (Z_HI_EXP - Z_LO_EXP) as usize);
}

/// R solved is the inverse of its formula: V e^(−V) = z with V = 1/R, and R' is its slope.
#[test]
fn r_inverts_v_exp_minus_v() {
    for z in [1e-30, 1e-12, 1e-6, 1e-3, 0.1, 0.3] {
        let (r, r1, _) = r_of_z(z);
        let v = 1.0 / r;
        assert!((v * (-v).exp() / z - 1.0).abs() < 1e-13, "{z}");
        let h = 1e-6 * z;
        let slope = (r_of_z(z + h).0 - r_of_z(z - h).0) / (2.0 * h);
        assert!((slope / r1 - 1.0).abs() < 1e-6, "{z}: {slope} vs {r1}");
    }
}

/// Below W_CONTINUED the force is continued: there value, stiffness and its slope are
/// continuous (C²), at w = 0 the force is 0 and the stiffness finite and the same on both
/// sides, and force and stiffness grow with w throughout.
#[test]
fn the_continuation_below_the_table_is_c2_and_monotone() {
    let (law, b, g_alpha) = law();
    let t = table(&law);
    let g = 0.4 * g_alpha;
    let s = t.s_at(g, false);
    let w_lo = W_CONTINUED;
    let f = |w: f64| t.force_with(s, w, b, || panic!("in the table"));
    let e = 1e-9 * w_lo;
    let (below, above) = (f(w_lo - e), f(w_lo + e));
    assert!((above.0 - below.0).abs() < 1e-6 * above.0);
    assert!((above.1 - below.1).abs() < 1e-6 * above.1);
    // dk/dw on both sides, by differences over 1 % of w_lo.
    let d = 0.01 * w_lo;
    let slope_below = (f(w_lo).1 - f(w_lo - d).1) / d;
    let slope_above = (f(w_lo + d).1 - f(w_lo).1) / d;
    assert!(
        (slope_above / slope_below - 1.0).abs() < 0.05,
        "{slope_below} {slope_above}"
    );
    // At w = 0.
    assert_eq!(f(0.0).0, 0.0);
    let k0 = f(0.0).1;
    assert!(k0 > 0.0 && (f(1e-3 * w_lo).1 / k0 - 1.0).abs() < 1e-2);
    assert_eq!(f(-1e-6), (-1e-6 * k0, k0));
    let mut last = f(0.0);
    for i in 1..=2000 {
        let w = 2.0 * w_lo * i as f64 / 2000.0;
        let now = f(w);
        assert!(now.0 > last.0 && now.1 >= last.1, "w {w:e}");
        last = now;
    }
    // The continuation errs by at most 0.5 % of the force at W_CONTINUED (measured 0.37 %)
    // below it, in stiffness by at most 20 % (measured 17 %, near w = 0, where the law's
    // stiffness falls to zero).
    let p_c = f(w_lo).0;
    for i in 1..=200 {
        let w = w_lo * i as f64 / 200.0;
        let (p0, k0) = law.solved_force_at(g, w, b, false);
        assert!((f(w).0 - p0).abs() < 5e-3 * p_c, "w {w:e}");
        assert!((f(w).1 / k0 - 1.0).abs() < 0.2, "w {w:e}");
    }
}

/// Where the table ends (z ≥ 2^Z_HI_EXP) the law is solved.
#[test]
fn beyond_the_table_the_law_is_solved() {
    let (law, b, g_alpha) = law();
    let t = table(&law);
    let g = 0.5 * g_alpha;
    let w = 1.01 * t.z_hi / t.s_at(g, false);
    assert!(t.force(g, w, b, false).is_none());
    assert_eq!(law.force(g, w, b), law.solved_force_at(g, w, b, false));
}
