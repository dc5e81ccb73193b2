//! What the mesh's integrator (`dop853`) shares with the dynamics: the state, the right-hand
//! side, the tolerances, the dense output of a step and the errors of a step.
//!
//! The integrator is hand-written instead of taken from a crate: the FMU needs one whose state
//! (step size, FSAL stage, dense-output coefficients) lives across fmi2DoStep calls, can be
//! copied and serialized bit for bit with the FMU state, allocates nothing per step, and lets
//! the caller own the step loop (sampling V_Σ on the dense output, stopping at communication
//! points).

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Dimension of the gear mesh state [φ1, ω1, Δσ, Δσ̇].
pub const DIM: usize = 4;
/// State vector.
pub type State = SVector<f64, DIM>;

/// A right-hand side y' = f(t, y).
pub trait System {
    /// Evaluates the derivative at time t (s) and state y.
    fn derivative(&self, t: f64, y: &State) -> State;
}

/// Error tolerances: a component's error is scaled by atol_i + rtol·max(|y_i|, |y_new,i|).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance per component, in the component's unit.
    pub atol: [f64; DIM],
}

/// The last accepted step, kept for dense output on [t0, t0 + h].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DenseStep {
    /// Start of the step, s.
    pub t0: f64,
    /// Length of the step, s.
    pub h: f64,
    /// Interpolation coefficients (Hairer's rcont1..8 of DOP853).
    pub r: [State; 8],
    /// End of the part of the step that was kept (t0 + h unless cut at an event), s.
    pub t_end: f64,
}

impl DenseStep {
    /// State at time t inside the step (the continuous extension of DOP853, order 7).
    pub fn eval(&self, t: f64) -> State {
        let th = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        let th1 = 1.0 - th;
        let r = &self.r;
        let mut v = r[7];
        for k in (0..7).rev() {
            v = r[k] + v * if k % 2 == 0 { th } else { th1 };
        }
        v
    }

    /// Time derivative at time t inside the step of the continuous extension (exact at the
    /// step's ends, where it is the first and the last stage).
    pub fn derivative(&self, t: f64) -> State {
        self.eval_with_derivative(t).1
    }

    /// Component `c` of the state at time t inside the step (as `eval`, for one component).
    pub fn component(&self, t: f64, c: usize) -> f64 {
        let th = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        let th1 = 1.0 - th;
        let r = &self.r;
        let mut v = r[7][c];
        for k in (0..7).rev() {
            v = r[k][c] + v * if k % 2 == 0 { th } else { th1 };
        }
        v
    }

    /// Component `c` of the state and its time derivative at time t inside the step (as
    /// `eval_with_derivative`, for one component only).
    pub fn component_with_derivative(&self, t: f64, c: usize) -> (f64, f64) {
        let th = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        let th1 = 1.0 - th;
        let r = &self.r;
        let (mut v, mut dv) = (r[7][c], 0.0);
        for k in (0..7).rev() {
            let (m, dm) = if k % 2 == 0 { (th, 1.0) } else { (th1, -1.0) };
            dv = v * dm + dv * m;
            v = r[k][c] + v * m;
        }
        (v, dv / self.h)
    }

    /// State and its time derivative at time t inside the step:
    /// u(θ) = r0 + θ (r1 + θ' (r2 + θ (r3 + θ' (r4 + θ (r5 + θ' (r6 + θ r7)))))), θ' = 1 − θ.
    pub fn eval_with_derivative(&self, t: f64) -> (State, State) {
        let th = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        let th1 = 1.0 - th;
        let r = &self.r;
        let mut v = r[7];
        let mut dv = State::zeros();
        // Innermost first; the factors alternate θ' and θ (d/dθ: −1 and +1).
        for k in (0..7).rev() {
            let (m, dm) = if k % 2 == 0 { (th, 1.0) } else { (th1, -1.0) };
            dv = v * dm + dv * m;
            v = r[k] + v * m;
        }
        (v, dv / self.h)
    }

    /// End of the kept part of the step, s.
    pub fn t1(&self) -> f64 {
        self.t_end
    }
}

/// Why a step could not be taken.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// Step size underflow at time t (s): the right-hand side cannot be integrated there.
    StepSizeTooSmall(f64),
    /// The state or its derivative became non-finite at time t (s).
    NonFinite(f64),
    /// The work limit of one communication step was used up: `steps` internal steps
    /// (accepted, rejected and event cuts) reached only time t (s) of a communication step
    /// of h (s). A smaller communication step may succeed.
    WorkLimit {
        /// Time reached, s.
        t: f64,
        /// Internal steps spent in the call.
        steps: u64,
        /// Communication step size asked for, s.
        h: f64,
    },
    /// The state left the validity envelope of the model at time t (s); `what` says how,
    /// in the model's terms (speeds in rpm, deflections in µm, forces in kN).
    OutsideEnvelope {
        /// Time, s.
        t: f64,
        /// What left the envelope.
        what: String,
    },
    /// A communication step size that is not finite and positive, s.
    BadStepSize(f64),
}

impl StepError {
    /// True when a smaller communication step may succeed (the work limit); false when the
    /// model cannot go on (left its envelope, non-finite, step size underflow).
    pub fn recoverable(&self) -> bool {
        matches!(self, Self::WorkLimit { .. })
    }
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::StepSizeTooSmall(t) => write!(f, "integrator step size underflow at t = {t} s"),
            Self::NonFinite(t) => write!(f, "non-finite state at t = {t} s"),
            Self::WorkLimit { t, steps, h } => write!(
                f,
                "work limit of the communication step reached: {steps} internal steps \
                 (accepted, rejected and event cuts) got only to t = {t} s of a step of {h} s; \
                 a smaller communication step may succeed"
            ),
            Self::OutsideEnvelope { t, what } => write!(
                f,
                "the gear mesh leaves the validity envelope of the model at t = {t} s: {what}"
            ),
            Self::BadStepSize(h) => {
                write!(
                    f,
                    "communication step size {h} s is not finite and positive"
                )
            }
        }
    }
}

impl std::error::Error for StepError {}
