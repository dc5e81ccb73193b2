//! The check of the coupling at LocoDrive's ports: a swapped or mis-signed connection to
//! the gear pair (issue 21, item 5).
//!
//! LocoDrive has no gear-ratio parameter (its ports take whatever gear GearMesh models),
//! but it knows two things of the gear at its ports: a traction gear is a reduction
//! (i = z2/z1 > 1: the pinion on the motor side turns farther than the wheel), and in
//! GearMesh's convention both gears turn positively in the driving sense. The mesh's
//! deflection and backlash let the two angles depart from the ratio by far less than
//! `DEFLECTION_BOUND` at the pinion; a port motion that departs by more, however fast or
//! slow it accumulates, is not a gear at the ports as LocoDrive expects them.

/// Largest departure of the port angles from a reduction gear that a mesh's deflection can
/// explain, rad at the pinion: a tooth pitch of a 60-tooth pinion, over a hundred times
/// a mesh's deflection plus backlash.
pub const DEFLECTION_BOUND: f64 = 0.1;

/// The warning for a port motion since initialization that contradicts a traction gear at
/// the ports, if it does, from the port angles now (`phi`, rad), at initialization
/// (`phi_start`, rad) and the time (s): the wheel port turned farther than the pinion port
/// (ports likely swapped), or the two turned in opposite senses (a port likely mis-signed).
pub fn contradiction(phi: [f64; 2], phi_start: [f64; 2], t: f64) -> Option<String> {
    let a1 = phi[0] - phi_start[0];
    let a2 = phi[1] - phi_start[1];
    if a1 * a2 < 0.0 && a1.abs().min(a2.abs()) > DEFLECTION_BOUND {
        return Some(format!(
            "the port motion contradicts the gear at the ports: since initialization the pinion port phi1 turned by {a1:.4} rad and the wheel port phi2 by {a2:.4} rad (t = {t:.6} s), in opposite senses, beyond what the mesh's deflection can explain ({DEFLECTION_BOUND} rad): a port is likely mis-signed (GearMesh's phi2, w2 are positive in the wheel's own direction of motion; a driveline with one global sense of rotation connects the wheel with a sign change); warned once"
        ));
    }
    if a1 * a2 >= 0.0 && a2.abs() > a1.abs() + DEFLECTION_BOUND {
        return Some(format!(
            "the port motion contradicts the gear at the ports: since initialization the wheel port phi2 turned by {a2:.4} rad, farther than the pinion port phi1 ({a1:.4} rad, t = {t:.6} s), beyond what the mesh's deflection can explain ({DEFLECTION_BOUND} rad); a traction gear reduces the speed from pinion to wheel (z2/z1 > 1): the ports are likely swapped (phi1, w1 are the pinion's motion, GearMesh's outputs phi1, w1; phi2, w2 the wheel's); warned once"
        ));
    }
    None
}
