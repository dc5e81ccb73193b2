//! A steady state of the locomotive pair on the physics alone (no FMI): balanced torques
//! (T1 = F r_b1, T2 = F r_b2) at a specific load, the pinion started at a fraction of the
//! main resonance speed n_E1 from the static equilibrium, settled over whole mesh periods,
//! then recorded at evenly spaced samples per mesh period. Prints the peak-to-peak travel
//! error Δσ and V_Σ,max = max F_N / F over the record, and the internal step counts: the
//! figures of the classic-mesh reference runs (tests/reference/classic_*.py).
//!
//!     cargo run --release --example steady_probe -- load=700 N=0.97 corner=0 model=constant \
//!         C_a=40 zeta=0.05 settle=60 rec=30 samples=1000 tol=1e-8 c_prime=0
//!
//! Every argument is optional (the values above are the defaults, C_a in µm on both gears;
//! `model` is constant, wb_linear or wb_nonlinear; c_prime in N/(mm·µm), 0 for ISO 6336's).

use gearmesh::physics::dynamics::{Inputs, Simulation};
use gearmesh::physics::geometry::GearPairGeometry;
use gearmesh::physics::params::{ModelParams, StiffnessModel};
use std::f64::consts::PI;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |name: &str, default: f64| -> f64 {
        args.iter()
            .find_map(|a| {
                a.strip_prefix(&format!("{name}="))
                    .map(|v| v.parse::<f64>())
            })
            .map(|r| r.unwrap_or_else(|_| panic!("{name}: not a number")))
            .unwrap_or(default)
    };
    let model = args
        .iter()
        .find_map(|a| a.strip_prefix("model="))
        .unwrap_or("constant");
    let stiffness_model = match model {
        "constant" => StiffnessModel::Constant,
        "wb_linear" => StiffnessModel::WbLinear,
        "wb_nonlinear" => StiffnessModel::WbNonlinear,
        other => panic!("model={other}: constant, wb_linear or wb_nonlinear"),
    };
    let load = arg("load", 700.0);
    let ratio = arg("N", 0.97);
    let c_a = arg("C_a", 40.0) * 1e-6;
    let (settle, rec, samples) = (
        arg("settle", 60.0) as usize,
        arg("rec", 30.0) as usize,
        arg("samples", 1000.0) as usize,
    );
    let base = ModelParams::default();
    let mut relief = base.relief;
    for r in relief.iter_mut() {
        r.amount = c_a;
    }
    let mut p = ModelParams {
        stiffness_model,
        corner_contact: arg("corner", 0.0) != 0.0,
        zeta: arg("zeta", 0.05),
        c_prime: arg("c_prime", 0.0) * 1e9,
        tol: arg("tol", base.tol),
        relief,
        ..base
    };
    let g = GearPairGeometry::new(&p.pair).expect("geometry");
    let f = load * 1e3 * p.pair.b;
    let inputs = Inputs::constant(f * g.r_b1, f * g.r_b2);
    let n_e1 = Simulation::new(&p, 0.0, inputs)
        .expect("initialization")
        .derived
        .n_e1;
    p.w1_start = ratio * n_e1;
    let mut s = Simulation::new(&p, 0.0, inputs).expect("initialization");
    let t_mesh = 2.0 * PI / (p.pair.z1 as f64 * p.w1_start);
    for _ in 0..settle {
        s.do_step(t_mesh).expect("step");
    }
    let h = t_mesh / samples as f64;
    let (mut lo, mut hi, mut fmax) = (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for _ in 0..rec * samples {
        s.do_step(h).expect("step");
        let o = &s.outputs;
        lo = lo.min(o.dsigma);
        hi = hi.max(o.dsigma);
        fmax = fmax.max(o.f_mesh);
    }
    let (a, r, e) = s.step_counts();
    println!(
        "{model} corner={} C_a={:.0}um zeta={} tol={:e} {load} N/mm at N={ratio} ({:.2} rpm): \
         dsigma_pp {:.4} um, V_Sigma_max {:.5}; {a} accepted, {r} rejected, {e} events",
        p.corner_contact as u8,
        c_a * 1e6,
        p.zeta,
        p.tol,
        p.w1_start * 30.0 / PI,
        (hi - lo) * 1e6,
        fmax / f
    );
}
