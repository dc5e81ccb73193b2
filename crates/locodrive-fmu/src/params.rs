//! LocoDrive's value store to the drive's parameters: every parameter checked against its
//! declared range (modelDescription.xml), the drive's own validation and cost check
//! (`locodrive::limits::check_cost`), and the tunable command and set speed.

use crate::variables::{Causality, VARIABLES, Values, VarInfo, VarKind, by_name, idx};
use locodrive::limits::check_cost;
use locodrive::{Control, LocoParams};

/// A bound as a person writes it: 64, 0.625, 1e12, 1e-6.
fn fmt_bound(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e7 || x.abs() < 1e-3) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn range_text(v: &VarInfo) -> String {
    let b = |x: Option<f64>, inf: &str| x.map_or(inf.to_string(), fmt_bound);
    format!("[{}, {}]", b(v.min, "-inf"), b(v.max, "inf"))
}

/// Checks every parameter against its declared range (modelDescription.xml) and builds the
/// drive's parameters; the error names the parameter and its valid range.
pub fn params_from_values(values: &Values) -> Result<LocoParams, String> {
    for (i, v) in VARIABLES.iter().enumerate() {
        if v.causality != Causality::Parameter {
            continue;
        }
        let x = values.get(i);
        let bad = !x.is_finite()
            || v.min.is_some_and(|m| x < m)
            || v.max.is_some_and(|m| x > m)
            || (v.kind == VarKind::Integer && x.fract() != 0.0);
        if bad {
            return Err(format!(
                "parameter {} = {} is outside its valid range {}",
                v.name,
                fmi2_shell::fmt::short(x),
                range_text(v)
            ));
        }
    }
    let g = |i: usize| values.get(i);
    let control = match g(idx::control) as i64 {
        1 => Control::TractiveEffort {
            command: g(idx::command),
        },
        _ => Control::Speed {
            v_set: g(idx::v_set),
            kp: g(idx::kp),
            ki: g(idx::ki),
        },
    };
    let p = LocoParams {
        j_m: g(idx::j_m),
        t_max: g(idx::t_max),
        p_max: g(idx::p_max),
        control,
        k_ms: g(idx::k_ms),
        d_ms: g(idx::d_ms),
        k_q: g(idx::k_q),
        d_q: g(idx::d_q),
        j_w: g(idx::j_w),
        r_w: g(idx::r_w),
        axle_load: g(idx::axle_load),
        f11: g(idx::f11),
        polach_ka: g(idx::polach_ka),
        polach_ks: g(idx::polach_ks),
        mu0: g(idx::mu0),
        polach_a: g(idx::polach_a),
        polach_b: g(idx::polach_b),
        v_creep_min: g(idx::v_creep_min),
        m_train: g(idx::m_train),
        n_axles: g(idx::n_axles) as u32,
        davis_a: g(idx::davis_a),
        davis_b: g(idx::davis_b),
        davis_c: g(idx::davis_c),
        v_eps: g(idx::v_eps),
    };
    p.validate()?;
    check_cost(&p, |name, x| {
        let v = &VARIABLES[by_name(name).expect("a parameter of the table")];
        v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m)
    })?;
    Ok(p)
}

/// The control of `values` with the tunable command and set speed applied to `c`.
pub fn tuned(c: Control, values: &Values) -> Control {
    match c {
        Control::TractiveEffort { .. } => Control::TractiveEffort {
            command: values.get(idx::command),
        },
        Control::Speed { kp, ki, .. } => Control::Speed {
            v_set: values.get(idx::v_set),
            kp,
            ki,
        },
    }
}

/// Checks the drive parameters `p` of a restored state against the variable values, field
/// by field: every fixed parameter equal (the controller's mode and gains too), the tunable
/// command and set speed (taken by the drive at the next step) valid; the error names the
/// field and both values.
pub fn check_restored_params(values: &Values, p: &LocoParams) -> Result<(), String> {
    let want = params_from_values(values)?;
    let short = fmi2_shell::fmt::short;
    let differ = |name: &str, got: f64, expect: f64| {
        Err(format!(
            "the restored parameter {name} = {} differs from the variable {name} = {}",
            short(got),
            short(expect)
        ))
    };
    let pairs = [
        ("j_m", p.j_m, want.j_m),
        ("t_max", p.t_max, want.t_max),
        ("p_max", p.p_max, want.p_max),
        ("k_ms", p.k_ms, want.k_ms),
        ("d_ms", p.d_ms, want.d_ms),
        ("k_q", p.k_q, want.k_q),
        ("d_q", p.d_q, want.d_q),
        ("j_w", p.j_w, want.j_w),
        ("r_w", p.r_w, want.r_w),
        ("axle_load", p.axle_load, want.axle_load),
        ("f11", p.f11, want.f11),
        ("polach_ka", p.polach_ka, want.polach_ka),
        ("polach_ks", p.polach_ks, want.polach_ks),
        ("mu0", p.mu0, want.mu0),
        ("polach_a", p.polach_a, want.polach_a),
        ("polach_b", p.polach_b, want.polach_b),
        ("v_creep_min", p.v_creep_min, want.v_creep_min),
        ("m_train", p.m_train, want.m_train),
        ("n_axles", p.n_axles as f64, want.n_axles as f64),
        ("davis_a", p.davis_a, want.davis_a),
        ("davis_b", p.davis_b, want.davis_b),
        ("davis_c", p.davis_c, want.davis_c),
        ("v_eps", p.v_eps, want.v_eps),
    ];
    for (name, got, expect) in pairs {
        // Bit for bit: a restored state holds the very values it was made from.
        if got.to_bits() != expect.to_bits() {
            return differ(name, got, expect);
        }
    }
    let in_range = |i: usize, x: f64| {
        let v = &VARIABLES[i];
        x.is_finite() && v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m)
    };
    match (p.control, want.control) {
        (Control::TractiveEffort { command }, Control::TractiveEffort { .. }) => {
            if !in_range(idx::command, command) {
                return Err(format!(
                    "the restored tunable command = {} is outside its valid range {}",
                    short(command),
                    range_text(&VARIABLES[idx::command])
                ));
            }
        }
        (
            Control::Speed { v_set, kp, ki },
            Control::Speed {
                kp: kp0, ki: ki0, ..
            },
        ) => {
            if kp.to_bits() != kp0.to_bits() {
                return differ("kp", kp, kp0);
            }
            if ki.to_bits() != ki0.to_bits() {
                return differ("ki", ki, ki0);
            }
            if !in_range(idx::v_set, v_set) {
                return Err(format!(
                    "the restored tunable v_set = {} m/s is outside its valid range {}",
                    short(v_set),
                    range_text(&VARIABLES[idx::v_set])
                ));
            }
        }
        (got, _) => {
            return Err(format!(
                "the restored controller {got:?} differs from the variable control = {}",
                values.get(idx::control)
            ));
        }
    }
    Ok(())
}
