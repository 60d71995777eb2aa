//! The error type of `hiprobot-dynamics`.

/// What can go wrong when building or simulating the hip robot model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// A physical parameter is out of its valid range (negative mass, foot
    /// height larger than the heel distance, non-finite value, ...).
    #[error("parameter `{parameter}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Name of the parameter, as the struct field is named.
        parameter: &'static str,
        /// The offending value (SI units).
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A state, input or initial condition that is not finite.
    #[error("`{what}` entry {index} is not finite ({value})")]
    NonFiniteInput {
        /// Which input (e.g. `q0`, `u`).
        what: &'static str,
        /// Index of the first non-finite entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The mass matrix is not positive definite at a configuration (only
    /// possible with non-physical parameters, e.g. a hand-made `Theta`).
    #[error("mass matrix not positive definite at q = {q:?} (pivot {pivot} = {value})")]
    MassMatrixNotPositiveDefinite {
        /// The configuration (m, rad, rad, rad).
        q: [f64; 4],
        /// Index of the failed Cholesky pivot.
        pivot: usize,
        /// Value of that pivot before the square root.
        value: f64,
    },
    /// The integrator failed (a diverging simulation, a bad step size).
    #[error("integration failed: {0}")]
    Integration(#[from] ode::OdeError),
}
