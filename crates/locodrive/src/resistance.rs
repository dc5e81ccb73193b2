//! The train's running resistance in the Davis form R = A + B·v + C·v² (Davis 1926; docs/LOCODRIVE.md,
//! "Train").

use crate::params::LocoParams;

/// Running resistance of the whole train at speed `v` (m/s), N, opposing the motion. The
/// constant term A acts like dry friction; it is regularized as A·v/√(v² + v_ε²) so that
/// the train at rest is not pushed backwards (v_ε = `LocoParams::v_eps`).
pub fn davis(p: &LocoParams, v: f64) -> f64 {
    let a = p.davis_a * v / (v * v + p.v_eps * p.v_eps).sqrt();
    a + p.davis_b * v + p.davis_c * v * v.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Far above v_ε the Davis quadratic; odd in v; zero at rest.
    #[test]
    fn davis_form() {
        let p = LocoParams::default();
        for v in [5.0, 20.0, 44.0] {
            let r = p.davis_a + p.davis_b * v + p.davis_c * v * v;
            // The regularization lowers the A term by a fraction v_ε²/(2v²) + O(v_ε⁴/v⁴).
            let bound = p.davis_a * p.v_eps * p.v_eps / (v * v);
            assert!((davis(&p, v) - r).abs() < bound, "{v}");
            assert!(davis(&p, v) < r);
            assert_eq!(davis(&p, -v), -davis(&p, v));
        }
        assert_eq!(davis(&p, 0.0), 0.0);
    }
}
