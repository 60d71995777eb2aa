//! The CSU Human Motion and Control lab / Motek D-Flow tab-separated export.
//!
//! Format (as in `gaitanalysistoolkit` 0.2.0,
//! `gaitanalysis/octave/2d_inverse_dynamics/test/rawdata.txt`, and the
//! bundled `fixtures/csu-walking/rawdata.txt`):
//! * line 1: the header, optionally starting with `% `, tab-separated names:
//!   `TimeStamp`, then markers `NAME.PosX`, `NAME.PosY` (m; `PosZ` allowed
//!   and ignored by [`read_csu_trial`]), force plates `FPn.ForX`, `FPn.ForY`
//!   (N) and `FPn.MomZ` (N m about the lab z axis through the lab origin);
//! * one line per frame, tab-separated; `NaN` marks a missing sample;
//! * axes: X forward (walking direction), Y up.
//!
//! # References
//! * van den Bogert, Geijtenbeek, Even-Zohar, Steenbrink, Hardin (2013), *A
//!   real-time system for biomechanical analysis of human movement and muscle
//!   function*, Med. Biol. Eng. Comput. 51:1069–1077 (the source trial).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use super::lines::TextLines;
use super::{Delimiter, RowWindows, parse_row, split_header};
use crate::error::{GaitDataError, Result};
use crate::table::{Column, ForcePlate2d, Marker2d, TimeSeriesTable, Trial2d, Unit};

/// Name of the time column.
pub const CSU_TIME_COLUMN: &str = "TimeStamp";

/// The five right-leg markers of the thesis' marker model (GTRO, LEK, LM, HEE,
/// MT5) as named in CSU exports.
pub const CSU_RIGHT_LEG_MARKERS: [&str; 5] = ["RGTRO", "RLEK", "RLM", "RHEE", "RMT5"];

/// Unit implied by a D-Flow column name suffix.
fn csu_unit(name: &str) -> Unit {
    let suffix = name.rsplit('.').next().unwrap_or("");
    match suffix {
        "PosX" | "PosY" | "PosZ" => Unit::Metre,
        "ForX" | "ForY" | "ForZ" => Unit::Newton,
        "MomX" | "MomY" | "MomZ" => Unit::NewtonMetre,
        _ if name == CSU_TIME_COLUMN => Unit::Second,
        _ => Unit::Other(String::new()),
    }
}

/// The header of a CSU file and where its time column is.
#[derive(Debug)]
struct CsuHeader {
    /// Its 1-based line.
    line: usize,
    /// The tab-separated names.
    names: Vec<String>,
    /// Index of [`CSU_TIME_COLUMN`].
    time: usize,
}

/// Reads the header line (the first non-blank one) of a CSU file; a header
/// that makes no sense in a file that is not text is the encoding error.
fn read_header<R: std::io::BufRead>(lines: &mut TextLines<R>) -> Result<CsuHeader> {
    match parse_header(lines) {
        Err(e @ (GaitDataError::MissingColumn { .. } | GaitDataError::Malformed { .. })) => {
            Err(lines.encoding_error_in_rest()?.unwrap_or(e))
        }
        other => other,
    }
}

/// The header line of a CSU file, checked.
fn parse_header<R: std::io::BufRead>(lines: &mut TextLines<R>) -> Result<CsuHeader> {
    let path = lines.path().to_owned();
    let Some(first) = lines.next_non_blank()? else {
        return Err(GaitDataError::NoData { path });
    };
    let line = first.number;
    let text = first.text.trim_start().strip_prefix('%').unwrap_or(first.text);
    let names = split_header(text, Delimiter::Tab);
    if names.len() == 1 {
        let one = &names[0];
        let sep = [(',', "commas"), (';', "semicolons"), (' ', "spaces")]
            .into_iter()
            .find(|(c, _)| one.contains(*c));
        if let Some((_, name)) = sep {
            return Err(GaitDataError::Malformed {
                path,
                line,
                format: "CSU",
                reason: format!(
                    "the header's fields are separated by {name}, not tabs: a CSU / D-Flow export is tab-separated (`TimeStamp<TAB>RLEK.PosX<TAB>...`)"
                ),
            });
        }
    }
    let time = names.iter().position(|h| h == CSU_TIME_COLUMN).ok_or_else(|| {
        GaitDataError::MissingColumn { path: path.clone(), line, column: CSU_TIME_COLUMN.into() }
    })?;
    for (i, a) in names.iter().enumerate() {
        if let Some(j) = names[i + 1..].iter().position(|b| b == a) {
            return Err(GaitDataError::DuplicateColumn {
                path,
                line,
                column: a.clone(),
                first_field: i + 1,
                second_field: i + j + 2,
            });
        }
    }
    Ok(CsuHeader { line, names, time })
}

/// Reads a CSU file row by row: the header, then every data row (counted
/// from 0). A row in one of `windows` is parsed and checked (field count,
/// cells, time strictly increasing after the previous parsed row) and
/// handed to `keep(header, window, line, values)`, one value per header
/// field; other rows are counted only. Returns the header and the number
/// of data rows read; the reading stops after the last window.
fn read_rows(
    path: &Path,
    windows: &mut RowWindows<'_>,
    mut keep: impl FnMut(&CsuHeader, usize, usize, &[f64]) -> Result<()>,
) -> Result<(CsuHeader, usize)> {
    let mut lines = TextLines::open(path)?;
    let header = read_header(&mut lines)?;
    let mut row = Vec::with_capacity(header.names.len());
    let mut rows = 0;
    let mut previous = f64::NEG_INFINITY;
    while let Some(line) = lines.next_line()? {
        if line.text.trim().is_empty() {
            continue;
        }
        let index = rows;
        rows += 1;
        let Some(w) = windows.window_of(index) else { continue };
        parse_row(path, &header.names, line.number, line.text, Delimiter::Tab, &mut row)?;
        let t = row[header.time];
        if !t.is_finite() || t <= previous {
            return Err(GaitDataError::NonIncreasingTime {
                path: path.to_owned(),
                line: line.number,
                column: CSU_TIME_COLUMN.into(),
                previous_s: previous,
                time_s: t,
            });
        }
        previous = t;
        keep(&header, w, line.number, &row)?;
        if windows.done_after(index) {
            return Ok((header, rows));
        }
    }
    if rows == 0 {
        return Err(GaitDataError::NoData { path: path.to_owned() });
    }
    windows.check_within(rows)?;
    Ok((header, rows))
}

/// Read a CSU tab-separated file as a table (time in s, columns in file units:
/// m, N, N m). The file is read line by line: only its values are held.
///
/// # Errors
/// [`GaitDataError::Io`], [`GaitDataError::Encoding`],
/// [`GaitDataError::MissingColumn`] (no `TimeStamp`),
/// [`GaitDataError::NonNumericCell`], [`GaitDataError::RaggedRow`],
/// [`GaitDataError::NonIncreasingTime`], [`GaitDataError::DuplicateColumn`],
/// [`GaitDataError::NoData`].
///
/// # Example
/// ```
/// let table = gait_data::readers::csu::read_csu_table(&gait_data::data_dirs::bundled_csu_trial())?;
/// assert_eq!(table.len(), 301);
/// # Ok::<(), gait_data::error::GaitDataError>(())
/// ```
pub fn read_csu_table(path: &Path) -> Result<TimeSeriesTable> {
    let mut columns: Vec<Vec<f64>> = Vec::new();
    let mut row_lines = Vec::new();
    let (header, _) = read_rows(path, &mut RowWindows::all(), |h, _, line, values| {
        if columns.is_empty() {
            columns = vec![Vec::new(); h.names.len()];
        }
        for (c, v) in columns.iter_mut().zip(values) {
            c.push(*v);
        }
        row_lines.push(line);
        Ok(())
    })?;
    let time_s = std::mem::take(&mut columns[header.time]);
    let columns = header
        .names
        .iter()
        .zip(columns)
        .enumerate()
        .filter(|(k, _)| *k != header.time)
        .map(|(_, (name, values))| Column { name: name.clone(), unit: csu_unit(name), values })
        .collect();
    TimeSeriesTable::new(
        path.to_owned(),
        header.line,
        CSU_TIME_COLUMN.into(),
        time_s,
        row_lines,
        columns,
    )
}

/// Where a CSU file's trial is: for each marker its `PosX` and `PosY`
/// fields, and the force plate's `ForX`, `ForY`, `MomZ` fields.
#[derive(Debug)]
struct TrialLayout {
    markers: Vec<(String, usize, usize)>,
    plate: Option<[usize; 3]>,
}

/// The layout of [`read_csu_trial`]: every `NAME.PosX`/`NAME.PosY` pair a
/// marker, the single force plate the plate.
fn trial_layout(path: &Path, header: &CsuHeader) -> Result<TrialLayout> {
    let find = |name: &str| {
        header.names.iter().position(|h| h == name).ok_or_else(|| GaitDataError::MissingColumn {
            path: path.to_owned(),
            line: header.line,
            column: name.to_owned(),
        })
    };
    let mut markers = Vec::new();
    let mut plates: Vec<&str> = Vec::new();
    for (k, name) in header.names.iter().enumerate() {
        if let Some(marker) = name.strip_suffix(".PosX") {
            markers.push((marker.to_owned(), k, find(&format!("{marker}.PosY"))?));
        } else if let Some(plate) = name.strip_suffix(".ForY") {
            plates.push(plate);
        }
    }
    let plate = match plates.as_slice() {
        [] => None,
        [p] => Some([
            find(&format!("{p}.ForX"))?,
            find(&format!("{p}.ForY"))?,
            find(&format!("{p}.MomZ"))?,
        ]),
        many => {
            return Err(GaitDataError::Malformed {
                path: path.to_owned(),
                line: header.line,
                format: "CSU",
                reason: format!("several force plates ({}); name one", many.join(", ")),
            });
        }
    };
    Ok(TrialLayout { markers, plate })
}

/// One window's values while it is read.
#[derive(Debug, Default)]
struct WindowColumns {
    time_s: Vec<f64>,
    row_lines: Vec<usize>,
    markers: Vec<(Vec<f64>, Vec<f64>)>,
    plate: [Vec<f64>; 3],
}

/// Reads the trial's `windows` (or every row) as one [`Trial2d`] each,
/// with the markers when `with_markers`.
fn read_trial_rows(
    path: &Path,
    body_mass_kg: f64,
    windows: &mut RowWindows<'_>,
    with_markers: bool,
) -> Result<Vec<Trial2d>> {
    check_mass(body_mass_kg)?;
    let mut layout: Option<TrialLayout> = None;
    let mut out: Vec<WindowColumns> =
        (0..windows.len()).map(|_| WindowColumns::default()).collect();
    let (header, _) = read_rows(path, windows, |h, w, line, values| {
        if layout.is_none() {
            layout = Some(trial_layout(path, h)?);
        }
        let Some(l) = &layout else { return Ok(()) };
        let c = &mut out[w];
        if with_markers && c.markers.is_empty() {
            c.markers = vec![(Vec::new(), Vec::new()); l.markers.len()];
        }
        c.time_s.push(values[h.time]);
        c.row_lines.push(line);
        if with_markers {
            for ((_, x, y), (cx, cy)) in l.markers.iter().zip(&mut c.markers) {
                cx.push(values[*x]);
                cy.push(values[*y]);
            }
        }
        if let Some(p) = l.plate {
            for (column, k) in c.plate.iter_mut().zip(p) {
                column.push(values[k]);
            }
        }
        Ok(())
    })?;
    let layout = match layout {
        Some(l) => l,
        None => trial_layout(path, &header)?,
    };
    Ok(out
        .into_iter()
        .map(|c| {
            let markers = if with_markers {
                layout
                    .markers
                    .iter()
                    .zip(c.markers)
                    .map(|((name, _, _), (x_m, y_m))| (name.clone(), Marker2d { x_m, y_m }))
                    .collect()
            } else {
                BTreeMap::new()
            };
            let [fx_n, fy_n, mz_nm] = c.plate;
            Trial2d {
                source: path.to_owned(),
                time_s: c.time_s,
                row_lines: c.row_lines,
                markers,
                force_plate: layout.plate.map(|_| ForcePlate2d { fx_n, fy_n, mz_nm }),
                body_mass_kg,
            }
        })
        .collect())
}

/// Read a CSU file as a sagittal [`Trial2d`]: every `NAME.PosX`/`NAME.PosY`
/// pair becomes marker `NAME`, and the single force plate with
/// `ForX`/`ForY`/`MomZ` columns becomes [`Trial2d::force_plate`]. The file
/// is read line by line: only the trial's values are held.
///
/// `body_mass_kg` is not in the file and must be supplied
/// ([`crate::data_dirs::BUNDLED_CSU_BODY_MASS_KG`] for the bundled trial).
///
/// # Errors
/// Those of [`read_csu_table`], plus [`GaitDataError::InvalidParameter`] for a
/// non-positive mass, [`GaitDataError::MissingColumn`] for a marker with
/// `PosX` but no `PosY` or an incomplete plate, and
/// [`GaitDataError::Malformed`] when several force plates are present (use
/// [`trial_from_csu_table`] to pick one).
///
/// # Example
/// ```
/// use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
/// use gait_data::readers::csu::read_csu_trial;
/// let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG)?;
/// assert!(trial.markers.contains_key("RLEK"));
/// assert!(trial.force_plate.is_some());
/// # Ok::<(), gait_data::error::GaitDataError>(())
/// ```
pub fn read_csu_trial(path: &Path, body_mass_kg: f64) -> Result<Trial2d> {
    let mut trials = read_trial_rows(path, body_mass_kg, &mut RowWindows::all(), true)?;
    Ok(trials.remove(0))
}

/// The whole record of a CSU file without its markers: the time, file line
/// and force plate of every frame, every row read and checked as by
/// [`read_csu_trial`] (the markers' cells too). Its plate tells which
/// frames a study needs ([`crate::events::detect_events`]), to read them
/// with [`read_csu_trial_windows`]; it holds four values per frame,
/// whatever the file's number of markers.
///
/// # Errors
/// Those of [`read_csu_trial`].
///
/// # Example
/// ```
/// use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
/// use gait_data::readers::csu::scan_csu_trial;
/// let record = scan_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG)?;
/// assert_eq!(record.len(), 301);
/// assert!(record.markers.is_empty() && record.force_plate.is_some());
/// # Ok::<(), gait_data::error::GaitDataError>(())
/// ```
pub fn scan_csu_trial(path: &Path, body_mass_kg: f64) -> Result<Trial2d> {
    let mut trials = read_trial_rows(path, body_mass_kg, &mut RowWindows::all(), false)?;
    Ok(trials.remove(0))
}

/// The frames `windows` of a CSU file (data rows counted from 0; sorted,
/// disjoint, non-empty ranges), each a [`Trial2d`] of its own with the
/// file's times and lines: what [`read_csu_trial`] followed by
/// [`Trial2d::slice_frames`] gives. Rows outside the windows are counted,
/// not parsed (check them with [`scan_csu_trial`]), and the reading stops
/// after the last window, so memory is that of the windows whatever the
/// file's length.
///
/// # Errors
/// Those of [`read_csu_trial`]; [`GaitDataError::InvalidParameter`] for
/// windows that are unsorted, overlapping, empty or past the last row.
///
/// # Example
/// ```
/// use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
/// use gait_data::readers::csu::{read_csu_trial, read_csu_trial_windows};
/// let path = bundled_csu_trial();
/// let parts = read_csu_trial_windows(&path, BUNDLED_CSU_BODY_MASS_KG, &[10..20, 200..260])?;
/// let whole = read_csu_trial(&path, BUNDLED_CSU_BODY_MASS_KG)?;
/// // Equal as read (`Debug` shows a missing sample as NaN, equal to NaN).
/// assert_eq!(format!("{:?}", parts[1]), format!("{:?}", whole.slice_frames(200..260)?));
/// # Ok::<(), gait_data::error::GaitDataError>(())
/// ```
pub fn read_csu_trial_windows(
    path: &Path,
    body_mass_kg: f64,
    windows: &[Range<usize>],
) -> Result<Vec<Trial2d>> {
    read_trial_rows(path, body_mass_kg, &mut RowWindows::of(windows)?, true)
}

/// Build a [`Trial2d`] from a CSU table; `force_plate` names the plate prefix
/// (e.g. `"FP2"`), or `None` to take the only one present (or none).
///
/// # Errors
/// [`GaitDataError::InvalidParameter`] (mass), [`GaitDataError::MissingColumn`]
/// (a named plate that is absent or incomplete, or a marker with `PosX` but
/// no `PosY`), [`GaitDataError::Malformed`] (several plates and none named).
pub fn trial_from_csu_table(
    table: &TimeSeriesTable,
    body_mass_kg: f64,
    force_plate: Option<&str>,
) -> Result<Trial2d> {
    check_mass(body_mass_kg)?;
    let path = table.source();
    let mut markers = BTreeMap::new();
    let mut plates: Vec<&str> = Vec::new();
    for name in table.column_names() {
        if let Some(marker) = name.strip_suffix(".PosX") {
            let y = table.values(&format!("{marker}.PosY"))?;
            markers.insert(
                marker.to_owned(),
                Marker2d { x_m: table.values(name)?.to_vec(), y_m: y.to_vec() },
            );
        } else if let Some(plate) = name.strip_suffix(".ForY") {
            plates.push(plate);
        }
    }
    let chosen = match (force_plate, plates.as_slice()) {
        (Some(p), _) => Some(p),
        (None, []) => None,
        (None, [p]) => Some(*p),
        (None, many) => {
            return Err(GaitDataError::Malformed {
                path: path.to_owned(),
                line: table.header_line(),
                format: "CSU",
                reason: format!("several force plates ({}); name one", many.join(", ")),
            });
        }
    };
    let force_plate = match chosen {
        None => None,
        Some(p) => Some(ForcePlate2d {
            fx_n: table.values(&format!("{p}.ForX"))?.to_vec(),
            fy_n: table.values(&format!("{p}.ForY"))?.to_vec(),
            mz_nm: table.values(&format!("{p}.MomZ"))?.to_vec(),
        }),
    };
    Ok(Trial2d {
        source: path.to_owned(),
        time_s: table.time_s().to_vec(),
        row_lines: table.row_lines().to_vec(),
        markers,
        force_plate,
        body_mass_kg,
    })
}

/// Body mass must be finite and positive.
pub(crate) fn check_mass(body_mass_kg: f64) -> Result<()> {
    if body_mass_kg.is_finite() && body_mass_kg > 0.0 {
        Ok(())
    } else {
        Err(GaitDataError::InvalidParameter {
            parameter: "body_mass_kg",
            value: body_mass_kg,
            reason: "must be finite and positive".into(),
        })
    }
}
