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
use std::path::Path;

use super::{CellAt, ends_with_line_end, numbered_lines, parse_cell, read_text};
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

/// Read a `.trc` file.
///
/// # Errors
/// [`GaitDataError::Io`]; [`GaitDataError::Malformed`] (missing header lines
/// or keys, `NumFrames`/`NumMarkers` inconsistent with the data);
/// [`GaitDataError::UnitMismatch`] (`Units` not mm/cm/m);
/// [`GaitDataError::NonNumericCell`]; [`GaitDataError::RaggedRow`];
/// [`GaitDataError::TruncatedRow`] (the file ends inside a short last row);
/// [`GaitDataError::NonIncreasingTime`].
pub fn read_trc(path: &Path) -> Result<TrcData> {
    let text = read_text(path)?;
    let lines: Vec<(usize, &str)> = numbered_lines(&text).collect();
    if lines.len() < 5 || !lines[0].1.starts_with("PathFileType") {
        return Err(malformed(
            path,
            1,
            "expected `PathFileType` on line 1 and 5 header lines".into(),
        ));
    }
    let keys: Vec<&str> = lines[1].1.split('\t').map(str::trim).collect();
    let values: Vec<&str> = lines[2].1.split('\t').map(str::trim).collect();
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
    let (names_line, names_text) = lines[3];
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
    let n_fields = 2 + 3 * marker_names.len();
    let column_names: Vec<String> =
        marker_names.iter().flat_map(|m| ["X", "Y", "Z"].map(|a| format!("{m}.{a}"))).collect();

    let mut time_s = Vec::new();
    let mut row_lines = Vec::new();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); column_names.len()];
    let last_line = lines.last().map_or(0, |l| l.0);
    let cut = !ends_with_line_end(&text);
    for &(n, line) in &lines[5..] {
        if line.trim().is_empty() {
            continue;
        }
        let mut f: Vec<&str> = line.split('\t').collect();
        while f.len() > n_fields && f.last().is_some_and(|s| s.trim().is_empty()) {
            f.pop();
        }
        // A file that ends inside its last row was cut short: its last
        // cell may be a number cut in the middle, so the row is refused.
        if cut && n == last_line && f.len() < n_fields {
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
        time_s.push(t);
        row_lines.push(n);
        for (k, cell) in f[2..].iter().enumerate() {
            let v = if cell.trim().is_empty() {
                f64::NAN
            } else {
                parse_cell(cell, CellAt { path, line: n, column: &column_names[k], field: k + 3 })?
                    * to_m
            };
            columns[k].push(v);
        }
    }
    if time_s.is_empty() {
        return Err(GaitDataError::NoData { path: path.to_owned() });
    }
    if (time_s.len() as f64 - num_frames).abs() > 0.5 {
        return Err(malformed(
            path,
            3,
            format!("NumFrames = {num_frames}, but {} data rows", time_s.len()),
        ));
    }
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
