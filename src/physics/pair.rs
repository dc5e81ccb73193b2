//! The pair force model: a tooth pair's position, its contact status and the contact mode of
//! the mesh, the pair damping, and the forces of one pair at a state (docs/MODEL.md: pair
//! forces on the compression w_j = Δσ − δ_j).

use super::params::ModelParams;
use serde::{Deserialize, Serialize};

/// ⌊x⌋ for |x| < 2^62 without a libm call (x86-64's baseline has no rounding instruction);
/// NaN gives 0.
#[inline]
pub fn fast_floor(x: f64) -> i64 {
    let i = x as i64;
    if (i as f64) > x { i - 1 } else { i }
}

/// ⌈x⌉ for |x| < 2^62 without a libm call; NaN gives 0.
#[inline]
pub fn fast_ceil(x: f64) -> i64 {
    -fast_floor(-x)
}

/// Position of one tooth pair on the line of action.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PairPosition {
    /// Pair index: increases by one for each pair entering; pair j is pinion tooth j mod z1.
    pub index: i64,
    /// Roll length from A, m.
    pub g: f64,
}

/// Force and state of one pair in contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce {
    /// Where the pair is.
    pub pos: PairPosition,
    /// Compression w_j = Δσ − δ_j, m (> 0 in contact).
    pub compression: f64,
    /// Elastic force P_j, N.
    pub elastic: f64,
    /// Total pair force F_j = max(0, P_j + D_j), N.
    pub force: f64,
    /// Tangent stiffness dP_j/dw, N/m.
    pub tangent_stiffness: f64,
}

/// How pair damping is computed. It depends on ζ and the mesh eigenfrequency ω_s (known only
/// once the nominal load is), so it belongs to the simulation, not to the shared mesh tables.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Damping {
    /// K_j = c · k_j with c = 2ζ/ω_s (s): proportional to the pair's tangent stiffness.
    StiffnessProportional(f64),
    /// One constant coefficient per pair, N·s/m.
    Constant(f64),
}

impl Damping {
    /// No damping (static analyses).
    pub const NONE: Damping = Damping::Constant(0.0);

    /// The damping of the parameters for mesh eigenfrequency ω_s (rad/s): constant per pair
    /// (`k_pair`) or stiffness-proportional with 2ζ/ω_s (0 for ω_s ≤ 0).
    pub fn from_params(p: &ModelParams, omega_s: f64) -> Self {
        if p.damping_constant {
            Damping::Constant(p.k_pair)
        } else if omega_s > 0.0 {
            Damping::StiffnessProportional(2.0 * p.zeta / omega_s)
        } else {
            Damping::StiffnessProportional(0.0)
        }
    }

    /// Damping force (N) of a pair of tangent stiffness k (N/m) compressed at rate ẇ (m/s).
    pub fn force(&self, k: f64, w_dot: f64) -> f64 {
        match *self {
            Damping::StiffnessProportional(c) => c * k * w_dot,
            Damping::Constant(c) => c * w_dot,
        }
    }
}

/// Backlash from which on the back flanks are switched off, m.
pub const BACKLASH_OFF: f64 = 0.01;

/// Which flank pair: drive (Δσ > 0 compresses it) or coast (back flanks, Δσ < −j_bn).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Flank {
    /// Drive flanks.
    #[default]
    Drive,
    /// Coast (back) flanks.
    Coast,
}

/// Contact status of a pair that touches (w > 0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Contact {
    /// Elastic plus damping force is positive: the pair pushes.
    #[default]
    Pushing,
    /// Damping would make the force negative: the pair carries nothing (teeth do not pull).
    Clipped,
}

/// Most pairs that can touch at once (both flanks).
pub const MAX_PAIRS: usize = 8;

/// The contact mode of the mesh: which pairs touch and how. Between switching events the
/// right-hand side is smooth in each mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Mode {
    n: usize,
    pairs: [(Flank, i64, Contact); MAX_PAIRS],
    /// Per pair, the piece of the contact function between its kinks (`RollTable::piece`)
    /// the pair is on: crossing a kink (the start of a relief) is a switch of mode too.
    pieces: [u8; MAX_PAIRS],
}

impl Mode {
    /// The pairs of the mode.
    pub fn pairs(&self) -> &[(Flank, i64, Contact)] {
        &self.pairs[..self.n.min(MAX_PAIRS)]
    }

    /// Whether the number of pairs is possible (a deserialized mode may say otherwise).
    pub fn is_consistent(&self) -> bool {
        self.n <= MAX_PAIRS
    }

    /// The pieces, writable (tests that corrupt a state).
    #[cfg(test)]
    pub(crate) fn pieces_mut(&mut self) -> &mut [u8] {
        let n = self.n.min(MAX_PAIRS);
        &mut self.pieces[..n]
    }

    /// The contact-function piece of each pair of `pairs()`.
    pub fn pieces(&self) -> &[u8] {
        &self.pieces[..self.n.min(MAX_PAIRS)]
    }

    /// Whether this mode (at the end of a step frozen in `start`) has the same force law as
    /// `start` and differs from it only by clipped pairs that stopped touching: the same
    /// pushing pairs on the same pieces, and no pair that `start` did not have. Such a step
    /// needs no event (the clipped pairs carried nothing before and carry nothing after).
    pub fn same_forces_leaving_clipped(&self, start: &Mode) -> bool {
        let pushing = |m: &Mode| {
            let mut v = [(Flank::Drive, 0i64, 0u8); MAX_PAIRS];
            let mut n = 0;
            for (p, &piece) in m.pairs().iter().zip(m.pieces()) {
                if p.2 == Contact::Pushing {
                    v[n] = (p.0, p.1, piece);
                    n += 1;
                }
            }
            (v, n)
        };
        let known =
            |p: &(Flank, i64, Contact)| start.pairs().iter().any(|q| q.0 == p.0 && q.1 == p.1);
        pushing(self) == pushing(start) && self.pairs().iter().all(known)
    }

    pub(crate) fn push(&mut self, p: (Flank, i64, Contact), piece: u8) {
        if self.n < MAX_PAIRS {
            self.pairs[self.n] = p;
            self.pieces[self.n] = piece;
            self.n += 1;
        }
    }
}

/// One pair's forces at a state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairEval {
    /// Flank and index.
    pub flank: Flank,
    /// Pair index.
    pub index: i64,
    /// Roll length on its line of action, m.
    pub g: f64,
    /// Compression, m.
    pub w: f64,
    /// Elastic force, N.
    pub elastic: f64,
    /// Damping force, N.
    pub damping: f64,
    /// Tangent stiffness dP/dw of the elastic force, N/m.
    pub stiffness: f64,
}

impl PairEval {
    /// Status, None when not touching.
    pub fn contact(&self) -> Option<Contact> {
        if self.w <= 0.0 {
            None
        } else if self.elastic + self.damping > 0.0 {
            Some(Contact::Pushing)
        } else {
            Some(Contact::Clipped)
        }
    }

    /// Force carried, N (≥ 0, acting on the flank's own side).
    pub fn force(&self) -> f64 {
        match self.contact() {
            Some(Contact::Pushing) => self.elastic + self.damping,
            _ => 0.0,
        }
    }
}
