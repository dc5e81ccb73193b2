//! Parameter validation in dependency order (docs/ROBUSTNESS.md, "Parameters"):
//!
//! 1. every parameter's own range, [`RANGES`](super::ranges::RANGES), which is exactly the min/max that
//!    modelDescription.xml declares (tests/model_description.rs walks the XML against it), so
//!    every non-finite value is refused, also of a parameter the current settings do not use;
//! 2. then the combinations (geometry of the pair, relief start diameters, tip edge radii).
//!
//! A refusal names the parameter the user set, its value and what would be valid, in the
//! display units of the description (mm, °, µm, rpm, …). For a combination, the valid interval
//! is found by varying the blamed parameter alone, the others as set.

use super::geometry::GearPairGeometry;
use super::params::{ModelParams, ParamError};
use super::ranges::{RANGES, range, show, show_interval};
use super::relief::ReliefStart;

/// Checks the own (declared) range of `name`: finite, lo ≤ v ≤ hi, integer if declared so.
pub fn check_own(name: &str, v: f64) -> Result<(), ParamError> {
    let Some(r) = range(name) else {
        return Ok(());
    };
    if v.is_finite() && v >= r.lo && v <= r.hi && (!r.integer || v.fract() == 0.0) {
        Ok(())
    } else {
        Err(ParamError::range(
            name,
            v,
            &format!(
                "{}{} (its declared range)",
                show_interval(name, r.lo, r.hi),
                if r.integer { ", an integer" } else { "" }
            ),
        ))
    }
}

/// Value of parameter `name` of `p` (SI), for the names of [`RANGES`].
pub fn get(p: &ModelParams, name: &str) -> Option<f64> {
    let g = &p.pair;
    Some(match name {
        "z1" => g.z1 as f64,
        "z2" => g.z2 as f64,
        "m_n" => g.m_n,
        "alpha_n" => g.alpha_n,
        "x1" => g.x1,
        "x2" => g.x2,
        "b" => g.b,
        "h_aP" => g.h_ap,
        "h_fP" => g.h_fp,
        "rho_fP" => g.rho_fp,
        "d_a1" => g.d_a1,
        "d_a2" => g.d_a2,
        "a_w" => g.a_w,
        "E" => p.e_modulus,
        "nu" => p.nu,
        "J1" => p.j1,
        "J2" => p.j2,
        "C_a1" => p.relief[0].amount,
        "C_a2" => p.relief[1].amount,
        "d_Ca1" => p.relief[0].d_ca,
        "d_Ca2" => p.relief[1].d_ca,
        "r_k1" => p.r_k[0],
        "r_k2" => p.r_k[1],
        "p_ref" => p.p_ref,
        "C_M" => p.c_m,
        "c_prime" => p.c_prime,
        "b_s" => p.b_s,
        "s_R" => p.s_r,
        "zeta" => p.zeta,
        "K_pair" => p.k_pair,
        "j_bn" => p.j_bn,
        "phi1_start" => p.phi1_start,
        "w1_start" => p.w1_start,
        "tol" => p.tol,
        "F_nom" => p.f_nom,
        _ => return None,
    })
}

/// Sets parameter `name` of `p` (SI); false for a name not in [`RANGES`].
pub fn set(p: &mut ModelParams, name: &str, v: f64) -> bool {
    let g = &mut p.pair;
    let slot: &mut f64 = match name {
        "z1" => {
            g.z1 = v as i32;
            return true;
        }
        "z2" => {
            g.z2 = v as i32;
            return true;
        }
        "m_n" => &mut g.m_n,
        "alpha_n" => &mut g.alpha_n,
        "x1" => &mut g.x1,
        "x2" => &mut g.x2,
        "b" => &mut g.b,
        "h_aP" => &mut g.h_ap,
        "h_fP" => &mut g.h_fp,
        "rho_fP" => &mut g.rho_fp,
        "d_a1" => &mut g.d_a1,
        "d_a2" => &mut g.d_a2,
        "a_w" => &mut g.a_w,
        "E" => &mut p.e_modulus,
        "nu" => &mut p.nu,
        "J1" => &mut p.j1,
        "J2" => &mut p.j2,
        "C_a1" => &mut p.relief[0].amount,
        "C_a2" => &mut p.relief[1].amount,
        "d_Ca1" => &mut p.relief[0].d_ca,
        "d_Ca2" => &mut p.relief[1].d_ca,
        "r_k1" => &mut p.r_k[0],
        "r_k2" => &mut p.r_k[1],
        "p_ref" => &mut p.p_ref,
        "C_M" => &mut p.c_m,
        "c_prime" => &mut p.c_prime,
        "b_s" => &mut p.b_s,
        "s_R" => &mut p.s_r,
        "zeta" => &mut p.zeta,
        "K_pair" => &mut p.k_pair,
        "j_bn" => &mut p.j_bn,
        "phi1_start" => &mut p.phi1_start,
        "w1_start" => &mut p.w1_start,
        "tol" => &mut p.tol,
        "F_nom" => &mut p.f_nom,
        _ => return false,
    };
    *slot = v;
    true
}

/// Parameters that take part in the combination checks, in dependency order.
const COMBINED: &[&str] = &[
    "z1", "z2", "m_n", "alpha_n", "x1", "x2", "h_aP", "h_fP", "rho_fP", "d_a1", "d_a2", "a_w",
    "d_Ca1", "d_Ca2", "r_k1", "r_k2",
];

/// What is wrong with the combination of (own-range valid) parameters, if anything.
fn combination_error(p: &ModelParams) -> Option<String> {
    let geo = match GearPairGeometry::new(&p.pair) {
        Ok(g) => g,
        Err(e) => return Some(e.valid),
    };
    for (k, gear) in [(0usize, "pinion"), (1, "wheel")] {
        let r_k = p.r_k[k];
        if r_k > 0.25 * p.pair.m_n {
            return Some(format!(
                "a tip edge radius of the {gear} of at most 0.25 m_n = {}",
                show("r_k1", 0.25 * p.pair.m_n)
            ));
        }
        let spec = &p.relief[k];
        if spec.start == ReliefStart::Diameter {
            let (rb, ra) = if k == 0 {
                (geo.r_b1, geo.r_a1)
            } else {
                (geo.r_b2, geo.r_a2)
            };
            let d = spec.d_ca;
            if !(d > 2.0 * rb && d < 2.0 * ra) {
                return Some(format!(
                    "a relief start diameter of the {gear} between its base diameter {} and its tip diameter {}",
                    show("d_a1", 2.0 * rb),
                    show("d_a1", 2.0 * ra)
                ));
            }
        }
    }
    None
}

/// Valid values of parameter `name` with the others of `p` as set, as intervals (SI) within
/// its declared range, found on a grid and refined by bisection.
fn valid_intervals(p: &ModelParams, name: &str) -> Vec<(f64, f64)> {
    let rg = range(name).expect("parameter with a range");
    let ok = |v: f64| {
        let mut q = p.clone();
        set(&mut q, name, v);
        combination_error(&q).is_none()
    };
    let mut grid: Vec<f64> = Vec::new();
    if rg.integer {
        let n = (rg.hi - rg.lo) as usize;
        grid.extend((0..=n).map(|i| rg.lo + i as f64));
    } else {
        const N: usize = 1500;
        grid.extend((0..=N).map(|i| rg.lo + (rg.hi - rg.lo) * i as f64 / N as f64));
        // A geometric grid as well, for parameters whose valid values are a small part of a
        // wide declared range (a centre distance in mm of a range in m).
        if rg.lo >= 0.0 {
            let lo = if rg.lo > 0.0 { rg.lo } else { rg.hi * 1e-9 };
            grid.extend((0..=N).map(|i| lo * (rg.hi / lo).powf(i as f64 / N as f64)));
        }
        if let Some(v) = get(p, name) {
            grid.push(v);
        }
        grid.sort_by(f64::total_cmp);
        grid.dedup();
    }
    let flags: Vec<bool> = grid.iter().map(|&v| ok(v)).collect();
    // Boundary between a valid point a and an invalid point b, on the valid side.
    let refine = |mut a: f64, mut b: f64| {
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if m == a || m == b {
                break;
            }
            if ok(m) { a = m } else { b = m }
        }
        a
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i < grid.len() {
        if !flags[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < grid.len() && flags[i + 1] {
            i += 1;
        }
        let (mut lo, mut hi) = (grid[start], grid[i]);
        if !rg.integer {
            if start > 0 {
                lo = refine(lo, grid[start - 1]);
            }
            if i + 1 < grid.len() {
                hi = refine(hi, grid[i + 1]);
            }
        }
        // A valid point alone (0 = derived, say) whose neighbourhood is invalid.
        if hi - lo < 1e-9 * (rg.hi - rg.lo) {
            hi = lo;
        }
        out.push((lo, hi));
        i += 1;
    }
    out
}

/// Rounds an interval inward to 4 significant digits in display units, so that the values
/// shown are valid.
fn round_inward(name: &str, lo: f64, hi: f64) -> (f64, f64) {
    let f = range(name).map_or(1.0, |r| r.factor);
    let round = |x: f64, up: bool| {
        let xd = x * f;
        if xd == 0.0 || !xd.is_finite() {
            return x;
        }
        let s = 10f64.powf(xd.abs().log10().floor() - 3.0);
        let y = if up {
            (xd / s).ceil()
        } else {
            (xd / s).floor()
        };
        y * s / f
    };
    let (l, h) = (round(lo, true), round(hi, false));
    if l <= h { (l, h) } else { (lo, hi) }
}

impl ModelParams {
    /// Checks every parameter, own ranges first, then the combinations (`validate`); the
    /// refusal names the parameter the user set.
    pub fn validate(&self) -> Result<(), ParamError> {
        validate(self)
    }
}

/// Validates all parameters: own ranges first, then the combinations; the first refusal
/// names the parameter the user set and what would be valid.
pub fn validate(p: &ModelParams) -> Result<(), ParamError> {
    for rg in RANGES {
        check_own(rg.name, get(p, rg.name).expect("every range has a value"))?;
    }
    let Some(why) = combination_error(p) else {
        return Ok(());
    };
    let defaults = ModelParams::default();
    let mut changed = Vec::new();
    let mut others = Vec::new();
    for name in COMBINED {
        let iv = valid_intervals(p, name);
        if iv.is_empty() {
            continue;
        }
        if get(p, name) != get(&defaults, name) {
            changed.push((*name, iv));
        } else {
            others.push((*name, iv));
        }
    }
    let blamed = if changed.is_empty() { others } else { changed };
    let Some((first, _)) = blamed.first() else {
        return Err(ParamError::range(
            "geometry",
            f64::NAN,
            &format!("{why} (no single parameter can make it valid)"),
        ));
    };
    let text: Vec<String> = blamed
        .iter()
        .map(|(name, iv)| {
            let parts: Vec<String> = iv
                .iter()
                .map(|&(lo, hi)| {
                    let (lo, hi) = round_inward(name, lo, hi);
                    show_interval(name, lo, hi)
                })
                .collect();
            format!("{name} {}", parts.join(" or "))
        })
        .collect();
    let value = get(p, first).unwrap_or(f64::NAN);
    Err(ParamError::range(
        first,
        value,
        &format!(
            "{} with the other parameters as set: the pair needs {why}",
            text.join("; or ")
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refusal(f: impl FnOnce(&mut ModelParams)) -> String {
        let mut p = ModelParams::default();
        f(&mut p);
        validate(&p).expect_err("refused").to_string()
    }

    #[test]
    fn defaults_are_valid() {
        assert!(validate(&ModelParams::default()).is_ok());
    }

    /// The five refusals of the trust issue, each naming what the user set, its value and
    /// what would be valid in display units.
    #[test]
    fn m_n_nan_names_m_n_in_mm() {
        let m = refusal(|p| p.pair.m_n = f64::NAN);
        assert!(m.starts_with("parameter m_n = NaN mm is invalid"), "{m}");
        assert!(m.contains("0.1 to 200 mm"), "{m}");
    }

    #[test]
    fn x2_minus_one_names_x2_and_its_valid_interval() {
        let m = refusal(|p| p.pair.x2 = -1.0);
        assert!(
            m.starts_with("parameter x2 = -1 is invalid: valid is x2 -0."),
            "{m}"
        );
        assert!(m.contains("with the other parameters as set"), "{m}");
        let mut p = ModelParams::default();
        let iv = valid_intervals(&p, "x2");
        assert_eq!(iv.len(), 1);
        let (lo, hi) = iv[0];
        assert!(lo > -1.0 && lo < 0.0 && hi > 0.0, "{lo} {hi}");
        p.pair.x2 = lo;
        assert!(validate(&p).is_ok());
        p.pair.x2 = lo - 1e-6;
        assert!(validate(&p).is_err());
    }

    #[test]
    fn alpha_n_at_its_minimum_names_alpha_n_in_degrees() {
        let m = refusal(|p| p.pair.alpha_n = 10f64.to_radians());
        assert!(
            m.starts_with("parameter alpha_n = 10 deg is invalid"),
            "{m}"
        );
        assert!(m.contains("deg with the other parameters as set"), "{m}");
        assert!(m.contains("undercut"), "{m}");
    }

    #[test]
    fn huge_centre_distance_names_a_w_in_mm() {
        let m = refusal(|p| p.pair.a_w = 1e30);
        assert!(m.starts_with("parameter a_w = 1e33 mm is invalid"), "{m}");
        assert!(m.contains("(its declared range)"), "{m}");
        // Inside the declared range but far too large for the pair: the combination names
        // a_w with the interval that gives ε_α ≥ 1 (about 700 to 778 mm here).
        let m = refusal(|p| p.pair.a_w = 5.0);
        assert!(
            m.starts_with("parameter a_w = 5000 mm is invalid: valid is a_w 0 mm or "),
            "{m}"
        );
        assert!(m.contains("ε_α"), "{m}");
    }

    #[test]
    fn unused_d_ca_nan_is_refused() {
        let m = refusal(|p| p.relief[0].d_ca = f64::NAN);
        assert!(m.starts_with("parameter d_Ca1 = NaN mm is invalid"), "{m}");
        let m = refusal(|p| p.relief[1].d_ca = -1.0);
        assert!(
            m.starts_with("parameter d_Ca2 = -1000 mm is invalid"),
            "{m}"
        );
    }

    #[test]
    fn every_parameter_non_finite_is_refused_by_name() {
        for rg in RANGES {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut p = ModelParams::default();
                set(&mut p, rg.name, bad);
                if rg.integer {
                    continue; // integers cannot hold NaN; their range is tested below
                }
                let e = validate(&p).expect_err(rg.name);
                assert_eq!(e.parameter, rg.name);
            }
            let mut p = ModelParams::default();
            set(&mut p, rg.name, rg.hi + (rg.hi.abs() * 1e-9).max(1.0));
            assert_eq!(validate(&p).unwrap_err().parameter, rg.name);
        }
    }

    #[test]
    fn own_range_before_combination() {
        // r_k1 beyond its own range with a module that would also refuse it in combination:
        // the own range of m_n comes first, then r_k1's.
        let m = refusal(|p| {
            p.pair.m_n = 1.0;
            p.r_k[0] = 1.0;
        });
        assert!(m.starts_with("parameter m_n = 1000 mm"), "{m}");
        let m = refusal(|p| p.r_k[0] = 0.004);
        assert!(
            m.starts_with("parameter r_k1 = 4 mm is invalid: valid is r_k1 0 to 3 mm"),
            "{m}"
        );
    }

    #[test]
    fn relief_start_diameter_outside_the_flank_names_d_ca_in_mm() {
        let m = refusal(|p| {
            p.relief[0].start = ReliefStart::Diameter;
            p.relief[0].d_ca = 0.1;
        });
        assert!(
            m.starts_with("parameter d_Ca1 = 100 mm is invalid: valid is d_Ca1 "),
            "{m}"
        );
        assert!(m.contains("mm with the other parameters as set"), "{m}");
    }
}
