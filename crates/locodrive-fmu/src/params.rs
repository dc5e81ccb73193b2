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
                "parameter {} = {x} is outside its valid range {}",
                v.name,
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
