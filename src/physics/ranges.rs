//! The declared range and display unit of every Real and Integer parameter, in SI units:
//! exactly the min/max and displayUnit of modelDescription.xml (tests/model_description.rs
//! walks the XML against this table both ways), and the formatting of values for messages.

/// The declared range of one Real or Integer parameter, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Parameter name (the FMU variable name).
    pub name: &'static str,
    /// Smallest valid value, SI.
    pub lo: f64,
    /// Largest valid value, SI.
    pub hi: f64,
    /// Display unit ("" for none): the description's displayUnit, else its unit.
    pub unit: &'static str,
    /// Factor from SI to the display unit.
    pub factor: f64,
    /// Integer-valued parameter.
    pub integer: bool,
}

const fn r(name: &'static str, lo: f64, hi: f64, unit: &'static str, factor: f64) -> Range {
    Range {
        name,
        lo,
        hi,
        unit,
        factor,
        integer: false,
    }
}

const fn int(name: &'static str, lo: f64, hi: f64) -> Range {
    Range {
        name,
        lo,
        hi,
        unit: "",
        factor: 1.0,
        integer: true,
    }
}

const DEG: f64 = 57.29577951308232;
const RPM: f64 = 9.549296585513721;

/// Own ranges of every Real and Integer parameter, in the order they are checked (the
/// geometry first: other checks depend on it).
pub const RANGES: &[Range] = &[
    int("z1", 6.0, 1000.0),
    int("z2", 6.0, 10000.0),
    r("m_n", 1e-4, 0.2, "mm", 1e3),
    r(
        "alpha_n",
        0.17453292519943295,
        0.6108652381980153,
        "deg",
        DEG,
    ),
    r("x1", -1.0, 1.5, "", 1.0),
    r("x2", -1.0, 1.5, "", 1.0),
    r("b", 1e-4, 2.0, "mm", 1e3),
    r("h_aP", 0.5, 1.5, "", 1.0),
    r("h_fP", 0.8, 2.0, "", 1.0),
    r("rho_fP", 0.0, 0.6, "", 1.0),
    r("d_a1", 0.0, 20.0, "mm", 1e3),
    r("d_a2", 0.0, 20.0, "mm", 1e3),
    r("a_w", 0.0, 20.0, "mm", 1e3),
    r("E", 1e9, 1e12, "N/mm2", 1e-6),
    r("nu", 0.0, 0.49, "", 1.0),
    r("J1", 1e-9, 1e6, "kg.m2", 1.0),
    r("J2", 1e-9, 1e6, "kg.m2", 1.0),
    r("C_a1", 0.0, 1e-3, "µm", 1e6),
    r("C_a2", 0.0, 1e-3, "µm", 1e6),
    r("d_Ca1", 0.0, 20.0, "mm", 1e3),
    r("d_Ca2", 0.0, 20.0, "mm", 1e3),
    r("r_k1", 0.0, 0.05, "mm", 1e3),
    r("r_k2", 0.0, 0.05, "mm", 1e3),
    r("p_ref", 1e3, 1e7, "N/mm", 1e-3),
    r("C_M", 0.1, 1.0, "", 1.0),
    r("c_prime", 0.0, 1e12, "N/(mm·µm)", 1e-9),
    r("b_s", 0.0, 2.0, "mm", 1e3),
    r("s_R", 0.0, 1.0, "mm", 1e3),
    r("zeta", 0.0, 1.0, "", 1.0),
    r("K_pair", 0.0, 1e9, "N.s/m", 1.0),
    r("j_bn", 0.0, 1.0, "mm", 1e3),
    r("phi1_start", -1e3, 1e3, "deg", DEG),
    r("w1_start", -1e4, 1e4, "rpm", RPM),
    r("tol", 1e-13, 1e-3, "", 1.0),
    r("F_nom", 0.0, 1e9, "kN", 1e-3),
];

/// The declared range of parameter `name`.
pub fn range(name: &str) -> Option<&'static Range> {
    RANGES.iter().find(|r| r.name == name)
}

/// A number for a message: 12 significant digits at most, shortest form.
pub fn num(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    if rounded.abs() >= 1e7 || rounded.abs() < 1e-4 {
        format!("{rounded:e}")
    } else {
        format!("{rounded}")
    }
}

/// A value of parameter `name` (SI) in its display unit, e.g. "12 mm".
pub fn show(name: &str, si: f64) -> String {
    match range(name) {
        Some(r) if !r.unit.is_empty() => format!("{} {}", num(si * r.factor), r.unit),
        Some(r) => num(si * r.factor),
        None => num(si),
    }
}

/// An interval of parameter `name` in display units: "0.1 to 200 mm".
pub fn show_interval(name: &str, lo: f64, hi: f64) -> String {
    let r = range(name).expect("parameter with a range");
    let unit = if r.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", r.unit)
    };
    if lo == hi {
        format!("{}{unit}", num(lo * r.factor))
    } else {
        format!("{} to {}{unit}", num(lo * r.factor), num(hi * r.factor))
    }
}
