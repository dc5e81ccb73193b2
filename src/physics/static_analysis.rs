//! Static analyses of the mesh (docs/MODEL.md, the derived mesh quantities): stiffness
//! function s, reduced stiffness ŝ and its Fourier components, load-dependent contact ratio
//! ε_t, gear engagement stiffness c̃_γ, the mean force of a constant Δσ and its inverse (the
//! construction of the paper's Fig. 10), and the static transmission error.

use super::integrator::State;
use super::mesh::Mesh;
use super::pair::{Damping, Flank, PairPosition};
use super::roots::Bracket;
use super::table::gauss3;
use serde::Serialize;

impl Mesh {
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
    /// Cells fully in contact take `full(cell integrals of 1, k, k δ)` when the mesh has them.
    fn period_mean(
        &self,
        dsigma: f64,
        f: impl Fn(f64) -> f64,
        full: impl Fn(&[f64; 3]) -> f64,
    ) -> f64 {
        let t = &self.contact_function;
        let n = t.values.len();
        let dg = t.spacing();
        let fast = self.cell_integrals.len() == n - 1;
        let mut sum = 0.0;
        for i in 0..n - 1 {
            let (d0, d1) = (t.values[i], t.values[i + 1]);
            if d0 >= dsigma && d1 >= dsigma {
                continue;
            }
            let (g0, g1) = (t.g_lo + i as f64 * dg, t.g_lo + (i + 1) as f64 * dg);
            // Part of the cell where Δσ > δ; δ is monotone in a cell (PCHIP), so one crossing
            // at most, found by regula falsi on the cell's cubic.
            let (a, b) = if d0 < dsigma && d1 < dsigma {
                if fast {
                    sum += full(&self.cell_integrals[i]);
                    continue;
                }
                (g0, g1)
            } else {
                let h = |g: f64| t.value(g).unwrap_or(d0) - dsigma;
                let bracket = Bracket {
                    a: g0,
                    fa: d0 - dsigma,
                    b: g1,
                    fb: d1 - dsigma,
                };
                let (lo, hi) = bracket.illinois(h, dg * 1e-15, 60);
                let gx = 0.5 * (lo + hi);
                if d0 < dsigma { (g0, gx) } else { (gx, g1) }
            };
            sum += gauss3(a, b, &f);
        }
        sum / self.geo.p_b
    }

    /// Load-dependent contact ratio ε_t(Δσ) at constant Δσ (paper eq. 7–8).
    pub fn load_dependent_contact_ratio(&self, dsigma: f64) -> f64 {
        self.period_mean(dsigma, |_| 1.0, |c| c[0])
    }

    /// Gear engagement stiffness c̃_γ(Δσ): mean of s over a mesh period per face width, N/m².
    pub fn engagement_stiffness(&self, dsigma: f64) -> f64 {
        let w_of = |g: f64| dsigma - self.contact_function.eval(g).map_or(0.0, |v| v.0);
        self.period_mean(
            dsigma,
            |g| {
                self.elastic_pair_force(g, w_of(g).max(1e-18))
                    .map_or(0.0, |(_, k)| k)
            },
            |c| c[1],
        ) / self.b
    }

    /// Mean elastic mesh force over one mesh period at constant Δσ (m), N.
    pub fn mean_force(&self, dsigma: f64) -> f64 {
        self.period_mean(
            dsigma,
            |g| {
                let delta = self.contact_function.eval(g).map_or(0.0, |v| v.0);
                self.elastic_pair_force(g, (dsigma - delta).max(0.0))
                    .map_or(0.0, |(p, _)| p)
            },
            |c| dsigma * c[1] - c[2],
        )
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
                    let y = State::new(phi1, 0.0, -(j_bn + x), 0.0);
                    let e = self.pair_eval(Damping::NONE, flank, j, g, &y);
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
    // a = lo below the target, b = hi above it.
    let mut br = Bracket {
        a: lo,
        fa: f(lo) - target,
        b: hi,
        fb: f_hi,
    };
    let mut side = 0i8;
    for _ in 0..200 {
        let Bracket {
            a: lo,
            fa: f_lo,
            b: hi,
            fb: f_hi,
        } = br;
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
        br.replace(x, fx, fx < 0.0, &mut side);
    }
    0.5 * (br.a + br.b)
}
