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
    /// The problem's cost function returned its own error (or `-inf`) in a
    /// population evaluation.
    #[error("cost evaluation failed in generation {generation}, candidate {candidate}: {source}")]
    Cost {
        /// Generation of the failing evaluation (0 is the initial population).
        generation: usize,
        /// Index of the candidate in the evaluated batch.
        candidate: usize,
        /// The problem's own error ([`crate::Problem::Error`]), or
        /// [`UnboundedCost`] for a cost of `-inf`.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The problem's cost function returned its own error (or `-inf`) during
    /// a [`crate::polish()`].
    #[error("cost call {evaluation} of the polish failed: {source}")]
    PolishCost {
        /// 1-based index of the failing call of the problem's cost within
        /// the polish.
        evaluation: usize,
        /// The problem's own error, or [`UnboundedCost`] for a cost of `-inf`.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The problem's cost function returned its own error (or `-inf`) on a
    /// sample of a sensitivity analysis ([`crate::sensitivity`]).
    #[error("cost of sensitivity sample {sample} failed: {source}")]
    SampleCost {
        /// 0-based index of the sample in the analysis' evaluation order.
        sample: usize,
        /// The problem's own error, or [`UnboundedCost`] for a cost of `-inf`.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// One trial of a [`crate::multi_start()`] failed.
    #[error("trial with seed {seed} failed: {source}")]
    Trial {
        /// Seed of the failing trial.
        seed: u64,
        /// What failed.
        #[source]
        source: Box<EvoOptError>,
    },
    /// A checkpoint could not be written or read.
    #[error("checkpoint `{path}`: {reason}")]
    Checkpoint {
        /// File path of the checkpoint.
        path: String,
        /// Underlying I/O or format error.
        reason: String,
    },
    /// A checkpoint was written for another problem (its
    /// [`crate::Problem::tag`] differs), so resuming it would continue a run
    /// of another cost.
    #[error(
        "checkpoint `{path}` was written for problem `{checkpoint_tag}`, not for `{problem_tag}`; \
         delete it or point the run at another file"
    )]
    ProblemTagMismatch {
        /// File path of the checkpoint.
        path: String,
        /// Tag stored in the checkpoint (empty for a checkpoint without one).
        checkpoint_tag: String,
        /// Tag of the problem being run.
        problem_tag: String,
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

/// The source of [`EvoOptError::Cost`] and [`EvoOptError::PolishCost`] when
/// the cost is `-inf`: it would win every comparison, so it is reported
/// instead of used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("cost is -inf; an unbounded problem cannot be minimised")]
pub struct UnboundedCost;

#[cfg(test)]
mod tests {
    use super::*;

    /// The error is usable across threads (the multi-start runs trials on rayon).
    #[test]
    fn error_is_send_and_sync() {
        fn check<T: Send + Sync + 'static>() {}
        check::<EvoOptError>();
    }
}
