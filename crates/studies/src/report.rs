//! Writing results: atomic files, CSV tables with units in the header, JSON,
//! and small SVG line and scatter plots, for the chapter reproductions.
//!
//! Every file is written to a temporary sibling and renamed into place
//! ([`write_atomic`]), so an interrupted run never leaves a half-written
//! result behind.
//!
//! # Example
//! ```
//! use studies::report::{CsvTable, LinePlot};
//! let t = [0.0, 0.5, 1.0];
//! let q = [0.1, 0.4, 0.2];
//! let csv = CsvTable::new().column("time_s", &t)?.column("knee_angle_rad", &q)?.to_csv_string();
//! assert!(csv.starts_with("time_s,knee_angle_rad\n"));
//! let svg = LinePlot::new("Knee angle", "time (s)", "angle (rad)").series("measured", &t, &q).to_svg();
//! assert!(svg.contains("<svg"));
//! # Ok::<(), studies::report::ReportError>(())
//! ```

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

mod csv;
mod scatter;
mod streamed;
mod svg;

pub use csv::{CsvRows, CsvTable};
pub use scatter::{Marker, ScatterFigure, ScatterPlot, ScatterSeries};
pub use streamed::StreamedFile;
use svg::escape;
pub use svg::{Figure, LinePlot, Series};

/// What can go wrong while writing results.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A file could not be written or renamed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A value could not be serialized to JSON.
    #[error("cannot serialize {} as JSON: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
    /// A summary value is `null` (a NaN, an infinity or a missing value).
    #[error("{}: `{pointer}` is not a number (NaN, infinite or missing): the run computed no value for it", path.display())]
    NotComputed {
        /// The file.
        path: PathBuf,
        /// JSON pointer of the value.
        pointer: String,
    },
    /// A CSV column whose length differs from the first column's.
    #[error("CSV column `{column}` has {found} rows, the table has {expected}")]
    ColumnLength {
        /// The column header.
        column: String,
        /// Rows of the table.
        expected: usize,
        /// Rows of the column.
        found: usize,
    },
}

/// Writes `bytes` to `path` atomically: to `path.tmp-<pid>` first, then a
/// rename. Creates the parent folder if needed.
///
/// # Errors
/// [`ReportError::Io`] naming the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let io = |source| ReportError::Io { path: path.to_owned(), source };
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io)?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp-{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    let result = (|| {
        #[expect(clippy::disallowed_methods, reason = "the temporary file of the atomic writer")]
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Serializes `value` as pretty JSON and writes it atomically.
///
/// # Errors
/// [`ReportError::Json`] or [`ReportError::Io`].
pub fn write_json<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), ReportError> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|source| ReportError::Json { path: path.to_owned(), source })?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Writes a run's `summary.json` like [`write_json`], after checking that
/// no value in it is `null`: serde writes a NaN or infinite number as
/// `null`, so a summary holding one would pass a value that was not
/// computed for a result. A value a study cannot compute is written as a
/// string `"not computed: <reason>"` ([`not_computed`]).
///
/// # Errors
/// [`ReportError::NotComputed`] naming the JSON path of the first `null`;
/// [`ReportError::Json`] or [`ReportError::Io`].
pub fn write_summary_json<T: serde::Serialize + ?Sized>(
    path: &Path,
    value: &T,
) -> Result<(), ReportError> {
    let v = serde_json::to_value(value)
        .map_err(|source| ReportError::Json { path: path.to_owned(), source })?;
    if let Some(pointer) = first_null(&v, String::new()) {
        return Err(ReportError::NotComputed { path: path.to_owned(), pointer });
    }
    write_json(path, &v)
}

/// Writes a `summary.json` like [`write_json`] with every `null` (a NaN or
/// infinite number, which serde writes as `null`, or an absent option)
/// replaced by the string `text_for(pointer)` for its JSON pointer: for
/// studies where a value legitimately has no number (the cost terms of a
/// closed-loop stride that failed, an unlimited drive's cap), so that no
/// `null` reaches the file and each says what it stands for.
///
/// # Errors
/// [`ReportError::Json`] or [`ReportError::Io`].
pub fn write_summary_json_marking<T: serde::Serialize + ?Sized>(
    path: &Path,
    value: &T,
    text_for: &dyn Fn(&str) -> String,
) -> Result<(), ReportError> {
    let mut v = serde_json::to_value(value)
        .map_err(|source| ReportError::Json { path: path.to_owned(), source })?;
    mark_nulls(&mut v, String::new(), text_for);
    write_json(path, &v)
}

/// Replaces every `null` in `v` (at JSON pointer `at`) by `text_for(pointer)`.
fn mark_nulls(v: &mut serde_json::Value, at: String, text_for: &dyn Fn(&str) -> String) {
    match v {
        serde_json::Value::Null => *v = serde_json::Value::String(text_for(&at)),
        serde_json::Value::Array(a) => {
            for (k, x) in a.iter_mut().enumerate() {
                mark_nulls(x, format!("{at}/{k}"), text_for);
            }
        }
        serde_json::Value::Object(o) => {
            for (k, x) in o.iter_mut() {
                mark_nulls(x, format!("{at}/{k}"), text_for);
            }
        }
        _ => {}
    }
}

/// JSON pointer of the first `null` in `v`.
fn first_null(v: &serde_json::Value, at: String) -> Option<String> {
    match v {
        serde_json::Value::Null => Some(if at.is_empty() { "/".into() } else { at }),
        serde_json::Value::Array(a) => {
            a.iter().enumerate().find_map(|(k, x)| first_null(x, format!("{at}/{k}")))
        }
        serde_json::Value::Object(o) => {
            o.iter().find_map(|(k, x)| first_null(x, format!("{at}/{k}")))
        }
        _ => None,
    }
}

/// `x` for a message: plain for ordinary magnitudes, in exponent form for
/// very large or very small ones (`1e300`, not three hundred digits).
pub fn short_number(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The text a summary writes for a value that was not computed.
pub fn not_computed(reason: &str) -> String {
    format!("not computed: {reason}")
}

/// `serialize_with` for an optional number of a summary that is `None`
/// when the study had no force plate or trunk marker for the kinetics.
///
/// # Errors
/// The serializer's.
pub fn none_without_kinetics<S: serde::Serializer>(
    v: &Option<f64>,
    s: S,
) -> Result<S::Ok, S::Error> {
    match v {
        Some(x) => s.serialize_f64(*x),
        None => s.serialize_str(&not_computed(
            "no inverse dynamics (no force plate with the GRF known at every frame, or no trunk marker)",
        )),
    }
}

/// `serialize_with` for an optional number of a summary that is `None`
/// when the design it belongs to is infeasible.
///
/// # Errors
/// The serializer's.
pub fn none_if_infeasible<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(x) => s.serialize_f64(*x),
        None => s.serialize_str(&not_computed("the design is infeasible on this stride")),
    }
}

/// `serialize_with` for a list of optional numbers of a summary, each
/// `None` when the design it belongs to is infeasible there.
///
/// # Errors
/// The serializer's.
pub fn each_none_if_infeasible<S: serde::Serializer>(
    v: &[Option<f64>],
    s: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq as _;
    let mut seq = s.serialize_seq(Some(v.len()))?;
    for x in v {
        match x {
            Some(x) => seq.serialize_element(x)?,
            None => {
                seq.serialize_element(&not_computed("the design is infeasible on this stride"))?
            }
        }
    }
    seq.end()
}

/// Prefix and infix of a staging folder's name: `<parent>/.<name>.staging-<pid>`
/// is where a run into `<parent>/<name>` writes before it is renamed into place.
const STAGING_INFIX: &str = ".staging-";

/// The folder a run's outputs end up in: `dir` itself, or for a staging
/// folder of [`StagedOutput`] (`.<name>.staging-<pid>`) its target
/// `<name>` beside it. Tables that name where the outputs are use it.
pub fn final_dir(dir: &Path) -> PathBuf {
    let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("");
    match name.strip_prefix('.').and_then(|n| n.rsplit_once(STAGING_INFIX)) {
        Some((target, pid)) if !target.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) => {
            dir.with_file_name(target)
        }
        _ => dir.to_owned(),
    }
}

/// A run's output folder that cannot go stale: the run writes into a fresh
/// staging folder beside the target, and only [`StagedOutput::commit`]
/// (after success) puts it in place of the target, whole. A failed run
/// ([`StagedOutput::fail`]) leaves the target's earlier outputs but marks
/// them: `status.json` says `failed` with the error, and the earlier
/// `summary.json` is renamed `previous-summary.json`, so no summary in the
/// folder looks like the result of the failed run.
#[derive(Debug)]
pub struct StagedOutput {
    target: PathBuf,
    staging: PathBuf,
}

impl StagedOutput {
    /// Creates an empty staging folder for `target` (its parent is created).
    ///
    /// # Errors
    /// [`ReportError::Io`] naming the folder.
    pub fn begin(target: &Path) -> Result<Self, ReportError> {
        let io = |path: &Path| {
            let path = path.to_owned();
            move |source| ReportError::Io { path, source }
        };
        let parent = target.parent().unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(io(parent))?;
        let parent = parent.canonicalize().map_err(io(parent))?;
        let name = target.file_name().and_then(|n| n.to_str()).unwrap_or("out").to_owned();
        let target = parent.join(&name);
        let staging = parent.join(format!(".{name}{STAGING_INFIX}{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
        }
        std::fs::create_dir_all(&staging).map_err(io(&staging))?;
        Ok(Self { target, staging })
    }

    /// Where the run writes now.
    pub fn dir(&self) -> &Path {
        &self.staging
    }

    /// Where the outputs end up.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes `status` (with `"status": "ok"`) as `status.json` into the
    /// staging folder and puts the folder in place of the target (the
    /// target's earlier contents are removed).
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn commit(self, mut status: serde_json::Value) -> Result<PathBuf, ReportError> {
        status["status"] = "ok".into();
        write_json(&self.staging.join("status.json"), &status)?;
        let io = |path: &Path| {
            let path = path.to_owned();
            move |source| ReportError::Io { path, source }
        };
        let old = self.staging.with_file_name(format!(
            ".{}.old-{}",
            self.target.file_name().and_then(|n| n.to_str()).unwrap_or("out"),
            std::process::id()
        ));
        if self.target.exists() {
            std::fs::rename(&self.target, &old).map_err(io(&self.target))?;
        }
        std::fs::rename(&self.staging, &self.target).map_err(io(&self.target))?;
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(io(&old))?;
        }
        Ok(self.target.clone())
    }

    /// After a failed run: removes the staging folder and, when the target
    /// holds an earlier run, writes `status` (with `"status": "failed"`)
    /// there as `status.json` and renames its `summary.json` to
    /// `previous-summary.json`.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn fail(self, mut status: serde_json::Value) -> Result<(), ReportError> {
        let _ = std::fs::remove_dir_all(&self.staging);
        if !self.target.is_dir() {
            return Ok(());
        }
        status["status"] = "failed".into();
        let summary = self.target.join("summary.json");
        if summary.exists() {
            std::fs::rename(&summary, self.target.join("previous-summary.json"))
                .map_err(|source| ReportError::Io { path: summary.clone(), source })?;
            status["previous_summary"] =
                "previous-summary.json: from an earlier run, not this one".into();
        }
        write_json(&self.target.join("status.json"), &status)
    }
}

/// Adds `"run": run` as the last key of the `summary.json` in `dir`
/// (inserted into the text, so the rest of the file stays byte for byte).
///
/// # Errors
/// [`ReportError::Io`]; [`ReportError::Json`] when the file is not a JSON
/// object.
pub fn stamp_summary(dir: &Path, run: &serde_json::Value) -> Result<(), ReportError> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|source| ReportError::Io { path: path.clone(), source })?;
    let body = text.trim_end();
    let Some(head) = body.strip_suffix('}') else {
        return Err(ReportError::Io {
            path,
            source: std::io::Error::new(std::io::ErrorKind::InvalidData, "not a JSON object"),
        });
    };
    let head = head.trim_end();
    let run_text = serde_json::to_string_pretty(run)
        .map_err(|source| ReportError::Json { path: path.clone(), source })?
        .replace('\n', "\n  ");
    let sep = if head.ends_with('{') { "" } else { "," };
    let out = format!("{head}{sep}\n  \"run\": {run_text}\n}}\n");
    write_atomic(&path, out.as_bytes())
}

/// FNV-1a (64 bit) of a file's bytes, as 16 hex digits, with its length:
/// the content hash a summary names its inputs by.
///
/// # Errors
/// The [`std::io::Error`] of reading the file.
pub fn file_hash(path: &Path) -> std::io::Result<(String, u64)> {
    use std::io::Read as _;
    // Read in blocks: a trial file of any length is hashed in bounded memory.
    let mut file = std::fs::File::open(path)?;
    let mut block = vec![0_u8; 1 << 16];
    let mut h = evo_opt::problem::TagHasher::new();
    let mut bytes = 0_u64;
    loop {
        let n = match file.read(&mut block) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        h.write_bytes(&block[..n]);
        bytes += n as u64;
    }
    Ok((h.finish_hex(), bytes))
}

/// Environment variable that moves the reproduction outputs: when set,
/// chapter `c` writes to `$REGEN_LEG_REPRODUCE_DIR/c` instead of
/// `target/reproduce/c` (used by the tests of the `reproduce` binary).
pub const REPRODUCE_DIR_ENV: &str = "REGEN_LEG_REPRODUCE_DIR";

/// The output folder of a chapter reproduction: `target/reproduce/<chapter>`
/// under the workspace root, or `$REGEN_LEG_REPRODUCE_DIR/<chapter>` when
/// that variable is set and not empty.
pub fn output_dir(chapter: &str) -> PathBuf {
    match std::env::var_os(REPRODUCE_DIR_ENV) {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir).join(chapter),
        _ => Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join("..")
            .join("target")
            .join("reproduce")
            .join(chapter),
    }
}

/// Writes `index.html` in `dir`: one page that shows every figure (`.svg`)
/// and text table (`.txt`) of the run inline and links its data files
/// (`.csv`, `.json`), in file-name order, under `title`. Call it last, after
/// the run wrote its files.
///
/// # Errors
/// [`ReportError::Io`] when the folder cannot be listed or the page written.
pub fn write_index_html(dir: &Path, title: &str) -> Result<PathBuf, ReportError> {
    let io = |source| ReportError::Io { path: dir.to_owned(), source };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file() && !p.to_string_lossy().contains(".tmp-"))
        .collect();
    files.sort();
    let name =
        |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = |p: &Path| p.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    let mut html = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>body{{font-family:sans-serif;max-width:70em;margin:auto}}img{{max-width:100%;border:1px solid #ddd}}pre{{background:#f6f6f6;padding:0.5em;overflow-x:auto}}</style></head><body>\n<h1>{t}</h1>\n",
        t = escape(title)
    );
    let texts: Vec<&PathBuf> = files.iter().filter(|p| ext(p).as_deref() == Some("txt")).collect();
    for p in texts {
        let text = std::fs::read_to_string(p).map_err(io)?;
        let _ = write!(html, "<h2>{}</h2>\n<pre>{}</pre>\n", escape(&name(p)), escape(&text));
    }
    for p in files.iter().filter(|p| ext(p).as_deref() == Some("svg")) {
        let n = escape(&name(p));
        let _ = write!(html, "<h2>{n}</h2>\n<p><img src=\"{n}\" alt=\"{n}\"></p>\n");
    }
    html.push_str("<h2>Data files</h2>\n<ul>\n");
    for p in files.iter().filter(|p| matches!(ext(p).as_deref(), Some("csv" | "json"))) {
        let n = escape(&name(p));
        let _ = writeln!(html, "<li><a href=\"{n}\">{n}</a></li>");
    }
    html.push_str("</ul>\n</body></html>\n");
    let path = dir.join("index.html");
    write_atomic(&path, html.as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests;
