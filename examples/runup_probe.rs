//! The run-up probe of docs/BENCHMARKS.md on the physics alone (no FMI): the locomotive
//! defaults accelerating from 100 to 1600 rpm in `seconds` at a specific load, communication
//! step 1 ms, driven as
//! python/gearmesh/runup.py drives the FMU (T1 = F r_b1 + J1 α, T2 = F r_b2 − J2 α r_b1/r_b2,
//! F_nom = F). Prints V_Σ,max of the run-up and the step counts. For callgrind:
//!
//!     cargo build --release --example runup_probe
//!     valgrind --tool=callgrind target/release/examples/runup_probe 500 3
//!
//! Arguments: load in N/mm (default 500), simulated seconds (default 3), then optionally
//! `init` to stop after the initialization, `tol=X` for the tolerance parameter and
//! `model=M` for the stiffness model (`constant`, `wb_linear` or `wb_nonlinear`; default:
//! the parameter's default, `wb_linear`):
//!
//!     valgrind --tool=callgrind target/release/examples/runup_probe 500 3 model=wb_nonlinear

use gearmesh::physics::dynamics::{Inputs, Simulation};
use gearmesh::physics::geometry::GearPairGeometry;
use gearmesh::physics::params::{ModelParams, StiffnessModel};
use std::f64::consts::PI;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let load: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(500.0);
    let secs: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(3.0);
    let init_only = args.iter().skip(3).any(|a| a == "init");
    // `tol=X` sets the tolerance parameter (default: the parameter's default).
    let tol = args
        .iter()
        .skip(3)
        .find_map(|a| a.strip_prefix("tol=").and_then(|v| v.parse::<f64>().ok()));
    // `model=M` sets the stiffness model (default: the parameter's default).
    let model = args
        .iter()
        .skip(3)
        .find_map(|a| a.strip_prefix("model="))
        .map(|m| match m {
            "constant" => StiffnessModel::Constant,
            "wb_linear" => StiffnessModel::WbLinear,
            "wb_nonlinear" => StiffnessModel::WbNonlinear,
            other => panic!("model={other}: constant, wb_linear or wb_nonlinear"),
        });
    let (n_from, n_to) = (100.0 * PI / 30.0, 1600.0 * PI / 30.0);
    let base = ModelParams::default();
    let g = GearPairGeometry::new(&base.pair).expect("geometry");
    let f = load * 1e3 * base.pair.b;
    let alpha = (n_to - n_from) / secs;
    let p = ModelParams {
        w1_start: n_from,
        f_nom: f,
        tol: tol.unwrap_or(base.tol),
        stiffness_model: model.unwrap_or(base.stiffness_model),
        ..base
    };
    let t1 = f * g.r_b1 + p.j1 * alpha;
    let t2 = f * g.r_b2 - p.j2 * alpha * g.r_b1 / g.r_b2;
    let t0 = std::time::Instant::now();
    let mut s = Simulation::new(&p, 0.0, Inputs::constant(t1, t2)).expect("initialization");
    let t_init = t0.elapsed().as_secs_f64();
    if init_only {
        println!("initialization {:.1} ms", t_init * 1e3);
        return;
    }
    let h = 1e-3;
    let mut vmax: f64 = 0.0;
    let t0 = std::time::Instant::now();
    for _ in 0..(secs / h).round() as usize {
        s.do_step(h).expect("step");
        vmax = vmax.max(s.outputs.v_sigma_max);
    }
    let wall = t0.elapsed().as_secs_f64();
    let (a, r, e) = s.step_counts();
    println!(
        "{load} N/mm, 100 -> 1600 rpm in {secs} s: V_Sigma_max {vmax:.4}, final {:.0} rpm; \
         init {:.1} ms, stepping {wall:.3} s wall; {a} accepted, {r} rejected, {e} events",
        s.outputs.w1 * 30.0 / PI,
        t_init * 1e3
    );
}
