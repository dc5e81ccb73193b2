//! The tooth mesh (docs/MODEL.md, "Mesh"): the tables of one gear pair built from its
//! parameters, which pairs of both flanks can touch at a pinion angle, and the pair forces
//! and contact modes at a state (the per-pair model is in `pair.rs`, the static analyses —
//! s, ŝ, ε_t, c̃_γ, static transmission error — in `static_analysis.rs`).
//!
//! Every pair is described by one function of the roll length g (all pairs are identical for
//! ideal geometry): the contact function δ(g) and the single-pair stiffness c(g) per face
//! width, tabulated once over the contact window; outside the window a pair cannot touch.

use super::contact::ContactGeometry;
use super::geometry::GearPairGeometry;
use super::integrator::State;
use super::params::{ModelParams, ParamError, StiffnessModel};
use super::relief::Relief;
use super::stiffness::{PairLaw, iso_rim_factor, iso_single_stiffness};
use serde::{Deserialize, Serialize};

pub use super::frozen::FrozenForce;
pub use super::pair::{
    BACKLASH_OFF, Contact, Damping, Flank, MAX_PAIRS, Mode, PairEval, PairForce, PairPosition,
    fast_ceil, fast_floor,
};
pub use super::table::RollTable;
use super::table::{gauss3, least_squares_smooth};
pub use super::wb::{PairCompliance, wb_compliances};

/// Intervals of the contact function table over A..E (node spacing ≈ 8 µm for the
/// locomotive pair: interpolation error below 0.01 µm, see the contact tests).
pub const CONTACT_CELLS: usize = 8000;
/// Intervals of the stiffness tables over A..E.
pub const STIFFNESS_CELLS: usize = 400;
/// Degree of the least-squares polynomial through the tabulated Weber–Banaschek values.
pub const STIFFNESS_FIT_DEGREE: usize = 12;

/// The mesh of one gear pair: geometry, per-pair tables and damping.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Mesh {
    /// Pair geometry.
    pub geo: GearPairGeometry,
    /// Tip reliefs of pinion and wheel on their roll lengths.
    pub relief: [Relief; 2],
    /// Contact function δ(g), m; its window is where a pair can touch.
    pub contact_function: RollTable,
    /// Force law of a pair.
    pub law: PairLaw,
    /// Maximum single-pair stiffness per face width (secant at p_ref for wb_nonlinear), N/m².
    pub c_single_max: f64,
    /// Stiffness model in use.
    pub model: StiffnessModel,
    /// Face width, m.
    pub b: f64,
    /// Normal backlash j_bn, m; back flanks are off when None.
    pub backlash: Option<f64>,
    /// Roll length of coast pair 0 at φ1 = 0, m (coast roll lengths run from the wheel tip
    /// A' to the pinion tip E' of the coast line of action and decrease as φ1 grows).
    pub coast_offset: f64,
    /// Per contact-function cell, for the linear pair laws: the three-point Gauss integrals
    /// over the cell of 1, k(g) and k(g) δ(g) (k = c b the pair stiffness), so that the period
    /// means over cells fully in contact cost an addition (empty: evaluate the integrand).
    #[serde(skip)]
    pub(crate) cell_integrals: Vec<[f64; 3]>,
}

impl Mesh {
    /// Builds the mesh tables for validated parameters: reliefs, the contact function by
    /// rigid contact analysis, and the pair force law of the stiffness model.
    pub fn new(p: &ModelParams) -> Result<Self, ParamError> {
        p.validate()?;
        let geo = GearPairGeometry::new(&p.pair)?;
        let relief = [
            Relief::resolve(&p.relief[0], &geo, 1)?,
            Relief::resolve(&p.relief[1], &geo, 2)?,
        ];
        let contact_function =
            ContactGeometry::with_edge_radii(&geo, relief[0], relief[1], p.corner_contact, p.r_k)
                .tabulate(CONTACT_CELLS);
        let c_r = iso_rim_factor(p.b_s, p.s_r, p.pair.b, p.pair.m_n);
        let (law, c_single_max) = match p.stiffness_model {
            StiffnessModel::Constant => {
                let c_prime = if p.c_prime > 0.0 {
                    p.c_prime
                } else {
                    iso_single_stiffness(&geo, p.b_s, p.s_r)
                };
                let c = RollTable::from_fn(0.0, geo.g_alpha, 2, |_| c_prime);
                (PairLaw::Linear { c }, c_prime)
            }
            StiffnessModel::WbLinear | StiffnessModel::WbNonlinear => {
                let factor = p.c_m * c_r;
                let pc = wb_compliances(p, &geo, STIFFNESS_CELLS);
                // The Weber–Banaschek values carry a quadrature noise of about 1e-7 (relative)
                // from node to node: the compliances are replaced by their least-squares
                // polynomial of degree 12 (within 1e-7 of every value; a linear operation, so
                // the secant compliance stays the sum of the smoothed tooth and Hertz terms
                // and the two WB laws keep meeting at p_ref), interpolated by C² splines: the
                // smooth stiffness the step-size control of the order-8 integrator needs.
                let smooth = |v: Vec<f64>| least_squares_smooth(&v, STIFFNESS_FIT_DEGREE);
                let total = smooth(pc.iter().map(|x| x.total()).collect());
                let secant: Vec<f64> = total.iter().map(|t| factor / t).collect();
                let c_max = secant.iter().cloned().fold(0.0, f64::max);
                let table = |v: Vec<f64>| RollTable::new_spline(0.0, geo.g_alpha, v);
                let law = if p.stiffness_model == StiffnessModel::WbLinear {
                    PairLaw::Linear { c: table(secant) }
                } else {
                    PairLaw::nonlinear(
                        table(smooth(
                            pc.iter()
                                .map(|x| x.tooth1.total() + x.tooth2.total())
                                .collect(),
                        )),
                        table(smooth(pc.iter().map(|x| x.hertz.a).collect())),
                        pc[0].hertz.k,
                        factor,
                    )
                };
                (law, c_max)
            }
        };
        // Coast pair j is at the coast pitch point when the pinion has turned on from drive
        // pair j at C by its tooth thickness on the working pitch circle (zero backlash
        // geometry; the backlash j_bn comes on top).
        let r_w1 = geo.a_w * p.pair.z1 as f64 / (p.pair.z1 + p.pair.z2) as f64;
        let coast_offset = geo.g_c + geo.tooth_thickness(1, r_w1) * r_w1.recip() * geo.r_b1;
        let mut mesh = Self {
            b: p.pair.b,
            geo,
            relief,
            contact_function,
            law,
            c_single_max,
            model: p.stiffness_model,
            backlash: (p.j_bn < BACKLASH_OFF).then_some(p.j_bn),
            coast_offset,
            cell_integrals: Vec::new(),
        };
        if let PairLaw::Linear { .. } = mesh.law {
            let t = &mesh.contact_function;
            let dg = t.spacing();
            let ints = (0..t.values.len() - 1)
                .map(|i| {
                    let (a, b) = (t.g_lo + i as f64 * dg, t.g_lo + (i + 1) as f64 * dg);
                    let k = |g: f64| mesh.law.force(g, 1.0, mesh.b).1;
                    let d = |g: f64| t.value(g).unwrap_or(0.0);
                    // A kink cell is integrated piecewise, each side of the kink smooth.
                    let int = |f: &dyn Fn(f64) -> f64| match t.kink_in_cell(i) {
                        Some(m) => gauss3(a, m, f) + gauss3(m, b, f),
                        None => gauss3(a, b, f),
                    };
                    [int(&|_| 1.0), int(&k), int(&|g| k(g) * d(g))]
                })
                .collect();
            mesh.cell_integrals = ints;
        }
        Ok(mesh)
    }

    /// Roll length of pair 0 at pinion angle φ1 (φ1 = 0: pair 0 at the pitch point C), m.
    pub fn roll_length(&self, phi1: f64) -> f64 {
        self.geo.g_c + self.geo.r_b1 * phi1
    }

    /// The pairs whose roll position lies in the contact window at pinion angle φ1 (rad).
    pub fn pairs(&self, phi1: f64) -> impl Iterator<Item = PairPosition> + '_ {
        let u = self.roll_length(phi1);
        let (lo, hi) = (self.contact_function.g_lo, self.contact_function.g_hi);
        let pb = self.geo.p_b;
        let j_min = fast_ceil((u - hi) / pb);
        let j_max = fast_floor((u - lo) / pb);
        (j_min..=j_max).filter_map(move |j| {
            let g = u - j as f64 * pb;
            (g >= lo && g <= hi).then_some(PairPosition { index: j, g })
        })
    }

    /// Elastic force P(w; g) in N and tangent stiffness dP/dw in N/m of one pair with
    /// compression w > 0 at roll length g, or None if g is outside the window.
    pub fn elastic_pair_force(&self, g: f64, w: f64) -> Option<(f64, f64)> {
        self.contact_function.eval(g)?;
        Some(self.law.force(g, w, self.b))
    }

    /// Force of pair `pos` for travel error Δσ (m), its rate Δσ̇ (m/s) and pinion speed ω1
    /// (rad/s) with the given damping; None when the pair is not in contact (w ≤ 0).
    pub fn pair_force(
        &self,
        pos: PairPosition,
        dsigma: f64,
        dsigma_dot: f64,
        w1: f64,
        damping: Damping,
    ) -> Option<PairForce> {
        let t = &self.contact_function;
        if !(pos.g >= t.g_lo && pos.g <= t.g_hi) {
            return None;
        }
        // The one pair model of both flanks (`pair_eval`), on the drive flank.
        let y = State::new(0.0, w1, dsigma, dsigma_dot);
        let e = self.pair_eval(damping, Flank::Drive, pos.index, pos.g, &y);
        (e.w > 0.0).then(|| PairForce {
            pos,
            compression: e.w,
            elastic: e.elastic,
            force: (e.elastic + e.damping).max(0.0),
            tangent_stiffness: e.stiffness,
        })
    }

    /// Total normal mesh force F_N (N, coast forces negative) and the number of pairs
    /// carrying force, at the actual state y = [φ1, ω1, Δσ, Δσ̇].
    pub fn mesh_force(&self, damping: Damping, y: &State) -> (f64, u32) {
        let mut f = 0.0;
        let mut n = 0;
        self.for_each_candidate(y[0], y[2], |flank, j, g| {
            let e = self.pair_eval(damping, flank, j, g, y);
            let fj = e.force();
            if fj > 0.0 {
                n += 1;
                f += if flank == Flank::Drive { fj } else { -fj };
            }
        });
        (f, n)
    }

    /// Roll length of pair j of a flank at pinion angle φ1, m.
    pub fn pair_roll_length(&self, flank: Flank, j: i64, phi1: f64) -> f64 {
        match flank {
            Flank::Drive => self.roll_length(phi1) - j as f64 * self.geo.p_b,
            Flank::Coast => self.coast_offset + j as f64 * self.geo.p_b - self.geo.r_b1 * phi1,
        }
    }

    /// Calls f(flank, j, g) for every pair of both flanks inside the contact window that can
    /// touch at travel error Δσ (δ ≥ 0, so drive pairs need Δσ > 0, coast pairs Δσ < −j_bn).
    pub fn for_each_candidate(&self, phi1: f64, dsigma: f64, mut f: impl FnMut(Flank, i64, f64)) {
        let (lo, hi) = (self.contact_function.g_lo, self.contact_function.g_hi);
        let pb = self.geo.p_b;
        let u = self.roll_length(phi1);
        if dsigma > 0.0 {
            for j in fast_ceil((u - hi) / pb)..=fast_floor((u - lo) / pb) {
                let g = u - j as f64 * pb;
                if g >= lo && g <= hi {
                    f(Flank::Drive, j, g);
                }
            }
        }
        if self.backlash.is_some_and(|j_bn| -dsigma - j_bn > 0.0) {
            let v = self.coast_offset - self.geo.r_b1 * phi1;
            for j in fast_ceil((lo - v) / pb)..=fast_floor((hi - v) / pb) {
                let g = v + j as f64 * pb;
                if g >= lo && g <= hi {
                    f(Flank::Coast, j, g);
                }
            }
        }
    }

    /// Compression, elastic and damping force of pair j of a flank at roll length g and
    /// state y (its ω1, Δσ and Δσ̇; g stands for φ1); outside the window the tables are
    /// continued from their ends (used while a mode is frozen over a step).
    pub fn pair_eval(&self, damping: Damping, flank: Flank, j: i64, g: f64, y: &State) -> PairEval {
        let dd = self.contact_function.eval_clamped(g);
        self.pair_eval_with(damping, flank, j, g, dd, (g, false), y)
    }

    /// As `pair_eval`, with the contact function on its smooth piece `piece` (continued
    /// beyond the piece's kinks), as in a frozen contact mode.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn pair_eval_in_piece(
        &self,
        damping: Damping,
        flank: Flank,
        j: i64,
        g: f64,
        piece: u8,
        y: &State,
    ) -> PairEval {
        let cf = &self.contact_function;
        let dd = cf.eval_in_piece(g, piece);
        // The stiffness on the same piece: beyond A or E (corner contact) held at its end
        // value, inside A..E continued smoothly past them.
        let (lo, hi) = cf.piece_bounds(piece);
        let g_alpha = self.geo.g_alpha;
        // (A and E are kinks of the contact function only to within its root finding:
        // half a cell decides.)
        let half_cell = 0.5 * cf.spacing();
        let at = if hi <= half_cell {
            (0.0, false)
        } else if lo >= g_alpha - half_cell {
            (g_alpha, false)
        } else {
            (g, true)
        };
        self.pair_eval_with(damping, flank, j, g, dd, at, y)
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn pair_eval_with(
        &self,
        damping: Damping,
        flank: Flank,
        j: i64,
        g: f64,
        (delta, ddelta): (f64, f64),
        (g_law, extrapolate): (f64, bool),
        y: &State,
    ) -> PairEval {
        let (w1, dsigma, dsigma_dot) = (y[1], y[2], y[3]);
        // dg/dt = ±r_b1 ω1; w = ±Δσ − δ (− j_bn on the coast side).
        let (w, w_dot) = match flank {
            Flank::Drive => (dsigma - delta, dsigma_dot - ddelta * self.geo.r_b1 * w1),
            Flank::Coast => (
                -dsigma - self.backlash.unwrap_or(BACKLASH_OFF) - delta,
                -dsigma_dot + ddelta * self.geo.r_b1 * w1,
            ),
        };
        let (elastic, k) = self.law.force_continued_at(g_law, w, self.b, extrapolate);
        let damping = damping.force(k, w_dot);
        PairEval {
            flank,
            index: j,
            g,
            w,
            elastic,
            damping,
            stiffness: k,
        }
    }

    /// The contact mode at the actual state y = [φ1, ω1, Δσ, Δσ̇].
    pub fn mode_at(&self, damping: Damping, y: &State) -> Mode {
        let mut m = Mode::default();
        let coast_gap = self.backlash.unwrap_or(BACKLASH_OFF);
        let dsigma = y[2];
        self.for_each_candidate(y[0], dsigma, |flank, j, g| {
            let dd = self.contact_function.eval_clamped(g);
            // A pair that does not touch needs no force law.
            let w = match flank {
                Flank::Drive => dsigma - dd.0,
                Flank::Coast => -dsigma - coast_gap - dd.0,
            };
            if w <= 0.0 || w.is_nan() {
                return;
            }
            let e = self.pair_eval_with(damping, flank, j, g, dd, (g, false), y);
            if let Some(c) = e.contact() {
                m.push((flank, j, c), self.contact_function.piece(g));
            }
        });
        m
    }

    /// F_N (N) with the mode frozen: pushing pairs on their smooth branch, others carry
    /// nothing, whatever the state says (discontinuity locking inside a step).
    pub fn mesh_force_in_mode(&self, damping: Damping, mode: &Mode, y: &State) -> f64 {
        let mut f = 0.0;
        for (&(flank, j, c), &piece) in mode.pairs().iter().zip(mode.pieces()) {
            if c == Contact::Pushing {
                let g = self.pair_roll_length(flank, j, y[0]);
                let e = self.pair_eval_in_piece(damping, flank, j, g, piece, y);
                let fj = e.elastic + e.damping;
                f += if flank == Flank::Drive { fj } else { -fj };
            }
        }
        f
    }

    /// All pairs touching at the actual state y = [φ1, ω1, Δσ, Δσ̇], with their forces.
    pub fn pair_evals(&self, damping: Damping, y: &State) -> Vec<PairEval> {
        let mut v = Vec::new();
        self.for_each_candidate(y[0], y[2], |flank, j, g| {
            let e = self.pair_eval(damping, flank, j, g, y);
            if e.w > 0.0 {
                v.push(e);
            }
        });
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::stiffness::N_PER_MM_UM;

    /// The classic mesh: ideal involutes, contact on A..E only, constant stiffness.
    fn mesh() -> Mesh {
        Mesh::new(&ideal_constant()).unwrap()
    }

    fn ideal_constant() -> ModelParams {
        let mut p = ModelParams {
            stiffness_model: StiffnessModel::Constant,
            corner_contact: false,
            ..Default::default()
        };
        p.relief[0].amount = 0.0;
        p.relief[1].amount = 0.0;
        p
    }

    #[test]
    fn pairs_in_contact_alternate_between_one_and_two() {
        let m = mesh();
        let period = 2.0 * std::f64::consts::PI / 53.0;
        let n = 20_000;
        let mut two = 0;
        for i in 0..n {
            let phi = period * (i as f64 + 0.5) / n as f64;
            let c = m.pairs(phi).count();
            assert!(c == 1 || c == 2, "{c} pairs at {phi}");
            if c == 2 {
                two += 1;
            }
        }
        // Fraction of double contact = ε_α − 1.
        let frac = two as f64 / n as f64;
        assert!((frac - (m.geo.eps_alpha - 1.0)).abs() < 1e-3, "{frac}");
    }

    #[test]
    fn constant_model_engagement_stiffness_is_c_prime_times_eps_alpha() {
        let m = mesh();
        let cg = m.engagement_stiffness(10e-6) / N_PER_MM_UM;
        let expect = m.c_single_max / N_PER_MM_UM * m.geo.eps_alpha;
        assert!((cg - expect).abs() < 1e-9, "{cg} vs {expect}");
        assert!((m.load_dependent_contact_ratio(1e-6) - m.geo.eps_alpha).abs() < 1e-12);
    }

    #[test]
    fn pair_force_is_the_drive_flank_of_pair_eval_with_either_damping() {
        let m = Mesh::new(&ModelParams::default()).unwrap();
        // φ1 = 0 puts pair 0 at the pitch point.
        let pos = m.pairs(0.0).find(|p| p.index == 0).unwrap();
        let (ds, ds_dot, w1) = (20e-6, 0.01, 60.0);
        for damping in [Damping::Constant(2e4), Damping::StiffnessProportional(1e-5)] {
            let f = m.pair_force(pos, ds, ds_dot, w1, damping).unwrap();
            let y = State::new(0.0, w1, ds, ds_dot);
            let e = m.pair_eval(damping, Flank::Drive, pos.index, pos.g, &y);
            assert_eq!(f.force, e.force());
            assert_eq!(f.tangent_stiffness, e.stiffness);
            // The damping is the model's: constant K_pair ẇ, or c k ẇ.
            let (_, dd) = m.contact_function.eval(pos.g).unwrap();
            let w_dot = ds_dot - dd * m.geo.r_b1 * w1;
            let d = damping.force(f.tangent_stiffness, w_dot);
            assert!(f.force > 0.0 && d != 0.0);
            assert!(
                (f.force - f.elastic - d).abs() <= 1e-9 * f.elastic,
                "{damping:?}"
            );
        }
        assert!(m.pair_force(pos, -1e-6, 0.0, 0.0, Damping::NONE).is_none());
    }

    #[test]
    fn static_transmission_error_in_single_contact() {
        let m = mesh();
        // φ1 = 0 puts pair 0 at the pitch point, in single contact for this pair.
        assert_eq!(m.pairs(0.0).count(), 1);
        let f = 500.0 * 150.0; // 500 N/mm
        let ds = m.static_transmission_error(0.0, f);
        let expect = f / (m.c_single_max * m.b);
        assert!((ds - expect).abs() < 1e-15, "{ds} vs {expect}");
    }
}
