//! Tip relief (profile modification at the tip, docs/MODEL.md, "Tip relief"): amount C_a, start (long, short or
//! an explicit diameter) and shape (linear or parabolic in roll length), per gear. The
//! modification is measured normal to the involute, i.e. along the line of action.

use super::error::ParamError;
use super::geometry::GearPairGeometry;
use serde::{Deserialize, Serialize};

/// Where the relief starts (FMU enumeration items in brackets).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ReliefStart {
    /// (1) At the single contact point (pinion: D, wheel: B): the whole double-contact zone.
    Long,
    /// (2) Half of the double-contact zone.
    Short,
    /// (3) At the start diameter d_Ca of the spec.
    Diameter,
}

/// Shape of the relief between its start and the tip.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ReliefShape {
    /// (1) Linear in roll length.
    Linear,
    /// (2) Parabolic (quadratic) in roll length.
    Parabolic,
}

/// Relief of one gear as given by the user.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReliefSpec {
    /// Amount at the tip, m.
    pub amount: f64,
    /// Start of relief.
    pub start: ReliefStart,
    /// Start diameter d_Ca, m (used with ReliefStart::Diameter).
    pub d_ca: f64,
    /// Shape.
    pub shape: ReliefShape,
}

impl ReliefSpec {
    /// No relief.
    pub fn none() -> Self {
        Self {
            amount: 0.0,
            start: ReliefStart::Long,
            d_ca: 0.0,
            shape: ReliefShape::Linear,
        }
    }
}

/// A gear's relief resolved on its own roll length ρ (distance from its base-circle tangent
/// point along the line of action): C(ρ) = C_a ((ρ − ρ_s)/(ρ_a − ρ_s))^k for ρ > ρ_s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Relief {
    /// Amount at the tip, m.
    pub amount: f64,
    /// Roll length of the start of relief, m.
    pub rho_start: f64,
    /// Roll length of the tip, m.
    pub rho_tip: f64,
    /// Exponent: 1 linear, 2 parabolic.
    pub exponent: i32,
}

impl Relief {
    /// Resolves the relief of gear 1 (pinion) or 2 (wheel) on the pair geometry.
    pub fn resolve(
        spec: &ReliefSpec,
        geo: &GearPairGeometry,
        gear: u8,
    ) -> Result<Self, ParamError> {
        let (rb, ra, name) = if gear == 1 {
            (geo.r_b1, geo.r_a1, "d_Ca1")
        } else {
            (geo.r_b2, geo.r_a2, "d_Ca2")
        };
        let rho_tip = (ra * ra - rb * rb).sqrt();
        // Roll length of gear `gear` at path position g (from A).
        let rho_at = |g: f64| {
            if gear == 1 {
                geo.t1a + g
            } else {
                geo.t1t2 - geo.t1a - g
            }
        };
        let double = geo.g_alpha - geo.p_b;
        let rho_start = match spec.start {
            // Pinion tip is at E: long starts at D (g = p_b); wheel tip at A: starts at B.
            ReliefStart::Long => rho_at(if gear == 1 { geo.p_b } else { double }),
            ReliefStart::Short => rho_at(if gear == 1 {
                geo.p_b + 0.5 * double
            } else {
                0.5 * double
            }),
            ReliefStart::Diameter => {
                let d = spec.d_ca;
                let r = d / 2.0;
                if !(r > rb && r < ra) {
                    return Err(ParamError::range(
                        name,
                        d,
                        &format!(
                            "between the base and tip diameters ({} m, {} m)",
                            2.0 * rb,
                            2.0 * ra
                        ),
                    ));
                }
                (r * r - rb * rb).sqrt()
            }
        };
        Ok(Self {
            amount: spec.amount,
            rho_start,
            rho_tip,
            exponent: match spec.shape {
                ReliefShape::Linear => 1,
                ReliefShape::Parabolic => 2,
            },
        })
    }

    /// Modification at roll length ρ (m), m.
    pub fn at(&self, rho: f64) -> f64 {
        if self.amount == 0.0 || rho <= self.rho_start {
            return 0.0;
        }
        let t = (rho - self.rho_start) / (self.rho_tip - self.rho_start);
        self.amount * t.powi(self.exponent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::geometry::GearPairInput;

    /// A linear relief of 50 µm from `start` (at diameter d_ca, m, for an explicit start).
    fn linear_50um(start: ReliefStart, d_ca: f64) -> ReliefSpec {
        ReliefSpec {
            amount: 50e-6,
            start,
            d_ca,
            shape: ReliefShape::Linear,
        }
    }

    #[test]
    fn long_relief_starts_at_the_single_contact_points() {
        let geo = GearPairGeometry::new(&GearPairInput::locomotive()).unwrap();
        let spec = linear_50um(ReliefStart::Long, 0.0);
        let r1 = Relief::resolve(&spec, &geo, 1).unwrap();
        let r2 = Relief::resolve(&spec, &geo, 2).unwrap();
        // Pinion: zero at D (g = p_b), full amount at E.
        assert_eq!(r1.at(geo.t1a + geo.p_b), 0.0);
        assert!((r1.at(geo.t1a + geo.g_alpha) - 50e-6).abs() < 1e-15);
        // Wheel: zero at B, full amount at A; half-way linear.
        let g_b = geo.g_alpha - geo.p_b;
        assert!(r2.at(geo.t1t2 - geo.t1a - g_b).abs() < 1e-18);
        assert!((r2.at(geo.t1t2 - geo.t1a) - 50e-6).abs() < 1e-15);
        assert!((r2.at(geo.t1t2 - geo.t1a - 0.5 * g_b) - 25e-6).abs() < 1e-12);
        let p = Relief::resolve(
            &ReliefSpec {
                shape: ReliefShape::Parabolic,
                ..spec
            },
            &geo,
            2,
        )
        .unwrap();
        assert!((p.at(geo.t1t2 - geo.t1a - 0.5 * g_b) - 12.5e-6).abs() < 1e-12);
    }

    #[test]
    fn start_diameter_outside_the_flank_is_refused() {
        let geo = GearPairGeometry::new(&GearPairInput::locomotive()).unwrap();
        let spec = linear_50um(ReliefStart::Diameter, 0.9);
        assert_eq!(
            Relief::resolve(&spec, &geo, 1).unwrap_err().parameter,
            "d_Ca1"
        );
    }
}
