//! Numbers in messages: short and exact enough to act on, never hundreds of digits.

/// `x` for a message: as Rust writes it (the shortest form that reads back as `x`: 200,
/// 0.625, 2000000000000, NaN, inf) when that is at most 16 characters, else in six
/// significant digits like C's `%.6g` with Rust's exponent form (1e300, -2e156, 8.78e83,
/// 1e-300, 0.3 for 0.30000000000000004): never the 301 digits Rust writes for 1e300.
pub fn short(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 16 {
        return plain;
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

/// `x` as `short` writes it when that reads back as `x`, else all the digits that tell it
/// from its neighbours (Rust's shortest round-trip form, with an exponent when large): for
/// messages that compare two numbers that may differ in the seventh digit.
pub fn exact(x: f64) -> String {
    let s = short(x);
    if s.parse::<f64>() == Ok(x) || x.is_nan() {
        s
    } else {
        format!("{x:?}")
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
            (1e-6, "0.000001"),
            (1.5e-5, "0.000015"),
            (123456.7, "123456.7"),
            (1e12, "1000000000000"),
            (1e17, "1e17"),
            (1e-300, "1e-300"),
            (0.1 + 0.2, "0.3"),
            (999999.9999999999, "1e6"),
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
        assert_eq!(super::exact(1.0000001), "1.0000001");
        assert_eq!(super::exact(0.5), "0.5");
        assert_eq!(super::exact(1e300), "1e300");
    }
}
