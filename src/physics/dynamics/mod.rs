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
//! The rooms, in the order a step meets them (each imports only the ones before it and
//! `simulation`, which holds the state and imports only the data rooms: `signals`,
//! `envelope`, `cycle`):
//! - `simulation`: the `Simulation` itself and the nominal force;
//! - `signals`: the input torques, the outputs and their derivatives, the calculated
//!   parameters;
//! - `start`: the static start (equilibrium, the calculated parameters, the refusal that
//!   names why there is no equilibrium);
//! - `envelope`: the validity envelope, its force limit and the nominal force;
//! - `motion`: the equations of motion and `MeshForces`, the one place that asks the mesh
//!   for the force and the contact mode;
//! - `stepping`: the step loop with its work budget, and new inputs;
//! - `events`: where an internal step ends (event location and its constants);
//! - `cycle`: the mesh-cycle tracker (V_Σ,max, F_mean) owning all of its updates;
//! - `sampling`: the V_Σ samples on the dense output that feed it;
//! - `outputs`: the outputs and their time derivatives;
//! - `saved`: the serialized state and its consistency check.

mod cycle;
mod envelope;
mod events;
mod motion;
mod outputs;
mod sampling;
mod saved;
mod signals;
mod simulation;
mod start;
mod stepping;
#[cfg(test)]
mod tests;

pub use envelope::{
    DEFLECTION_LIMIT_MODULES, Envelope, FORCE_LIMIT_FACTOR, FORCE_REFERENCE_DEFLECTION,
    NOMINAL_FORCE_FLOOR_PER_WIDTH, SPEED_LIMIT_FACTOR,
};
pub use signals::{Derived, Inputs, OutputDerivatives, Outputs};
pub use simulation::Simulation;
pub use stepping::{WORK_BASE_STEPS, WORK_STEPS_PER_MAX_STEP, WORK_STEPS_PER_SECOND_MAX};
