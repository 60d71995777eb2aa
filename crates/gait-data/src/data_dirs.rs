//! Where the walking data lives: the bundled `fixtures/` folder of the
//! repository, and the optional shared data folder named by the environment
//! variable [`SHARED_DATA_ENV`].
//!
//! Tests that need the shared data call [`shared_data_dir`]: it returns
//! `None` when the variable is unset (a fresh clone: the test is skipped with
//! a message), and panics when the variable is set but the folder is missing,
//! so that CI, which sets it, cannot silently skip them.

use std::path::{Path, PathBuf};

/// Environment variable naming the shared data folder (set by `.ci/run` in CI).
pub const SHARED_DATA_ENV: &str = "REGEN_LEG_DATA_DIR";

/// The repository's `fixtures/` folder (data bundled with the code).
pub fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("..").join("fixtures")
}

/// The bundled CSU walking trial (`fixtures/csu-walking/rawdata.txt`, with
/// its licence and origin in `NOTICE.md` beside it). It lives in the
/// repository's `fixtures/`, not inside the crate, so a packaged `gait-data`
/// outside this tree has no bundled trial: the path then names no file and
/// the readers say so.
pub fn bundled_csu_trial() -> PathBuf {
    fixtures_dir().join("csu-walking").join("rawdata.txt")
}

/// Body mass of the subject of the bundled CSU trial ([`bundled_csu_trial`])
/// in kg, from the lab's test script: the file itself holds no mass, so
/// every reader of it is given this one.
pub const BUNDLED_CSU_BODY_MASS_KG: f64 = 67.2;

/// The shared data folder, if [`SHARED_DATA_ENV`] is set.
///
/// Returns `None` when the variable is unset or empty.
///
/// # Panics
/// When the variable is set but does not name an existing folder: a run that
/// asked for the shared data must not pass without it.
pub fn shared_data_dir() -> Option<PathBuf> {
    let value = std::env::var_os(SHARED_DATA_ENV)?;
    if value.is_empty() {
        return None;
    }
    let dir = PathBuf::from(value);
    assert!(
        dir.is_dir(),
        "{SHARED_DATA_ENV}={} is set but is not a folder; the data tests are mandatory when it is set",
        dir.display()
    );
    Some(dir)
}

/// The shared data folder, if [`SHARED_DATA_ENV`] is set, for programs: a
/// variable that names no folder is an error, not a panic.
///
/// # Errors
/// [`crate::error::GaitDataError::SharedDataDirMissing`] when the variable
/// is set but does not name an existing folder.
pub fn shared_data_dir_checked() -> Result<Option<PathBuf>, crate::error::GaitDataError> {
    let Some(value) = std::env::var_os(SHARED_DATA_ENV) else { return Ok(None) };
    if value.is_empty() {
        return Ok(None);
    }
    let dir = PathBuf::from(value);
    if !dir.is_dir() {
        return Err(crate::error::GaitDataError::SharedDataDirMissing {
            variable: SHARED_DATA_ENV,
            path: dir,
        });
    }
    Ok(Some(dir))
}

/// For tests: the shared data folder, or `None` after printing why the
/// calling test is skipped.
pub fn shared_data_dir_or_skip(test_name: &str) -> Option<PathBuf> {
    let dir = shared_data_dir();
    if dir.is_none() {
        eprintln!("{test_name}: skipped, {SHARED_DATA_ENV} is not set");
    }
    dir
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_trial_is_present() {
        let path = bundled_csu_trial();
        assert!(path.is_file(), "missing bundled trial {}", path.display());
    }
}
