//! The frozen-mode mesh force prepared once per internal step (docs/NUMERICS.md, "Smooth
//! tables"): the same function as `Mesh::mesh_force_in_mode`, with each pushing pair's
//! roll-length offset, contact-function piece and stiffness rule looked up once, for the
//! linear pair laws and the precomputed non-linear one (`pair_law.rs`). The law is chosen
//! once per step (`FrozenForce` is one of two monomorphic prepared forces), so that the
//! loop over the pairs of a linear law is what it was before the non-linear law had one.

use super::integrator::State;
use super::mesh::Mesh;
use super::pair::{BACKLASH_OFF, Contact, Damping, Flank, Mode};
use super::pair_law::NonlinearTable;
use super::stiffness::PairLaw;
use super::table::{PieceView, RollTable};
use std::cell::Cell;

/// One pushing pair of a frozen mode (`Mesh::frozen_force`): roll length g = g0 + dg/dφ1 · φ1,
/// compression w = sign · Δσ − offset − δ(g) on its piece; the law's roll-length
/// coefficient continued past A and E or, beyond them, held at its end value.
#[derive(Clone, Copy, Debug, Default)]
struct FrozenPair {
    g0: f64,
    dg_dphi: f64,
    sign: f64,
    offset: f64,
    view: PieceView,
    /// The coefficient held beyond A or E (`FrozenLaw::held`); None inside A..E.
    held: Option<f64>,
}

/// Most pushing pairs a prepared frozen force holds (more take `mesh_force_in_mode`).
const FROZEN_PAIRS: usize = 4;

/// A pair law as the prepared frozen force evaluates it.
trait FrozenLaw: Copy {
    /// The law's coefficient of the roll length held at roll length g (m; 0 or g_α) for
    /// face width b (m).
    fn held(&self, g: f64, b: f64) -> f64;
    /// P (N) and dP/dw (N/m) of pair p at roll length g (m), compression w (m), face width
    /// b (m).
    fn force(&self, p: &FrozenPair, g: f64, w: f64, b: f64) -> (f64, f64);
}

/// A linear law, P = c(g) b w; the held coefficient is the pair stiffness c b (N/m).
#[derive(Clone, Copy)]
struct Linear<'a>(&'a RollTable);

impl FrozenLaw for Linear<'_> {
    #[inline(always)]
    fn held(&self, g: f64, b: f64) -> f64 {
        self.0.value_clamped(g) * b
    }

    #[inline(always)]
    fn force(&self, p: &FrozenPair, g: f64, w: f64, b: f64) -> (f64, f64) {
        let k = match p.held {
            Some(k) => k,
            None => self.0.value_at(g, true) * b,
        };
        (k * w, k)
    }
}

/// The precomputed non-linear law with its table of s(g) (the held coefficient, 1/m) and,
/// where its table ends, the law to solve (held at A or E: the end nearer to g).
#[derive(Clone, Copy)]
struct Nonlinear<'a> {
    table: &'a NonlinearTable,
    s: &'a RollTable,
    law: &'a PairLaw,
    g_alpha: f64,
}

impl FrozenLaw for Nonlinear<'_> {
    #[inline(always)]
    fn held(&self, g: f64, _b: f64) -> f64 {
        self.s.value_clamped(g)
    }

    #[inline(always)]
    fn force(&self, p: &FrozenPair, g: f64, w: f64, b: f64) -> (f64, f64) {
        let (s, g_law, extrapolate) = match p.held {
            Some(s) if g < 0.5 * self.g_alpha => (s, 0.0, false),
            Some(s) => (s, self.g_alpha, false),
            None => (self.table.s_of(self.s, g), g, true),
        };
        self.table.force_with(s, w, b, || {
            self.law.solved_force_at(g_law, w, b, extrapolate)
        })
    }
}

/// The frozen-mode mesh force of one internal step for one kind of law.
struct Prepared<'a, L> {
    mesh: &'a Mesh,
    law: L,
    damping: Damping,
    n: usize,
    pairs: [FrozenPair; FROZEN_PAIRS],
    /// Per pair, (flank, index) and the least compression w (m) of all evaluations so far.
    least_w: [(Flank, i64, Cell<f64>); FROZEN_PAIRS],
}

/// The frozen-mode mesh force of one internal step (`Mesh::frozen_force`).
pub struct FrozenForce<'a>(Kind<'a>);

enum Kind<'a> {
    Linear(Prepared<'a, Linear<'a>>),
    Nonlinear(Prepared<'a, Nonlinear<'a>>),
}

impl Mesh {
    /// The frozen-mode force of `mode` prepared for repeated evaluation within one step
    /// (the same function as `mesh_force_in_mode`, with each pushing pair's roll-length
    /// offset, contact-function piece and stiffness rule looked up once); None for a
    /// non-linear law that is not precomputed and for more than four pushing pairs, which
    /// take `mesh_force_in_mode`.
    pub fn frozen_force(&self, damping: Damping, mode: &Mode) -> Option<FrozenForce<'_>> {
        let kind = match &self.law {
            PairLaw::Linear { c } => Kind::Linear(self.prepare(Linear(c), damping, mode)?),
            PairLaw::Nonlinear { table, .. } => {
                let law = Nonlinear {
                    table,
                    s: table.s_table()?,
                    law: &self.law,
                    g_alpha: self.geo.g_alpha,
                };
                Kind::Nonlinear(self.prepare(law, damping, mode)?)
            }
        };
        Some(FrozenForce(kind))
    }

    #[inline(always)]
    fn prepare<L: FrozenLaw>(
        &self,
        law: L,
        damping: Damping,
        mode: &Mode,
    ) -> Option<Prepared<'_, L>> {
        let cf = &self.contact_function;
        let (rb1, pb, g_alpha) = (self.geo.r_b1, self.geo.p_b, self.geo.g_alpha);
        let half_cell = 0.5 * cf.spacing();
        let mut ff = Prepared {
            mesh: self,
            law,
            damping,
            n: 0,
            pairs: [FrozenPair::default(); FROZEN_PAIRS],
            least_w: std::array::from_fn(|_| (Flank::Drive, 0, Cell::new(f64::INFINITY))),
        };
        for (&(flank, j, status), &piece) in mode.pairs().iter().zip(mode.pieces()) {
            if status != Contact::Pushing {
                continue;
            }
            if ff.n == FROZEN_PAIRS {
                return None;
            }
            let (lo, hi) = cf.piece_bounds(piece);
            // The stiffness rule of `pair_eval_in_piece`.
            let held_at = if hi <= half_cell {
                Some(0.0)
            } else if lo >= g_alpha - half_cell {
                Some(g_alpha)
            } else {
                None
            };
            let (g0, dg_dphi, sign, offset) = match flank {
                Flank::Drive => (self.geo.g_c - j as f64 * pb, rb1, 1.0, 0.0),
                Flank::Coast => (
                    self.coast_offset + j as f64 * pb,
                    -rb1,
                    -1.0,
                    self.backlash.unwrap_or(BACKLASH_OFF),
                ),
            };
            ff.pairs[ff.n] = FrozenPair {
                g0,
                dg_dphi,
                sign,
                offset,
                view: cf.piece_view(piece),
                held: held_at.map(|g| law.held(g, self.b)),
            };
            ff.least_w[ff.n].0 = flank;
            ff.least_w[ff.n].1 = j;
            ff.n += 1;
        }
        Some(ff)
    }
}

impl<L: FrozenLaw> Prepared<'_, L> {
    #[inline(always)]
    fn force(&self, y: &State) -> f64 {
        let (phi1, w1, dsigma, dsigma_dot) = (y[0], y[1], y[2], y[3]);
        let m = self.mesh;
        let mut f = 0.0;
        for (p, least) in self.pairs[..self.n].iter().zip(&self.least_w) {
            let g = p.g0 + p.dg_dphi * phi1;
            let (delta, ddelta) = m.contact_function.eval_view(&p.view, g);
            let w = p.sign * dsigma - p.offset - delta;
            if w < least.2.get() {
                least.2.set(w);
            }
            let w_dot = p.sign * dsigma_dot - ddelta * p.dg_dphi * w1;
            let (elastic, k) = self.law.force(p, g, w, m.b);
            let fj = elastic + self.damping.force(k, w_dot);
            f += p.sign * fj;
        }
        f
    }

    fn least_compression(&self, flank: Flank, j: i64) -> Option<f64> {
        self.least_w[..self.n]
            .iter()
            .find(|x| x.0 == flank && x.1 == j)
            .map(|x| x.2.get())
    }
}

impl FrozenForce<'_> {
    /// F_N (N) at the state y = [φ1, ω1, Δσ, Δσ̇] (rad, rad/s, m, m/s).
    #[inline]
    pub fn force(&self, y: &State) -> f64 {
        match &self.0 {
            Kind::Linear(f) => f.force(y),
            Kind::Nonlinear(f) => f.force(y),
        }
    }

    /// The least compression w (m) of pushing pair j of the flank over all evaluations of
    /// `force` so far (the stages of the step's trials), if the pair is one of this force's.
    pub fn least_compression(&self, flank: Flank, j: i64) -> Option<f64> {
        match &self.0 {
            Kind::Linear(f) => f.least_compression(flank, j),
            Kind::Nonlinear(f) => f.least_compression(flank, j),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::integrator::State;
    use super::super::mesh::{Damping, Mesh};
    use super::super::params::{ModelParams, StiffnessModel};

    /// The prepared force is `mesh_force_in_mode` (to rounding) for both kinds of law, with
    /// either damping, in the modes of states over a mesh cycle, also at states where the
    /// frozen pairs have left the window or let go (w < 0), and it records the least
    /// compression of each pushing pair.
    #[test]
    fn the_prepared_force_is_the_frozen_mode_force() {
        for model in [StiffnessModel::WbLinear, StiffnessModel::WbNonlinear] {
            let p = ModelParams {
                stiffness_model: model,
                ..Default::default()
            };
            let m = Mesh::new(&p).unwrap();
            let period = 2.0 * std::f64::consts::PI / p.pair.z1 as f64;
            let mut checked = 0;
            for damping in [Damping::StiffnessProportional(1e-5), Damping::Constant(2e4)] {
                for i in 0..400 {
                    let phi = period * i as f64 / 400.0;
                    let y = State::new(phi, 60.0, 20e-6 + 8e-6 * (i as f64).sin(), 0.02);
                    let mode = m.mode_at(damping, &y);
                    let Some(ff) = m.frozen_force(damping, &mode) else {
                        continue;
                    };
                    checked += 1;
                    if mode.pairs().is_empty() {
                        continue;
                    }
                    let mut least = f64::INFINITY;
                    for (dphi, ds) in [(0.0, 0.0), (0.3 * period, -1e-6), (-0.004, -30e-6)] {
                        let z = State::new(y[0] + dphi, y[1], y[2] + ds, y[3]);
                        let a = ff.force(&z);
                        let b = m.mesh_force_in_mode(damping, &mode, &z);
                        // The same arithmetic but for the roll length, g0 + r_b1 φ1 with
                        // g0 = g_c − j p_b instead of g_c + r_b1 φ1 − j p_b: a few roundings.
                        assert!(
                            (a - b).abs() <= 1e-12 * b.abs(),
                            "{model:?} {i}: {a} vs {b}"
                        );
                        let (flank, j, _) = mode.pairs()[0];
                        let g = m.pair_roll_length(flank, j, z[0]);
                        let w = z[2] - m.contact_function.eval_in_piece(g, mode.pieces()[0]).0;
                        least = least.min(w);
                    }
                    let (flank, j, c) = mode.pairs()[0];
                    if c == super::Contact::Pushing {
                        let recorded = ff.least_compression(flank, j).unwrap();
                        assert!((recorded - least).abs() < 1e-17, "{recorded} vs {least}");
                    }
                }
            }
            assert!(checked > 700, "{model:?}: {checked} modes");
        }
    }
}
