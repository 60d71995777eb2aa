//! Writing results: atomic files, CSV tables with units in the header, JSON,
//! and small SVG line plots, for the chapter reproductions.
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
    let bytes = std::fs::read(path)?;
    let mut h = evo_opt::problem::TagHasher::new();
    h.write_bytes(&bytes);
    Ok((h.finish_hex(), bytes.len() as u64))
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

/// A table of numeric columns written as CSV; headers carry the unit
/// (`knee_angle_rad`, `grf_vertical_N`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsvTable {
    headers: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl CsvTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a column.
    ///
    /// # Errors
    /// [`ReportError::ColumnLength`] if its length differs from the first
    /// column's.
    pub fn column(mut self, header: &str, values: &[f64]) -> Result<Self, ReportError> {
        if let Some(first) = self.columns.first()
            && first.len() != values.len()
        {
            return Err(ReportError::ColumnLength {
                column: header.to_owned(),
                expected: first.len(),
                found: values.len(),
            });
        }
        self.headers.push(header.to_owned());
        self.columns.push(values.to_vec());
        Ok(self)
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The CSV text: one header line, then one line per row; numbers in
    /// Rust's shortest round-trip form, so no precision is lost.
    pub fn to_csv_string(&self) -> String {
        let mut out = self.headers.join(",");
        out.push('\n');
        for row in 0..self.rows() {
            for (k, column) in self.columns.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                let _ = write!(out, "{}", column[row]);
            }
            out.push('\n');
        }
        out
    }

    /// Writes the CSV atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_atomic(path, self.to_csv_string().as_bytes())
    }
}

/// One line of a [`LinePlot`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (non-finite points break the line).
    pub y: Vec<f64>,
    /// Drawn dashed (e.g. a reference or the thesis' curve).
    pub dashed: bool,
}

const PALETTE: [&str; 8] =
    ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"];

/// A small SVG line plot with axes, ticks, labels and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// Label of the horizontal axis, with unit.
    pub x_label: String,
    /// Label of the vertical axis, with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

impl LinePlot {
    /// An empty plot.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_owned(),
            x_label: x_label.to_owned(),
            y_label: y_label.to_owned(),
            series: Vec::new(),
        }
    }

    /// Adds a solid line.
    pub fn series(mut self, name: &str, x: &[f64], y: &[f64]) -> Self {
        self.series.push(Series {
            name: name.to_owned(),
            x: x.to_vec(),
            y: y.to_vec(),
            dashed: false,
        });
        self
    }

    /// Adds a dashed line.
    pub fn dashed_series(mut self, name: &str, x: &[f64], y: &[f64]) -> Self {
        self.series.push(Series {
            name: name.to_owned(),
            x: x.to_vec(),
            y: y.to_vec(),
            dashed: true,
        });
        self
    }

    /// The plot as a standalone SVG document (640 x 400).
    pub fn to_svg(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="640" height="400" viewBox="0 0 640 400" font-family="sans-serif" font-size="12">"#
        );
        out.push_str(r##"<rect width="640" height="400" fill="white"/>"##);
        self.draw(&mut out, 0.0, 0.0, 640.0, 400.0);
        out.push_str("</svg>\n");
        out
    }

    /// Writes the SVG atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_atomic(path, self.to_svg().as_bytes())
    }

    fn draw(&self, out: &mut String, ox: f64, oy: f64, width: f64, height: f64) {
        let (left, right, top, bottom) =
            (ox + 70.0, ox + width - 20.0, oy + 30.0, oy + height - 45.0);
        let finite = |v: &&f64| v.is_finite();
        let xs = self.series.iter().flat_map(|s| s.x.iter()).filter(finite);
        let ys = self.series.iter().flat_map(|s| s.y.iter()).filter(finite);
        let (x_min, x_max) = padded_range(xs.copied(), 0.0);
        let (y_min, y_max) = padded_range(ys.copied(), 0.05);
        let sx = |x: f64| left + (x - x_min) / (x_max - x_min) * (right - left);
        let sy = |y: f64| bottom - (y - y_min) / (y_max - y_min) * (bottom - top);
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="14">{}</text>"#,
            (left + right) / 2.0,
            oy + 18.0,
            escape(&self.title)
        );
        let _ = writeln!(
            out,
            r#"<rect x="{left:.1}" y="{top:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="black"/>"#,
            right - left,
            bottom - top
        );
        for tick in ticks(x_min, x_max) {
            let x = sx(tick);
            let _ = writeln!(
                out,
                r##"<line x1="{x:.1}" y1="{top:.1}" x2="{x:.1}" y2="{bottom:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                bottom + 15.0,
                format_tick(tick)
            );
        }
        for tick in ticks(y_min, y_max) {
            let y = sy(tick);
            let _ = writeln!(
                out,
                r##"<line x1="{left:.1}" y1="{y:.1}" x2="{right:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                left - 5.0,
                y + 4.0,
                format_tick(tick)
            );
        }
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            (left + right) / 2.0,
            oy + height - 10.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">{}</text>"#,
            ox + 18.0,
            (top + bottom) / 2.0,
            ox + 18.0,
            (top + bottom) / 2.0,
            escape(&self.y_label)
        );
        for (k, series) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let dash = if series.dashed { r#" stroke-dasharray="6 4""# } else { "" };
            let mut path = String::new();
            let mut pen_down = false;
            for (&x, &y) in series.x.iter().zip(&series.y) {
                if x.is_finite() && y.is_finite() {
                    let _ = write!(
                        path,
                        "{}{:.2},{:.2} ",
                        if pen_down { "L" } else { "M" },
                        sx(x),
                        sy(y)
                    );
                    pen_down = true;
                } else {
                    pen_down = false;
                }
            }
            let _ = writeln!(
                out,
                r#"<path d="{}" fill="none" stroke="{color}" stroke-width="1.5"{dash}/>"#,
                path.trim_end()
            );
            let ly = top + 14.0 + 15.0 * k as f64;
            let _ = writeln!(
                out,
                r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{color}" stroke-width="2"{dash}/><text x="{:.1}" y="{:.1}">{}</text>"#,
                right - 150.0,
                ly - 4.0,
                right - 130.0,
                ly - 4.0,
                right - 125.0,
                ly,
                escape(&series.name)
            );
        }
    }
}

/// Several [`LinePlot`]s in a grid, one SVG document (like the thesis'
/// multi-panel figures).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Panels, filled row by row.
    pub panels: Vec<LinePlot>,
    /// Panels per row (at least 1).
    pub columns: usize,
}

impl Figure {
    /// A figure with `columns` panels per row.
    pub fn new(columns: usize) -> Self {
        Self { panels: Vec::new(), columns: columns.max(1) }
    }

    /// Adds a panel.
    pub fn panel(mut self, plot: LinePlot) -> Self {
        self.panels.push(plot);
        self
    }

    /// The figure as one SVG document (640 x 400 per panel).
    pub fn to_svg(&self) -> String {
        let rows = self.panels.len().div_ceil(self.columns).max(1);
        let (w, h) = (640.0 * self.columns as f64, 400.0 * rows as f64);
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(out, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        for (k, panel) in self.panels.iter().enumerate() {
            let (row, col) = (k / self.columns, k % self.columns);
            panel.draw(&mut out, 640.0 * col as f64, 400.0 * row as f64, 640.0, 400.0);
        }
        out.push_str("</svg>\n");
        out
    }

    /// Writes the SVG atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_atomic(path, self.to_svg().as_bytes())
    }
}

fn padded_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(1.0) {
        return (lo - 0.5, hi + 0.5);
    }
    let margin = pad * (hi - lo);
    (lo - margin, hi + margin)
}

/// "Nice" tick positions (1, 2, 5 x 10^k) covering `[lo, hi]`.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 6.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn format_tick(v: f64) -> String {
    if v.abs() < 1e-12 {
        "0".to_owned()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    }
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_page_shows_every_figure_and_table_and_links_the_data() {
        let dir = std::env::temp_dir().join(format!("regen-leg-index-{}", std::process::id()));
        let svg = LinePlot::new("a", "x", "y").series("s", &[0.0, 1.0], &[0.0, 1.0]).to_svg();
        write_atomic(&dir.join("figure_b.svg"), svg.as_bytes()).expect("svg");
        write_atomic(&dir.join("table.txt"), b"a < b & c").expect("txt");
        write_json(&dir.join("summary.json"), &[1, 2]).expect("json");
        let page = std::fs::read_to_string(write_index_html(&dir, "Chapter X").expect("index"))
            .expect("readable");
        assert!(page.contains("<img src=\"figure_b.svg\""), "{page}");
        assert!(page.contains("<pre>a &lt; b &amp; c</pre>"), "{page}");
        assert!(page.contains("<a href=\"summary.json\">"), "{page}");
        assert!(!page.contains("index.html"), "the page does not list itself: {page}");
        std::fs::remove_dir_all(&dir).expect("cleanup");
    }

    #[test]
    fn csv_round_trips_numbers_exactly() {
        let values = [0.1, 1.0 / 3.0, -2.5e-17, 6726.0];
        let csv = CsvTable::new().column("x_m", &values).expect("one column").to_csv_string();
        let parsed: Vec<f64> = csv.lines().skip(1).map(|l| l.parse().expect("a number")).collect();
        assert_eq!(parsed, values);
    }

    #[test]
    fn csv_rejects_ragged_columns() {
        let res = CsvTable::new().column("a", &[1.0, 2.0]).and_then(|t| t.column("b", &[1.0]));
        assert!(matches!(res, Err(ReportError::ColumnLength { expected: 2, found: 1, .. })));
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("regen-leg-report-{}", std::process::id()));
        let path = dir.join("out.txt");
        write_atomic(&path, b"first").expect("write");
        write_atomic(&path, b"second").expect("rewrite");
        assert_eq!(std::fs::read(&path).expect("read"), b"second");
        let leftovers = std::fs::read_dir(&dir).expect("dir").count();
        assert_eq!(leftovers, 1);
        std::fs::remove_dir_all(&dir).expect("cleanup");
    }

    #[test]
    fn ticks_are_nice_and_cover_the_range() {
        let t = ticks(0.0, 1.0);
        assert_eq!(t.len(), 6);
        assert!(t.iter().all(|v| (0.0..=1.0).contains(v)));
        assert!((t[1] - t[0] - 0.2).abs() < 1e-12);
    }

    #[test]
    fn svg_has_one_path_per_series_and_breaks_at_nan() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let plot = LinePlot::new("t", "x", "y")
            .series("a", &x, &[0.0, 1.0, f64::NAN, 3.0])
            .dashed_series("b", &x, &[1.0, 1.0, 1.0, 1.0]);
        let svg = plot.to_svg();
        assert_eq!(svg.matches("<path").count(), 2);
        assert!(svg.contains("stroke-dasharray"));
        // The NaN lifts the pen: the first path has two M commands.
        let first_path = svg.split("<path d=\"").nth(1).expect("a path");
        assert_eq!(first_path.split('"').next().expect("d").matches('M').count(), 2);
    }

    #[test]
    fn summary_with_nan_or_null_is_refused() {
        let dir = std::env::temp_dir().join(format!("report-null-{}", std::process::id()));
        let path = dir.join("summary.json");
        let e = write_summary_json(&path, &serde_json::json!({"a": [1.0, f64::NAN]})).unwrap_err();
        assert!(matches!(&e, ReportError::NotComputed { pointer, .. } if pointer == "/a/1"), "{e}");
        assert!(!path.exists());
        write_summary_json(&path, &serde_json::json!({"a": not_computed("no plate")})).expect("ok");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn staging_folder_maps_to_its_target() {
        let d = Path::new("/x/out/.chapter2.staging-123");
        assert_eq!(final_dir(d), Path::new("/x/out/chapter2"));
        assert_eq!(final_dir(Path::new("/x/out/chapter2")), Path::new("/x/out/chapter2"));
        assert_eq!(final_dir(Path::new("/x/.a.staging-1b")), Path::new("/x/.a.staging-1b"));
    }

    #[test]
    fn commit_replaces_and_fail_marks_the_target() {
        let root = std::env::temp_dir().join(format!("report-stage-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let target = root.join("chapterX");
        std::fs::create_dir_all(&target).expect("dir");
        std::fs::write(target.join("stale.csv"), "old").expect("write");
        let stage = StagedOutput::begin(&target).expect("begin");
        write_json(&stage.dir().join("summary.json"), &serde_json::json!({"x": 1})).expect("w");
        stamp_summary(stage.dir(), &serde_json::json!({"version": "v"})).expect("stamp");
        stage.commit(serde_json::json!({})).expect("commit");
        assert!(!target.join("stale.csv").exists(), "the earlier run's file stayed");
        let text = std::fs::read_to_string(target.join("summary.json")).expect("summary");
        assert_eq!(text, "{\n  \"x\": 1,\n  \"run\": {\n    \"version\": \"v\"\n  }\n}\n");
        let stage = StagedOutput::begin(&target).expect("begin");
        stage.fail(serde_json::json!({"error": "bad"})).expect("fail");
        assert!(!target.join("summary.json").exists());
        assert!(target.join("previous-summary.json").exists());
        let status = std::fs::read_to_string(target.join("status.json")).expect("status");
        assert!(status.contains("\"failed\"") && status.contains("bad"), "{status}");
        let names: Vec<String> = std::fs::read_dir(&root)
            .expect("list")
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["chapterX".to_owned()]);
        let _ = std::fs::remove_dir_all(&root);
    }
}
