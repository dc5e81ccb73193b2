//! The oracle's model of an instance: its FMI state and what it knows of the parameters
//! and inputs set so far, from which each action derives the status it must see.

/// The FMI 2.0 Co-Simulation state of the instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum St {
    Instantiated,
    Init,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

/// What the oracle knows about the parameters and inputs set so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Params {
    /// Start values or values that are valid in any combination.
    Good,
    /// In their declared ranges, but the combination may be refused.
    Maybe,
    /// At least one outside its declared range: initialization must fail.
    Bad,
}

/// The oracle's model of the instance (saved with each FMU state it takes).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Model {
    pub st: St,
    /// Good, or Maybe once a parameter was set inside its range.
    pub params: Params,
    /// Parameters (bits: index in the target's params) holding a value outside their range.
    pub bad: u128,
    /// Inputs that may make initialization or a step fail (huge or abrupt values).
    pub wild_inputs: bool,
    pub time: f64,
    pub stop: Option<f64>,
    pub start: f64,
    /// Initialization completed (the instance has a simulation).
    pub sim: bool,
    /// Largest step warned of (targets that warn of large steps).
    pub warned: f64,
}

impl Model {
    /// A new (or reset) instance.
    pub fn new() -> Self {
        Model {
            st: St::Instantiated,
            params: Params::Good,
            bad: 0,
            wild_inputs: false,
            time: 0.0,
            stop: None,
            start: 0.0,
            sim: false,
            warned: 0.0,
        }
    }

    /// What initialization must do with the parameters as set now.
    pub fn level(&self) -> Params {
        if self.bad != 0 {
            Params::Bad
        } else {
            self.params
        }
    }

    /// Records parameter `ri` set to a value of kind `kind`.
    pub fn set_param(&mut self, ri: usize, kind: Params) {
        if kind == Params::Bad {
            self.bad |= 1 << ri;
        } else {
            self.bad &= !(1u128 << ri);
            self.params = worse(self.params, kind);
        }
    }

    /// Values may be set (fmi2SetReal, fmi2SetRealInputDerivatives).
    pub fn settable(&self) -> bool {
        matches!(self.st, St::Instantiated | St::Init | St::StepComplete)
    }

    /// Initialization has been passed: the status functions answer and parameters read
    /// back as the model holds them.
    pub fn initialized(&self) -> bool {
        matches!(self.st, St::StepComplete | St::StepFailed | St::Terminated)
    }

    /// In initialization mode with values that may make a read fail.
    pub fn init_may_fail(&self) -> bool {
        self.st == St::Init && (self.level() != Params::Good || self.wild_inputs)
    }
}

fn worse(a: Params, b: Params) -> Params {
    match (a, b) {
        (Params::Bad, _) | (_, Params::Bad) => Params::Bad,
        (Params::Maybe, _) | (_, Params::Maybe) => Params::Maybe,
        _ => Params::Good,
    }
}
