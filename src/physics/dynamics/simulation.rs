//! The running simulation: its state, what it is made of, and the nominal force that V_Σ and
//! the envelope's force limit refer to. Its behaviour is in the rooms around it: `start`,
//! `stepping`, `events`, `sampling`, `outputs`, `saved`.

use super::super::dop853::Dop853;
use super::super::integrator::{DIM, DenseStep};
use super::super::mesh::{Damping, Mesh, Mode};
use super::super::mesh_cache::mesh_for;
use super::super::params::{ModelParams, ParamError};
use super::cycle::CycleTracker;
use super::envelope::{Envelope, NOMINAL_FORCE_FLOOR_PER_WIDTH};
use super::signals::{Derived, Inputs, Outputs};
use serde::Serialize;
use std::sync::Arc;

/// A running simulation of the gear mesh.
///
/// Serialization writes the parameters and the dynamic state only (in the field order of
/// `saved::SimulationData`, which deserializes it); the mesh tables are shared (`Arc`) and
/// come from `mesh_cache` on deserialization, which also runs `check_consistency` and fails
/// with a message when the state is not one this model can continue from.
#[derive(Clone, Debug, Serialize, PartialEq)]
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
    pub(super) integrator: Dop853,
    /// The contact mode frozen over the next internal step.
    pub(super) mode: Mode,
    /// The last internal step, for its dense output.
    pub(super) last_step: Option<DenseStep>,
    /// V_Σ is sampled up to this time, s.
    pub(super) processed_to: f64,
    pub(super) tracker: CycleTracker,
    /// Switching events located so far.
    pub(super) events: u64,
    /// Limits of the validity envelope (a function of the parameters and `derived`).
    #[serde(skip_serializing)]
    pub(super) envelope: Envelope,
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

    /// The validity envelope of this simulation.
    pub fn envelope(&self) -> Envelope {
        self.envelope
    }

    /// Nominal force for V_Σ at time t, N: the fixed F_nom, else T2(t) / r_b2.
    #[inline]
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

    /// V_Σ at time t (s) for the mesh force f (N).
    pub(super) fn v_sigma(&self, t: f64, f: f64) -> f64 {
        self.v_sigma_for(f, self.nominal_force(t))
    }

    /// V_Σ = f / fnom for the mesh force f and the nominal force fnom (N); 0 below the floor.
    #[inline]
    pub(super) fn v_sigma_for(&self, f: f64, fnom: f64) -> f64 {
        if fnom.abs() >= self.nominal_force_floor() {
            f / fnom
        } else {
            0.0
        }
    }

    /// Largest |F_N| (N) inside the envelope at time t.
    pub fn force_limit(&self, t: f64) -> f64 {
        self.envelope.force_limit(self.nominal_force(t))
    }
}
