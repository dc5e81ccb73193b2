//! The real mesh against what must hold independently of the code: the relief sum inside
//! A..E, the contact ratio limits of docs/MODEL.md ("Mesh"), ISO 6336-1's single stiffness, the Harris
//! optimum of long relief, and the static equilibrium. Plus the `gearmesh static` command.

use gearmesh::physics::geometry::{GearPairGeometry, GearPairInput};
use gearmesh::physics::mesh::Mesh;
use gearmesh::physics::params::{ModelParams, StiffnessModel};
use gearmesh::physics::relief::ReliefShape;
use gearmesh::physics::stiffness::{N_PER_MM_UM, iso_single_stiffness};
use std::process::Command;

fn params(model: StiffnessModel, relief_um: f64, corner: bool) -> ModelParams {
    let mut p = ModelParams {
        stiffness_model: model,
        corner_contact: corner,
        ..Default::default()
    };
    p.relief[0].amount = relief_um * 1e-6;
    p.relief[1].amount = relief_um * 1e-6;
    p
}

/// Specific load (N/mm) to the constant Δσ whose mean force it is.
fn dsigma_at(mesh: &Mesh, load: f64) -> f64 {
    mesh.dsigma_for_mean_force(load * 1e3 * mesh.b)
}

#[test]
fn relief_inside_a_to_e_is_c1_plus_c2_for_both_shapes() {
    for shape in [ReliefShape::Linear, ReliefShape::Parabolic] {
        let mut p = params(StiffnessModel::WbLinear, 0.0, true);
        p.relief[0].amount = 40e-6;
        p.relief[1].amount = 60e-6;
        p.relief[0].shape = shape;
        p.relief[1].shape = shape;
        let mesh = Mesh::new(&p).unwrap();
        let geo = &mesh.geo;
        let k = if shape == ReliefShape::Linear { 1 } else { 2 };
        for i in 0..=300 {
            let g = geo.g_alpha * i as f64 / 300.0;
            // Closed form of the long relief: from D to E on the pinion, from B to A on the wheel.
            let c1 = 40e-6 * ((g - geo.p_b).max(0.0) / (geo.g_alpha - geo.p_b)).powi(k);
            let gb = geo.g_alpha - geo.p_b;
            let c2 = 60e-6 * ((gb - g).max(0.0) / gb).powi(k);
            let (d, _) = mesh.contact_function.eval(g).unwrap();
            assert!(
                (d - c1 - c2).abs() < 0.01e-6,
                "{shape:?} g = {g}: δ = {d}, C1 + C2 = {}",
                c1 + c2
            );
        }
    }
}

#[test]
fn ideal_profiles_contact_ratio_grows_with_load_through_corner_contact() {
    let mesh = Mesh::new(&params(StiffnessModel::WbLinear, 0.0, true)).unwrap();
    let eps_a = mesh.geo.eps_alpha;
    let mut prev = eps_a;
    for load in [50.0, 200.0, 500.0, 700.0] {
        let e = mesh.load_dependent_contact_ratio(dsigma_at(&mesh, load));
        assert!(e > prev, "ε_t({load}) = {e} not above {prev}");
        prev = e;
    }
    assert!(
        prev > eps_a + 0.05,
        "corner contact adds {} at 700 N/mm",
        prev - eps_a
    );
    let classic = Mesh::new(&params(StiffnessModel::WbLinear, 0.0, false)).unwrap();
    for load in [50.0, 700.0] {
        let e = classic.load_dependent_contact_ratio(dsigma_at(&classic, load));
        assert!((e - eps_a).abs() < 1e-9, "without corner contact ε_t = {e}");
    }
}

#[test]
fn long_relief_on_both_gears_leaves_two_minus_eps_alpha_at_vanishing_load() {
    for model in [StiffnessModel::WbLinear, StiffnessModel::WbNonlinear] {
        let mesh = Mesh::new(&params(model, 50.0, true)).unwrap();
        let e0 = mesh.load_dependent_contact_ratio(1e-12);
        let expect = 2.0 - mesh.geo.eps_alpha;
        assert!(
            (e0 - expect).abs() < 0.02,
            "ε_t(0+) = {e0}, 2 − ε_α = {expect}"
        );
    }
}

/// The pairs of the check, solid standard gears (z = 17 with x1 = 0.2, which a standard
/// rack would otherwise undercut).
fn iso_pairs() -> Vec<GearPairInput> {
    [(53, 65, 0.0), (20, 40, 0.0), (30, 30, 0.0), (17, 80, 0.2)]
        .into_iter()
        .map(|(z1, z2, x1)| GearPairInput {
            z1,
            z2,
            x1,
            ..GearPairInput::locomotive()
        })
        .collect()
}

#[test]
fn weber_banaschek_single_stiffness_agrees_with_iso_6336() {
    for pair in iso_pairs() {
        let mut p = params(StiffnessModel::WbLinear, 0.0, true);
        p.pair = pair.clone();
        let mesh = Mesh::new(&p).unwrap();
        let geo = GearPairGeometry::new(&pair).unwrap();
        let c_iso = iso_single_stiffness(&geo, 0.0, 0.0);
        let ratio = mesh.c_single_max / c_iso;
        assert!(
            (ratio - 1.0).abs() < 0.15,
            "{}/{}: WB {:.3} vs c' {:.3}",
            pair.z1,
            pair.z2,
            mesh.c_single_max / N_PER_MM_UM,
            c_iso / N_PER_MM_UM
        );
    }
}

#[test]
fn wb_nonlinear_is_progressive_and_meets_wb_linear_at_the_linearization_load() {
    let lin = Mesh::new(&params(StiffnessModel::WbLinear, 0.0, true)).unwrap();
    let non = Mesh::new(&params(StiffnessModel::WbNonlinear, 0.0, true)).unwrap();
    let p_ref = ModelParams::default().p_ref;
    // Pair by pair: at the deflection where wb_linear carries p_ref, wb_nonlinear does too.
    for i in 0..=50 {
        let g = lin.geo.g_alpha * i as f64 / 50.0;
        let (_, k_lin) = lin.law.force(g, 1e-6, lin.b);
        let w = p_ref * lin.b / k_lin;
        let (p_non, k_non) = non.law.force(g, w, non.b);
        assert!(
            (p_non / (p_ref * non.b) - 1.0).abs() < 1e-9,
            "g = {g}: {p_non}"
        );
        // Progressive: the tangent stiffness exceeds the secant.
        assert!(k_non > p_non / w);
    }
    let rise = |m: &Mesh| {
        m.engagement_stiffness(dsigma_at(m, 700.0)) / m.engagement_stiffness(dsigma_at(m, 50.0))
    };
    assert!(
        rise(&non) > rise(&lin) + 0.05,
        "c̃_γ rise: nonlinear {} linear {}",
        rise(&non),
        rise(&lin)
    );
}

fn ste_pp(mesh: &Mesh, load: f64) -> f64 {
    let s = mesh.static_over_period(load * 1e3 * mesh.b, 120);
    let (lo, hi) = s.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| {
        (a.0.min(x.dsigma), a.1.max(x.dsigma))
    });
    hi - lo
}

#[test]
fn harris_long_linear_relief_minimizes_transmission_error_near_the_design_load() {
    let f_d = 500.0; // N/mm
    let ideal = Mesh::new(&params(StiffnessModel::WbLinear, 0.0, true)).unwrap();
    let c_a = f_d * 1e3 / ideal.c_single_max; // C_a = F_d/(b c')
    let mesh = Mesh::new(&params(StiffnessModel::WbLinear, c_a * 1e6, true)).unwrap();
    let loads: Vec<f64> = (4..=40).map(|k| 25.0 * k as f64).collect();
    let pp: Vec<f64> = loads.iter().map(|l| ste_pp(&mesh, *l)).collect();
    let (imin, _) =
        pp.iter().enumerate().fold(
            (0, f64::INFINITY),
            |a, (i, v)| if *v < a.1 { (i, *v) } else { a },
        );
    let best = loads[imin];
    assert!(
        (best / f_d - 1.0).abs() <= 0.25,
        "smallest STE at {best} N/mm, design {f_d}"
    );
    let at_design = ste_pp(&mesh, f_d);
    let ideal_pp = ste_pp(&ideal, f_d);
    assert!(
        at_design < 0.3 * ideal_pp,
        "{at_design} vs ideal {ideal_pp}"
    );
    // The static solution carries the load.
    for s in mesh.static_over_period(f_d * 1e3 * mesh.b, 60) {
        let sum: f64 = s.pairs.iter().map(|x| x.1).sum();
        assert!(
            (sum / (f_d * 1e3 * mesh.b) - 1.0).abs() < 1e-9,
            "Σ F_j = {sum}"
        );
    }
}

fn cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gearmesh"))
        .args(args)
        .output()
        .expect("run gearmesh")
}

#[test]
fn gearmesh_static_prints_the_analyses_as_json() {
    let dir = std::env::temp_dir().join(format!("gearmesh-cli-{}", std::process::id()));
    let out = cli(&[
        "static",
        "--set",
        "stiffness_model=wb_nonlinear",
        "--set",
        "C_a1=40e-6",
        "--load",
        "100,500",
        "--csv",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["eps_alpha"].as_f64().unwrap() - 1.7808).abs() < 1e-4);
    assert!((v["p_b_mm"].as_f64().unwrap() - 35.426).abs() < 1e-3);
    let loads = v["loads"].as_array().unwrap();
    assert_eq!(loads.len(), 2);
    assert_eq!(loads[1]["fourier"].as_array().unwrap().len(), 6);
    assert!(loads[1]["c_gamma"].as_f64().unwrap() > loads[0]["c_gamma"].as_f64().unwrap());
    for f in [
        "contact_function.csv",
        "single_pair_stiffness.csv",
        "stiffness_100.csv",
        "static_500.csv",
    ] {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(text.lines().count() > 10, "{f}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn gearmesh_static_refuses_bad_input_with_exit_code_2() {
    for args in [
        vec!["static", "--set", "no_such=1"],
        vec!["static", "--set", "stiffness_model=quadratic"],
        vec!["static", "--set", "z1=3"],
        vec!["static", "--set", "b=abc"],
        vec!["static", "--load", "-5"],
        vec!["static", "--set", "F_mesh=1"],
    ] {
        let out = cli(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(out.stdout.is_empty());
    }
}
