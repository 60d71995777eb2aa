//! What an NSGA-II checkpoint holds, and reading it back.

use serde::{Deserialize, Serialize};

use super::FrontRecord;
use super::population::Population;
use crate::checkpoint::{self, Checkpoint};
use crate::{EvoOptError, Rng, SearchSpace};

pub(super) const NAME: &str = "NSGA-II";

/// Everything a checkpoint holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct RunState {
    pub(super) algorithm: String,
    pub(super) settings: serde_json::Value,
    pub(super) space: SearchSpace,
    pub(super) objective_count: usize,
    pub(super) problem_tag: String,
    pub(super) seed: u64,
    pub(super) generation: usize,
    pub(super) evaluations: usize,
    pub(super) rng: Rng,
    pub(super) history: Vec<FrontRecord>,
    pub(super) population: Population,
}

/// The identity of a checkpointed run, read before the state.
#[derive(Debug, Deserialize)]
pub(super) struct Header {
    pub(super) algorithm: String,
    pub(super) settings: serde_json::Value,
    pub(super) space: SearchSpace,
    pub(super) objective_count: usize,
    pub(super) problem_tag: String,
    pub(super) seed: u64,
}

/// Reads the run state if the file exists, refusing a checkpoint of another
/// algorithm, settings, search space, objective count, problem tag or seed.
pub(super) fn load(cp: &Checkpoint, expected: &Header) -> Result<Option<RunState>, EvoOptError> {
    let Some(bytes) = checkpoint::read(cp)? else {
        return Ok(None);
    };
    let header: Header = checkpoint::parse(cp, &bytes)?;
    let mismatch = if header.algorithm != expected.algorithm {
        Some(format!("written by {}, resumed with {}", header.algorithm, expected.algorithm))
    } else if header.settings != expected.settings {
        Some(format!("settings differ: checkpoint {}, run {}", header.settings, expected.settings))
    } else if header.space != expected.space {
        Some("search space differs from the problem's".to_owned())
    } else if header.objective_count != expected.objective_count {
        Some(format!(
            "objective count differs: checkpoint {}, problem {}",
            header.objective_count, expected.objective_count
        ))
    } else if header.problem_tag != expected.problem_tag {
        Some(format!(
            "problem tag differs: checkpoint `{}`, problem `{}`",
            header.problem_tag, expected.problem_tag
        ))
    } else if header.seed != expected.seed {
        Some(format!("seed differs: checkpoint {}, run {}", header.seed, expected.seed))
    } else {
        None
    };
    if let Some(reason) = mismatch {
        return Err(checkpoint::error(cp, reason));
    }
    checkpoint::parse(cp, &bytes).map(Some)
}
