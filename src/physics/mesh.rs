//! The tooth mesh: which pairs are in contact at a pinion angle, the pair forces on the
//! compression w_j = Δσ − δ_j (MODEL.md §5–6), and the derived mesh quantities of §8:
//! stiffness function s, reduced stiffness ŝ, load-dependent contact ratio ε_t, gear engagement
//! stiffness c̃_γ and the static transmission error.
//!
//! Every pair is described by one function of the roll length g (all pairs are identical for
//! ideal geometry): the contact function δ(g) and the single-pair stiffness c(g) per face
//! width, tabulated once over the contact window; outside the window a pair cannot touch.

use super::contact::ContactGeometry;
use super::geometry::GearPairGeometry;
use super::params::{ModelParams, ParamError, StiffnessModel};
use super::relief::Relief;
use super::stiffness::{PairLaw, iso_rim_factor, iso_single_stiffness};
use super::wb::{Elastic, Hertz, ToothCompliance, ToothProfile, tooth_compliance};
use serde::{Deserialize, Serialize};

/// Intervals of the contact function table over A..E (node spacing ≈ 8 µm for the
/// locomotive pair: interpolation error below 0.01 µm, see the contact tests).
pub const CONTACT_CELLS: usize = 8000;
/// Intervals of the stiffness tables over A..E.
pub const STIFFNESS_CELLS: usize = 400;

/// A function of roll length tabulated on a uniform grid over [g_lo, g_hi] and interpolated
/// by shape-preserving cubic Hermite polynomials (PCHIP, Fritsch–Carlson slopes): continuous
/// in value and slope, no overshoot at kinks such as the start of a relief. A continuous
/// slope keeps the mesh force smooth between nodes, which the step-size control needs (with
/// linear interpolation every node crossing is a kink in the force). Undefined (None)
/// outside the window.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RollTable {
    /// Start of the window, m (roll length from A).
    pub g_lo: f64,
    /// End of the window, m.
    pub g_hi: f64,
    /// Values at the grid nodes.
    pub values: Vec<f64>,
    /// Slopes d/dg at the grid nodes.
    pub slopes: Vec<f64>,
}

impl RollTable {
    /// A table of node values over [g_lo, g_hi] (at least two).
    pub fn new(g_lo: f64, g_hi: f64, values: Vec<f64>) -> Self {
        let n = values.len();
        assert!(n >= 2, "a roll table needs two nodes");
        let h = (g_hi - g_lo) / (n - 1) as f64;
        let d: Vec<f64> = values.windows(2).map(|w| (w[1] - w[0]) / h).collect();
        let mut slopes = vec![0.0; n];
        for i in 1..n - 1 {
            // Harmonic mean of the secants where they agree in sign, else a flat node.
            slopes[i] = if d[i - 1] * d[i] > 0.0 {
                2.0 / (1.0 / d[i - 1] + 1.0 / d[i])
            } else {
                0.0
            };
        }
        // One-sided three-point ends, limited to keep the end cells monotone.
        let end = |d0: f64, d1: f64| {
            let m = 1.5 * d0 - 0.5 * d1;
            if m * d0 <= 0.0 {
                0.0
            } else if d0 * d1 <= 0.0 && m.abs() > 3.0 * d0.abs() {
                3.0 * d0
            } else {
                m
            }
        };
        if n == 2 {
            slopes = vec![d[0], d[0]];
        } else {
            slopes[0] = end(d[0], d[1]);
            slopes[n - 1] = end(d[n - 2], d[n - 3]);
        }
        Self {
            g_lo,
            g_hi,
            values,
            slopes,
        }
    }

    /// Tabulates f on n ≥ 2 nodes over [g_lo, g_hi].
    pub fn from_fn(g_lo: f64, g_hi: f64, n: usize, f: impl Fn(f64) -> f64) -> Self {
        let n = n.max(2);
        let dg = (g_hi - g_lo) / (n - 1) as f64;
        Self::new(
            g_lo,
            g_hi,
            (0..n).map(|i| f(g_lo + i as f64 * dg)).collect(),
        )
    }

    fn cell(&self, g: f64) -> Option<(usize, f64, f64)> {
        if !(g >= self.g_lo && g <= self.g_hi) {
            return None;
        }
        let n = self.values.len();
        let dg = (self.g_hi - self.g_lo) / (n - 1) as f64;
        let x = (g - self.g_lo) / dg;
        let i = (x.floor() as usize).min(n - 2);
        Some((i, x - i as f64, dg))
    }

    /// Value and slope d/dg at g, or None outside the window.
    pub fn eval(&self, g: f64) -> Option<(f64, f64)> {
        let (i, t, h) = self.cell(g)?;
        let (y0, y1) = (self.values[i], self.values[i + 1]);
        let (m0, m1) = (self.slopes[i] * h, self.slopes[i + 1] * h);
        let (t2, t3) = (t * t, t * t * t);
        let v = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
            + (t3 - 2.0 * t2 + t) * m0
            + (-2.0 * t3 + 3.0 * t2) * y1
            + (t3 - t2) * m1;
        let dv = (6.0 * t2 - 6.0 * t) * y0
            + (3.0 * t2 - 4.0 * t + 1.0) * m0
            + (-6.0 * t2 + 6.0 * t) * y1
            + (3.0 * t2 - 2.0 * t) * m1;
        Some((v, dv / h))
    }

    /// Value and slope at g clamped into the window (the nearest end outside it). A NaN
    /// roll length gives NaN (a diverged state is then caught by the integrator).
    pub fn eval_clamped(&self, g: f64) -> (f64, f64) {
        self.eval(g.clamp(self.g_lo, self.g_hi))
            .unwrap_or((f64::NAN, f64::NAN))
    }

    /// Node spacing, m.
    pub fn spacing(&self) -> f64 {
        (self.g_hi - self.g_lo) / (self.values.len() - 1) as f64
    }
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

    fn push(&mut self, p: (Flank, i64, Contact)) {
        if self.n < MAX_PAIRS {
            self.pairs[self.n] = p;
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

/// Weber–Banaschek compliances of one pair at one roll position, per face width (m²/N).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PairCompliance {
    /// Roll length from A, m.
    pub g: f64,
    /// Pinion tooth.
    pub tooth1: ToothCompliance,
    /// Wheel tooth.
    pub tooth2: ToothCompliance,
    /// Hertzian flattening, secant at the reference load.
    pub hertz_secant: f64,
    /// Hertz constants at this position.
    pub hertz: Hertz,
}

impl PairCompliance {
    /// Total theoretical compliance (secant), m²/N.
    pub fn total(&self) -> f64 {
        self.tooth1.total() + self.tooth2.total() + self.hertz_secant
    }
}

/// Weber–Banaschek compliances over A..E on `cells` intervals (theoretical: no C_M, C_R).
pub fn wb_compliances(
    p: &ModelParams,
    geo: &GearPairGeometry,
    cells: usize,
) -> Vec<PairCompliance> {
    let el = Elastic {
        e: p.e_modulus,
        nu: p.nu,
    };
    let prof1 = ToothProfile::generate(geo, 1);
    let prof2 = ToothProfile::generate(geo, 2);
    (0..=cells)
        .map(|i| {
            let g = geo.g_alpha * i as f64 / cells as f64;
            let t1 = tooth_compliance(geo, &prof1, 1, g, el);
            let t2 = tooth_compliance(geo, &prof2, 2, g, el);
            let (r1, r2) = geo.curvature_radii_at(g);
            let hertz = Hertz::new(el, r1 * r2 / (r1 + r2), t1.h, t2.h);
            PairCompliance {
                g,
                tooth1: t1,
                tooth2: t2,
                hertz_secant: hertz.secant(p.p_ref),
                hertz,
            }
        })
        .collect()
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
                let secant: Vec<f64> = pc.iter().map(|x| factor / x.total()).collect();
                let c_max = secant.iter().cloned().fold(0.0, f64::max);
                let table = |v: Vec<f64>| RollTable::new(0.0, geo.g_alpha, v);
                let law = if p.stiffness_model == StiffnessModel::WbLinear {
                    PairLaw::Linear { c: table(secant) }
                } else {
                    PairLaw::Nonlinear {
                        qt: table(
                            pc.iter()
                                .map(|x| x.tooth1.total() + x.tooth2.total())
                                .collect(),
                        ),
                        hertz_a: table(pc.iter().map(|x| x.hertz.a).collect()),
                        k: pc[0].hertz.k,
                        factor,
                    }
                };
                (law, c_max)
            }
        };
        // Coast pair j is at the coast pitch point when the pinion has turned on from drive
        // pair j at C by its tooth thickness on the working pitch circle (zero backlash
        // geometry; the backlash j_bn comes on top).
        let r_w1 = geo.a_w * p.pair.z1 as f64 / (p.pair.z1 + p.pair.z2) as f64;
        let coast_offset = geo.g_c + geo.tooth_thickness(1, r_w1) * r_w1.recip() * geo.r_b1;
        Ok(Self {
            b: p.pair.b,
            geo,
            relief,
            contact_function,
            law,
            c_single_max,
            model: p.stiffness_model,
            backlash: (p.j_bn < BACKLASH_OFF).then_some(p.j_bn),
            coast_offset,
        })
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
        let j_min = ((u - hi) / pb).ceil() as i64;
        let j_max = ((u - lo) / pb).floor() as i64;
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
        let (delta, ddelta_dg) = self.contact_function.eval(pos.g)?;
        let w = dsigma - delta;
        if w <= 0.0 {
            return None;
        }
        let (elastic, k) = self.elastic_pair_force(pos.g, w)?;
        // δ̇_j = dδ/dg · dg/dt with dg/dt = r_b1 ω1.
        let w_dot = dsigma_dot - ddelta_dg * self.geo.r_b1 * w1;
        let damping = damping.force(k, w_dot);
        Some(PairForce {
            pos,
            compression: w,
            elastic,
            force: (elastic + damping).max(0.0),
            tangent_stiffness: k,
        })
    }

    /// Total normal mesh force F_N (N, coast forces negative) and the number of pairs
    /// carrying force, at the actual state.
    pub fn mesh_force(
        &self,
        damping: Damping,
        phi1: f64,
        w1: f64,
        dsigma: f64,
        dsigma_dot: f64,
    ) -> (f64, u32) {
        let mut f = 0.0;
        let mut n = 0;
        self.for_each_candidate(phi1, dsigma, |flank, j, g| {
            let e = self.pair_eval(damping, flank, j, g, w1, dsigma, dsigma_dot);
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
            for j in ((u - hi) / pb).ceil() as i64..=((u - lo) / pb).floor() as i64 {
                let g = u - j as f64 * pb;
                if g >= lo && g <= hi {
                    f(Flank::Drive, j, g);
                }
            }
        }
        if self.backlash.is_some_and(|j_bn| -dsigma - j_bn > 0.0) {
            let v = self.coast_offset - self.geo.r_b1 * phi1;
            for j in ((lo - v) / pb).ceil() as i64..=((hi - v) / pb).floor() as i64 {
                let g = v + j as f64 * pb;
                if g >= lo && g <= hi {
                    f(Flank::Coast, j, g);
                }
            }
        }
    }

    /// Compression, elastic and damping force of one pair; outside the window the tables
    /// are continued from their ends (used while a mode is frozen over a step).
    #[allow(clippy::too_many_arguments)]
    pub fn pair_eval(
        &self,
        damping: Damping,
        flank: Flank,
        j: i64,
        g: f64,
        w1: f64,
        dsigma: f64,
        dsigma_dot: f64,
    ) -> PairEval {
        let (delta, ddelta) = self.contact_function.eval_clamped(g);
        // dg/dt = ±r_b1 ω1; w = ±Δσ − δ (− j_bn on the coast side).
        let (w, w_dot) = match flank {
            Flank::Drive => (dsigma - delta, dsigma_dot - ddelta * self.geo.r_b1 * w1),
            Flank::Coast => (
                -dsigma - self.backlash.unwrap_or(BACKLASH_OFF) - delta,
                -dsigma_dot + ddelta * self.geo.r_b1 * w1,
            ),
        };
        let (elastic, k) = if w > 0.0 {
            self.law.force(g, w, self.b)
        } else {
            // The smooth continuation of the contact branch below w = 0.
            let (_, k0) = self.law.force(g, 1e-12, self.b);
            (k0 * w, k0)
        };
        let damping = damping.force(k, w_dot);
        PairEval {
            flank,
            index: j,
            g,
            w,
            elastic,
            damping,
        }
    }

    /// The contact mode at the actual state.
    pub fn mode_at(
        &self,
        damping: Damping,
        phi1: f64,
        w1: f64,
        dsigma: f64,
        dsigma_dot: f64,
    ) -> Mode {
        let mut m = Mode::default();
        self.for_each_candidate(phi1, dsigma, |flank, j, g| {
            if let Some(c) = self
                .pair_eval(damping, flank, j, g, w1, dsigma, dsigma_dot)
                .contact()
            {
                m.push((flank, j, c));
            }
        });
        m
    }

    /// F_N (N) with the mode frozen: pushing pairs on their smooth branch, others carry
    /// nothing, whatever the state says (discontinuity locking inside a step).
    pub fn mesh_force_in_mode(
        &self,
        damping: Damping,
        mode: &Mode,
        phi1: f64,
        w1: f64,
        dsigma: f64,
        dsigma_dot: f64,
    ) -> f64 {
        let mut f = 0.0;
        for &(flank, j, c) in mode.pairs() {
            if c == Contact::Pushing {
                let g = self.pair_roll_length(flank, j, phi1);
                let e = self.pair_eval(damping, flank, j, g, w1, dsigma, dsigma_dot);
                let fj = e.elastic + e.damping;
                f += if flank == Flank::Drive { fj } else { -fj };
            }
        }
        f
    }

    /// All pairs touching at the actual state, with their forces.
    pub fn pair_evals(
        &self,
        damping: Damping,
        phi1: f64,
        w1: f64,
        dsigma: f64,
        dsigma_dot: f64,
    ) -> Vec<PairEval> {
        let mut v = Vec::new();
        self.for_each_candidate(phi1, dsigma, |flank, j, g| {
            let e = self.pair_eval(damping, flank, j, g, w1, dsigma, dsigma_dot);
            if e.w > 0.0 {
                v.push(e);
            }
        });
        v
    }

    /// Stiffness function s(φ1; Δσ) = Σ tangent stiffness of the pairs in contact, N/m.
    pub fn stiffness_function(&self, phi1: f64, dsigma: f64) -> f64 {
        self.pairs(phi1)
            .filter_map(|pos| self.pair_force(pos, dsigma, 0.0, 0.0, Damping::NONE))
            .map(|pf| pf.tangent_stiffness)
            .sum()
    }

    /// Reduced stiffness ŝ(φ1; Δσ) = Σ P_j / Δσ, N/m.
    pub fn reduced_stiffness(&self, phi1: f64, dsigma: f64) -> f64 {
        let p: f64 = self
            .pairs(phi1)
            .filter_map(|pos| self.pair_force(pos, dsigma, 0.0, 0.0, Damping::NONE))
            .map(|pf| pf.elastic)
            .sum();
        if dsigma > 0.0 { p / dsigma } else { 0.0 }
    }

    /// Mean over one mesh period of Σ_j f(g_j) [Δσ > δ_j]: the integral over the contact
    /// window of one pair divided by p_b, resolved to the crossing points of the tables.
    fn period_mean(&self, dsigma: f64, f: impl Fn(f64) -> f64) -> f64 {
        let t = &self.contact_function;
        let n = t.values.len();
        let dg = t.spacing();
        let mut sum = 0.0;
        for i in 0..n - 1 {
            let (g0, g1) = (t.g_lo + i as f64 * dg, t.g_lo + (i + 1) as f64 * dg);
            let (d0, d1) = (t.values[i], t.values[i + 1]);
            // Part of the cell where Δσ > δ; δ is monotone in a cell (PCHIP), so one crossing
            // at most, found by bisection.
            let (a, b) = if d0 < dsigma && d1 < dsigma {
                (g0, g1)
            } else if d0 >= dsigma && d1 >= dsigma {
                continue;
            } else {
                let (mut lo, mut hi) = (g0, g1);
                for _ in 0..50 {
                    let mid = 0.5 * (lo + hi);
                    let below = t.eval(mid).is_some_and(|v| v.0 < dsigma);
                    if below == (d0 < dsigma) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let gx = 0.5 * (lo + hi);
                if d0 < dsigma { (g0, gx) } else { (gx, g1) }
            };
            // Three-point Gauss on the sub-interval.
            let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
            let x = r * (0.6f64).sqrt();
            sum += r * (5.0 * f(m - x) + 8.0 * f(m) + 5.0 * f(m + x)) / 9.0;
        }
        sum / self.geo.p_b
    }

    /// Load-dependent contact ratio ε_t(Δσ) at constant Δσ (paper eq. 7–8).
    pub fn load_dependent_contact_ratio(&self, dsigma: f64) -> f64 {
        self.period_mean(dsigma, |_| 1.0)
    }

    /// Gear engagement stiffness c̃_γ(Δσ): mean of s over a mesh period per face width, N/m².
    pub fn engagement_stiffness(&self, dsigma: f64) -> f64 {
        let w_of = |g: f64| dsigma - self.contact_function.eval(g).map_or(0.0, |v| v.0);
        self.period_mean(dsigma, |g| {
            self.elastic_pair_force(g, w_of(g).max(1e-18))
                .map_or(0.0, |(_, k)| k)
        }) / self.b
    }

    /// Mean elastic mesh force over one mesh period at constant Δσ (m), N.
    pub fn mean_force(&self, dsigma: f64) -> f64 {
        self.period_mean(dsigma, |g| {
            let delta = self.contact_function.eval(g).map_or(0.0, |v| v.0);
            self.elastic_pair_force(g, (dsigma - delta).max(0.0))
                .map_or(0.0, |(p, _)| p)
        })
    }

    /// The constant Δσ (m) whose mean force over a mesh period is F (N) (the construction of
    /// the paper's Fig. 10); a vanishing load gives Δσ → 0+ (1 nm).
    pub fn dsigma_for_mean_force(&self, force: f64) -> f64 {
        if force <= 0.0 {
            return 1e-9;
        }
        bisect_monotone(|ds| self.mean_force(ds), force)
    }

    /// Static transmission error: the Δσ (m) at which the elastic pair forces at pinion angle
    /// φ1 carry the normal force F (N) > 0. Bisection on a monotone function.
    pub fn static_transmission_error(&self, phi1: f64, force: f64) -> f64 {
        if force <= 0.0 {
            return 0.0;
        }
        let total = |ds: f64| -> f64 { self.elastic_forces(phi1, ds).iter().map(|x| x.1).sum() };
        bisect_monotone(total, force)
    }
}

/// The static load case at one pinion angle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StaticState {
    /// Pinion angle, rad.
    pub phi1: f64,
    /// Static transmission error Δσ_st, m.
    pub dsigma: f64,
    /// Pairs in contact with their roll position (m) and elastic force (N).
    pub pairs: Vec<(PairPosition, f64)>,
}

impl Mesh {
    /// Pinion rotation of one mesh period Φ = 2π/z1, rad.
    pub fn mesh_period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.geo.input.z1 as f64
    }

    /// Elastic pair forces at pinion angle φ1 for a constant Δσ.
    pub fn elastic_forces(&self, phi1: f64, dsigma: f64) -> Vec<(PairPosition, f64)> {
        self.pairs(phi1)
            .filter_map(|pos| {
                let (delta, _) = self.contact_function.eval(pos.g)?;
                let w = dsigma - delta;
                (w > 0.0).then(|| (pos, self.law.force(pos.g, w, self.b).0))
            })
            .collect()
    }

    /// Static travel error (m) for a normal force F (N) of either sign at pinion angle φ1:
    /// drive flanks for F > 0, back flanks for F < 0 (Δσ = −(j_bn + their deflection)).
    pub fn static_dsigma(&self, phi1: f64, force: f64) -> f64 {
        if force >= 0.0 {
            return self.static_transmission_error(phi1, force);
        }
        let Some(j_bn) = self.backlash else {
            return 0.0;
        };
        let coast_total = |x: f64| -> f64 {
            let mut sum = 0.0;
            self.for_each_candidate(phi1, -(j_bn + x), |flank, j, g| {
                if flank == Flank::Coast {
                    let e = self.pair_eval(Damping::NONE, flank, j, g, 0.0, -(j_bn + x), 0.0);
                    if e.w > 0.0 {
                        sum += e.elastic;
                    }
                }
            });
            sum
        };
        -(j_bn + bisect_monotone(coast_total, -force))
    }

    /// Static load case at pinion angle φ1 under the normal force F (N).
    pub fn static_state(&self, phi1: f64, force: f64) -> StaticState {
        let dsigma = self.static_transmission_error(phi1, force);
        StaticState {
            phi1,
            dsigma,
            pairs: self.elastic_forces(phi1, dsigma),
        }
    }

    /// Static load cases at n pinion angles over one mesh period starting at φ1 = 0.
    pub fn static_over_period(&self, force: f64, n: usize) -> Vec<StaticState> {
        let per = self.mesh_period();
        (0..n)
            .map(|i| self.static_state(per * i as f64 / n as f64, force))
            .collect()
    }

    /// Fourier components C_k/C_0 (k = 1..=kmax) of the reduced stiffness ŝ(φ1; Δσ) over one
    /// mesh period (paper eq. 2), from n samples.
    pub fn reduced_stiffness_fourier(&self, dsigma: f64, kmax: usize, n: usize) -> Vec<f64> {
        let per = self.mesh_period();
        let s: Vec<f64> = (0..n)
            .map(|i| self.reduced_stiffness(per * (i as f64 + 0.5) / n as f64, dsigma))
            .collect();
        let c0 = s.iter().sum::<f64>() / n as f64;
        (1..=kmax)
            .map(|k| {
                let (mut re, mut im) = (0.0, 0.0);
                for (i, v) in s.iter().enumerate() {
                    let a = 2.0 * std::f64::consts::PI * k as f64 * (i as f64 + 0.5) / n as f64;
                    re += v * a.cos();
                    im += v * a.sin();
                }
                2.0 * (re * re + im * im).sqrt() / n as f64 / c0
            })
            .collect()
    }
}

/// Solves f(x) = target for x > 0 with f non-decreasing and f(0) ≤ target: brackets from
/// 1 µm upwards, then regula falsi with the Illinois modification (superlinear, keeps the
/// bracket) until the force matches to 1e-14 or the bracket collapses; NaN if no root below
/// 1 m. Mesh functions are smooth in Δσ between contact changes, where bisection takes over.
fn bisect_monotone(f: impl Fn(f64) -> f64, target: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1e-6);
    let mut f_hi = f(hi) - target;
    while f_hi < 0.0 {
        lo = hi;
        hi *= 2.0;
        if hi > 1.0 {
            return f64::NAN;
        }
        f_hi = f(hi) - target;
    }
    let mut f_lo = f(lo) - target;
    let mut side = 0i8;
    for _ in 0..200 {
        let x = if f_hi > f_lo {
            (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        } else {
            0.5 * (lo + hi)
        };
        // Fall back to bisection when the secant lands on (or outside) the bracket.
        let x = if x > lo && x < hi { x } else { 0.5 * (lo + hi) };
        if x <= lo || x >= hi {
            break;
        }
        let fx = f(x) - target;
        if fx.abs() <= 1e-14 * target.abs().max(f64::MIN_POSITIVE) {
            return x;
        }
        if fx < 0.0 {
            lo = x;
            f_lo = fx;
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        } else {
            hi = x;
            f_hi = fx;
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (lo + hi)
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
