//! Plain comma-separated files with a header line (Winter's tables, the
//! Orthotrak exports, the CSU `leg2d` reference output), and headerless ones
//! (`example_vertical_grf.csv`).
//!
//! Units come from an optional units row below the header (`(deg)`,
//! `(Nm/kg)`), or else from the column-name suffix used by the shared data
//! conversions (`_cm`, `_rad_per_s`, `_Nm_per_kg`, `_N_per_N`, ... see
//! [`unit_from_name`]). Values are kept in the file's units;
//! [`TimeSeriesTable::values_in`] converts lengths and angles.

use std::path::Path;

use super::{CellAt, Delimiter, NumericBlock, numbered_lines, parse_cell, read_text, split_header};
use crate::error::{GaitDataError, Result};
use crate::table::{Column, TextColumn, TimeSeriesTable, Unit};

/// How to read a CSV file.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvOptions {
    /// Lines to skip before the header (or before the data when
    /// [`CsvOptions::names`] is given).
    pub skip_lines: usize,
    /// Column names for a file without a header line; `None`: the first line
    /// after [`CsvOptions::skip_lines`] is the header.
    pub names: Option<Vec<String>>,
    /// The line after the header gives the units, e.g. `(deg)`.
    pub units_row: bool,
    /// Name of the time column.
    pub time_column: String,
    /// Factor from the time column to seconds (1 for seconds; `T/100` for a
    /// percent-of-cycle column of a cycle lasting `T` s).
    pub time_scale_s: f64,
    /// Columns holding labels rather than numbers (e.g. `event`).
    pub text_columns: Vec<String>,
    /// Empty numeric cells are missing samples (NaN) instead of an error.
    pub empty_is_missing: bool,
}

impl CsvOptions {
    /// A file with a one-line header and a time column in seconds; no text
    /// columns, empty cells are errors.
    pub fn with_header(time_column: &str) -> Self {
        Self {
            skip_lines: 0,
            names: None,
            units_row: false,
            time_column: time_column.to_owned(),
            time_scale_s: 1.0,
            text_columns: Vec::new(),
            empty_is_missing: false,
        }
    }

    /// A headerless file whose columns are `names`; `time_column` is one of them.
    pub fn headerless(names: &[&str], time_column: &str) -> Self {
        Self {
            names: Some(names.iter().map(|s| (*s).to_owned()).collect()),
            ..Self::with_header(time_column)
        }
    }

    /// Declare label columns.
    pub fn text(mut self, columns: &[&str]) -> Self {
        self.text_columns = columns.iter().map(|s| (*s).to_owned()).collect();
        self
    }
}

/// Unit implied by a column-name suffix of the shared data conversions.
///
/// ```
/// use gait_data::{readers::csv::unit_from_name, table::Unit};
/// assert_eq!(unit_from_name("knee_flex_moment_Nm_per_kg"), Unit::NewtonMetrePerKg);
/// assert_eq!(unit_from_name("lek_knee_x_cm"), Unit::Centimetre);
/// assert_eq!(unit_from_name("foot_alpha_rad_per_s2"), Unit::RadianPerSecondSquared);
/// ```
pub fn unit_from_name(name: &str) -> Unit {
    const SUFFIXES: [(&str, Unit); 22] = [
        ("_Nm_per_kg", Unit::NewtonMetrePerKg),
        ("_W_per_kg", Unit::WattPerKg),
        ("_N_per_kg", Unit::NewtonPerKg),
        ("_N_per_N", Unit::PerBodyWeight),
        ("_J_per_kg", Unit::JoulePerKg),
        ("_rad_per_s2", Unit::RadianPerSecondSquared),
        ("_rad_per_s", Unit::RadianPerSecond),
        ("_deg_per_s", Unit::DegreePerSecond),
        ("_m_per_s2", Unit::MetrePerSecondSquared),
        ("_m_per_s", Unit::MetrePerSecond),
        ("_rad", Unit::Radian),
        ("_deg", Unit::Degree),
        ("_mm", Unit::Millimetre),
        ("_cm", Unit::Centimetre),
        ("_m", Unit::Metre),
        ("_s", Unit::Second),
        ("_Nm", Unit::NewtonMetre),
        ("_N", Unit::Newton),
        ("_W", Unit::Watt),
        ("_J", Unit::Joule),
        ("_percent", Unit::Percent),
        ("percent_", Unit::Percent),
    ];
    for (suffix, unit) in SUFFIXES {
        let hit =
            if suffix.ends_with('_') { name.starts_with(suffix) } else { name.ends_with(suffix) };
        if hit {
            return unit;
        }
    }
    match name {
        "frame" | "sample" => Unit::Dimensionless,
        _ => Unit::Other(String::new()),
    }
}

/// Read a CSV file into a [`TimeSeriesTable`].
///
/// Columns whose header name is empty and whose cells are all empty are
/// dropped (spreadsheet exports have such spacer columns). A data line whose
/// fields are all empty is skipped like a blank line.
///
/// # Errors
/// [`GaitDataError::Io`], [`GaitDataError::MissingColumn`] (time or a text
/// column), [`GaitDataError::NonNumericCell`], [`GaitDataError::RaggedRow`],
/// [`GaitDataError::NonIncreasingTime`], [`GaitDataError::DuplicateColumn`],
/// [`GaitDataError::NoData`], [`GaitDataError::InvalidParameter`] (time scale).
pub fn read_csv_table(path: &Path, options: &CsvOptions) -> Result<TimeSeriesTable> {
    if !(options.time_scale_s.is_finite() && options.time_scale_s > 0.0) {
        return Err(GaitDataError::InvalidParameter {
            parameter: "time_scale_s",
            value: options.time_scale_s,
            reason: "must be finite and positive".into(),
        });
    }
    let text = read_text(path)?;
    let mut lines = numbered_lines(&text).skip(options.skip_lines);
    let (header_line, header) = match &options.names {
        Some(names) => (0, names.clone()),
        None => {
            let Some((n, line)) = lines.by_ref().find(|(_, l)| !l.trim().is_empty()) else {
                return Err(GaitDataError::NoData { path: path.to_owned() });
            };
            (n, split_header(line, Delimiter::Comma))
        }
    };
    let mut units: Vec<Unit> = header.iter().map(|h| unit_from_name(h)).collect();
    if options.units_row {
        let Some((n, line)) = lines.next() else {
            return Err(GaitDataError::NoData { path: path.to_owned() });
        };
        let cells = Delimiter::Comma.split(line);
        if cells.len() < header.len() {
            return Err(GaitDataError::RaggedRow {
                path: path.to_owned(),
                line: n,
                expected: header.len(),
                found: cells.len(),
            });
        }
        for (u, cell) in units.iter_mut().zip(cells) {
            let c = cell.trim().trim_start_matches('(').trim_end_matches(')');
            if !c.is_empty() {
                *u = Unit::parse(c);
            }
        }
    }
    let find = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| GaitDataError::MissingColumn {
            path: path.to_owned(),
            line: header_line,
            column: name.to_owned(),
        })
    };
    let time_index = find(&options.time_column)?;
    let text_indices =
        options.text_columns.iter().map(|c| find(c)).collect::<Result<Vec<usize>>>()?;

    // Rows as strings first, so spacer columns and text columns can be told apart.
    let mut rows: Vec<(usize, Vec<&str>)> = Vec::new();
    for (n, line) in lines {
        let mut fields = Delimiter::Comma.split(line);
        if fields.iter().all(|f| f.trim().is_empty()) {
            continue;
        }
        if fields.len() == header.len() + 1 && fields.last().is_some_and(|f| f.trim().is_empty()) {
            fields.pop();
        }
        if fields.len() != header.len() {
            return Err(GaitDataError::RaggedRow {
                path: path.to_owned(),
                line: n,
                expected: header.len(),
                found: fields.len(),
            });
        }
        rows.push((n, fields));
    }
    if rows.is_empty() {
        return Err(GaitDataError::NoData { path: path.to_owned() });
    }
    let spacer: Vec<bool> = (0..header.len())
        .map(|k| header[k].is_empty() && rows.iter().all(|(_, f)| f[k].trim().is_empty()))
        .collect();

    let mut block = NumericBlock {
        columns: vec![Vec::with_capacity(rows.len()); header.len()],
        row_lines: rows.iter().map(|(n, _)| *n).collect(),
    };
    for (n, fields) in &rows {
        for (k, cell) in fields.iter().enumerate() {
            if spacer[k] || text_indices.contains(&k) {
                continue;
            }
            let value = if options.empty_is_missing && cell.trim().is_empty() && k != time_index {
                f64::NAN
            } else {
                parse_cell(cell, CellAt { path, line: *n, column: &header[k], field: k + 1 })?
            };
            block.columns[k].push(value);
        }
    }
    let time_s: Vec<f64> =
        block.columns[time_index].iter().map(|t| t * options.time_scale_s).collect();
    let columns = header
        .iter()
        .zip(block.columns)
        .zip(units)
        .enumerate()
        .filter(|(k, _)| *k != time_index && !spacer[*k] && !text_indices.contains(k))
        .map(|(_, ((name, values), unit))| Column { name: name.clone(), unit, values })
        .collect();
    let text_columns = text_indices
        .iter()
        .map(|&k| TextColumn {
            name: header[k].clone(),
            values: rows.iter().map(|(_, f)| f[k].trim().to_owned()).collect(),
        })
        .collect();
    TimeSeriesTable::new(
        path.to_owned(),
        header_line,
        options.time_column.clone(),
        time_s,
        block.row_lines,
        columns,
    )?
    .with_text_columns(text_columns)
}

/// A CSV file read as rows of text cells, for files that are not time series
/// (e.g. `orthotrak_trials_summary.csv`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CsvRecords {
    /// Header names.
    pub header: Vec<String>,
    /// Header line (1-based).
    pub header_line: usize,
    /// Each data row: its 1-based line and its cells (trimmed).
    pub rows: Vec<(usize, Vec<String>)>,
}

impl CsvRecords {
    /// Index of column `name`.
    ///
    /// # Errors
    /// [`GaitDataError::MissingColumn`].
    pub fn index(&self, path: &Path, name: &str) -> Result<usize> {
        self.header.iter().position(|h| h == name).ok_or_else(|| GaitDataError::MissingColumn {
            path: path.to_owned(),
            line: self.header_line,
            column: name.to_owned(),
        })
    }
}

/// Read a CSV file with a header as text records (every row must have as
/// many fields as the header).
///
/// # Errors
/// [`GaitDataError::Io`], [`GaitDataError::RaggedRow`], [`GaitDataError::NoData`].
pub fn read_csv_records(path: &Path) -> Result<CsvRecords> {
    let text = read_text(path)?;
    let mut lines = numbered_lines(&text).filter(|(_, l)| !l.trim().is_empty());
    let Some((header_line, line)) = lines.next() else {
        return Err(GaitDataError::NoData { path: path.to_owned() });
    };
    let header = split_header(line, Delimiter::Comma);
    let mut rows = Vec::new();
    for (n, line) in lines {
        let fields: Vec<String> =
            Delimiter::Comma.split(line).iter().map(|f| f.trim().to_owned()).collect();
        if fields.len() != header.len() {
            return Err(GaitDataError::RaggedRow {
                path: path.to_owned(),
                line: n,
                expected: header.len(),
                found: fields.len(),
            });
        }
        rows.push((n, fields));
    }
    if rows.is_empty() {
        return Err(GaitDataError::NoData { path: path.to_owned() });
    }
    Ok(CsvRecords { header, header_line, rows })
}
