//! Accuracy of the tolerance parameter `tol` (docs/NUMERICS.md, "Tolerances"): steady runs of
//! the locomotive defaults at constant torques, 50 ms sampled every 0.1 ms, each tol against
//! tol = 1e-11; prints the largest Δσ error (µm), the largest F_N error relative to the
//! largest F_N, and the internal steps.
//!
//!     cargo run --release --example tol_probe

use gearmesh::physics::dynamics::{Inputs, Simulation};
use gearmesh::physics::geometry::GearPairGeometry;
use gearmesh::physics::params::ModelParams;
use std::f64::consts::PI;

fn run(load: f64, rpm: f64, tol: f64) -> (Vec<(f64, f64)>, u64) {
    let base = ModelParams::default();
    let g = GearPairGeometry::new(&base.pair).expect("geometry");
    let f = load * 1e3 * base.pair.b;
    let p = ModelParams {
        w1_start: rpm * PI / 30.0,
        tol,
        ..base
    };
    let mut s = Simulation::new(&p, 0.0, Inputs::constant(f * g.r_b1, f * g.r_b2)).expect("init");
    let mut v = Vec::new();
    for _ in 0..500 {
        s.do_step_with_budget(1e-4, u64::MAX).expect("step");
        v.push((s.outputs.dsigma, s.outputs.f_mesh));
    }
    let (a, r, e) = s.step_counts();
    (v, a + r + e)
}

fn main() {
    println!(
        "| load N/mm | n1 rpm | tol | max Δσ error µm | max F error / F_max | internal steps |"
    );
    println!("|---|---|---|---|---|---|");
    for (load, rpm) in [
        (500.0, 600.0),
        (500.0, 1600.0),
        (200.0, 1000.0),
        (50.0, 600.0),
    ] {
        let (reference, _) = run(load, rpm, 1e-11);
        let f_max = reference.iter().map(|x| x.1.abs()).fold(0.0, f64::max);
        for tol in [1e-8, 1e-7, 1e-6, 1e-5, 1e-4] {
            let (v, n) = run(load, rpm, tol);
            let ed = v
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a.0 - b.0).abs())
                .fold(0.0, f64::max);
            let ef = v
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a.1 - b.1).abs())
                .fold(0.0, f64::max);
            println!(
                "| {load} | {rpm} | {tol:.0e} | {:.2e} | {:.2e} | {n} |",
                ed * 1e6,
                ef / f_max
            );
        }
    }
}
