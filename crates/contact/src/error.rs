//! The crate's single error type, [`ContactError`].

use thiserror::Error;

/// Every error `contact` returns.
///
/// Variants name the offending parameter or input series and carry the
/// rejected value, so that a caller can report it without guessing.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ContactError {
    /// A model parameter is out of its valid range (non-finite, wrong sign, ...).
    #[error("invalid contact parameter `{parameter}` = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter, as spelled in the parameter struct.
        parameter: &'static str,
        /// The rejected value.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// Two input series that must have the same length do not.
    #[error("input series `{series}` has {found} samples, expected {expected}")]
    LengthMismatch {
        /// Name of the series with the wrong length.
        series: &'static str,
        /// Expected number of samples (the length of the time vector).
        expected: usize,
        /// Number of samples found.
        found: usize,
    },
    /// Too few samples to define a stride.
    #[error("{found} samples given, at least {minimum} are needed")]
    TooFewSamples {
        /// Number of samples given.
        found: usize,
        /// Minimum number of samples.
        minimum: usize,
    },
    /// An input sample is NaN or infinite.
    #[error("input series `{series}` has a non-finite value {value} at sample {index}")]
    NonFiniteSample {
        /// Name of the series.
        series: &'static str,
        /// Index of the sample (0-based).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// Sample times are not strictly increasing.
    #[error("time is not strictly increasing at sample {index}: {previous} s then {current} s")]
    NonIncreasingTime {
        /// Index of the later sample (0-based).
        index: usize,
        /// Time of the previous sample (s).
        previous: f64,
        /// Time of this sample (s).
        current: f64,
    },
    /// A decision vector has the wrong number of entries for the model variant.
    #[error("decision vector has {found} entries, the {variant} model needs {expected}")]
    DecisionVectorLength {
        /// Model variant name.
        variant: &'static str,
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A bound of the search space is invalid (non-finite or lower > upper).
    #[error("invalid bound for `{parameter}`: [{lower}, {upper}]: {reason}")]
    InvalidBound {
        /// Name of the decision variable.
        parameter: &'static str,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
        /// Why the bound is rejected.
        reason: &'static str,
    },
    /// The optimizer failed.
    #[error("optimizer: {0}")]
    Optimizer(#[from] evo_opt::EvoOptError),
}
