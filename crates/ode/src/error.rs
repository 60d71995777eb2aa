//! The error type of the integrators.

/// What can go wrong while integrating.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OdeError {
    /// A state vector's length differs from the system's dimension.
    #[error("state has {found} entries but the system has {expected} states")]
    DimensionMismatch {
        /// The system's dimension.
        expected: usize,
        /// The length that was passed.
        found: usize,
    },
    /// A step size that is not finite and positive.
    #[error("step size {step_s} s is not finite and positive")]
    InvalidStepSize {
        /// The offending step size (s).
        step_s: f64,
    },
    /// A tolerance or option that is out of range.
    #[error("integrator option `{parameter}` = {value} is invalid: {reason}")]
    InvalidOption {
        /// Option name.
        parameter: &'static str,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// An integration interval that is empty, reversed or not finite.
    #[error("integration interval [{t0}, {t_end}] is not finite and increasing")]
    InvalidInterval {
        /// Start time (s).
        t0: f64,
        /// End time (s).
        t_end: f64,
    },
    /// The state became NaN or infinite: the simulation diverged.
    #[error("state {index} is not finite at t = {t} s (the simulation diverged)")]
    NonFiniteState {
        /// Time of the step that produced it (s).
        t: f64,
        /// Index of the first non-finite state.
        index: usize,
    },
    /// The adaptive step size fell below what floating point can resolve.
    #[error("step size {step_s} s too small at t = {t} s (stiff or discontinuous system?)")]
    StepSizeTooSmall {
        /// Time where it happened (s).
        t: f64,
        /// The step size (s).
        step_s: f64,
    },
    /// The adaptive integrator reached its step budget.
    #[error("more than {max_steps} steps needed; stopped at t = {t} s")]
    TooManySteps {
        /// Time reached (s).
        t: f64,
        /// The budget.
        max_steps: usize,
    },
}
