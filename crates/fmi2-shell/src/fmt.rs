//! Numbers in messages: short and exact enough to act on, never hundreds of digits.

/// `x` in at most six significant digits, like C's `%.6g` but with Rust's exponent form:
/// fixed notation from 1e-5 up to below 1e6 (trailing zeros dropped: 200, 0.625, 1.5e-7,
/// 1e300, -2.35e156), `NaN`, `inf` and `-inf` as Rust writes them.
pub fn short(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    // Rounded to six digits first: the exponent is that of the rounded value (999999.7 is
    // 1e6, not 999999.7).
    let sci = format!("{x:.5e}");
    let (mantissa, exp) = sci.split_once('e').expect("Rust's exponent form");
    let exp: i32 = exp.parse().expect("an integer exponent");
    if (-5..6).contains(&exp) {
        let decimals = (5 - exp) as usize;
        trim(&format!("{x:.decimals$}")).to_string()
    } else {
        format!("{}e{exp}", trim(mantissa))
    }
}

/// `s` without trailing zeros after a decimal point (and without the point if nothing is
/// left after it).
fn trim(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::short;

    /// Six significant digits at most, Rust's exponent form, special values as Rust's.
    #[test]
    fn short_forms() {
        let cases = [
            (1e300, "1e300"),
            (-2.0e156, "-2e156"),
            (8.78e83, "8.78e83"),
            (200.0, "200"),
            (-150.0, "-150"),
            (0.625, "0.625"),
            (1e-6, "1e-6"),
            (1.5e-5, "0.000015"),
            (123456.7, "123457"),
            (999999.7, "1e6"),
            (1e12, "1e12"),
            (std::f64::consts::PI, "3.14159"),
            (0.0, "0"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for (x, want) in cases {
            assert_eq!(short(x), want, "{x:e}");
        }
        assert!(short(-f64::MAX).len() <= 14);
    }
}
