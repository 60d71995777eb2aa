//! Where the walking data lives: the bundled `fixtures/` folder of the
//! repository, and the optional shared data folder named by the environment
//! variable [`SHARED_DATA_ENV`].
//!
//! Tests that need the shared data call [`shared_data_dir`]: it returns
//! `None` when the variable is unset (a fresh clone: the test is skipped with
//! a message), and panics when the variable is set but the folder is missing,
//! so that CI, which sets it, cannot silently skip them.

use std::path::{Path, PathBuf};

/// Environment variable naming the shared data folder (`../shared/data` in CI).
pub const SHARED_DATA_ENV: &str = "REGEN_LEG_DATA_DIR";

/// The repository's `fixtures/` folder (data bundled with the code).
pub fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("..").join("fixtures")
}

/// The bundled CSU walking trial's bytes, embedded in the crate so that a
/// packaged `gait-data` works outside this repository (the file is
/// `fixtures/csu-walking/rawdata.txt`; licence and origin in
/// [`BUNDLED_CSU_TRIAL_NOTICE`]).
pub const BUNDLED_CSU_TRIAL: &str = include_str!("../data/csu-walking-rawdata.txt");

/// Origin and licence (Apache-2.0) of [`BUNDLED_CSU_TRIAL`].
pub const BUNDLED_CSU_TRIAL_NOTICE: &str = include_str!("../data/csu-walking-NOTICE.md");

/// The bundled CSU walking trial as a file: `fixtures/csu-walking/rawdata.txt`
/// in the repository; outside it (a packaged crate), the embedded copy
/// [`BUNDLED_CSU_TRIAL`] written once to
/// `<temp dir>/regen-leg-<version>/csu-walking/rawdata.txt`.
///
/// # Panics
/// Outside the repository, when the temporary folder cannot be written
/// (nothing else can then be written either).
pub fn bundled_csu_trial() -> PathBuf {
    let in_tree = fixtures_dir().join("csu-walking").join("rawdata.txt");
    if in_tree.is_file() {
        return in_tree;
    }
    let dir = std::env::temp_dir()
        .join(concat!("regen-leg-", env!("CARGO_PKG_VERSION")))
        .join("csu-walking");
    let path = dir.join("rawdata.txt");
    if std::fs::read_to_string(&path).is_ok_and(|t| t == BUNDLED_CSU_TRIAL) {
        return path;
    }
    let tmp = dir.join(format!("rawdata.txt.tmp-{}", std::process::id()));
    let written = std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::write(&tmp, BUNDLED_CSU_TRIAL))
        .and_then(|()| std::fs::rename(&tmp, &path));
    if let Err(e) = written {
        panic!("cannot write the embedded bundled trial to {}: {e}", path.display());
    }
    path
}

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
    fn embedded_trial_is_the_fixture_byte_for_byte() {
        let fixture =
            std::fs::read_to_string(fixtures_dir().join("csu-walking").join("rawdata.txt"))
                .expect("fixture readable");
        assert_eq!(fixture, BUNDLED_CSU_TRIAL);
        assert!(BUNDLED_CSU_TRIAL_NOTICE.contains("Apache"));
    }

    #[test]
    fn bundled_trial_is_present() {
        let path = bundled_csu_trial();
        assert!(path.is_file(), "missing bundled trial {}", path.display());
    }
}
