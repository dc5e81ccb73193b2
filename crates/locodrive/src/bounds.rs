//! The bounds of what LocoDrive represents, as numbers (`crate::envelope` applies them; the
//! drive's internal step takes the train-speed bound for its resistance slope). They import
//! nothing, so both can.

/// Largest port angle taken, rad: 1e9 rad is 5 years at 6 rad/s and still resolves 1.2e-7
/// rad (f64 spacing); beyond it a shaft twist loses its digits in the angles.
pub const PHI_PORT_MAX: f64 = 1e9;
/// Largest port speed taken, rad/s (95 493 rpm, GearMesh's own w1_start range).
pub const W_PORT_MAX: f64 = 1e4;
/// Largest motor or wheelset speed of the envelope, rad/s: ten times the port range.
pub const W_ENVELOPE: f64 = 10.0 * W_PORT_MAX;
/// Largest train speed of the envelope, m/s: over six times the fastest train ever run
/// (167 m/s) and the set-speed range (150 m/s).
pub const V_ENVELOPE: f64 = 1e3;
