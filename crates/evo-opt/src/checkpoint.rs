//! Checkpoint and resume: the whole run state as JSON, written atomically.
//!
//! A checkpoint holds the algorithm name and settings, the search space, the
//! seed, the problem's tag, the generation and evaluation counters, the
//! wall time so far, the random number generator's state, the history and
//! the algorithm's own state (population,
//! costs, velocities, covariance, ...). Resuming from it continues the run
//! exactly: the resumed run is bit-identical to an uninterrupted one.
//!
//! Floating-point numbers are written by `serde_json` in shortest round-trip
//! form and read back exactly (the `float_roundtrip` feature); non-finite
//! costs (`+inf` marks infeasible candidates) are written as the strings
//! `"inf"`, `"-inf"` and `"nan"`, which plain JSON numbers cannot hold.

use std::path::PathBuf;

use serde::{Serialize, de::DeserializeOwned};

use crate::run::RunState;
use crate::{EvoOptError, SearchSpace};

/// Where and how often to checkpoint a run.
///
/// With a checkpoint set, a run first looks for the file: if it exists, the
/// run resumes from it (after checking it was written by the same algorithm,
/// settings, search space, seed and [`crate::Problem::tag`]); otherwise it
/// starts fresh. The file is
/// rewritten every `every_generations` generations, when the observer stops
/// the run, and after the last generation (resuming a finished run returns its
/// result without evaluating anything). On resume, the observer sees only the
/// generations run after the checkpoint; the result's history is complete and
/// its [`crate::OptimizationResult::elapsed_s`] adds the wall time spent
/// before the checkpoint (stored in the file).
///
/// # Example
/// ```
/// use evo_opt::{Checkpoint, RunOptions};
/// let dir = std::env::temp_dir();
/// let options = RunOptions {
///     checkpoint: Some(Checkpoint { path: dir.join("bbo_actuator.json"), every_generations: 10 }),
///     ..RunOptions::seeded(1)
/// };
/// assert!(options.checkpoint.is_some());
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checkpoint {
    /// Checkpoint file (JSON).
    pub path: PathBuf,
    /// Save every this many generations (0: only on stop and at the end).
    pub every_generations: usize,
}

/// A checkpoint error naming the file.
pub(crate) fn error(cp: &Checkpoint, reason: impl Into<String>) -> EvoOptError {
    EvoOptError::Checkpoint { path: cp.path.display().to_string(), reason: reason.into() }
}

/// Writes `state` as JSON to `cp.path` through a temporary file and a
/// rename, so that the file on disk is always a complete checkpoint.
pub(crate) fn save<T: Serialize>(cp: &Checkpoint, state: &T) -> Result<(), EvoOptError> {
    let bytes = serde_json::to_vec(state).map_err(|e| error(cp, format!("serialize: {e}")))?;
    let mut tmp_name = cp.path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    tmp_name.push(format!(".tmp{}", std::process::id()));
    let tmp = cp.path.with_file_name(tmp_name);
    #[expect(
        clippy::disallowed_methods,
        reason = "the temporary file of the atomic checkpoint writer"
    )]
    std::fs::write(&tmp, &bytes).map_err(|e| error(cp, format!("write {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, &cp.path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        error(cp, format!("rename {} to it: {e}", tmp.display()))
    })
}

/// The checkpoint file's bytes, or `None` if it does not exist.
pub(crate) fn read(cp: &Checkpoint) -> Result<Option<Vec<u8>>, EvoOptError> {
    match std::fs::read(&cp.path) {
        Ok(b) => Ok(Some(b)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(error(cp, format!("read: {e}"))),
    }
}

/// Parses checkpoint bytes as `T`; an error names the line and column.
pub(crate) fn parse<T: DeserializeOwned>(cp: &Checkpoint, bytes: &[u8]) -> Result<T, EvoOptError> {
    serde_json::from_slice(bytes)
        .map_err(|e| error(cp, format!("parse (line {}, column {}): {e}", e.line(), e.column())))
}

/// The identity of a checkpointed run, read before the algorithm state so
/// that a checkpoint of another algorithm gets a clear error.
#[derive(serde::Deserialize)]
struct Header {
    algorithm: String,
    settings: serde_json::Value,
    space: SearchSpace,
    seed: u64,
    /// A checkpoint without a tag reads as the empty tag, which no
    /// problem's tag matches, so it is refused.
    #[serde(default)]
    tag: String,
}

/// What a checkpoint must match to be resumed.
pub(crate) struct Expected<'a> {
    pub(crate) algorithm: &'a str,
    pub(crate) settings: &'a serde_json::Value,
    pub(crate) space: &'a SearchSpace,
    pub(crate) seed: u64,
    pub(crate) tag: &'a str,
}

/// Reads the run state if the file exists, refusing a checkpoint written by
/// another algorithm, settings, search space, seed or problem tag.
pub(crate) fn load<S: Serialize + DeserializeOwned>(
    cp: &Checkpoint,
    expected: &Expected<'_>,
) -> Result<Option<RunState<S>>, EvoOptError> {
    let Some(bytes) = read(cp)? else {
        return Ok(None);
    };
    let header: Header = parse(cp, &bytes)?;
    if header.algorithm != expected.algorithm {
        return Err(error(
            cp,
            format!("written by {}, resumed with {}", header.algorithm, expected.algorithm),
        ));
    }
    if &header.settings != expected.settings {
        return Err(error(
            cp,
            format!("settings differ: checkpoint {}, run {}", header.settings, expected.settings),
        ));
    }
    if &header.space != expected.space {
        return Err(error(cp, "search space differs from the problem's"));
    }
    if header.seed != expected.seed {
        return Err(error(
            cp,
            format!("seed differs: checkpoint {}, run {}", header.seed, expected.seed),
        ));
    }
    if header.tag != expected.tag {
        return Err(EvoOptError::ProblemTagMismatch {
            path: cp.path.display().to_string(),
            checkpoint_tag: header.tag,
            problem_tag: expected.tag.to_owned(),
        });
    }
    parse(cp, &bytes).map(Some)
}

/// Serde helpers for `f64` values that may be infinite or NaN.
pub(crate) mod f64_json {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Num(f64),
        Text(String),
    }

    fn to_repr(x: f64) -> Repr {
        if x.is_finite() {
            Repr::Num(x)
        } else if x.is_nan() {
            Repr::Text("nan".into())
        } else if x > 0.0 {
            Repr::Text("inf".into())
        } else {
            Repr::Text("-inf".into())
        }
    }

    fn from_repr<E: serde::de::Error>(r: Repr) -> Result<f64, E> {
        match r {
            Repr::Num(x) => Ok(x),
            Repr::Text(t) => match t.as_str() {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "nan" => Ok(f64::NAN),
                other => Err(E::custom(format!(
                    "expected a number, \"inf\", \"-inf\" or \"nan\", found \"{other}\""
                ))),
            },
        }
    }

    pub(crate) fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        to_repr(*x).serialize(s)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        from_repr(Repr::deserialize(d)?)
    }

    /// The same for vectors.
    pub(crate) mod vec {
        use super::*;

        pub(crate) fn serialize<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(xs.iter().map(|&x| to_repr(x)))
        }

        pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
            Vec::<Repr>::deserialize(d)?.into_iter().map(from_repr).collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Serialize, Deserialize, Debug)]
    struct T {
        #[serde(with = "super::f64_json")]
        x: f64,
        #[serde(with = "super::f64_json::vec")]
        v: Vec<f64>,
    }

    /// Non-finite values survive, finite ones round-trip bit for bit
    /// (including values whose shortest decimal form is long).
    #[test]
    fn f64_round_trip_is_exact() {
        let v = vec![
            f64::INFINITY,
            -0.0,
            0.1 + 0.2,
            1e-300,
            f64::MAX,
            5e-324,
            -1.234_567_890_123_456_7e10,
            f64::NAN,
        ];
        let t = T { x: f64::INFINITY, v: v.clone() };
        let json = serde_json::to_string(&t).unwrap();
        let back: T = serde_json::from_str(&json).unwrap();
        assert_eq!(back.x.to_bits(), f64::INFINITY.to_bits());
        for (a, b) in back.v.iter().zip(&v) {
            assert_eq!(a.to_bits(), b.to_bits(), "{json}");
        }
    }
}
