//! OpenSim / Motion Analysis `.trc` marker files.
//!
//! Layout (`PathFileType 4`, tab-separated):
//! 1. `PathFileType  4  (X/Y/Z)  name`;
//! 2. keys `DataRate CameraRate NumFrames NumMarkers Units ...`;
//! 3. their values;
//! 4. `Frame#  Time  M1 _ _  M2 _ _ ...` (each marker name spans 3 fields);
//! 5. `_ _ X1 Y1 Z1 X2 ...`;
//! 6. then one row per frame; an empty cell is a missing sample (NaN).
//!
//! Coordinates are converted from the file's `Units` (mm, cm or m) to metres.
//! [`trc_to_trial2d`] projects onto the sagittal plane of the OpenSim lab
//! frame: x = X (forward), y = Y (up); Z (to the subject's right) is dropped.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use super::lines::TextLines;
use super::{CellAt, RowWindows, parse_cell};
use crate::error::{GaitDataError, Result};
use crate::readers::csu::check_mass;
use crate::table::{Column, Marker2d, TimeSeriesTable, Trial2d, Unit};

const FORMAT: &str = "TRC";

/// A `.trc` file: header values and the markers as columns `NAME.X`,
/// `NAME.Y`, `NAME.Z` in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct TrcData {
    /// Declared `DataRate` (Hz).
    pub data_rate_hz: f64,
    /// Unit declared by the file (before conversion).
    pub file_unit: Unit,
    /// Marker names in file order.
    pub marker_names: Vec<String>,
    /// Time (s) and columns `NAME.X/Y/Z` (m).
    pub table: TimeSeriesTable,
}

fn malformed(path: &Path, line: usize, reason: String) -> GaitDataError {
    GaitDataError::Malformed { path: path.to_owned(), line, format: FORMAT, reason }
}

/// The five header lines of a `.trc` file.
#[derive(Debug)]
struct TrcHeader {
    data_rate_hz: f64,
    num_frames: f64,
    file_unit: Unit,
    to_m: f64,
    marker_names: Vec<String>,
    names_line: usize,
    /// `NAME.X`, `NAME.Y`, `NAME.Z` of every marker, in file order.
    column_names: Vec<String>,
}

impl TrcHeader {
    /// Fields of a data row: `Frame#`, `Time` and three per marker.
    fn fields(&self) -> usize {
        2 + 3 * self.marker_names.len()
    }
}

/// Reads and checks the five header lines; a header that makes no sense
/// in a file that is not text is the encoding error.
fn read_header<R: std::io::BufRead>(lines: &mut TextLines<R>) -> Result<TrcHeader> {
    match parse_header(lines) {
        Err(e @ GaitDataError::Malformed { .. }) => {
            Err(lines.encoding_error_in_rest()?.unwrap_or(e))
        }
        other => other,
    }
}

/// The five header lines of a `.trc` file, checked.
fn parse_header<R: std::io::BufRead>(lines: &mut TextLines<R>) -> Result<TrcHeader> {
    let path = lines.path().to_owned();
    let path = path.as_path();
    let mut head: Vec<(usize, String)> = Vec::with_capacity(5);
    while head.len() < 5 {
        match lines.next_line()? {
            Some(l) => head.push((l.number, l.text.to_owned())),
            None => break,
        }
    }
    if head.len() < 5 || !head[0].1.starts_with("PathFileType") {
        return Err(malformed(
            path,
            1,
            "expected `PathFileType` on line 1 and 5 header lines".into(),
        ));
    }
    let keys: Vec<&str> = head[1].1.split('\t').map(str::trim).collect();
    let values: Vec<&str> = head[2].1.split('\t').map(str::trim).collect();
    let get = |key: &str| -> Result<(&str, usize)> {
        let k = keys
            .iter()
            .position(|k| *k == key)
            .ok_or_else(|| malformed(path, 2, format!("header key `{key}` missing")))?;
        values
            .get(k)
            .map(|v| (*v, k + 1))
            .ok_or_else(|| malformed(path, 3, format!("no value for `{key}`")))
    };
    let number = |key: &'static str| -> Result<f64> {
        let (v, field) = get(key)?;
        let x = parse_cell(v, CellAt { path, line: 3, column: key, field })?;
        if x.is_nan() { Err(malformed(path, 3, format!("`{key}` is NaN"))) } else { Ok(x) }
    };
    let data_rate_hz = number("DataRate")?;
    let num_frames = number("NumFrames")?;
    let num_markers = number("NumMarkers")?;
    let (unit_text, _) = get("Units")?;
    let file_unit = Unit::parse(unit_text);
    if !file_unit.is_length() {
        return Err(GaitDataError::UnitMismatch {
            path: path.to_owned(),
            line: 3,
            column: "Units".into(),
            expected: "mm, cm or m".into(),
            found: unit_text.to_owned(),
        });
    }
    let (_, to_m) = file_unit.to_si();

    // Line 4: Frame#, Time, then marker names every third field.
    let (names_line, names_text) = (head[3].0, head[3].1.as_str());
    let fields: Vec<&str> = names_text.split('\t').collect();
    if fields.len() < 2 || fields[0].trim() != "Frame#" || fields[1].trim() != "Time" {
        return Err(malformed(path, names_line, "expected `Frame#` and `Time` first".into()));
    }
    let marker_names: Vec<String> =
        fields[2..].iter().map(|s| s.trim()).filter(|s| !s.is_empty()).map(str::to_owned).collect();
    if (marker_names.len() as f64 - num_markers).abs() > 0.5 {
        return Err(malformed(
            path,
            names_line,
            format!("{} marker names, NumMarkers = {num_markers}", marker_names.len()),
        ));
    }
    for (k, name) in marker_names.iter().enumerate() {
        if fields.get(2 + 3 * k).map(|s| s.trim()) != Some(name.as_str()) {
            return Err(malformed(
                path,
                names_line,
                format!("marker `{name}` not at field {}", 3 + 3 * k),
            ));
        }
    }
    for (i, a) in marker_names.iter().enumerate() {
        if let Some(j) = marker_names[i + 1..].iter().position(|b| b == a) {
            return Err(GaitDataError::DuplicateColumn {
                path: path.to_owned(),
                line: names_line,
                column: a.clone(),
                first_field: 3 + 3 * i,
                second_field: 3 + 3 * (i + 1 + j),
            });
        }
    }
    let column_names: Vec<String> =
        marker_names.iter().flat_map(|m| ["X", "Y", "Z"].map(|a| format!("{m}.{a}"))).collect();
    Ok(TrcHeader {
        data_rate_hz,
        num_frames,
        file_unit,
        to_m,
        marker_names,
        names_line,
        column_names,
    })
}

/// Reads a `.trc` file row by row: the header, then every data row
/// (counted from 0, from line 6). A row in one of `windows` is parsed and
/// checked (field count, cells, time strictly increasing after the
/// previous parsed row) and handed to `keep(header, window, line, time,
/// coordinates)`, coordinates in metres (NaN for an empty cell); other
/// rows are counted only. When every row is read, their number is checked
/// against `NumFrames`; otherwise the reading stops after the last window.
fn read_rows(
    path: &Path,
    windows: &mut RowWindows<'_>,
    mut keep: impl FnMut(&TrcHeader, usize, usize, f64, &[f64]),
) -> Result<TrcHeader> {
    let mut lines = TextLines::open(path)?;
    let header = read_header(&mut lines)?;
    let n_fields = header.fields();
    let mut rows = 0;
    let mut previous = f64::NEG_INFINITY;
    let mut coordinates = Vec::with_capacity(header.column_names.len());
    while let Some(line) = lines.next_line()? {
        let (n, text) = (line.number, line.text);
        if text.trim().is_empty() {
            continue;
        }
        let index = rows;
        rows += 1;
        let Some(w) = windows.window_of(index) else { continue };
        let mut f: Vec<&str> = text.split('\t').collect();
        while f.len() > n_fields && f.last().is_some_and(|s| s.trim().is_empty()) {
            f.pop();
        }
        // A file that ends inside its last row was cut short: its last
        // cell may be a number cut in the middle, so the row is refused.
        if !line.terminated && f.len() < n_fields {
            return Err(GaitDataError::TruncatedRow {
                path: path.to_owned(),
                line: n,
                expected: n_fields,
                found: f.len(),
            });
        }
        // Trailing missing markers may be cut short by some exporters (the
        // row still ends with its line end): pad with empties.
        if f.len() < n_fields && f.len() >= 2 {
            f.resize(n_fields, "");
        }
        if f.len() != n_fields {
            return Err(GaitDataError::RaggedRow {
                path: path.to_owned(),
                line: n,
                expected: n_fields,
                found: f.len(),
            });
        }
        let t = parse_cell(f[1], CellAt { path, line: n, column: "Time", field: 2 })?;
        if !t.is_finite() || t <= previous {
            return Err(GaitDataError::NonIncreasingTime {
                path: path.to_owned(),
                line: n,
                column: "Time".into(),
                previous_s: previous,
                time_s: t,
            });
        }
        previous = t;
        coordinates.clear();
        for (k, cell) in f[2..].iter().enumerate() {
            coordinates.push(if cell.trim().is_empty() {
                f64::NAN
            } else {
                let column = &header.column_names[k];
                parse_cell(cell, CellAt { path, line: n, column, field: k + 3 })? * header.to_m
            });
        }
        keep(&header, w, n, t, &coordinates);
        if windows.done_after(index) {
            return Ok(header);
        }
    }
    if rows == 0 {
        return Err(GaitDataError::NoData { path: path.to_owned() });
    }
    if (rows as f64 - header.num_frames).abs() > 0.5 {
        return Err(malformed(
            path,
            3,
            format!("NumFrames = {}, but {rows} data rows", header.num_frames),
        ));
    }
    windows.check_within(rows)?;
    Ok(header)
}

/// Read a `.trc` file, line by line (only its values are held).
///
/// # Errors
/// [`GaitDataError::Io`]; [`GaitDataError::Encoding`];
/// [`GaitDataError::Malformed`] (missing header lines or keys,
/// `NumFrames`/`NumMarkers` inconsistent with the data);
/// [`GaitDataError::UnitMismatch`] (`Units` not mm/cm/m);
/// [`GaitDataError::NonNumericCell`]; [`GaitDataError::RaggedRow`];
/// [`GaitDataError::TruncatedRow`] (the file ends inside a short last row);
/// [`GaitDataError::NonIncreasingTime`].
pub fn read_trc(path: &Path) -> Result<TrcData> {
    let mut time_s = Vec::new();
    let mut row_lines = Vec::new();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    let header = read_rows(path, &mut RowWindows::all(), |h, _, line, t, coordinates| {
        if columns.is_empty() {
            columns = vec![Vec::new(); h.column_names.len()];
        }
        time_s.push(t);
        row_lines.push(line);
        for (c, v) in columns.iter_mut().zip(coordinates) {
            c.push(*v);
        }
    })?;
    columns.resize(header.column_names.len(), Vec::new());
    let TrcHeader { data_rate_hz, file_unit, marker_names, names_line, column_names, .. } = header;
    let columns = column_names
        .into_iter()
        .zip(columns)
        .map(|(name, values)| Column { name, unit: Unit::Metre, values })
        .collect();
    let table = TimeSeriesTable::new(
        path.to_owned(),
        names_line,
        "Time".into(),
        time_s,
        row_lines,
        columns,
    )?;
    Ok(TrcData { data_rate_hz, file_unit, marker_names, table })
}

/// Reads the `windows` (or every row) of a `.trc` file as sagittal trials
/// (x = X, y = Y), with the markers when `with_markers`.
fn read_trial_rows(
    path: &Path,
    body_mass_kg: f64,
    windows: &mut RowWindows<'_>,
    with_markers: bool,
) -> Result<Vec<Trial2d>> {
    check_mass(body_mass_kg)?;
    let blank = || Trial2d {
        source: path.to_owned(),
        time_s: Vec::new(),
        row_lines: Vec::new(),
        markers: BTreeMap::new(),
        force_plate: None,
        body_mass_kg,
    };
    // Each window's trial, and its markers' x and y while they are read.
    type XY = Vec<(Vec<f64>, Vec<f64>)>;
    let mut out: Vec<(Trial2d, XY)> = (0..windows.len()).map(|_| (blank(), Vec::new())).collect();
    let header = read_rows(path, windows, |h, w, line, t, coordinates| {
        let (trial, xy) = &mut out[w];
        trial.time_s.push(t);
        trial.row_lines.push(line);
        if with_markers {
            if xy.is_empty() {
                *xy = vec![(Vec::new(), Vec::new()); h.marker_names.len()];
            }
            for (k, (x, y)) in xy.iter_mut().enumerate() {
                x.push(coordinates[3 * k]);
                y.push(coordinates[3 * k + 1]);
            }
        }
    })?;
    Ok(out
        .into_iter()
        .map(|(mut trial, xy)| {
            if with_markers {
                trial.markers = header
                    .marker_names
                    .iter()
                    .cloned()
                    .zip(xy)
                    .map(|(name, (x_m, y_m))| (name, Marker2d { x_m, y_m }))
                    .collect();
            }
            trial
        })
        .collect())
}

/// A `.trc` file read straight to its sagittal [`Trial2d`] (what
/// [`read_trc`] and [`trc_to_trial2d`] give, without holding the Z
/// coordinates).
///
/// # Errors
/// Those of [`read_trc`]; [`GaitDataError::InvalidParameter`] for the mass.
pub fn read_trc_trial2d(path: &Path, body_mass_kg: f64) -> Result<Trial2d> {
    let mut trials = read_trial_rows(path, body_mass_kg, &mut RowWindows::all(), true)?;
    Ok(trials.remove(0))
}

/// The whole record of a `.trc` file without its markers: the time and
/// file line of every frame, every row read and checked as by
/// [`read_trc`] (see [`crate::readers::csu::scan_csu_trial`]).
///
/// # Errors
/// Those of [`read_trc_trial2d`].
pub fn scan_trc_trial(path: &Path, body_mass_kg: f64) -> Result<Trial2d> {
    let mut trials = read_trial_rows(path, body_mass_kg, &mut RowWindows::all(), false)?;
    Ok(trials.remove(0))
}

/// The frames `windows` of a `.trc` file (data rows counted from 0;
/// sorted, disjoint, non-empty), each a sagittal [`Trial2d`] of its own,
/// as [`read_trc_trial2d`] followed by [`Trial2d::slice_frames`] gives
/// them; rows outside the windows are counted, not parsed, and the reading
/// stops after the last window.
///
/// # Errors
/// Those of [`read_trc_trial2d`]; [`GaitDataError::InvalidParameter`] for
/// windows that are unsorted, overlapping, empty or past the last row.
pub fn read_trc_trial_windows(
    path: &Path,
    body_mass_kg: f64,
    windows: &[Range<usize>],
) -> Result<Vec<Trial2d>> {
    read_trial_rows(path, body_mass_kg, &mut RowWindows::of(windows)?, true)
}

/// Sagittal projection of a `.trc` file (x = X forward, y = Y up, m), without
/// force plate; `body_mass_kg` from the caller.
///
/// # Errors
/// [`GaitDataError::InvalidParameter`] for the mass; table errors.
pub fn trc_to_trial2d(trc: &TrcData, body_mass_kg: f64) -> Result<Trial2d> {
    check_mass(body_mass_kg)?;
    let t = &trc.table;
    let mut markers = BTreeMap::new();
    for m in &trc.marker_names {
        markers.insert(
            m.clone(),
            Marker2d {
                x_m: t.values(&format!("{m}.X"))?.to_vec(),
                y_m: t.values(&format!("{m}.Y"))?.to_vec(),
            },
        );
    }
    Ok(Trial2d {
        source: t.source().to_owned(),
        time_s: t.time_s().to_vec(),
        row_lines: t.row_lines().to_vec(),
        markers,
        force_plate: None,
        body_mass_kg,
    })
}
