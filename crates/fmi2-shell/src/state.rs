//! The Co-Simulation state machine: the states of an instance and, for each function, the
//! states in which it may be called (after the FMI 2.0 standard's table of allowed calls,
//! section 4.2.4; FMI 3.0 Co-Simulation has the same states under other names).

use serde::{Deserialize, Serialize};

/// States of the Co-Simulation state machine. Part of the serialized FMU state: the order
/// of the variants is the format's (bincode writes the variant index).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ModelState {
    /// After instantiation or reset.
    Instantiated,
    /// Between entering and leaving initialization mode.
    InitializationMode,
    /// Ready for a step.
    StepComplete,
    /// A step failed; the last values can still be read.
    StepFailed,
    /// A step was canceled (never entered: steps are synchronous).
    StepCanceled,
    /// After terminate.
    Terminated,
    /// After an error; only reading, reset and freeing are possible.
    Error,
}

use ModelState::*;

/// Bit of each state in an allowed-states mask.
pub const fn bit(s: ModelState) -> u32 {
    1 << (s as u32)
}

/// States in which a function may be called, after the standard's table of allowed calls.
pub mod allowed {
    use super::*;
    /// Every state of an existing instance.
    pub const ANY: u32 = bit(Instantiated)
        | bit(InitializationMode)
        | bit(StepComplete)
        | bit(StepFailed)
        | bit(StepCanceled)
        | bit(Terminated)
        | bit(Error);
    /// fmi2SetupExperiment, fmi2EnterInitializationMode.
    pub const INSTANTIATED: u32 = bit(Instantiated);
    /// fmi2ExitInitializationMode.
    pub const INIT: u32 = bit(InitializationMode);
    /// fmi2DoStep.
    pub const STEP: u32 = bit(StepComplete);
    /// fmi2Terminate.
    pub const TERMINATE: u32 = bit(StepComplete) | bit(StepFailed);
    /// fmi2Get*: not before initialization.
    pub const GET: u32 = ANY & !bit(Instantiated);
    /// fmi2Set*: instantiated, initialization mode, between steps.
    pub const SET: u32 = bit(Instantiated) | bit(InitializationMode) | bit(StepComplete);
    /// fmi2GetRealOutputDerivatives.
    pub const OUTPUT_DERIVATIVES: u32 =
        bit(StepComplete) | bit(StepFailed) | bit(StepCanceled) | bit(Terminated) | bit(Error);
    /// fmi2Get*Status.
    pub const STATUS: u32 =
        bit(StepComplete) | bit(StepFailed) | bit(StepCanceled) | bit(Terminated);
}

impl ModelState {
    /// The state machine holds a running simulation in this state.
    pub fn needs_simulation(self) -> bool {
        matches!(self, StepComplete | StepFailed | StepCanceled)
    }

    /// The state machine holds no simulation yet in this state.
    pub fn before_simulation(self) -> bool {
        matches!(self, Instantiated | InitializationMode)
    }
}
