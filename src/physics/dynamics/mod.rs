//! Two rotating masses coupled by the mesh (docs/MODEL.md, "Dynamics"), integrated over
//! communication steps, with the V_Σ bookkeeping.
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
//!
//! The rooms, in the order a step meets them:
//! - `signals`: the input torques, the outputs and their derivatives;
//! - `start`: the static start (equilibrium, the calculated parameters, the refusal that
//!   names why there is no equilibrium);
//! - `envelope`: the validity envelope, its force limit and the nominal force;
//! - `motion`: the equations of motion and `MeshForces`, the one place that asks the mesh
//!   for the force and the contact mode;
//! - `stepping`: the step loop with its work budget, and new inputs;
//! - `events`: where an internal step ends (event location and its constants);
//! - `cycle`: the V_Σ samples and the mesh-cycle tracker (V_Σ,max, F_mean);
//! - `outputs`: the outputs and their time derivatives;
//! - `saved`: the serialized state and its consistency check.

mod cycle;
mod envelope;
mod events;
mod motion;
mod outputs;
mod saved;
mod signals;
mod start;
mod stepping;
#[cfg(test)]
mod tests;

pub use envelope::{
    DEFLECTION_LIMIT_MODULES, Envelope, FORCE_LIMIT_FACTOR, FORCE_REFERENCE_DEFLECTION,
    NOMINAL_FORCE_FLOOR_PER_WIDTH, SPEED_LIMIT_FACTOR,
};
pub use signals::{Inputs, OutputDerivatives, Outputs};
pub use start::Derived;
pub use stepping::{WORK_BASE_STEPS, WORK_STEPS_PER_MAX_STEP, WORK_STEPS_PER_SECOND_MAX};

use super::dop853::Dop853;
use super::integrator::{DIM, DenseStep};
use super::mesh::{Damping, Mesh, Mode};
use super::mesh_cache::mesh_for;
use super::params::{ModelParams, ParamError};
use cycle::CycleTracker;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A running simulation of the gear mesh.
///
/// Serialization writes the parameters and the dynamic state only (in the field order of
/// `saved::SimulationData`); the mesh tables are shared (`Arc`) and come from `mesh_cache` on
/// deserialization, which also runs `check_consistency` and fails with a message when the
/// state is not one this model can continue from.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(try_from = "saved::SimulationData")]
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
    /// The contact mode frozen over the next internal step.
    mode: Mode,
    /// The last internal step, for its dense output.
    last_step: Option<DenseStep>,
    /// V_Σ is sampled up to this time, s.
    processed_to: f64,
    tracker: CycleTracker,
    /// Switching events located so far.
    events: u64,
    /// Limits of the validity envelope (a function of the parameters and `derived`).
    #[serde(skip_serializing)]
    envelope: Envelope,
}

impl Simulation {
    /// (Re)attaches the mesh tables from the cache (built if missing), e.g. after the
    /// parameters were changed in place.
    pub fn attach_mesh(&mut self) -> Result<(), ParamError> {
        self.mesh = mesh_for(&self.params)?;
        Ok(())
    }

    /// Internal steps accepted and rejected, and switching events located, so far.
    pub fn step_counts(&self) -> (u64, u64, u64) {
        (
            self.integrator.accepted,
            self.integrator.rejected,
            self.events,
        )
    }

    /// Dimension of the integrated state.
    pub const STATE_DIM: usize = DIM;
}
