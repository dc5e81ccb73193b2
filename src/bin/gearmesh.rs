//! `gearmesh static`: the static mesh analyses of the paper's sections 2 and 4 for any
//! parameter set, as one JSON object on standard output (and CSV curves for plotting).
//!
//!     gearmesh static [--set NAME=VALUE]... [--load L1,L2,...] [--csv DIR]
//!
//! NAME is an FMU parameter name, VALUE in SI units or an enumeration item's name; loads are
//! specific loads F/b in N/mm. Bad input (also an argument that is not UTF-8, a result that
//! is not finite, an output that cannot be written) gives a one-line error and exit code 2;
//! `--help` prints the usage with exit code 0; a closed standard output (`| head`) ends the
//! program quietly with exit code 0, as Unix filters do.

use gearmesh::interface::params::params_from_values;
use gearmesh::interface::variables::{Causality, VARIABLES, Values, by_name, parse_value};
use gearmesh::physics::mesh::{Mesh, wb_compliances};
use gearmesh::physics::stiffness::N_PER_MM_UM;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

const USAGE: &str = "usage: gearmesh static [--set NAME=VALUE]... [--load L1,L2,...] [--csv DIR]";
/// Largest specific load accepted, N/mm (a hundred times what case-hardened steel gears carry).
const MAX_LOAD_N_PER_MM: f64 = 1e5;

/// How the program ends when it does not print a report.
enum Failure {
    /// `--help`: the usage on standard output, exit code 0.
    Help,
    /// A one-line error on standard error, exit code 2.
    Usage(String),
}

impl From<String> for Failure {
    fn from(s: String) -> Self {
        Failure::Usage(s)
    }
}
/// Samples of one mesh period for the curves and the static transmission error.
const PERIOD_SAMPLES: usize = 360;

#[derive(Serialize)]
struct LoadResult {
    #[serde(rename = "load_N_per_mm")]
    load_n_per_mm: f64,
    eps_t: f64,
    c_gamma: f64,
    ste_pp_um: f64,
    ste_mean_um: f64,
    fourier: Vec<f64>,
}

/// Where the theoretical Weber–Banaschek single-pair compliance goes, as fractions of the
/// total at the position of maximum single-pair stiffness.
#[derive(Serialize)]
struct ComplianceSplit {
    g_mm: f64,
    c_theoretical: f64,
    bending: [f64; 2],
    shear: [f64; 2],
    compression: [f64; 2],
    foundation: [f64; 2],
    hertz: f64,
}

#[derive(Serialize)]
struct Report {
    eps_alpha: f64,
    p_b_mm: f64,
    g_alpha_mm: f64,
    c_single_max: f64,
    eps_t_zero_load: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    wb_compliance_split: Option<ComplianceSplit>,
    loads: Vec<LoadResult>,
}

fn compliance_split(
    params: &gearmesh::physics::params::ModelParams,
    mesh: &Mesh,
) -> Option<ComplianceSplit> {
    use gearmesh::physics::params::StiffnessModel;
    if params.stiffness_model == StiffnessModel::Constant {
        return None;
    }
    let pc = wb_compliances(params, &mesh.geo, 400);
    let best = pc.iter().min_by(|a, b| a.total().total_cmp(&b.total()))?;
    let q = best.total();
    let (t1, t2) = (&best.tooth1, &best.tooth2);
    Some(ComplianceSplit {
        g_mm: best.g * 1e3,
        c_theoretical: 1.0 / q / N_PER_MM_UM,
        bending: [t1.bending / q, t2.bending / q],
        shear: [t1.shear / q, t2.shear / q],
        compression: [t1.compression / q, t2.compression / q],
        foundation: [t1.foundation / q, t2.foundation / q],
        hertz: best.hertz_secant / q,
    })
}

struct Args {
    values: Values,
    loads: Vec<f64>,
    csv: Option<PathBuf>,
}

fn parse_args(args: &[String]) -> Result<Args, Failure> {
    if args.iter().any(|a| a == "-h" || a == "--help") {
        return Err(Failure::Help);
    }
    let mut it = args.iter();
    match it.next().map(String::as_str) {
        Some("static") => {}
        None => return Err(Failure::Usage(USAGE.into())),
        Some(other) => return Err(format!("unknown command {other:?}; {USAGE}").into()),
    }
    let mut values = Values::start();
    let mut loads = vec![50.0, 100.0, 200.0, 350.0, 500.0, 700.0];
    let mut csv = None;
    while let Some(a) = it.next() {
        let mut value_of = |flag: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value; {USAGE}"))
        };
        match a.as_str() {
            "--set" => {
                let kv = value_of("--set")?;
                let (name, text) = kv
                    .split_once('=')
                    .ok_or_else(|| format!("--set {kv:?}: expected NAME=VALUE"))?;
                let i = by_name(name).ok_or_else(|| format!("unknown parameter {name:?}"))?;
                let var = &VARIABLES[i];
                if var.causality != Causality::Parameter {
                    return Err(
                        format!("{name} is not a parameter (it is {:?})", var.causality).into(),
                    );
                }
                values.set(i, parse_value(var, text)?);
            }
            "--load" => {
                let list = value_of("--load")?;
                loads = list
                    .split(',')
                    .map(|s| match s.trim().parse::<f64>() {
                        Ok(v) if v > 0.0 && v <= MAX_LOAD_N_PER_MM => Ok(v),
                        _ => Err(format!(
                            "--load: {s:?} is not a specific load in N/mm in (0, {MAX_LOAD_N_PER_MM:e}]"
                        )),
                    })
                    .collect::<Result<_, _>>()?;
            }
            "--csv" => {
                let dir = value_of("--csv")?;
                if dir.trim().is_empty() {
                    return Err(
                        "--csv needs a directory name (use --csv . for the current directory)"
                            .to_string()
                            .into(),
                    );
                }
                csv = Some(PathBuf::from(dir));
            }
            other => return Err(format!("unknown option {other:?}; {USAGE}").into()),
        }
    }
    Ok(Args { values, loads, csv })
}

fn write_csv(dir: &Path, name: &str, header: &str, rows: &[Vec<f64>]) -> Result<(), String> {
    let mut text = String::from(header);
    text.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v:.9e}")).collect();
        writeln!(text, "{}", line.join(",")).unwrap();
    }
    std::fs::write(dir.join(name), text)
        .map_err(|e| format!("writing {}: {e}", dir.join(name).display()))
}

/// Everything an independent dynamics solver needs, in SI units: the node values of the
/// contact function and of the pair law (interpolate them by PCHIP on their uniform grids),
/// the kinematics of both flanks and the inertias.
fn mesh_tables(
    params: &gearmesh::physics::params::ModelParams,
    mesh: &Mesh,
    report: &Report,
) -> serde_json::Value {
    use gearmesh::physics::stiffness::PairLaw;
    let table = |t: &gearmesh::physics::mesh::RollTable| serde_json::json!({"g_lo": t.g_lo, "g_hi": t.g_hi, "values": t.values});
    let law = match &mesh.law {
        PairLaw::Linear { c } => serde_json::json!({"kind": "linear", "c": table(c)}),
        PairLaw::Nonlinear {
            qt,
            hertz_a,
            k,
            factor,
            ..
        } => serde_json::json!({
            "kind": "nonlinear", "qt": table(qt), "hertz_a": table(hertz_a), "k": k, "factor": factor
        }),
    };
    let g = &mesh.geo;
    serde_json::json!({
        "about": "GearMesh mesh tables (SI): w = Δσ − δ(g) drive, −Δσ − j_bn − δ(g) coast; \
                  drive g = g_c + r_b1 φ1 − j p_b, coast g = coast_offset + j p_b − r_b1 φ1; \
                  linear P = c(g) b w; nonlinear w·factor = p qt + (p/π)(A − k ln p), P = p b; \
                  tables are uniform grids interpolated by PCHIP, clamped outside for the law",
        "z1": params.pair.z1, "z2": params.pair.z2,
        "r_b1": g.r_b1, "r_b2": g.r_b2, "p_b": g.p_b, "g_alpha": g.g_alpha, "g_c": g.g_c,
        "coast_offset": mesh.coast_offset, "b": mesh.b,
        "j_bn": mesh.backlash, "J1": params.j1, "J2": params.j2,
        "zeta": params.zeta, "damping_constant": params.damping_constant, "K_pair": params.k_pair,
        "contact_function": table(&mesh.contact_function),
        "law": law,
        "c_gamma_by_load": report.loads.iter()
            .map(|l| serde_json::json!([l.load_n_per_mm, l.c_gamma * N_PER_MM_UM]))
            .collect::<Vec<_>>(),
    })
}

/// The path of the first value that is not a finite number (JSON null) in `v`, if any.
fn first_null(v: &serde_json::Value, path: &str) -> Option<String> {
    match v {
        serde_json::Value::Null => Some(path.to_string()),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_null(x, &format!("{path}[{i}]"))),
        serde_json::Value::Object(o) => o.iter().find_map(|(k, x)| {
            first_null(
                x,
                &if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                },
            )
        }),
        _ => None,
    }
}

fn run(args: Args) -> Result<String, String> {
    let params = params_from_values(&args.values).map_err(|e| e.to_string())?;
    let mesh = Mesh::new(&params).map_err(|e| e.to_string())?;
    let b = mesh.b;
    let per = mesh.mesh_period();
    let mut loads = Vec::new();
    let mut curves = Vec::new();
    for &l in &args.loads {
        let f = l * 1e3 * b;
        let ds = mesh.dsigma_for_mean_force(f);
        let statics = mesh.static_over_period(f, PERIOD_SAMPLES);
        let ste: Vec<f64> = statics.iter().map(|s| s.dsigma).collect();
        let (lo, hi) = ste.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
            (a.0.min(*v), a.1.max(*v))
        });
        loads.push(LoadResult {
            load_n_per_mm: l,
            eps_t: mesh.load_dependent_contact_ratio(ds),
            c_gamma: mesh.engagement_stiffness(ds) / N_PER_MM_UM,
            ste_pp_um: (hi - lo) * 1e6,
            ste_mean_um: ste.iter().sum::<f64>() / ste.len() as f64 * 1e6,
            fourier: mesh.reduced_stiffness_fourier(ds, 6, 720),
        });
        curves.push((l, ds, f, statics));
    }
    let report = Report {
        eps_alpha: mesh.geo.eps_alpha,
        p_b_mm: mesh.geo.p_b * 1e3,
        g_alpha_mm: mesh.geo.g_alpha * 1e3,
        c_single_max: mesh.c_single_max / N_PER_MM_UM,
        eps_t_zero_load: mesh.load_dependent_contact_ratio(1e-12),
        wb_compliance_split: compliance_split(&params, &mesh),
        loads,
    };
    if let Some(dir) = &args.csv {
        std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
        let tables = mesh_tables(&params, &mesh, &report);
        std::fs::write(dir.join("mesh.json"), tables.to_string())
            .map_err(|e| format!("writing mesh.json: {e}"))?;
        let t = &mesh.contact_function;
        let rows: Vec<Vec<f64>> = (0..t.values.len())
            .map(|i| vec![(t.g_lo + i as f64 * t.spacing()) * 1e3, t.values[i] * 1e6])
            .collect();
        write_csv(dir, "contact_function.csv", "g_mm,delta_um", &rows)?;
        let n = 400;
        let rows: Vec<Vec<f64>> = (0..=n)
            .map(|i| {
                let g = mesh.geo.g_alpha * i as f64 / n as f64;
                let w_ref = params.p_ref / mesh.c_single_max.max(1.0);
                let (p, k) = mesh.law.force(g, w_ref, b);
                vec![g * 1e3, p / w_ref / b / N_PER_MM_UM, k / b / N_PER_MM_UM]
            })
            .collect();
        write_csv(
            dir,
            "single_pair_stiffness.csv",
            "g_mm,c_secant_N_per_mm_um,c_tangent_N_per_mm_um",
            &rows,
        )?;
        for (l, ds, f, statics) in &curves {
            let rows: Vec<Vec<f64>> = (0..PERIOD_SAMPLES)
                .map(|i| {
                    let phi = per * i as f64 / PERIOD_SAMPLES as f64;
                    vec![
                        phi.to_degrees(),
                        mesh.stiffness_function(phi, *ds) / b / N_PER_MM_UM,
                        mesh.reduced_stiffness(phi, *ds) / b / N_PER_MM_UM,
                    ]
                })
                .collect();
            write_csv(
                dir,
                &format!("stiffness_{l}.csv"),
                "phi1_deg,s_N_per_mm_um,s_hat_N_per_mm_um",
                &rows,
            )?;
            let rows: Vec<Vec<f64>> = statics
                .iter()
                .map(|s| {
                    // Load share of up to three pairs, the last to enter first.
                    let mut shares = [0.0; 3];
                    let mut pairs = s.pairs.clone();
                    pairs.sort_by_key(|p| std::cmp::Reverse(p.0.index));
                    for (k, (_, pf)) in pairs.iter().take(3).enumerate() {
                        shares[k] = pf / f;
                    }
                    vec![
                        s.phi1.to_degrees(),
                        s.dsigma * 1e6,
                        shares[0],
                        shares[1],
                        shares[2],
                    ]
                })
                .collect();
            write_csv(
                dir,
                &format!("static_{l}.csv"),
                "phi1_deg,ste_um,share_1,share_2,share_3",
                &rows,
            )?;
        }
    }
    let value = serde_json::to_value(&report).map_err(|e| e.to_string())?;
    if let Some(path) = first_null(&value, "") {
        let load = path
            .strip_prefix("loads[")
            .and_then(|r| r.split(']').next())
            .and_then(|i| i.parse::<usize>().ok())
            .and_then(|i| args.loads.get(i))
            .map(|l| format!(" at --load {l} N/mm"))
            .unwrap_or_default();
        return Err(format!(
            "the static analysis gives no finite {path}{load}: no static equilibrium for this parameter set and load"
        ));
    }
    serde_json::to_string_pretty(&value).map_err(|e| e.to_string())
}

/// Writes `text` and a newline to standard output: exit code 0, or 0 quietly when the
/// reader has gone (closed pipe), or 2 with a message for any other failure (a full disk).
fn emit(text: &str) -> ExitCode {
    use std::io::{ErrorKind, Write};
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => fail(&format!("writing standard output: {e}")),
    }
}

/// One line on standard error (ignoring a closed stderr), exit code 2.
fn fail(msg: &str) -> ExitCode {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "gearmesh: {msg}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let mut args = Vec::new();
    for (i, a) in std::env::args_os().skip(1).enumerate() {
        match a.into_string() {
            Ok(s) => args.push(s),
            Err(bad) => {
                return fail(&format!(
                    "argument {} ({:?}) is not valid UTF-8",
                    i + 1,
                    bad.to_string_lossy()
                ));
            }
        }
    }
    match parse_args(&args) {
        Err(Failure::Help) => emit(USAGE),
        Err(Failure::Usage(msg)) => fail(&msg),
        Ok(a) => match run(a) {
            Ok(json) => emit(&json),
            Err(msg) => fail(&msg),
        },
    }
}
