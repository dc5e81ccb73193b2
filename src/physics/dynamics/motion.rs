//! The equations of motion (docs/MODEL.md, "Dynamics") and the one place where the mesh
//! enters them: `MeshForces` answers the step loop, the event location's mode checks and
//! the outputs with the contact mode at a state and the mesh force, actual or with a mode
//! frozen over an internal step. A new force of the mesh (the slices of a helical face,
//! friction on the flanks) is a concept of `physics::mesh` that this one place asks for,
//! not an edit of the step loop.

use super::super::integrator::{State, System};
use super::super::mesh::{Damping, Flank, FrozenForce, Mesh, Mode};
use super::signals::Inputs;
use super::simulation::Simulation;

/// The mesh with the simulation's pair damping: its forces and contact modes at a state.
#[derive(Clone, Copy)]
pub(super) struct MeshForces<'a> {
    /// The mesh tables.
    pub mesh: &'a Mesh,
    /// Pair damping of the simulation.
    pub damping: Damping,
}

impl<'a> MeshForces<'a> {
    /// The contact mode at the actual state y.
    pub fn mode(&self, y: &State) -> Mode {
        self.mesh.mode_at(self.damping, y)
    }

    /// F_N (N, coast forces negative) and the number of pairs carrying force at the actual
    /// state y.
    pub fn force(&self, y: &State) -> (f64, u32) {
        self.mesh.mesh_force(self.damping, y)
    }

    /// The force with `mode` frozen (discontinuity locking over an internal step), prepared
    /// once for the step where the pair law allows.
    pub fn frozen(&self, mode: &'a Mode) -> FrozenMode<'a> {
        FrozenMode {
            forces: *self,
            mode,
            prepared: self.mesh.frozen_force(self.damping, mode),
        }
    }
}

/// The mesh force in one frozen contact mode.
pub(super) struct FrozenMode<'a> {
    forces: MeshForces<'a>,
    mode: &'a Mode,
    /// The mode's force prepared once for the step (linear pair laws).
    prepared: Option<FrozenForce<'a>>,
}

impl FrozenMode<'_> {
    /// The least compression (m) of a pushing pair over the evaluations of `force` so far,
    /// where the prepared force records it (linear pair laws).
    pub fn least_compression(&self, flank: Flank, j: i64) -> Option<f64> {
        self.prepared
            .as_ref()
            .and_then(|ff| ff.least_compression(flank, j))
    }

    /// F_N (N) at state y with the mode frozen: pushing pairs on their smooth branch.
    #[inline]
    pub fn force(&self, y: &State) -> f64 {
        match &self.prepared {
            Some(ff) => ff.force(y),
            None => {
                let MeshForces { mesh, damping } = self.forces;
                mesh.mesh_force_in_mode(damping, self.mode, y)
            }
        }
    }
}

/// The right-hand side in one contact mode, for given torques.
pub(super) struct Rhs<'a> {
    /// The mesh force of the frozen mode.
    pub force: FrozenMode<'a>,
    /// Inertia of the pinion side, kg·m².
    pub j1: f64,
    /// Inertia of the wheel side, kg·m².
    pub j2: f64,
    /// The input torques.
    pub inputs: Inputs,
    /// Base radii of pinion and wheel, m.
    pub rb: (f64, f64),
}

impl System for Rhs<'_> {
    fn derivative(&self, t: f64, y: &State) -> State {
        let f = self.force.force(y);
        accelerations(self.rb, self.j1, self.j2, self.inputs.at(t), f, y)
    }
}

/// ẏ of y = [φ1, ω1, Δσ, Δσ̇] for base radii rb (m), inertias j1, j2 (kg·m²), torques
/// (T1, T2) (N·m) and mesh force f (N).
pub(super) fn accelerations(
    (rb1, rb2): (f64, f64),
    j1: f64,
    j2: f64,
    (t1, t2): (f64, f64),
    f: f64,
    y: &State,
) -> State {
    let a1 = (t1 - rb1 * f) / j1;
    let a2 = (rb2 * f - t2) / j2;
    State::new(y[1], a1, y[3], rb1 * a1 - rb2 * a2)
}

impl Simulation {
    /// The mesh of this simulation with its pair damping.
    pub(super) fn forces(&self) -> MeshForces<'_> {
        MeshForces {
            mesh: &self.mesh,
            damping: self.damping,
        }
    }

    /// ẏ at the communication time for the state y with mesh force f (N).
    pub(super) fn motion(&self, f: f64, y: &State) -> State {
        let rb = (self.mesh.geo.r_b1, self.mesh.geo.r_b2);
        let (j1, j2) = (self.params.j1, self.params.j2);
        accelerations(rb, j1, j2, self.inputs.at(self.time), f, y)
    }
}
