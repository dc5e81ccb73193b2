//! What an FMU state holds (`Snapshot`: everything that determines the continuation), its
//! serialized form (`format`: magic, version, GUID, length, payload, CRC-32) and the checks
//! of a restored one (`check`). Independent of the FMI version: the FMI 2.0 front end stores
//! a `Snapshot` behind an fmi2FMUstate, an FMI 3.0 one would behind an fmi3FMUState.

mod check;
mod format;

pub use format::crc32;

use crate::model::{InputRamps, Model};
use crate::state::ModelState;
use crate::vars::{Values, input_count};
use serde::{Deserialize, Serialize};

/// What an FMU state holds: everything that determines the continuation. Serialized
/// (bincode) in this field order: the order is part of the state format.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(bound = "")]
pub struct Snapshot<M: Model> {
    /// State machine state.
    pub state: ModelState,
    /// Variable values.
    pub values: Values<M>,
    /// The running simulation, after initialization.
    pub sim: Option<M::Sim>,
    /// Start time from the experiment setup, s.
    pub start_time: f64,
    /// Stop time, if defined, s.
    pub stop_time: Option<f64>,
    /// First time derivatives of the inputs (fmi2SetRealInputDerivatives), by input in table
    /// order, unit of the input per s.
    pub input_slope: Vec<f64>,
    /// Times at which the input values (and slopes) were last set, s.
    pub input_set_at: Vec<f64>,
}

impl<M: Model> Snapshot<M> {
    /// The state of a new instance: start values, state Instantiated, no simulation.
    pub fn new() -> Self {
        Self {
            state: ModelState::Instantiated,
            values: Values::start(),
            sim: None,
            start_time: 0.0,
            stop_time: None,
            input_slope: vec![0.0; input_count::<M>()],
            input_set_at: vec![0.0; input_count::<M>()],
        }
    }

    /// The inputs as the simulation sees them: values, slopes and their reference times.
    pub fn inputs(&self) -> InputRamps<'_, M> {
        InputRamps {
            values: &self.values,
            slope: &self.input_slope,
            set_at: &self.input_set_at,
        }
    }
}

impl<M: Model> Default for Snapshot<M> {
    fn default() -> Self {
        Self::new()
    }
}
