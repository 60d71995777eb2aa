//! The crate's single error type, [`EvoOptError`].

use thiserror::Error;

/// Every error `evo-opt` returns.
///
/// Variants name the offending setting or input so that a caller can report
/// it without guessing.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EvoOptError {
    /// A setting (population size, rate, tolerance, ...) is out of range.
    #[error("invalid setting `{setting}` = {value}: {reason}")]
    InvalidSetting {
        /// Name of the setting, as spelled in the settings struct.
        setting: &'static str,
        /// The rejected value, formatted.
        value: String,
        /// What the valid range is.
        reason: &'static str,
    },
    /// The starting point or an initial candidate is unusable.
    #[error("invalid starting point `{what}`: {reason}")]
    InvalidStart {
        /// Which input is wrong (for example `x0[3]` or `initial candidate 1`).
        what: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A search-space definition is invalid.
    #[error("invalid search space, variable {index} (`{name}`): {reason}")]
    InvalidSearchSpace {
        /// Index of the variable in the space.
        index: usize,
        /// Name of the variable.
        name: String,
        /// Why it is rejected.
        reason: String,
    },
    /// The problem's cost function returned its own error (or `-inf`).
    #[error("cost evaluation failed in generation {generation}, candidate {candidate}: {message}")]
    Cost {
        /// Generation of the failing evaluation (0 is the initial population).
        generation: usize,
        /// Index of the candidate in the evaluated batch.
        candidate: usize,
        /// The problem's error message.
        message: String,
    },
    /// A checkpoint could not be written or read.
    #[error("checkpoint `{path}`: {reason}")]
    Checkpoint {
        /// File path of the checkpoint.
        path: String,
        /// Underlying I/O or format error.
        reason: String,
    },
    /// A multi-objective evaluation failed: the problem's own error, or an
    /// unusable result ([`crate::nsga2::InvalidEvaluation`]).
    #[error("objective evaluation failed in generation {generation}, candidate {candidate}")]
    Objectives {
        /// Generation of the failing evaluation (0 is the initial population).
        generation: usize,
        /// Index of the candidate in the evaluated batch.
        candidate: usize,
        /// The problem's own error or an [`crate::nsga2::InvalidEvaluation`].
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A point set or reference point given to [`crate::hypervolume()`] is unusable.
    #[error("hypervolume input, {what}: {reason}")]
    HypervolumeInput {
        /// Which input is wrong (for example `point 3, objective 1`).
        what: String,
        /// Why it is rejected.
        reason: String,
    },
}
