//! GearMesh as a model of the generic FMI shell (`fmi2_shell::model::Model`): the value
//! store to the physics and back (`super::params`), the checks of initialization and of a
//! restored state that are GearMesh's own.

pub use super::variables::GearMesh;

use super::params::{inputs_from_values, params_from_values, write_outputs};
use super::variables::{GUID, Values, idx, slot};
use crate::physics::dynamics::{Inputs, Simulation};
use crate::physics::mesh_cache::mesh_for;
use fmi2_shell::model::{InputRamps, Model, StepFailure};

/// Mesh eigenfrequency above which ExitInitializationMode warns of the cost, rad/s: 10 times
/// that of the defaults (about 6 100 rad/s), 1e5 internal steps per simulated second.
const COSTLY_OMEGA_S: f64 = 6.1e4;
/// Mesh eigenfrequency above which initialization is refused, rad/s: 100 times that of the
/// defaults, 1e6 internal steps (a few seconds of CPU) per simulated second.
const MAX_OMEGA_S: f64 = 6.1e5;

/// The two input torques T1, T2 as the simulation sees them.
fn inputs(u: InputRamps<'_, GearMesh>) -> Inputs {
    let two = |x: &[f64]| [x[slot::T1], x[slot::T2]];
    inputs_from_values(u.values, two(u.slope), two(u.set_at))
}

impl GearMesh {
    fn cost_warning(sim: &Simulation) -> Option<String> {
        let d = &sim.derived;
        if d.omega_s.is_nan() || d.omega_s <= COSTLY_OMEGA_S {
            return None;
        }
        let steps = 10.0 * d.omega_s / (2.0 * std::f64::consts::PI);
        let p = &sim.params;
        Some(format!(
            "with J1 = {} kg.m2, J2 = {} kg.m2 (m_red = {:.3e} kg) the mesh eigenfrequency is omega_s = {:.3e} rad/s: a simulated second takes at least {:.2e} internal steps, about {:.0} times the cost at the default inertias (about 1e4 steps per second)",
            p.j1,
            p.j2,
            d.m_red,
            d.omega_s,
            steps,
            steps / 1e4
        ))
    }
    fn inertia_advice(sim: &Simulation) -> String {
        let d = &sim.derived;
        let k = d.omega_s * d.omega_s * d.m_red; // c_γ b, N/m
        let m_min = k / (MAX_OMEGA_S * MAX_OMEGA_S);
        let q = sim.params.j2 / sim.params.j1;
        let j1 = m_min * (d.r_b2 * d.r_b2 + q * d.r_b1 * d.r_b1) / q;
        format!(
            "valid for these gears is m_red >= {m_min:.3e} kg, e.g. J1 >= {j1:.3e} kg.m2 and J2 >= {:.3e} kg.m2 at the ratio J2/J1 set",
            q * j1
        )
    }
}

impl Model for GearMesh {
    const NAME: &'static str = "GearMesh";
    const GUID: &'static str = GUID;
    const STATE_MAGIC: [u8; 8] = *b"GEARMESH";
    /// Bumped with every change of the layout (docs/DECISIONS.md).
    const STATE_FORMAT_VERSION: u32 = 4;
    type Sim = Simulation;

    fn check_parameters(values: &Values) -> Result<(), String> {
        // All parameters validated, and the mesh tables built into the process-wide cache
        // (shared read-only by every instance with the same tables).
        let p = params_from_values(values).map_err(|e| e.to_string())?;
        mesh_for(&p).map_err(|e| e.to_string())?;
        Ok(())
    }

    fn initialize(start_time: f64, u: InputRamps<'_, Self>) -> Result<Simulation, String> {
        let p = params_from_values(u.values).map_err(|e| e.to_string())?;
        Simulation::new(&p, start_time, inputs(u)).map_err(|e| e.to_string())
    }

    fn initialized_message(sim: &Simulation) -> Option<String> {
        let d = &sim.derived;
        Some(format!(
            "initialized: eps_alpha = {:.4}, c_gamma = {:.3} N/(mm·µm), omega_s = {:.1} rad/s, n_E1 = {:.1} rpm, dsigma = {:.4} µm",
            d.eps_alpha,
            d.c_gamma * 1e-9,
            d.omega_s,
            d.n_e1 * 60.0 / (2.0 * std::f64::consts::PI),
            sim.outputs.dsigma * 1e6
        ))
    }

    fn accept(sim: &Simulation) -> Result<Option<String>, String> {
        let cost = Self::cost_warning(sim);
        match cost {
            Some(msg) if sim.derived.omega_s > MAX_OMEGA_S => Err(format!(
                "{msg}; refused above omega_s = {MAX_OMEGA_S:e} rad/s (1e6 internal steps per simulated second): {}",
                Self::inertia_advice(sim)
            )),
            other => Ok(other),
        }
    }

    fn terminated_message(sim: &Simulation) -> Option<String> {
        let (acc, rej, ev) = sim.step_counts();
        Some(format!(
            "terminated at t = {} s: {acc} steps accepted, {rej} rejected, {ev} switching events",
            sim.time
        ))
    }

    fn time(sim: &Simulation) -> f64 {
        sim.time
    }

    fn set_inputs(sim: &mut Simulation, u: InputRamps<'_, Self>) {
        sim.set_inputs(inputs(u));
    }

    fn do_step(sim: &mut Simulation, h: f64) -> Result<(), StepFailure> {
        sim.do_step(h).map_err(|e| StepFailure {
            message: e.to_string(),
            recoverable: e.recoverable(),
        })
    }

    fn write_outputs(sim: &Simulation, values: &mut Values) {
        write_outputs(sim, values);
    }

    fn output_derivative(sim: &Simulation, var: usize) -> Option<f64> {
        let d = sim.output_derivatives();
        Some(match var {
            idx::phi1 => d.phi1,
            idx::phi2 => d.phi2,
            idx::w1 => d.w1,
            idx::w2 => d.w2,
            idx::dsigma => d.dsigma,
            idx::F_mesh => d.f_mesh,
            idx::V_Sigma => d.v_sigma,
            idx::V_Sigma_max => d.v_sigma_max,
            idx::F_pair_1 => d.f_pair[0],
            idx::F_pair_2 => d.f_pair[1],
            idx::F_pair_3 => d.f_pair[2],
            idx::F_mean => d.f_mean,
            idx::c_mesh => d.c_mesh,
            _ => return None,
        })
    }

    fn check_restored(values: &Values, sim: &mut Simulation) -> Result<(), String> {
        let p = params_from_values(values).map_err(|e| format!("{e}"))?;
        p.validate().map_err(|e| format!("{e}"))?;
        if sim.params != p {
            return Err("the simulation's parameters differ from the variable values".into());
        }
        // Deserializing a Simulation already takes the tables from the cache and checks its
        // consistency; both again here, for states that did not come through bincode.
        sim.check_consistency()?;
        sim.attach_mesh().map_err(|e| e.to_string())
    }

    fn unload() {
        // The shared mesh tables would otherwise stay allocated after the code that owns
        // them is gone (about 190 kB per parameter set and load/unload cycle).
        crate::physics::mesh_cache::clear();
    }
}
