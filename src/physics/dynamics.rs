//! Two rotating masses coupled by the mesh (docs/MODEL.md, "Dynamics"), integrated over communication
//! steps, with the V_Σ bookkeeping (docs/MODEL.md, "Dynamics").
//!
//! State y = [φ1, ω1, Δσ, Δσ̇]: the travel error is integrated directly instead of being the
//! difference of two large angles, so it keeps full precision over long runs; φ2 and ω2 follow
//! from Δσ = r_b1 φ1 − r_b2 φ2. The linear invariant p = J1 ω1/r_b1 + J2 ω2/r_b2 is linear in
//! this state and therefore kept by the Runge–Kutta method to round-off.
//!
//! The integrator runs on its own step sequence: a communication point is served from the
//! dense output of the step that covers it, and the integration restarts there only when an
//! input has changed. With constant inputs the trajectory, and the V_Σ samples taken on the
//! dense output at fixed fractions of each internal step, do not depend on the communication
//! step size at all.

use super::dop853::Dop853;
use super::integrator::{DIM, DenseStep, State, StepError, System, Tolerance};
use super::mesh::{Contact, Damping, Flank, FrozenForce, MAX_PAIRS, Mesh, Mode, fast_floor};
use super::mesh_cache::mesh_for;
use super::params::{ModelParams, ParamError, StiffnessModel};
use super::roots::illinois_after;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::Arc;

/// Deflection scale for the absolute tolerances, m (1 µm).
const DEFLECTION_SCALE: f64 = 1e-6;
/// V_Σ is sampled at K evenly spaced points of each internal step (the last at its end, or at
/// the end of a step cut at an event), K = max(MIN_SAMPLES, ⌈SAMPLES_PER_MAX_STEP · h / h_max⌉):
/// at least 160 samples per mesh natural period 2π/ω_s = 10 h_max whatever the step sizes.
const MIN_SAMPLES: usize = 4;
/// Samples per largest internal step h_max (see MIN_SAMPLES).
const SAMPLES_PER_MAX_STEP: f64 = 16.0;
/// Bisection steps that locate a switching event inside a step (2^-60 of the step) when
/// the switching function does not bracket it (a discontinuous change of the mode).
const EVENT_BISECTIONS: usize = 60;
/// A switching point is located to this fraction of the step by the root finder.
const EVENT_TIME_RESOLUTION: f64 = 1e-9;
/// Regula falsi iterations of the root finder before it continues by bisection.
const EVENT_ITERATIONS: usize = 60;

/// Work limit of one `do_step(h)`: internal steps (accepted + rejected + event cuts) allowed
/// are `WORK_BASE_STEPS + min(WORK_STEPS_PER_MAX_STEP · h / h_max, WORK_STEPS_PER_SECOND_MAX · h)`,
/// h_max the largest internal step (a tenth of the mesh natural period 2π/ω_s). See
/// docs/NUMERICS.md, "Work limit".
pub const WORK_BASE_STEPS: u64 = 200;
/// Internal steps allowed per largest internal step h_max of simulated time.
pub const WORK_STEPS_PER_MAX_STEP: f64 = 100.0;
/// Internal steps allowed per second of simulated time whatever h_max is: a stiff mesh (tiny
/// inertias) cannot make one call cost more than a few seconds per simulated second.
pub const WORK_STEPS_PER_SECOND_MAX: f64 = 2e6;
/// Envelope: |n1| ≤ SPEED_LIMIT_FACTOR · n_E1 (and the wheel at the same mesh frequency).
pub const SPEED_LIMIT_FACTOR: f64 = 10.0;
/// Envelope: the travel error stays within DEFLECTION_LIMIT_MODULES · m_n of the flanks
/// (Δσ ≤ 0.1 m_n on the drive side, Δσ ≥ −(j_bn + 0.1 m_n) on the coast side, j_bn taken as
/// at most one base pitch when the back flanks are off).
pub const DEFLECTION_LIMIT_MODULES: f64 = 0.1;
/// Envelope: |F_N| ≤ FORCE_LIMIT_FACTOR · max(|F_nom|, c̃_γ b · FORCE_REFERENCE_DEFLECTION).
pub const FORCE_LIMIT_FACTOR: f64 = 100.0;
/// Deflection whose engagement force is the floor of the force limit's reference, m.
pub const FORCE_REFERENCE_DEFLECTION: f64 = 10e-6;
/// Nominal forces below NOMINAL_FORCE_FLOOR_PER_WIDTH · b (N/m, i.e. 0.001 N/mm of face
/// width) count as no load: V_Σ = 0 by definition.
pub const NOMINAL_FORCE_FLOOR_PER_WIDTH: f64 = 1.0;

/// Input torques, N·m, ramping linearly from the time they were set:
/// T(t) = T + dT/dt (t − t_ref).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Inputs {
    /// Driving torque on the pinion at t_ref, N·m.
    pub t1: f64,
    /// Load torque on the wheel at t_ref, N·m.
    pub t2: f64,
    /// dT1/dt, N·m/s.
    pub dt1: f64,
    /// dT2/dt, N·m/s.
    pub dt2: f64,
    /// Time the values and slopes refer to, s.
    pub t_ref: f64,
}

impl Inputs {
    /// Constant torques.
    pub fn constant(t1: f64, t2: f64) -> Self {
        Self {
            t1,
            t2,
            ..Default::default()
        }
    }

    /// Torques at time t (s).
    pub fn at(&self, t: f64) -> (f64, f64) {
        let dt = t - self.t_ref;
        (self.t1 + self.dt1 * dt, self.t2 + self.dt2 * dt)
    }
}

/// Outputs at the current communication point.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Outputs {
    /// Pinion angle, rad.
    pub phi1: f64,
    /// Wheel angle, rad.
    pub phi2: f64,
    /// Pinion speed, rad/s.
    pub w1: f64,
    /// Wheel speed, rad/s.
    pub w2: f64,
    /// Travel error Δσ, m.
    pub dsigma: f64,
    /// Total normal mesh force F_N, N (coast forces negative).
    pub f_mesh: f64,
    /// Dynamic factor V_Σ = F_N / F_nom.
    pub v_sigma: f64,
    /// Maximum of V_Σ over the last completed mesh cycle.
    pub v_sigma_max: f64,
    /// Tooth pairs carrying force (both flanks).
    pub n_contact: u32,
    /// Drive-flank forces of up to three pairs, slot 0 the pair that entered last, N.
    pub f_pair: [f64; 3],
    /// Pinion tooth number (0..z1−1) of slot 0, −1 when no drive pair touches.
    pub tooth_1: i32,
    /// Mean mesh force over the last completed mesh cycle, N.
    pub f_mean: f64,
    /// No pair carries force.
    pub separated: bool,
    /// Realised mesh stiffness per face width: Σ tangent stiffness of the pairs carrying
    /// force / b, N/m².
    pub c_mesh: f64,
}

/// Calculated parameters, evaluated at the nominal load at the end of initialization.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Derived {
    /// Transverse contact ratio ε_α.
    pub eps_alpha: f64,
    /// Base pitch, m.
    pub p_b: f64,
    /// Length of path of contact, m.
    pub g_alpha: f64,
    /// Base radius of the pinion, m.
    pub r_b1: f64,
    /// Base radius of the wheel, m.
    pub r_b2: f64,
    /// Maximum single-pair stiffness per face width, N/m².
    pub c_single_max: f64,
    /// Gear engagement stiffness c̃_γ per face width at the nominal load, N/m².
    pub c_gamma: f64,
    /// Reduced mass on the line of action, kg.
    pub m_red: f64,
    /// Mesh eigenfrequency ω_s = sqrt(c_γ b / m_red), rad/s.
    pub omega_s: f64,
    /// Pinion speed of the main resonance n_E1 = ω_s / z1, rad/s.
    pub n_e1: f64,
    /// Nominal force used for the calculated parameters, N.
    pub f_nominal: f64,
}

/// Per mesh cycle: maximum of V_Σ over the samples and the time mean of F_N from the
/// pinion's momentum balance, r_b1 ∫F_N dt = ∫T1 dt − J1 Δω1 over the cycle (exact whatever
/// the force does between samples; docs/NUMERICS.md, "Outputs").
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
struct CycleTracker {
    cycle: i64,
    current_max: f64,
    last_max: Option<f64>,
    /// ∫T1 dt since the cycle's first sample, N·m·s.
    int_t1: f64,
    /// Time since the cycle's first sample, s.
    int_t: f64,
    /// ω1 at the cycle's first sample, rad/s.
    w1_start: f64,
    last_mean: Option<f64>,
    /// The last sample: time (s), mesh force (N), ω1 (rad/s).
    prev: Option<(f64, f64, f64)>,
    /// Where the ∫T1 of the next sample interval starts: time (s) and T1 there (N·m), moved
    /// to the communication point when the inputs change, with the part before it kept in
    /// `t1_pending` (N·m·s).
    t1_mark: (f64, f64),
    t1_pending: f64,
}

impl CycleTracker {
    /// Mean F_N (N) since the cycle's first sample, from the momentum balance of the pinion
    /// (inertia j1 in kg·m², base radius rb1 in m); None before a second sample.
    fn cycle_mean(&self, j1: f64, rb1: f64) -> Option<f64> {
        let (_, _, w1) = self.prev?;
        (self.int_t > 0.0).then(|| (self.int_t1 - j1 * (w1 - self.w1_start)) / (rb1 * self.int_t))
    }
}

/// First time derivatives of the outputs at the communication point, each in its output's
/// unit per second. Outputs that are piecewise constant by definition (V_Σ,max, F_mean,
/// n_contact, tooth_1, separated) have derivative 0 (docs/NUMERICS.md, "Output derivatives").
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct OutputDerivatives {
    /// dφ1/dt = ω1, rad/s.
    pub phi1: f64,
    /// dφ2/dt = ω2, rad/s.
    pub phi2: f64,
    /// dω1/dt, rad/s².
    pub w1: f64,
    /// dω2/dt, rad/s².
    pub w2: f64,
    /// dΔσ/dt, m/s.
    pub dsigma: f64,
    /// dF_N/dt, N/s.
    pub f_mesh: f64,
    /// dV_Σ/dt, 1/s.
    pub v_sigma: f64,
    /// 0 (piecewise constant).
    pub v_sigma_max: f64,
    /// 0 (piecewise constant).
    pub n_contact: f64,
    /// dF_pair/dt of the three slots, N/s.
    pub f_pair: [f64; 3],
    /// 0 (piecewise constant).
    pub tooth_1: f64,
    /// 0 (piecewise constant).
    pub f_mean: f64,
    /// 0 (piecewise constant).
    pub separated: f64,
    /// dc_mesh/dt, N/(m²·s).
    pub c_mesh: f64,
}

/// The right-hand side in one contact mode, for given torques.
struct Rhs<'a> {
    mesh: &'a Mesh,
    damping: Damping,
    mode: &'a Mode,
    /// The mode's force prepared once for the step (linear pair laws).
    frozen: Option<FrozenForce<'a>>,
    j1: f64,
    j2: f64,
    inputs: Inputs,
}

impl System for Rhs<'_> {
    fn derivative(&self, t: f64, y: &State) -> State {
        let f = match &self.frozen {
            Some(ff) => ff.force(y),
            None => self.mesh.mesh_force_in_mode(self.damping, self.mode, y),
        };
        accelerations(self.mesh, self.j1, self.j2, self.inputs.at(t), f, y)
    }
}

fn accelerations(mesh: &Mesh, j1: f64, j2: f64, (t1, t2): (f64, f64), f: f64, y: &State) -> State {
    let (rb1, rb2) = (mesh.geo.r_b1, mesh.geo.r_b2);
    let a1 = (t1 - rb1 * f) / j1;
    let a2 = (rb2 * f - t2) / j2;
    State::new(y[1], a1, y[3], rb1 * a1 - rb2 * a2)
}

/// Limits of the model's validity envelope for one simulation (docs/NUMERICS.md,
/// "Validity envelope").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Envelope {
    /// Largest |ω1|, rad/s.
    pub w1_max: f64,
    /// Largest |ω2|, rad/s.
    pub w2_max: f64,
    /// Largest Δσ (drive side), m.
    pub dsigma_max: f64,
    /// Smallest Δσ (coast side), m.
    pub dsigma_min: f64,
    /// Floor of the reference force of the force limit, N.
    pub force_floor: f64,
}

impl Envelope {
    /// The envelope for parameters p with calculated parameters d on mesh m.
    pub fn new(p: &ModelParams, d: &Derived, m: &Mesh) -> Self {
        let w_mesh = SPEED_LIMIT_FACTOR * d.omega_s;
        let ds = DEFLECTION_LIMIT_MODULES * p.pair.m_n;
        let pb = m.geo.p_b;
        Envelope {
            w1_max: w_mesh / p.pair.z1 as f64,
            w2_max: w_mesh / p.pair.z2 as f64,
            dsigma_max: ds,
            dsigma_min: -(m.backlash.unwrap_or(pb).min(pb) + ds),
            force_floor: d.c_gamma * m.b * FORCE_REFERENCE_DEFLECTION,
        }
    }
}

/// The serialized form of a `Simulation`: everything but the mesh tables, which are taken
/// from the cache (or rebuilt) when a state is read back.
#[derive(Deserialize)]
struct SimulationData {
    params: ModelParams,
    derived: Derived,
    damping: Damping,
    time: f64,
    inputs: Inputs,
    outputs: Outputs,
    integrator: Dop853,
    mode: Mode,
    last_step: Option<DenseStep>,
    processed_to: f64,
    tracker: CycleTracker,
    events: u64,
}

/// A running simulation of the gear mesh.
///
/// Serialization writes the parameters and the dynamic state only; the mesh tables are
/// shared (`Arc`) and come from `mesh_cache` on deserialization, which also runs
/// `check_consistency` and fails with a message when the state is not one this model can
/// continue from.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(try_from = "SimulationData")]
pub struct Simulation {
    /// Parameters.
    pub params: ModelParams,
    /// Mesh tables, shared read-only between simulations with the same table parameters.
    #[serde(skip_serializing)]
    pub mesh: Arc<Mesh>,
    /// Calculated parameters.
    pub derived: Derived,
    /// Pair damping (depends on ζ and ω_s, so not part of the shared tables).
    pub damping: Damping,
    /// Communication time, s.
    pub time: f64,
    /// Inputs in effect.
    pub inputs: Inputs,
    /// Outputs at `time`.
    pub outputs: Outputs,
    integrator: Dop853,
    mode: Mode,
    last_step: Option<DenseStep>,
    processed_to: f64,
    tracker: CycleTracker,
    events: u64,
    /// Limits of the validity envelope (a function of the parameters and `derived`).
    #[serde(skip_serializing)]
    envelope: Envelope,
}

impl TryFrom<SimulationData> for Simulation {
    type Error = String;

    fn try_from(d: SimulationData) -> Result<Self, String> {
        let mesh = mesh_for(&d.params).map_err(|e| e.to_string())?;
        let envelope = Envelope::new(&d.params, &d.derived, &mesh);
        let sim = Simulation {
            params: d.params,
            mesh,
            derived: d.derived,
            damping: d.damping,
            time: d.time,
            inputs: d.inputs,
            outputs: d.outputs,
            integrator: d.integrator,
            mode: d.mode,
            last_step: d.last_step,
            processed_to: d.processed_to,
            tracker: d.tracker,
            events: d.events,
            envelope,
        };
        sim.check_consistency()?;
        Ok(sim)
    }
}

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
        let ds_max = DEFLECTION_LIMIT_MODULES * params.pair.m_n;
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
        let ds_min = -(mesh.backlash.unwrap_or(geo.p_b).min(geo.p_b) + ds_max);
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
        let w1_max = SPEED_LIMIT_FACTOR * derived.omega_s / params.pair.z1 as f64;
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
        let envelope = Envelope::new(params, &derived, &mesh);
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
            tracker: CycleTracker {
                cycle: 0,
                current_max: f64::NEG_INFINITY,
                last_max: None,
                int_t1: 0.0,
                int_t: 0.0,
                w1_start: y0[1],
                last_mean: None,
                prev: None,
                t1_mark: (t_start, t1_start),
                t1_pending: 0.0,
            },
            events: 0,
            envelope,
        };
        sim.tracker.cycle = sim.mesh_cycle(&y0);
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

    /// (Re)attaches the mesh tables from the cache (built if missing), e.g. after the
    /// parameters were changed in place.
    pub fn attach_mesh(&mut self) -> Result<(), ParamError> {
        self.mesh = mesh_for(&self.params)?;
        Ok(())
    }

    /// Nominal force for V_Σ at time t, N: the fixed F_nom, else T2(t) / r_b2.
    pub fn nominal_force(&self, t: f64) -> f64 {
        if self.params.f_nom > 0.0 {
            self.params.f_nom
        } else {
            self.inputs.at(t).1 / self.mesh.geo.r_b2
        }
    }

    /// Nominal forces below this count as no load (V_Σ = 0), N.
    pub fn nominal_force_floor(&self) -> f64 {
        NOMINAL_FORCE_FLOOR_PER_WIDTH * self.mesh.b
    }

    fn v_sigma(&self, t: f64, f: f64) -> f64 {
        let fnom = self.nominal_force(t);
        if fnom.abs() >= self.nominal_force_floor() {
            f / fnom
        } else {
            0.0
        }
    }

    /// The validity envelope of this simulation.
    pub fn envelope(&self) -> Envelope {
        self.envelope
    }

    /// Largest |F_N| (N) inside the envelope at time t.
    pub fn force_limit(&self, t: f64) -> f64 {
        let e = &self.envelope;
        let fnom = self.nominal_force(t).abs();
        FORCE_LIMIT_FACTOR
            * if fnom > e.force_floor {
                fnom
            } else {
                e.force_floor
            }
    }

    /// Err when the state y at time t is outside the envelope (speeds, travel error, finite).
    fn check_envelope(&self, t: f64, y: &State) -> Result<(), StepError> {
        let e = &self.envelope;
        let rpm = 30.0 / PI;
        let out = |what: String| Err(StepError::OutsideEnvelope { t, what });
        if !y.iter().all(|v| v.is_finite()) {
            return out(format!(
                "the state is not finite (φ1 = {} rad, ω1 = {} rad/s, Δσ = {} m)",
                y[0], y[1], y[2]
            ));
        }
        let (rb1, rb2) = (self.mesh.geo.r_b1, self.mesh.geo.r_b2);
        let w2 = (rb1 * y[1] - y[3]) / rb2;
        if y[1].abs() > e.w1_max {
            return out(format!(
                "pinion speed n1 = {:.4e} rpm beyond ±{:.0} rpm ({SPEED_LIMIT_FACTOR} × the main \
                 resonance speed n_E1)",
                y[1] * rpm,
                e.w1_max * rpm
            ));
        }
        if w2.abs() > e.w2_max {
            return out(format!(
                "wheel speed n2 = {:.4e} rpm beyond ±{:.0} rpm (mesh frequency {SPEED_LIMIT_FACTOR} \
                 × the mesh natural frequency)",
                w2 * rpm,
                e.w2_max * rpm
            ));
        }
        if y[2] > e.dsigma_max {
            return out(format!(
                "travel error Δσ = {:.1} µm beyond the tooth model's limit of {:.0} µm (0.1 m_n)",
                y[2] * 1e6,
                e.dsigma_max * 1e6
            ));
        }
        if y[2] < e.dsigma_min {
            return out(format!(
                "travel error Δσ = {:.1} µm below the coast-side limit of {:.0} µm (backlash + \
                 0.1 m_n)",
                y[2] * 1e6,
                e.dsigma_min * 1e6
            ));
        }
        Ok(())
    }

    fn mesh_cycle(&self, y: &State) -> i64 {
        self.mesh_cycle_at(y[0])
    }

    fn mesh_cycle_at(&self, phi1: f64) -> i64 {
        fast_floor(phi1 * self.params.pair.z1 as f64 / (2.0 * PI))
    }

    /// Samples V_Σ at (t, y) into the cycle tracker; Err when the mesh force is beyond the
    /// envelope's force limit.
    fn sample(&mut self, t: f64, y: &State) -> Result<(), StepError> {
        let f = self.sample_force(t, y);
        self.sample_force_at(t, y[0], y[1], f)
    }

    /// Samples V_Σ at time t (s), pinion angle φ1 (rad) and speed ω1 (rad/s) with mesh
    /// force f (N).
    fn sample_force_at(&mut self, t: f64, phi1: f64, w1: f64, f: f64) -> Result<(), StepError> {
        // force_limit and v_sigma on one evaluation of the nominal force.
        let fnom = self.nominal_force(t);
        let fa = fnom.abs();
        let limit = FORCE_LIMIT_FACTOR
            * if fa > self.envelope.force_floor {
                fa
            } else {
                self.envelope.force_floor
            };
        if f.is_nan() || f.abs() > limit {
            return Err(StepError::OutsideEnvelope {
                t,
                what: format!(
                    "mesh force F_N = {:.4e} kN beyond ±{:.4e} kN ({FORCE_LIMIT_FACTOR} × the \
                     nominal force, at least that of a {:.0} µm mesh deflection)",
                    f / 1e3,
                    limit / 1e3,
                    FORCE_REFERENCE_DEFLECTION * 1e6
                ),
            });
        }
        let v = if fa >= self.nominal_force_floor() {
            f / fnom
        } else {
            0.0
        };
        let cycle = self.mesh_cycle_at(phi1);
        let (j1, rb1) = (self.params.j1, self.mesh.geo.r_b1);
        let (t1, _) = self.inputs.at(t);
        let tr = &mut self.tracker;
        if cycle != tr.cycle {
            tr.last_max = Some(tr.current_max);
            if let Some(mean) = tr.cycle_mean(j1, rb1) {
                tr.last_mean = Some(mean);
            }
            tr.current_max = f64::NEG_INFINITY;
            tr.int_t1 = 0.0;
            tr.int_t = 0.0;
            tr.w1_start = tr.prev.map_or(w1, |p| p.2);
            tr.cycle = cycle;
        }
        if let Some((tp, _, _)) = tr.prev {
            let (tm, t1m) = tr.t1_mark;
            tr.int_t1 += tr.t1_pending + 0.5 * (t1m + t1) * (t - tm);
            tr.int_t += t - tp;
        }
        tr.t1_pending = 0.0;
        tr.t1_mark = (t, t1);
        tr.prev = Some((t, f, w1));
        tr.current_max = tr.current_max.max(v);
        Ok(())
    }

    /// F_N (N) at the actual state (the first sample, at the start); the samples on the
    /// steps take it from the continuous extension (`process_samples`).
    fn sample_force(&self, _t: f64, y: &State) -> f64 {
        self.mesh.mesh_force(self.damping, y).0
    }

    fn outputs_at(&self, y: &State) -> Outputs {
        let g = &self.mesh.geo;
        let (f, n) = self.mesh.mesh_force(self.damping, y);
        let evals = self.mesh.pair_evals(self.damping, y);
        let c_mesh = evals
            .iter()
            .filter(|e| e.force() > 0.0)
            .map(|e| e.stiffness)
            .sum::<f64>()
            / self.mesh.b;
        let mut drive: Vec<(i64, f64)> = evals
            .iter()
            .filter(|e| e.flank == Flank::Drive)
            .map(|e| (e.index, e.force()))
            .collect();
        drive.sort_by_key(|p| std::cmp::Reverse(p.0));
        let mut f_pair = [0.0; 3];
        for (k, (_, fj)) in drive.iter().take(3).enumerate() {
            f_pair[k] = *fj;
        }
        let z1 = self.params.pair.z1 as i64;
        let tr = &self.tracker;
        Outputs {
            phi1: y[0],
            phi2: (g.r_b1 * y[0] - y[2]) / g.r_b2,
            w1: y[1],
            w2: (g.r_b1 * y[1] - y[3]) / g.r_b2,
            dsigma: y[2],
            f_mesh: f,
            v_sigma: self.v_sigma(self.time, f),
            v_sigma_max: tr.last_max.unwrap_or(tr.current_max),
            n_contact: n,
            f_pair,
            tooth_1: drive.first().map_or(-1, |p| p.0.rem_euclid(z1) as i32),
            f_mean: tr
                .last_mean
                .or_else(|| tr.cycle_mean(self.params.j1, g.r_b1))
                .unwrap_or(f),
            separated: n == 0,
            c_mesh,
        }
    }

    /// F_N, the three drive-pair slots and c_mesh at state y with the contact mode frozen
    /// (pushing pairs on their smooth branch): smooth in y, for the output derivatives.
    fn frozen_force_outputs(&self, mode: &Mode, y: &State) -> (f64, [f64; 3], f64) {
        let m = &self.mesh;
        let mut f = 0.0;
        let mut c = 0.0;
        let mut drive: [(i64, f64); MAX_PAIRS] = [(i64::MIN, 0.0); MAX_PAIRS];
        let mut nd = 0;
        for &(flank, j, contact) in mode.pairs() {
            let g = m.pair_roll_length(flank, j, y[0]);
            let e = m.pair_eval(self.damping, flank, j, g, y);
            let fj = if contact == Contact::Pushing {
                c += m.law.force(g, e.w, m.b).1;
                e.elastic + e.damping
            } else {
                0.0
            };
            if flank == Flank::Drive {
                f += fj;
                drive[nd] = (j, fj);
                nd += 1;
            } else {
                f -= fj;
            }
        }
        let drive = &mut drive[..nd];
        drive.sort_by_key(|p| std::cmp::Reverse(p.0));
        let mut f_pair = [0.0; 3];
        for (k, (_, fj)) in drive.iter().take(3).enumerate() {
            f_pair[k] = *fj;
        }
        (f, f_pair, c / m.b)
    }

    /// First time derivatives of the outputs at the communication point. Kinematic outputs
    /// from the equations of motion; F_N, V_Σ, F_pair and c_mesh by the chain rule along the
    /// trajectory in the current contact mode (d/dt F(y) = ∇F·ẏ, evaluated as a central
    /// difference of the mode-frozen force law along ẏ over ±1e-6 of the mesh natural
    /// period); 0 for the piecewise constant outputs.
    pub fn output_derivatives(&self) -> OutputDerivatives {
        let y = self.state_at_time();
        let mode = self.mesh.mode_at(self.damping, &y);
        let (f, _, _) = self.frozen_force_outputs(&mode, &y);
        let yd = accelerations(
            &self.mesh,
            self.params.j1,
            self.params.j2,
            self.inputs.at(self.time),
            f,
            &y,
        );
        let eps = 1e-6 * 2.0 * PI / self.derived.omega_s;
        let (fp, pp, cp) = self.frozen_force_outputs(&mode, &(y + yd * eps));
        let (fm, pm, cm) = self.frozen_force_outputs(&mode, &(y - yd * eps));
        let df = (fp - fm) / (2.0 * eps);
        let fnom = self.nominal_force(self.time);
        let dfnom = if self.params.f_nom > 0.0 {
            0.0
        } else {
            self.inputs.dt2 / self.mesh.geo.r_b2
        };
        let dv = if fnom.abs() >= self.nominal_force_floor() {
            df / fnom - f * dfnom / (fnom * fnom)
        } else {
            0.0
        };
        let (rb1, rb2) = (self.mesh.geo.r_b1, self.mesh.geo.r_b2);
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        OutputDerivatives {
            phi1: finite(y[1]),
            phi2: finite((rb1 * y[1] - y[3]) / rb2),
            w1: finite(yd[1]),
            w2: finite((rb1 * yd[1] - yd[3]) / rb2),
            dsigma: finite(y[3]),
            f_mesh: finite(df),
            v_sigma: finite(dv),
            v_sigma_max: 0.0,
            n_contact: 0.0,
            f_pair: [0, 1, 2].map(|k| finite((pp[k] - pm[k]) / (2.0 * eps))),
            tooth_1: 0.0,
            f_mean: 0.0,
            separated: 0.0,
            c_mesh: finite((cp - cm) / (2.0 * eps)),
        }
    }

    /// Samples V_Σ on the dense output of the last step for times in (processed_to, limit].
    fn process_samples(&mut self, limit: f64) -> Result<(), StepError> {
        let Some(d) = self.last_step.clone() else {
            return Ok(());
        };
        let k = ((SAMPLES_PER_MAX_STEP * d.h / self.integrator.h_max).ceil() as usize)
            .clamp(MIN_SAMPLES, 4 * SAMPLES_PER_MAX_STEP as usize);
        for i in 1..=k {
            let th = i as f64 / k as f64;
            let ts = (d.t0 + th * d.h).min(d.t_end);
            if ts > self.processed_to && ts <= limit {
                // F_N = (T1 − J1 ω̇1) / r_b1 with ω̇1 from the continuous extension of the
                // step (exact at its end): no new evaluation of the mesh.
                // Only φ1 (for the mesh cycle) and ω̇1 are needed.
                let phi1 = if ts == d.t0 + d.h {
                    d.r[0][0] + d.r[1][0]
                } else {
                    d.component(ts, 0)
                };
                let (w1, a1) = d.component_with_derivative(ts, 1);
                let (t1, _) = self.inputs.at(ts);
                let f = (t1 - self.params.j1 * a1) / self.mesh.geo.r_b1;
                self.sample_force_at(ts, phi1, w1, f)?;
                self.processed_to = ts;
            }
            if ts >= d.t_end {
                break;
            }
        }
        self.processed_to = self.processed_to.max(limit.min(d.t1()));
        Ok(())
    }

    /// State at the communication time.
    fn state_at_time(&self) -> State {
        match &self.last_step {
            Some(d) if self.time < self.integrator.t && self.time >= d.t0 => d.eval(self.time),
            _ => self.integrator.y,
        }
    }

    /// Whether `u` is the same function of time as the inputs in effect: equal values at the
    /// current time and equal slopes (the reference time may differ).
    pub fn same_inputs(&self, u: &Inputs) -> bool {
        u.at(self.time) == self.inputs.at(self.time)
            && u.dt1 == self.inputs.dt1
            && u.dt2 == self.inputs.dt2
    }

    /// Sets the inputs for the next step. Inputs that are the same function of time as those
    /// in effect change nothing (the integrator goes on undisturbed); others restart the
    /// integration at the current communication point, and V_Σ (which depends directly on T2
    /// through the nominal force) is updated at once.
    pub fn set_inputs(&mut self, inputs: Inputs) {
        if self.same_inputs(&inputs) {
            return;
        }
        if self.integrator.t != self.time {
            let y = self.state_at_time();
            self.integrator.restart(self.time, y);
            self.last_step = None;
            self.mode = self.mesh.mode_at(self.damping, &y);
        } else {
            self.integrator.k1 = None;
        }
        self.processed_to = self.time;
        // The ∫T1 of the cycle mean: the old inputs up to the communication point, the new
        // ones after it.
        let tr = &mut self.tracker;
        let (tm, t1m) = tr.t1_mark;
        if self.time > tm {
            tr.t1_pending += 0.5 * (t1m + self.inputs.at(self.time).0) * (self.time - tm);
        }
        tr.t1_mark = (self.time, inputs.at(self.time).0);
        self.inputs = inputs;
        let v = self.v_sigma(self.time, self.outputs.f_mesh);
        self.outputs.v_sigma = if v.is_finite() { v } else { 0.0 };
    }

    /// One internal step in the frozen mode; if the mode at its end differs, the step is cut
    /// at the switching point, located by bisection on the dense output. Spends `budget`.
    fn internal_step(&mut self, budget: &mut u64) -> Result<(), StepError> {
        let rhs = Rhs {
            mesh: &self.mesh,
            damping: self.damping,
            mode: &self.mode,
            frozen: self.mesh.frozen_force(self.damping, &self.mode),
            j1: self.params.j1,
            j2: self.params.j2,
            inputs: self.inputs,
        };
        let mut ig = self.integrator.clone();
        let mut d = ig.step(&rhs, f64::INFINITY, budget)?;
        if !d.r.iter().all(|r| r.iter().all(|v| v.is_finite())) {
            return Err(StepError::NonFinite(d.t0));
        }
        self.check_envelope(ig.t, &ig.y)?;
        let damping = self.damping;
        let mode_of = |y: &State| self.mesh.mode_at(damping, y);
        let end_mode = mode_of(&ig.y);
        let mut new_mode = end_mode;
        // A switch inside the step that its ends do not show (a contact that begins and ends
        // within it): the first interior sample whose touching pairs differ ends the search
        // interval instead of the step's end.
        let scan = self.interior_switch(&d, &ig.y);
        let (t_chk, chk_mode) = match scan {
            Some(ts) => (ts, mode_of(&d.eval(ts))),
            None => (d.t_end, end_mode),
        };
        if scan.is_some()
            || (end_mode != self.mode && !end_mode.same_forces_leaving_clipped(&self.mode))
        {
            let mut dc = d.clone();
            dc.t_end = t_chk;
            let located = self.locate_switch(&dc, &chk_mode);
            let hi = match located {
                Some((t, _)) => t,
                None => {
                    let (mut lo, mut hi) = (d.t0, t_chk);
                    for _ in 0..EVENT_BISECTIONS {
                        let mid = 0.5 * (lo + hi);
                        if mid <= lo || mid >= hi {
                            break;
                        }
                        if mode_of(&d.eval(mid)) == self.mode {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    hi
                }
            };
            if hi < d.t_end {
                let y = d.eval(hi);
                d.t_end = hi;
                ig.t = hi;
                ig.y = y;
                new_mode = match located {
                    Some((_, m)) => m,
                    None => mode_of(&y),
                };
            }
            ig.k1 = None;
            self.events += 1;
            // An event cut costs a step's worth of work.
            *budget = budget.saturating_sub(1);
        }
        self.mode = new_mode;
        self.integrator = ig;
        self.last_step = Some(d);
        Ok(())
    }

    /// The first of the evenly spaced interior points of the step `d` (as many as its V_Σ
    /// samples), ending in state `y1`, at which a pair that `Mesh::switch_suspects` names has
    /// switched, if any.
    fn interior_switch(&self, d: &DenseStep, y1: &State) -> Option<f64> {
        let (suspects, n) = self.mesh.switch_suspects(&self.mode, &d.r[0], y1, d.h);
        if n == 0 {
            return None;
        }
        let k = ((SAMPLES_PER_MAX_STEP * d.h / self.integrator.h_max).ceil() as usize)
            .clamp(MIN_SAMPLES, 4 * SAMPLES_PER_MAX_STEP as usize);
        (1..k)
            .map(|i| d.t0 + (i as f64 / k as f64) * d.h)
            .take_while(|&ts| ts < d.t_end)
            .find(|&ts| {
                let (phi1, dsigma) = (d.component(ts, 0), d.component(ts, 2));
                self.mesh.suspect_switched(&suspects[..n], phi1, dsigma)
            })
    }

    /// Locates the first switch from the frozen mode `self.mode` to another inside the step
    /// `d` whose end is in `end_mode`, by regula falsi (Illinois) on a continuous switching
    /// function on the dense output: the smallest, over the pairs whose status differs, of a
    /// function that is positive exactly while the pair keeps its frozen-mode status (built
    /// from w, the distance inside the contact window, Δσ on the flank's side and P + D).
    /// Returns the time just after the switch (its mode differs from the frozen one) and the
    /// mode there, or None when the switching function does not bracket the switch (a
    /// discontinuous change), for the bisection on the mode itself.
    fn locate_switch(&self, d: &DenseStep, end_mode: &Mode) -> Option<(f64, Mode)> {
        let m = &*self.mesh;
        let status = |mode: &Mode, flank: Flank, j: i64| {
            mode.pairs()
                .iter()
                .zip(mode.pieces())
                .find(|(p, _)| p.0 == flank && p.1 == j)
                .map(|(p, &piece)| (p.2, piece))
        };
        // Pairs whose status or contact-function piece differs between the ends, with their
        // status in the frozen mode and, when the piece differs, the frozen piece.
        type Diff = (Flank, i64, Option<Contact>, Option<u8>, bool);
        let mut diff: [Diff; 2 * MAX_PAIRS] = [(Flank::Drive, 0, None, None, false); 2 * MAX_PAIRS];
        let mut nd = 0;
        for &(flank, j, _) in self.mode.pairs().iter().chain(end_mode.pairs()) {
            if diff[..nd].iter().any(|x| x.0 == flank && x.1 == j) {
                continue;
            }
            let (s0, s1) = (status(&self.mode, flank, j), status(end_mode, flank, j));
            let (c0, c1) = (s0.map(|s| s.0), s1.map(|s| s.0));
            let piece_changed = matches!((s0, s1), (Some(a), Some(b)) if a.1 != b.1);
            if c0 != c1 || piece_changed {
                diff[nd] = (flank, j, c0, s0.map(|s| s.1), c0 != c1);
                nd += 1;
            }
        }
        if nd == 0 {
            return None;
        }
        let cf = &m.contact_function;
        let (lo_g, hi_g) = (cf.g_lo, cf.g_hi);
        let kinks: [f64; 8] = {
            let mut k = [f64::NAN; 8];
            for (x, g) in k.iter_mut().zip(cf.kinks()) {
                *x = g;
            }
            k
        };
        // Positive exactly while every differing pair keeps its frozen-mode status: touching
        // is min(w, distance inside the window, Δσ on the flank's side) > 0, pushing is
        // touching with P + D > 0, clipped touching with P + D ≤ 0; and, for a pair whose
        // piece differs, while its roll length stays between the kinks of its frozen piece.
        let switching = |t: f64| -> f64 {
            let y = d.eval(t);
            let mut s = f64::INFINITY;
            for &(flank, j, s0, piece, status_changed) in &diff[..nd] {
                let g = m.pair_roll_length(flank, j, y[0]);
                if let Some(p) = piece {
                    let p = p as usize;
                    let below = if p == 0 {
                        f64::INFINITY
                    } else {
                        g - kinks[p - 1]
                    };
                    let above = kinks.get(p).map_or(f64::INFINITY, |k| k - g);
                    let inside = below.min(if above.is_nan() { f64::INFINITY } else { above });
                    s = s.min(inside);
                }
                if !status_changed {
                    continue;
                }
                let e = match piece {
                    Some(p) => m.pair_eval_in_piece(self.damping, flank, j, g, p, &y),
                    None => m.pair_eval(self.damping, flank, j, g, &y),
                };
                let side = match flank {
                    Flank::Drive => y[2],
                    Flank::Coast => -y[2] - m.backlash.unwrap_or(f64::INFINITY),
                };
                let touch = e.w.min(g - lo_g).min(hi_g - g).min(side);
                // P + D in metres of compression (divided by the tangent stiffness), the unit
                // of the touching terms: the regula falsi then sees one smooth scale.
                let push = e.elastic + e.damping;
                let push = if e.stiffness > 0.0 {
                    push / e.stiffness
                } else {
                    push
                };
                let v = match s0 {
                    Some(Contact::Pushing) => touch.min(push),
                    Some(Contact::Clipped) => touch.min(-push),
                    None => -touch,
                };
                s = s.min(v);
            }
            s
        };
        let (t0, t1) = (d.t0, d.t_end);
        let (f0, f1) = (switching(t0), switching(t1));
        if !(f0 > 0.0 && f1 < 0.0) {
            return None;
        }
        // The resolution, but not below a few rounding units of the time itself.
        let width = (EVENT_TIME_RESOLUTION * (t1 - t0)).max(8.0 * f64::EPSILON * t1.abs());
        let (_, b) = illinois_after(switching, t0, t1, f0, f1, width, EVENT_ITERATIONS);
        let yb = d.eval(b);
        let mode_b = m.mode_at(self.damping, &yb);
        (mode_b != self.mode).then_some((b, mode_b))
    }

    /// Internal steps that one `do_step(h)` may spend: WORK_BASE_STEPS +
    /// min(WORK_STEPS_PER_MAX_STEP · h / h_max, WORK_STEPS_PER_SECOND_MAX · h).
    pub fn work_budget(&self, h: f64) -> u64 {
        let n = (WORK_STEPS_PER_MAX_STEP * h / self.integrator.h_max)
            .min(WORK_STEPS_PER_SECOND_MAX * h);
        WORK_BASE_STEPS.saturating_add(if n.is_finite() && n > 0.0 {
            n.ceil().min(1e18) as u64
        } else {
            0
        })
    }

    /// Advances the communication time by h (s), with the work limit of `work_budget(h)`.
    /// On error the simulation is left as it was at the start of the call (time, state and
    /// outputs of the last completed communication point).
    pub fn do_step(&mut self, h: f64) -> Result<(), StepError> {
        self.do_step_with_budget(h, self.work_budget(h))
    }

    /// `do_step` with an explicit work limit of `budget` internal steps.
    pub fn do_step_with_budget(&mut self, h: f64, budget: u64) -> Result<(), StepError> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(StepError::BadStepSize(h));
        }
        for (name, v) in [
            ("T1", self.inputs.t1),
            ("T2", self.inputs.t2),
            ("dT1/dt", self.inputs.dt1),
            ("dT2/dt", self.inputs.dt2),
        ] {
            if !v.is_finite() {
                return Err(StepError::OutsideEnvelope {
                    t: self.time,
                    what: format!("input {name} = {v} is not finite"),
                });
            }
        }
        let backup = self.clone();
        let result = self.advance(h, budget);
        if result.is_err() {
            *self = backup;
        }
        result
    }

    fn advance(&mut self, h: f64, budget: u64) -> Result<(), StepError> {
        let target = self.time + h;
        let mut left = budget;
        loop {
            self.process_samples(target)?;
            if self.integrator.t >= target {
                break;
            }
            self.internal_step(&mut left).map_err(|e| match e {
                StepError::WorkLimit { t, .. } => StepError::WorkLimit {
                    t,
                    steps: budget,
                    h,
                },
                e => e,
            })?;
        }
        self.time = target;
        let y = self.state_at_time();
        let o = self.outputs_at(&y);
        if !outputs_finite(&o) {
            return Err(StepError::NonFinite(target));
        }
        self.outputs = o;
        Ok(())
    }

    /// Time derivatives at the communication point of [φ1, ω1, Δσ, Δσ̇]: speeds and
    /// accelerations (rad/s, rad/s², m/s, m/s²).
    pub fn state_derivative(&self) -> State {
        let y = self.state_at_time();
        let (f, _) = self.mesh.mesh_force(self.damping, &y);
        accelerations(
            &self.mesh,
            self.params.j1,
            self.params.j2,
            self.inputs.at(self.time),
            f,
            &y,
        )
    }

    /// Internal steps accepted and rejected, and switching events located, so far.
    pub fn step_counts(&self) -> (u64, u64, u64) {
        (
            self.integrator.accepted,
            self.integrator.rejected,
            self.events,
        )
    }

    /// Checks a (deserialized) simulation for a state this model can continue from: finite
    /// and positive tolerances and step sizes, finite state, outputs and inputs, times in
    /// order, a contact mode of consistent size, calculated parameters that match the mesh.
    pub fn check_consistency(&self) -> Result<(), String> {
        let bad = |what: &str| Err(format!("inconsistent simulation state: {what}"));
        let ig = &self.integrator;
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !(pos(ig.tol.rtol) && ig.tol.atol.iter().all(|&a| pos(a))) {
            return bad("integrator tolerances must be finite and positive");
        }
        if !(pos(ig.h) && pos(ig.h_max)) {
            return bad("integrator step sizes must be finite and positive");
        }
        if !(ig.t.is_finite() && ig.y.iter().all(|v| v.is_finite())) {
            return bad("integrator state is not finite");
        }
        if ig.k1.is_some_and(|k| !k.iter().all(|v| v.is_finite())) {
            return bad("integrator stage is not finite");
        }
        if !(self.time.is_finite() && self.time <= ig.t) {
            return bad("communication time is not finite or beyond the integrator's time");
        }
        if !(self.processed_to.is_finite() && self.processed_to <= ig.t) {
            return bad("sampling time is not finite or beyond the integrator's time");
        }
        match &self.last_step {
            Some(d) => {
                let ok = pos(d.h)
                    && d.t0.is_finite()
                    && d.t0 <= d.t_end
                    && d.t_end <= d.t0 + d.h
                    && d.t_end == ig.t
                    && d.t0 <= self.time
                    && d.r.iter().all(|r| r.iter().all(|v| v.is_finite()));
                if !ok {
                    return bad("last step's dense output is not consistent");
                }
            }
            None if self.time != ig.t => {
                return bad("no dense output although the integrator is ahead of the time");
            }
            None => {}
        }
        if !self.mode.is_consistent() {
            return bad("contact mode has an impossible number of pairs");
        }
        let i = &self.inputs;
        if ![i.t1, i.t2, i.dt1, i.dt2, i.t_ref]
            .iter()
            .all(|v| v.is_finite())
        {
            return bad("inputs are not finite");
        }
        if !outputs_finite(&self.outputs) {
            return bad("outputs are not finite");
        }
        let tr = &self.tracker;
        let tr_ok = tr.current_max.is_finite()
            && tr.int_t1.is_finite()
            && tr.w1_start.is_finite()
            && tr.t1_pending.is_finite()
            && tr.t1_mark.0.is_finite()
            && tr.t1_mark.1.is_finite()
            && tr.int_t.is_finite()
            && tr.int_t >= 0.0
            && tr.last_max.is_none_or(f64::is_finite)
            && tr.last_mean.is_none_or(f64::is_finite)
            && tr
                .prev
                .is_none_or(|(a, b, c)| a.is_finite() && b.is_finite() && c.is_finite());
        if !tr_ok {
            return bad("V_Σ cycle bookkeeping is not finite");
        }
        let dd = &self.derived;
        if !(pos(dd.omega_s) && pos(dd.c_gamma) && pos(dd.m_red))
            || dd.r_b1 != self.mesh.geo.r_b1
            || dd.r_b2 != self.mesh.geo.r_b2
        {
            return bad("calculated parameters do not match the mesh");
        }
        let damping_ok = match self.damping {
            Damping::StiffnessProportional(c) | Damping::Constant(c) => c.is_finite() && c >= 0.0,
        };
        if !damping_ok || self.damping != Damping::from_params(&self.params, dd.omega_s) {
            return bad("damping does not match the parameters");
        }
        if (ig.tol.rtol - self.params.tol).abs() > 0.0 {
            return bad("integrator tolerance does not match the parameter tol");
        }
        Ok(())
    }

    /// Dimension of the integrated state.
    pub const STATE_DIM: usize = DIM;
}

fn outputs_finite(o: &Outputs) -> bool {
    [
        o.phi1,
        o.phi2,
        o.w1,
        o.w2,
        o.dsigma,
        o.f_mesh,
        o.v_sigma,
        o.v_sigma_max,
        o.f_mean,
        o.c_mesh,
    ]
    .iter()
    .chain(o.f_pair.iter())
    .all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loaded(load_n_per_mm: f64, rpm: f64) -> (ModelParams, Inputs) {
        let p = ModelParams {
            w1_start: rpm * 2.0 * PI / 60.0,
            ..Default::default()
        };
        let g = super::super::geometry::GearPairGeometry::new(&p.pair).unwrap();
        let f = load_n_per_mm * p.pair.b * 1e3;
        (p, Inputs::constant(f * g.r_b1, f * g.r_b2))
    }

    #[test]
    fn static_equilibrium_at_rest_stays_put() {
        let (p, u) = loaded(500.0, 0.0);
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        let ds0 = s.outputs.dsigma;
        for _ in 0..100 {
            s.do_step(1e-4).unwrap();
        }
        assert!(
            (s.outputs.dsigma - ds0).abs() < 1e-6 * ds0,
            "{} vs {ds0}",
            s.outputs.dsigma
        );
        assert!((s.outputs.v_sigma - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_non_finite_input_is_an_error_not_a_hang() {
        let (p, u) = loaded(300.0, 300.0);
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        s.set_inputs(Inputs::constant(f64::NAN, u.t2));
        let e = s.do_step(1e-3).unwrap_err();
        assert!(matches!(e, StepError::OutsideEnvelope { .. }), "{e:?}");
        assert!(e.to_string().contains("T1 = NaN"), "{e}");
        assert_eq!(s.time, 0.0);
    }

    #[test]
    fn communication_step_does_not_change_the_trajectory() {
        let (p, u) = loaded(300.0, 300.0);
        let mut a = Simulation::new(&p, 0.0, u).unwrap();
        let mut b = a.clone();
        for _ in 0..10 {
            a.do_step(1e-3).unwrap();
        }
        for _ in 0..1000 {
            b.do_step(1e-5).unwrap();
        }
        assert!((a.outputs.dsigma - b.outputs.dsigma).abs() < 1e-12);
        assert_eq!(a.outputs.v_sigma_max, b.outputs.v_sigma_max);
    }

    #[test]
    fn a_second_simulation_with_the_same_tables_shares_the_mesh() {
        let (p, u) = loaded(500.0, 600.0);
        let a = Simulation::new(&p, 0.0, u).unwrap();
        let q = ModelParams {
            zeta: 0.02,
            j1: 20.0,
            w1_start: 10.0,
            ..p.clone()
        };
        let b = Simulation::new(&q, 0.0, u).unwrap();
        assert!(Arc::ptr_eq(&a.mesh, &b.mesh));
        // ζ lives in the simulation, not in the shared tables.
        assert_ne!(a.damping, b.damping);
    }

    #[test]
    fn an_absurd_torque_leaves_the_envelope_within_a_few_steps() {
        let (p, u) = loaded(500.0, 600.0);
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        s.do_step(1e-3).unwrap();
        let before = s.clone();
        s.set_inputs(Inputs {
            t1: 1e12,
            t_ref: s.time,
            ..u
        });
        for _ in 0..10 {
            // 50 internal steps are enough to see the speed or deflection leave the envelope:
            // the error is the envelope's, not the work limit's.
            let e = s.do_step_with_budget(1e-3, 50).unwrap_err();
            assert!(matches!(e, StepError::OutsideEnvelope { .. }), "{e}");
            assert!(!e.recoverable());
            // With the full budget the same.
            let e2 = s.do_step(1e-3).unwrap_err();
            assert_eq!(e, e2);
            assert_eq!(s.time, before.time);
            assert_eq!(s.outputs, before.outputs);
        }
    }

    #[test]
    fn a_torque_of_1e300_is_refused_not_integrated_to_absurd_speeds() {
        let (p, u) = loaded(500.0, 600.0);
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        s.set_inputs(Inputs::constant(1e300, u.t2));
        let e = s.do_step(1e-3).unwrap_err();
        assert!(!e.recoverable(), "{e}");
        assert_eq!(s.time, 0.0);
        assert!(s.outputs.w1.abs() < 100.0, "{}", s.outputs.w1);
        assert!(outputs_finite(&s.outputs));
    }

    #[test]
    fn the_work_limit_is_recoverable_and_leaves_the_state_untouched() {
        let (p, u) = loaded(500.0, 600.0);
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        s.do_step(1e-3).unwrap();
        let mut reference = s.clone();
        let e = s.do_step_with_budget(1e-3, 5).unwrap_err();
        assert!(
            matches!(e, StepError::WorkLimit { steps: 5, h, .. } if h == 1e-3),
            "{e:?}"
        );
        assert!(e.recoverable());
        assert!(e.to_string().contains("smaller communication step"), "{e}");
        assert_eq!(s, reference);
        // The same state goes on exactly as if the failed call had never happened.
        s.do_step(1e-3).unwrap();
        reference.do_step(1e-3).unwrap();
        assert_eq!(s.outputs, reference.outputs);
    }

    #[test]
    fn the_work_budget_leaves_room_at_nominal_load_and_grows_with_the_step() {
        let (p, u) = loaded(500.0, 1600.0);
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        let h = 1e-3;
        for _ in 0..50 {
            let (a, r, e) = s.step_counts();
            s.do_step(h).unwrap();
            let (a2, r2, e2) = s.step_counts();
            let spent = (a2 - a) + (r2 - r) + (e2 - e);
            assert!(
                spent * 2 < s.work_budget(h),
                "{spent} of {}",
                s.work_budget(h)
            );
        }
        assert!(s.work_budget(100.0) > 99 * s.work_budget(1.0) / 100 * 100);
    }

    #[test]
    fn a_stiff_parameter_set_hits_the_work_limit_instead_of_running_for_minutes() {
        // Inertias of 1e-6 kg·m² raise ω_s about 3500-fold: h_max ≈ 30 ns, so the bound per
        // largest step alone would allow 3e9 internal steps per simulated second.
        let (mut p, _) = loaded(500.0, 600.0);
        p.j1 = 1e-6;
        p.j2 = 1e-6;
        let g = super::super::geometry::GearPairGeometry::new(&p.pair).unwrap();
        let f = 500.0 * p.pair.b * 1e3;
        let mut s = Simulation::new(&p, 0.0, Inputs::constant(f * g.r_b1, f * g.r_b2)).unwrap();
        assert!(WORK_STEPS_PER_MAX_STEP / s.integrator.h_max > 100.0 * WORK_STEPS_PER_SECOND_MAX);
        assert!(s.work_budget(1.0) <= WORK_BASE_STEPS + WORK_STEPS_PER_SECOND_MAX as u64);
        let before = s.clone();
        let e = s.do_step(1e-2).unwrap_err();
        assert!(
            matches!(e, StepError::WorkLimit { .. }) && e.recoverable(),
            "{e}"
        );
        assert_eq!(s.time, before.time);
    }

    #[test]
    fn rejections_over_the_instance_life_do_not_end_a_run() {
        let (p, u) = loaded(500.0, 600.0);
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        s.integrator.rejected = 5_000_000;
        s.integrator.accepted = 50_000_000;
        s.do_step(1e-3).unwrap();
    }

    #[test]
    fn a_long_communication_step_completes() {
        // 100 s in one call at nominal torques (heavy inertias keep the test cheap: the mesh
        // natural period, and so h_max, is about 300 × the locomotive's).
        let (mut p, u) = loaded(500.0, 0.0);
        p.j1 = 1e6;
        p.j2 = 1e6;
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        s.do_step(100.0).unwrap();
        assert_eq!(s.time, 100.0);
        assert!(
            (s.outputs.v_sigma - 1.0).abs() < 1e-6,
            "{}",
            s.outputs.v_sigma
        );
    }

    #[test]
    fn no_static_equilibrium_is_refused_naming_the_cause() {
        let (mut p, u) = loaded(500.0, 600.0);
        p.stiffness_model = StiffnessModel::Constant;
        p.c_prime = 1e3;
        let e = Simulation::new(&p, 0.0, u).unwrap_err();
        assert_eq!(e.parameter, "c_prime");
        assert!(e.valid.contains("static equilibrium"), "{e}");
        // The same stiffness carries a small enough load (at rest: the soft mesh has a low
        // main resonance, and 600 rpm would be beyond the envelope's speed).
        p.w1_start = 0.0;
        let tiny = Inputs::constant(1e-3, 1e-3);
        if let Err(e) = Simulation::new(&p, 0.0, tiny) {
            panic!("{e}");
        }
        // A WB model under an absurd load: the load is named.
        let (q, _) = loaded(500.0, 600.0);
        let e = Simulation::new(&q, 0.0, Inputs::constant(0.0, 1e12)).unwrap_err();
        assert_eq!(e.parameter, "T2");
        // A coast load without back flanks.
        let r = ModelParams {
            j_bn: 0.02,
            ..q.clone()
        };
        let e = Simulation::new(&r, 0.0, Inputs::constant(0.0, -1e4)).unwrap_err();
        assert_eq!(e.parameter, "T2");
    }

    #[test]
    fn a_start_speed_outside_the_envelope_is_refused() {
        let (mut p, u) = loaded(500.0, 0.0);
        p.j1 = 1e6;
        p.j2 = 1e6;
        p.w1_start = 1e4;
        let e = Simulation::new(&p, 0.0, u).unwrap_err();
        assert_eq!(e.parameter, "w1_start");
        assert!(e.valid.contains("rpm"), "{e}");
    }

    #[test]
    fn a_vanishing_load_gives_finite_v_sigma() {
        let (p, _) = loaded(500.0, 600.0);
        let mut s = Simulation::new(&p, 0.0, Inputs::constant(0.0, 5e-324)).unwrap();
        assert!(outputs_finite(&s.outputs), "{:?}", s.outputs);
        assert_eq!(s.outputs.v_sigma, 0.0);
        for _ in 0..20 {
            s.do_step(1e-3).unwrap();
            assert!(outputs_finite(&s.outputs), "{:?}", s.outputs);
            assert_eq!(s.outputs.v_sigma, 0.0);
        }
    }

    #[test]
    fn re_setting_equal_inputs_does_not_change_the_trajectory() {
        let (p, u) = loaded(500.0, 600.0);
        let mut a = Simulation::new(&p, 0.0, u).unwrap();
        let mut b = a.clone();
        for _ in 0..200 {
            // As an importer that sets the inputs before every step does (new reference time).
            a.set_inputs(Inputs { t_ref: a.time, ..u });
            a.do_step(1e-4).unwrap();
            b.do_step(1e-4).unwrap();
        }
        assert_eq!(a.outputs, b.outputs);
        assert_eq!(a.step_counts(), b.step_counts());
        // A changed slope is a change.
        let s = Inputs { dt2: 1.0, ..u };
        assert!(!a.same_inputs(&s));
    }

    #[test]
    fn a_new_load_torque_updates_v_sigma_at_once() {
        let (p, u) = loaded(500.0, 600.0);
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        s.do_step(1e-3).unwrap();
        let v0 = s.outputs.v_sigma;
        s.set_inputs(Inputs {
            t2: 2.0 * u.t2,
            t_ref: s.time,
            ..u
        });
        let expect = s.outputs.f_mesh / (2.0 * u.t2 / s.mesh.geo.r_b2);
        assert_eq!(s.outputs.v_sigma, expect);
        assert!((s.outputs.v_sigma - 0.5 * v0).abs() < 1e-12 * v0);
    }

    #[test]
    fn output_derivatives_match_a_difference_of_the_outputs() {
        let (mut p, u) = loaded(300.0, 1200.0);
        // The difference quotient over 1e-8 s is taken on the dense output: it must be
        // accurate well below the 1e-4 asked of the derivatives (the default tol is not).
        p.tol = 1e-8;
        let mut s = Simulation::new(&p, 0.0, Inputs { dt2: 1e3, ..u }).unwrap();
        let mut checked = 0;
        for _ in 0..40 {
            s.do_step(1e-4).unwrap();
            let (o0, d0) = (s.outputs, s.output_derivatives());
            let dt = 1e-8;
            let mut n = s.clone();
            n.do_step(dt).unwrap();
            let (o1, d1) = (n.outputs, n.output_derivatives());
            if o0.n_contact != o1.n_contact || o0.tooth_1 != o1.tooth_1 || o0.n_contact == 0 {
                continue; // a contact change inside the interval
            }
            checked += 1;
            let close = |name: &str, x0: f64, x1: f64, dx0: f64, dx1: f64, scale: f64| {
                let diff = (x1 - x0) / dt;
                let mean = 0.5 * (dx0 + dx1);
                assert!(
                    (diff - mean).abs() <= 1e-4 * scale,
                    "{name}: difference {diff} vs derivative {mean} (scale {scale})"
                );
            };
            let fs = s.derived.f_nominal * s.derived.omega_s;
            close(
                "dsigma",
                o0.dsigma,
                o1.dsigma,
                d0.dsigma,
                d1.dsigma,
                1e-6 * s.derived.omega_s,
            );
            close("w1", o0.w1, o1.w1, d0.w1, d1.w1, d0.w1.abs().max(1.0));
            close("phi2", o0.phi2, o1.phi2, d0.phi2, d1.phi2, o0.w2.abs());
            close("f_mesh", o0.f_mesh, o1.f_mesh, d0.f_mesh, d1.f_mesh, fs);
            close(
                "v_sigma",
                o0.v_sigma,
                o1.v_sigma,
                d0.v_sigma,
                d1.v_sigma,
                s.derived.omega_s,
            );
            for k in 0..3 {
                close(
                    "f_pair",
                    o0.f_pair[k],
                    o1.f_pair[k],
                    d0.f_pair[k],
                    d1.f_pair[k],
                    fs,
                );
            }
            let cs = s.derived.c_gamma * s.derived.omega_s;
            close("c_mesh", o0.c_mesh, o1.c_mesh, d0.c_mesh, d1.c_mesh, cs);
            assert_eq!(d0.v_sigma_max, 0.0);
            assert_eq!(d0.f_mean, 0.0);
        }
        assert!(checked > 20, "{checked}");
    }

    #[test]
    fn a_state_round_trips_without_the_mesh_and_bad_states_are_refused() {
        let (p, u) = loaded(500.0, 600.0);
        let mut s = Simulation::new(&p, 0.0, u).unwrap();
        for _ in 0..7 {
            s.do_step(1e-3).unwrap();
        }
        let bytes = bincode::serialize(&s).unwrap();
        assert!(bytes.len() < 2_000, "{} bytes", bytes.len());
        let r: Simulation = bincode::deserialize(&bytes).unwrap();
        assert!(Arc::ptr_eq(&r.mesh, &s.mesh));
        assert_eq!(r, s);
        assert!(s.check_consistency().is_ok());
        let mut bad = s.clone();
        bad.integrator.tol.rtol = f64::NAN;
        assert!(bad.check_consistency().unwrap_err().contains("tolerances"));
        let e = bincode::deserialize::<Simulation>(&bincode::serialize(&bad).unwrap());
        assert!(e.unwrap_err().to_string().contains("tolerances"));
        let mut bad = s.clone();
        bad.time = bad.integrator.t + 1.0;
        assert!(bad.check_consistency().is_err());
        let mut bad = s.clone();
        bad.integrator.y[2] = f64::INFINITY;
        assert!(bad.check_consistency().is_err());
        let mut bad = s.clone();
        bad.integrator.h = 0.0;
        assert!(bad.check_consistency().is_err());
    }
}
