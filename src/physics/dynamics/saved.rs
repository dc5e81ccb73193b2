//! The saved data of a simulation (the FMU state): what is serialized, how it is read back
//! (the mesh tables from the cache, the envelope recomputed) and the check that a state read
//! back is one this model can continue from.
//!
//! The serialized layout (field names, order and types of `SimulationData`, which
//! `Simulation` serializes in the same order) is the format of saved FMU states: a state
//! written by an earlier build must still restore.

use super::super::dop853::Dop853;
use super::super::integrator::DenseStep;
use super::super::mesh::{Damping, Mode};
use super::super::mesh_cache::mesh_for;
use super::super::params::ModelParams;
use super::cycle::CycleTracker;
use super::envelope::Envelope;
use super::signals::{Derived, Inputs, Outputs, outputs_finite};
use super::simulation::Simulation;
use serde::{Deserialize, Deserializer};

/// The serialized form of a `Simulation`: everything but the mesh tables, which are taken
/// from the cache (or rebuilt) when a state is read back.
#[derive(Deserialize)]
pub(super) struct SimulationData {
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

impl<'de> Deserialize<'de> for Simulation {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let data = SimulationData::deserialize(deserializer)?;
        Simulation::try_from(data).map_err(serde::de::Error::custom)
    }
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

impl Simulation {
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
        // The frozen mode is always the one of the integrator's state (the next step starts
        // from it): a mode that is not, e.g. a pair on a contact-function piece that does
        // not exist, is refused before anything uses it.
        let actual = self.forces().mode(&ig.y);
        if actual != self.mode {
            return bad(&format!(
                "contact mode (pairs and contact-function pieces {:?} / {:?}) is not the one of                  the state ({:?} / {:?})",
                self.mode.pairs(),
                self.mode.pieces(),
                actual.pairs(),
                actual.pieces()
            ));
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
        if !self.tracker.is_finite() {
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
}
