//! The static start: the gears at static equilibrium for the start torques, the calculated
//! parameters (`Derived`) at the nominal load, and, when there is no equilibrium inside the validity
//! envelope, a refusal that names its cause (docs/DECISIONS.md, "Kinematics and
//! initialization").

use super::super::dop853::Dop853;
use super::super::integrator::{State, Tolerance};
use super::super::mesh::{Damping, Mesh};
use super::super::mesh_cache::mesh_for;
use super::super::params::{ModelParams, ParamError, StiffnessModel};
use super::cycle::{CycleTracker, mesh_cycle};
use super::envelope::{Envelope, NOMINAL_FORCE_FLOOR_PER_WIDTH, SPEED_LIMIT_FACTOR};
use super::signals::{Derived, Inputs, Outputs, outputs_finite};
use super::simulation::Simulation;
use std::f64::consts::PI;
use std::sync::Arc;

/// Deflection scale for the absolute tolerances, m (1 µm).
const DEFLECTION_SCALE: f64 = 1e-6;

fn no_equilibrium(p: &ModelParams, mesh: &Mesh, phi0: f64, t2: f64, ds_max: f64) -> ParamError {
    let f = t2 / mesh.geo.r_b2;
    let limit_um = ds_max * 1e6;
    if p.stiffness_model == StiffnessModel::Constant && p.c_prime > 0.0 {
        let c_min = f.abs() / (mesh.b * ds_max);
        return ParamError::range(
            "c_prime",
            p.c_prime,
            &format!(
                "c_prime ≥ {c_min:.4e} N/m² ({:.4} N/(mm·µm)) for the load T2 = {t2} N·m \
                 (F = {:.4} kN): with less the static deflection exceeds the tooth model's limit \
                 of {limit_um:.0} µm (0.1 m_n) and there is no static equilibrium",
                c_min / 1e9,
                f / 1e3
            ),
        );
    }
    let f_max: f64 = mesh.elastic_forces(phi0, ds_max).iter().map(|x| x.1).sum();
    ParamError::range(
        "T2",
        t2,
        &format!(
            "|T2| ≤ {:.4e} N·m, the load the mesh carries at the tooth model's deflection limit \
             of {limit_um:.0} µm (0.1 m_n) at phi1_start; beyond it there is no static \
             equilibrium",
            f_max * mesh.geo.r_b2
        ),
    )
}

impl Simulation {
    /// Builds (or takes from the cache) the mesh and puts the gears at static equilibrium for
    /// the given torques at time t_start (s): pinion at φ1 = phi1_start, Δσ the static
    /// transmission error under F = T2 / r_b2 (back flanks for F < 0), wheel at the kinematic
    /// speed. Refused (naming the cause) when there is no static equilibrium inside the
    /// model's validity envelope, or the start speed is outside it.
    pub fn new(params: &ModelParams, t_start: f64, inputs: Inputs) -> Result<Self, ParamError> {
        Self::with_mesh(params, mesh_for(params)?, t_start, inputs)
    }

    /// As `new`, on mesh tables already built for these parameters.
    pub fn with_mesh(
        params: &ModelParams,
        mesh: impl Into<Arc<Mesh>>,
        t_start: f64,
        inputs: Inputs,
    ) -> Result<Self, ParamError> {
        let mesh: Arc<Mesh> = mesh.into();
        if !t_start.is_finite() {
            return Err(ParamError::range("startTime", t_start, "a finite time"));
        }
        let (t1, t2) = inputs.at(t_start);
        for (name, v) in [
            ("T1", t1),
            ("T2", t2),
            ("dT1/dt", inputs.dt1),
            ("dT2/dt", inputs.dt2),
        ] {
            if !v.is_finite() {
                return Err(ParamError::range(name, v, "a finite torque (slope)"));
            }
        }
        let geo = &mesh.geo;
        let (rb1, rb2) = (geo.r_b1, geo.r_b2);
        let floor = NOMINAL_FORCE_FLOOR_PER_WIDTH * mesh.b;
        let (ds_max, ds_min) = Envelope::deflection_limits(params, &mesh);
        let phi0 = params.phi1_start;
        let f_static = t2 / rb2;
        if f_static < -floor && mesh.backlash.is_none() {
            return Err(ParamError::range(
                "T2",
                t2,
                "T2 ≥ 0 while the back flanks are off (j_bn ≥ 10 mm): a coast load has no \
                 static equilibrium without them",
            ));
        }
        let ds0 = mesh.static_dsigma(phi0, f_static);
        if !(ds0.is_finite() && ds0 <= ds_max && ds0 >= ds_min) {
            return Err(no_equilibrium(params, &mesh, phi0, t2, ds_max));
        }
        let f_nominal = if params.f_nom > 0.0 {
            params.f_nom
        } else {
            f_static.abs()
        };
        let ds_nominal =
            mesh.dsigma_for_mean_force(if f_nominal >= floor { f_nominal } else { 0.0 });
        if !(ds_nominal.is_finite() && ds_nominal <= ds_max) {
            return Err(if params.f_nom > 0.0 {
                ParamError::range(
                    "F_nom",
                    params.f_nom,
                    &format!(
                        "F_nom ≤ {:.4e} N, the mean force the mesh carries at the tooth model's \
                         deflection limit of {:.0} µm (0.1 m_n)",
                        mesh.mean_force(ds_max),
                        ds_max * 1e6
                    ),
                )
            } else {
                no_equilibrium(params, &mesh, phi0, t2, ds_max)
            });
        }
        let c_gamma = mesh.engagement_stiffness(ds_nominal);
        let m_red = params.reduced_mass(rb1, rb2);
        let omega_s = (c_gamma * mesh.b / m_red).sqrt();
        if !(omega_s.is_finite() && omega_s > 0.0) {
            return Err(ParamError::range(
                "c_prime/C_M",
                c_gamma,
                "a positive finite mesh stiffness at the nominal load",
            ));
        }
        let damping = Damping::from_params(params, omega_s);
        let derived = Derived {
            eps_alpha: geo.eps_alpha,
            p_b: geo.p_b,
            g_alpha: geo.g_alpha,
            r_b1: rb1,
            r_b2: rb2,
            c_single_max: mesh.c_single_max,
            c_gamma,
            m_red,
            omega_s,
            n_e1: omega_s / params.pair.z1 as f64,
            f_nominal,
        };
        let envelope = Envelope::new(params, &derived, &mesh);
        let w1_max = envelope.w1_max;
        if params.w1_start.abs() > w1_max {
            return Err(ParamError::range(
                "w1_start",
                params.w1_start,
                &format!(
                    "|w1_start| ≤ {w1_max:.1} rad/s ({:.0} rpm, {SPEED_LIMIT_FACTOR} × the main \
                     resonance speed n_E1), the speed range of the model",
                    w1_max * 30.0 / PI
                ),
            ));
        }
        let y0 = State::new(phi0, params.w1_start, ds0, 0.0);
        let t1_start = inputs.at(t_start).0;
        let d = DEFLECTION_SCALE * params.tol;
        let tol = Tolerance {
            rtol: params.tol,
            atol: [d / rb1, d * omega_s / rb1, d, d * omega_s],
        };
        let period = 2.0 * PI / omega_s;
        let integrator = Dop853::new(t_start, y0, period / 100.0, period / 10.0, tol);
        let mode = mesh.mode_at(damping, &y0);
        let mut sim = Self {
            params: params.clone(),
            mesh,
            derived,
            damping,
            time: t_start,
            inputs,
            outputs: Outputs::default(),
            integrator,
            mode,
            last_step: None,
            processed_to: t_start,
            tracker: CycleTracker::new(mesh_cycle(params, phi0), t_start, y0[1], t1_start),
            events: 0,
            envelope,
        };
        let y0_outputs = sim
            .sample(t_start, &y0)
            .map(|_| sim.outputs_at(&y0))
            .ok()
            .filter(outputs_finite);
        match y0_outputs {
            Some(o) => sim.outputs = o,
            None => {
                return Err(ParamError::range(
                    "T1/T2",
                    t2,
                    "torques whose static equilibrium gives finite outputs inside the \
                     validity envelope",
                ));
            }
        }
        Ok(sim)
    }
}
