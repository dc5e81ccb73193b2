//! What one call of a sequence may be: the actions, how often each is drawn, and the
//! function that makes and checks it.

use super::context::Seq;
use super::{lifecycle, states, values};

/// One FMI call (or a few that belong together) of a sequence, made and checked against
/// the oracle by its own function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// fmi2SetupExperiment with good or absurd start and stop times.
    Setup,
    /// fmi2EnterInitializationMode.
    Enter,
    /// fmi2ExitInitializationMode.
    Exit,
    /// fmi2DoStep, mostly at the right point with a sensible step.
    Step,
    /// fmi2SetReal of inputs: sensible, absurd or abrupt values.
    SetInputs,
    /// fmi2SetReal or fmi2SetInteger of a parameter inside, at or outside its range.
    SetParameter,
    /// fmi2GetReal of a few Real variables (sometimes an unknown value reference).
    GetReals,
    /// fmi2GetRealOutputDerivatives of an output, order 1 or 2.
    GetOutputDerivative,
    /// fmi2SetRealInputDerivatives of a ramped input.
    SetInputDerivative,
    /// fmi2GetFMUstate, into a new state or one taken before.
    GetState,
    /// fmi2SetFMUstate of a state taken before.
    SetState,
    /// A state taken before serialized, corrupted or not, and deserialized.
    SerializeState,
    /// fmi2Terminate.
    Terminate,
    /// fmi2Reset (half of the times drawn).
    Reset,
    /// fmi2GetStatus, fmi2GetRealStatus and fmi2GetBooleanStatus.
    Statuses,
    /// fmi2CancelStep and fmi2SetDebugLogging.
    CancelAndLogging,
    /// fmi2GetInteger of an Integer parameter.
    GetInteger,
    /// NULL arrays and pointers where the standard requires valid ones.
    NullArguments,
}

impl Action {
    /// The actions drawn uniformly from this table (an action's weight is how often it
    /// stands in it); the order is part of the sequences: it must not change, or the
    /// seeds name other sequences.
    pub const DRAWS: [Action; 23] = [
        Action::Setup,
        Action::Enter,
        Action::Exit,
        Action::Step,
        Action::Step,
        Action::Step,
        Action::SetInputs,
        Action::SetInputs,
        Action::SetParameter,
        Action::GetReals,
        Action::GetReals,
        Action::GetOutputDerivative,
        Action::SetInputDerivative,
        Action::GetState,
        Action::SetState,
        Action::SetState,
        Action::SerializeState,
        Action::Terminate,
        Action::Reset,
        Action::Statuses,
        Action::CancelAndLogging,
        Action::GetInteger,
        Action::NullArguments,
    ];

    /// Makes the call and checks its status (and what it returns) against the oracle,
    /// which it updates.
    pub(crate) fn run(self, s: &mut Seq) {
        match self {
            Action::Setup => lifecycle::setup(s),
            Action::Enter => lifecycle::enter(s),
            Action::Exit => lifecycle::exit(s),
            Action::Step => values::step(s),
            Action::SetInputs => values::set_inputs(s),
            Action::SetParameter => values::set_parameter(s),
            Action::GetReals => values::get_reals(s),
            Action::GetOutputDerivative => values::get_output_derivative(s),
            Action::SetInputDerivative => values::set_input_derivative(s),
            Action::GetState => states::get_state(s),
            Action::SetState => states::set_state(s),
            Action::SerializeState => states::serialize_state(s),
            Action::Terminate => lifecycle::terminate(s),
            Action::Reset => lifecycle::reset(s),
            Action::Statuses => lifecycle::statuses(s),
            Action::CancelAndLogging => lifecycle::cancel_and_logging(s),
            Action::GetInteger => values::get_integer(s),
            Action::NullArguments => lifecycle::null_arguments(s),
        }
    }
}
