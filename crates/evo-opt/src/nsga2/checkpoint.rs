//! What an NSGA-II checkpoint holds, and writing and reading it.

use serde::{Deserialize, Serialize};

use super::FrontRecord;
use super::population::Population;
use crate::checkpoint::Checkpoint;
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

fn checkpoint_error(cp: &Checkpoint, reason: impl Into<String>) -> EvoOptError {
    EvoOptError::Checkpoint { path: cp.path.display().to_string(), reason: reason.into() }
}

/// Writes the run state through a temporary file and a rename, so that the
/// file on disk is always a complete checkpoint.
pub(super) fn save(cp: &Checkpoint, run: &RunState) -> Result<(), EvoOptError> {
    let bytes =
        serde_json::to_vec(run).map_err(|e| checkpoint_error(cp, format!("serialize: {e}")))?;
    let mut tmp_name = cp.path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    tmp_name.push(format!(".tmp{}", std::process::id()));
    let tmp = cp.path.with_file_name(tmp_name);
    std::fs::write(&tmp, &bytes)
        .map_err(|e| checkpoint_error(cp, format!("write {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, &cp.path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        checkpoint_error(cp, format!("rename {} to it: {e}", tmp.display()))
    })
}

/// Reads the run state if the file exists, refusing a checkpoint of another
/// algorithm, settings, search space, objective count, problem tag or seed.
pub(super) fn load(cp: &Checkpoint, expected: &Header) -> Result<Option<RunState>, EvoOptError> {
    let bytes = match std::fs::read(&cp.path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(checkpoint_error(cp, format!("read: {e}"))),
    };
    let parse_err = |e: serde_json::Error| {
        checkpoint_error(cp, format!("parse (line {}, column {}): {e}", e.line(), e.column()))
    };
    let header: Header = serde_json::from_slice(&bytes).map_err(parse_err)?;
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
        return Err(checkpoint_error(cp, reason));
    }
    serde_json::from_slice(&bytes).map(Some).map_err(parse_err)
}
