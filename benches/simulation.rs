//! End-to-end and micro benchmarks of the physics (no FMI overhead).
//!
//!     cargo bench --bench simulation
//!
//! Prints the cost of one mesh force evaluation and the wall time of one simulated second of
//! the locomotive case (500 N/mm, 600 rpm), with the integrator's step counts.

use gearmesh::physics::dynamics::{Inputs, Simulation};
use gearmesh::physics::integrator::State;
use gearmesh::physics::params::ModelParams;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let p = ModelParams {
        w1_start: 600.0 * std::f64::consts::PI / 30.0,
        ..Default::default()
    };
    let sim = Simulation::new(&p, 0.0, Inputs::default()).unwrap();
    let (rb1, rb2) = (sim.derived.r_b1, sim.derived.r_b2);
    let f = 500e3 * p.pair.b;
    let inputs = Inputs::constant(f * rb1, f * rb2);

    // Initialization: mesh tables (contact analysis, Weber–Banaschek) and static equilibrium.
    let t0 = Instant::now();
    let n_init = 5;
    for _ in 0..n_init {
        black_box(Simulation::new(&p, 0.0, inputs).unwrap());
    }
    println!(
        "initialization (mesh tables + static equilibrium): {:.1} ms",
        t0.elapsed().as_secs_f64() / n_init as f64 * 1e3
    );
    let t0 = Instant::now();
    for _ in 0..n_init {
        black_box(gearmesh::physics::mesh::Mesh::new(&p).unwrap());
    }
    println!(
        "  of which the mesh tables: {:.1} ms",
        t0.elapsed().as_secs_f64() / n_init as f64 * 1e3
    );

    // Micro: mesh force over a sweep of positions.
    let n = 2_000_000;
    let t0 = Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        let phi = i as f64 * 1e-6;
        acc += sim
            .mesh
            .mesh_force(sim.damping, &State::new(black_box(phi), 60.0, 30e-6, 0.0))
            .0;
    }
    black_box(acc);
    let per_call = t0.elapsed().as_secs_f64() / n as f64;
    println!("mesh_force: {:.1} ns per call", per_call * 1e9);

    // End to end: 1 s simulated at h = 1e-4 s.
    let mut best = f64::INFINITY;
    let mut counts = (0, 0, 0);
    for _ in 0..3 {
        let mut s = Simulation::new(&p, 0.0, inputs).unwrap();
        let t0 = Instant::now();
        for _ in 0..10_000 {
            s.do_step(1e-4).unwrap();
        }
        best = best.min(t0.elapsed().as_secs_f64());
        counts = s.step_counts();
    }
    println!(
        "locomotive 500 N/mm, 600 rpm, 1 s simulated (h = 1e-4 s): {:.3} s wall (best of 3), \
         real-time factor {:.1}, {} steps accepted, {} rejected, {} switching events",
        best,
        1.0 / best,
        counts.0,
        counts.1,
        counts.2
    );
}
