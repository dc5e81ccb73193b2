//! Wheel–rail creep force after Polach's method for traction at the adhesion limit
//! (O. Polach, "Creep forces in simulations of traction vehicles running on adhesion limit",
//! Wear 258 (2005) 992–1000; docs/LOCODRIVE.md, "Wheelset on the rail").
//!
//! Per wheel, longitudinal creep only (no lateral creep, no spin):
//!   F = (2 Q μ / π) · [ k_A ε / (1 + (k_A ε)²) + arctan(k_S ε) ],
//!   ε = (π/4) · f11 · s / (Q μ),  μ = μ0 · [ (1 − A) e^(−B w) + A ],
//! with Q the wheel load (N), s the creepage, w = |slip velocity| (m/s), f11 = G a b c11
//! Kalker's linear creep coefficient (N). At small creepage F → (k_A + k_S)/2 · f11 · s, so
//! k_A = k_S = 1 is Kalker's linear theory.

use crate::params::LocoParams;

/// Friction coefficient at slip velocity `w` (m/s): falls from μ0 to A·μ0 as the slip grows.
pub fn friction(p: &LocoParams, w: f64) -> f64 {
    p.mu0 * ((1.0 - p.polach_a) * (-p.polach_b * w.abs()).exp() + p.polach_a)
}

/// Creepage: slip velocity over rolling speed, the rolling speed kept above `v_creep_min`
/// (m/s) so that it stays finite at standstill.
pub fn creepage(p: &LocoParams, slip_velocity: f64, v: f64) -> f64 {
    slip_velocity / v.abs().max(p.v_creep_min)
}

/// Longitudinal creep force of the wheelset (both wheels), N, positive driving the train,
/// for slip velocity `slip` = ω_w·R_w − v (m/s) at train speed `v` (m/s).
pub fn creep_force(p: &LocoParams, slip: f64, v: f64) -> f64 {
    let q = p.wheel_load();
    let mu = friction(p, slip);
    let s = creepage(p, slip, v);
    let eps = std::f64::consts::FRAC_PI_4 * p.f11 * s / (q * mu);
    let ka = p.polach_ka * eps;
    let f =
        2.0 * q * mu / std::f64::consts::PI * (ka / (1.0 + ka * ka) + (p.polach_ks * eps).atan());
    2.0 * f
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small creepage: the slope is (k_A + k_S)/2 · f11 per wheel (the Kalker limit).
    #[test]
    fn small_creep_slope_is_the_kalker_limit() {
        let p = LocoParams::default();
        let v = 20.0;
        let s = 1e-7;
        let f = creep_force(&p, s * v, v);
        let expect = 2.0 * (p.polach_ka + p.polach_ks) / 2.0 * p.f11 * s;
        assert!((f / expect - 1.0).abs() < 1e-6, "{f} vs {expect}");
        assert_eq!(creep_force(&p, -s * v, v), -f);
    }

    /// Below μ0 times the axle load at every creepage (for k_A ≥ k_S the bracket stays below
    /// π/2); a maximum between 0.1 % and 10 % creepage and a falling branch beyond it, as
    /// μ falls with the slip velocity (traction at the adhesion limit).
    #[test]
    fn saturates_below_the_friction_limit_and_falls() {
        let p = LocoParams::default();
        let v = 10.0;
        let axle = 2.0 * p.wheel_load();
        let mut best = (0.0, 0.0);
        for k in 1..4000 {
            let s = k as f64 * 1e-4;
            let f = creep_force(&p, s * v, v);
            assert!(f > 0.0 && f < p.mu0 * axle, "s = {s}: {f}");
            if f > best.1 {
                best = (s, f);
            }
        }
        assert!(best.0 > 1e-3 && best.0 < 0.1, "maximum at s = {}", best.0);
        assert!(creep_force(&p, 0.3 * v, v) < 0.9 * best.1);
        assert!(friction(&p, 100.0) < p.mu0 * (p.polach_a + 1e-6));
    }
}
