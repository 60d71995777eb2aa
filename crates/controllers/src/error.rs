//! The error type of the `controllers` crate.

/// What can go wrong when building or running a controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A gain, threshold or setting outside its valid range.
    #[error("parameter `{parameter}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Name of the parameter (e.g. `impedance_inertia[1]`).
        parameter: String,
        /// The offending value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A vector or matrix whose length does not match the plant.
    #[error("`{what}` has {found} entries but {expected} are needed")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Length passed.
        found: usize,
    },
    /// The mass matrix is not positive definite at this configuration.
    #[error("mass matrix is not positive definite (pivot {pivot} = {value})")]
    SingularMassMatrix {
        /// Index of the failing Cholesky pivot.
        pivot: usize,
        /// Its value.
        value: f64,
    },
    /// A state-machine table that cannot work (e.g. a state without exit).
    #[error("state machine table is invalid: {reason}")]
    InvalidStateMachine {
        /// What is wrong.
        reason: String,
    },
    /// The closed-loop simulation failed (non-finite state, bad step).
    #[error("closed-loop simulation failed at t = {t_s} s: {source}")]
    Simulation {
        /// Simulated time of the failure (s).
        t_s: f64,
        /// The integrator's error.
        #[source]
        source: ode::OdeError,
    },
    /// Input data (reference trajectories) that cannot be used.
    #[error("reference data is invalid: {reason}")]
    InvalidReference {
        /// What is wrong.
        reason: String,
    },
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn check_positive(parameter: impl Into<String>, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidParameter {
            parameter: parameter.into(),
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Checks a slice length.
pub(crate) fn check_len(
    what: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), ControlError> {
    if expected == found {
        Ok(())
    } else {
        Err(ControlError::DimensionMismatch { what, expected, found })
    }
}
