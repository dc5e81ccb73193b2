//! Internal steps per communication step against the work limit of `do_step`, for the
//! locomotive defaults at constant torques (the table "Work limit" of docs/NUMERICS.md).
//! Run: `cargo run --release --example work_probe`.

use gearmesh::physics::dynamics::{Inputs, Simulation};
use gearmesh::physics::geometry::GearPairGeometry;
use gearmesh::physics::params::ModelParams;
use std::f64::consts::PI;

fn main() {
    // (load N/mm, pinion speed rpm, simulated seconds)
    let cases = [
        (500.0, 600.0, 0.3),
        (500.0, 1600.0, 0.3),
        (200.0, 100.0, 0.3),
        (200.0, 1600.0, 0.3),
        (200.0, 8000.0, 0.1),
        (200.0, 0.0, 1.0),
        (50.0, 900.0, 0.3),
        (50.0, 1200.0, 0.3),
        (10.0, 1500.0, 0.3),
    ];
    let h = 1e-3;
    for (load, rpm, secs) in cases {
        let p = ModelParams {
            w1_start: rpm * PI / 30.0,
            ..Default::default()
        };
        let g = GearPairGeometry::new(&p.pair).expect("geometry");
        let f = load * p.pair.b * 1e3;
        let u = Inputs::constant(f * g.r_b1, f * g.r_b2);
        let mut s = match Simulation::new(&p, 0.0, u) {
            Ok(s) => s,
            Err(e) => {
                println!("{load} N/mm, {rpm} rpm: {e}");
                continue;
            }
        };
        let h_max = 2.0 * PI / s.derived.omega_s / 10.0;
        let t0 = std::time::Instant::now();
        let (mut worst, mut last) = (0u64, 0u64);
        let mut err = None;
        for _ in 0..(secs / h) as usize {
            if let Err(e) = s.do_step(h) {
                err = Some(e.to_string());
                break;
            }
            let (a, r, ev) = s.step_counts();
            worst = worst.max(a + r + ev - last);
            last = a + r + ev;
        }
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "{load} N/mm, {rpm} rpm (n_E1 {:.0} rpm): {:.1} steps per h_max, worst call {worst} \
             of budget {}; {last} steps in {wall:.3} s wall ({:.2} µs/step); error {err:?}",
            s.derived.n_e1 * 30.0 / PI,
            last as f64 / secs * h_max,
            s.work_budget(h),
            wall / last.max(1) as f64 * 1e6
        );
    }
}
