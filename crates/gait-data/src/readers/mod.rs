//! Readers for the gait-lab formats in use, with typed errors.
//!
//! | format | function | produces |
//! |---|---|---|
//! | CSU / Motek D-Flow tab-separated (`RLEK.PosX`, `FP2.ForY`, ...) | [`csu::read_csu_table`], [`csu::read_csu_trial`] | [`TimeSeriesTable`], [`Trial2d`] |
//! | plain CSV with a header (or headerless with given names) | [`csv::read_csv_table`], [`csv::read_csv_records`] | [`TimeSeriesTable`] |
//! | Winter's Appendix A and ensemble CSVs | [`winter::read_winter_trial`], [`winter::read_winter_table`], [`winter::read_winter_normal`] | [`Trial2d`], [`TimeSeriesTable`] |
//! | Cleveland Clinic Orthotrak CSVs | [`orthotrak::read_orthotrak_table`], [`orthotrak::read_cc_knee_stride`] | [`TimeSeriesTable`], [`orthotrak::KneeStrideRecord`] |
//! | OpenSim `.trc` markers (mm → m) | [`trc::read_trc`], [`trc::trc_to_trial2d`] | [`trc::TrcData`], [`Trial2d`] |
//! | OpenSim `.mot` / `.sto` | [`mot::read_mot`], [`mot::grf_to_force_plate2d`] | [`mot::MotData`], [`crate::table::ForcePlate2d`] |
//! | C3D (`.c3d`, markers, TYPE-2/4 plates, events) | [`crate::c3d::read_c3d`], [`crate::c3d::read_c3d_trial2d`] | [`crate::c3d::C3dTrial`], [`Trial2d`] |
//! | any of the above, by extension | [`read_trial2d`] | [`Trial2d`] |
//! | some frames of a CSU or `.trc` file | [`scan_trial2d`], [`read_trial2d_windows`] | [`Trial2d`] of the record without markers, one per window |
//!
//! Common rules, shared by every reader:
//! * the file must be UTF-8 (an invalid byte is
//!   [`GaitDataError::Encoding`], with its byte offset and line); a UTF-8
//!   byte-order mark is dropped;
//! * lines end with LF, CRLF or a lone CR (old Mac exports); lines are
//!   counted from 1; errors name file, line and column;
//! * a cell reading `NaN` (any case) is a missing sample, kept as NaN for
//!   [`crate::gaps`]; any other non-number (including `inf`) is
//!   [`GaitDataError::NonNumericCell`];
//! * time must be finite and strictly increasing
//!   ([`GaitDataError::NonIncreasingTime`]);
//! * units are converted to SI where the format declares them;
//! * CSU and `.trc` files are read line by line ([`lines::TextLines`]):
//!   only the values are held, and [`read_trial2d_windows`] holds only the
//!   frames asked for, so a trial of any length can be read.
//!
//! [`TimeSeriesTable`]: crate::table::TimeSeriesTable
//! [`Trial2d`]: crate::table::Trial2d

use std::ops::Range;
use std::path::Path;

use crate::error::{GaitDataError, Result};

pub mod csu;
pub mod csv;
pub mod lines;
pub mod mot;
pub mod orthotrak;
pub mod trc;
pub mod winter;

/// Read a sagittal trial from any marker format, chosen by extension:
/// `.trc` → [`trc::read_trc_trial2d`] (no force plate);
/// `.c3d` → [`crate::c3d::read_c3d_trial2d`] (3-D markers projected on the
/// sagittal plane, all plates summed);
/// `.mot`, `.sto` (OpenSim forces or coordinates, no markers) →
/// [`GaitDataError::UnsupportedFormat`];
/// anything else → the CSU tab-separated reader.
///
/// # Errors
/// Those of the chosen reader; [`GaitDataError::UnsupportedFormat`].
pub fn read_trial2d(path: &Path, body_mass_kg: f64) -> Result<crate::table::Trial2d> {
    match Format::of(path)? {
        Format::Trc => trc::read_trc_trial2d(path, body_mass_kg),
        Format::C3d => crate::c3d::read_c3d_trial2d(path, body_mass_kg),
        Format::Csu => csu::read_csu_trial(path, body_mass_kg),
    }
}

/// The marker formats of [`read_trial2d`], by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Trc,
    C3d,
    Csu,
}

impl Format {
    fn of(path: &Path) -> Result<Self> {
        Ok(match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("mot") || e.eq_ignore_ascii_case("sto") => {
                return Err(GaitDataError::UnsupportedFormat {
                    path: path.to_owned(),
                    format: format!(".{e} (OpenSim motion/storage)"),
                    reason: "it holds forces or joint coordinates, not marker positions; give the trial's markers as .trc, .c3d or a CSU tab-separated .txt".into(),
                });
            }
            Some(e) if e.eq_ignore_ascii_case("trc") => Self::Trc,
            Some(e) if e.eq_ignore_ascii_case("c3d") => Self::C3d,
            _ => Self::Csu,
        })
    }
}

/// The whole record of a text marker file without its markers (the time,
/// file line and force plate of every frame, every row checked), to find
/// the frames a study needs before reading them with
/// [`read_trial2d_windows`]: [`csu::scan_csu_trial`], [`trc::scan_trc_trial`].
/// `None` for a C3D file, which is read whole.
///
/// # Errors
/// Those of the chosen reader; [`GaitDataError::UnsupportedFormat`].
pub fn scan_trial2d(path: &Path, body_mass_kg: f64) -> Result<Option<crate::table::Trial2d>> {
    match Format::of(path)? {
        Format::Trc => trc::scan_trc_trial(path, body_mass_kg).map(Some),
        Format::Csu => csu::scan_csu_trial(path, body_mass_kg).map(Some),
        Format::C3d => Ok(None),
    }
}

/// The frames `windows` (sorted, disjoint, non-empty) of a trial, each a
/// [`crate::table::Trial2d`] of its own, reading only those rows' values
/// ([`csu::read_csu_trial_windows`], [`trc::read_trc_trial_windows`]); a
/// C3D file is read whole and sliced.
///
/// # Errors
/// Those of the chosen reader; [`GaitDataError::InvalidParameter`] for
/// bad windows; [`GaitDataError::UnsupportedFormat`].
pub fn read_trial2d_windows(
    path: &Path,
    body_mass_kg: f64,
    windows: &[Range<usize>],
) -> Result<Vec<crate::table::Trial2d>> {
    match Format::of(path)? {
        Format::Trc => trc::read_trc_trial_windows(path, body_mass_kg, windows),
        Format::Csu => csu::read_csu_trial_windows(path, body_mass_kg, windows),
        Format::C3d => {
            RowWindows::of(windows)?;
            let whole = crate::c3d::read_c3d_trial2d(path, body_mass_kg)?;
            windows.iter().map(|w| whole.slice_frames(w.clone())).collect()
        }
    }
}

/// Read a whole text file, stripping a UTF-8 byte-order mark: the first
/// step of every reader here, for readers of other formats to share.
///
/// # Errors
/// [`GaitDataError::Io`]; [`GaitDataError::Encoding`] at the first byte
/// that is not UTF-8 (offset from the start of the file, and its line).
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path)
        .map_err(|source| GaitDataError::Io { path: path.to_owned(), source })?;
    let text = decode_utf8(path, bytes)?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_owned(),
        None => text,
    })
}

/// `bytes` as UTF-8 text, or [`GaitDataError::Encoding`] naming the byte
/// offset and 1-based line of the first invalid byte (a UTF-16 file, with
/// its `FF FE` or `FE FF` mark, is named as such).
pub(crate) fn decode_utf8(path: &Path, bytes: Vec<u8>) -> Result<String> {
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = 1 + line_breaks(&bytes[..offset]);
        let hint = if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
            "the file is UTF-16; save it as UTF-8".to_owned()
        } else {
            format!("byte 0x{:02X} is not UTF-8; save the file as UTF-8", bytes[offset])
        };
        GaitDataError::Encoding { path: path.to_owned(), byte_offset: offset, line, reason: hint }
    })
}

/// Line ends in `bytes` (LF, CRLF and a lone CR each count once).
fn line_breaks(bytes: &[u8]) -> usize {
    let mut n = 0;
    for (k, &b) in bytes.iter().enumerate() {
        if b == b'\n' || (b == b'\r' && bytes.get(k + 1) != Some(&b'\n')) {
            n += 1;
        }
    }
    n
}

/// Where a cell sits, for error messages.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CellAt<'a> {
    pub(crate) path: &'a Path,
    pub(crate) line: usize,
    pub(crate) column: &'a str,
    pub(crate) field: usize,
}

/// Parse one numeric cell: surrounding blanks are ignored, `NaN` (any case)
/// is a missing sample, everything else must be a finite number.
pub(crate) fn parse_cell(text: &str, at: CellAt<'_>) -> Result<f64> {
    let t = text.trim();
    if t.eq_ignore_ascii_case("nan") {
        return Ok(f64::NAN);
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(GaitDataError::NonNumericCell {
            path: at.path.to_owned(),
            line: at.line,
            column: at.column.to_owned(),
            field: at.field,
            cell: t.to_owned(),
        }),
    }
}

/// The lines of `text` with their 1-based line numbers; a line ends with
/// LF, CRLF or a lone CR, and the line end is removed.
pub fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    split_lines(text).into_iter().enumerate().map(|(i, l)| (i + 1, l))
}

/// `text` split at LF, CRLF and lone CR; no empty last line for a final
/// line end.
fn split_lines(text: &str) -> Vec<&str> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut start = 0;
    let mut k = 0;
    while k < bytes.len() {
        match bytes[k] {
            b'\n' => {
                out.push(&text[start..k]);
                start = k + 1;
            }
            b'\r' => {
                out.push(&text[start..k]);
                if bytes.get(k + 1) == Some(&b'\n') {
                    k += 1;
                }
                start = k + 1;
            }
            _ => {}
        }
        k += 1;
    }
    if start < bytes.len() {
        out.push(&text[start..]);
    }
    out
}

/// How the fields of a line are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Delimiter {
    /// One tab per field boundary (empty fields possible).
    Tab,
    /// One comma per field boundary.
    Comma,
    /// Any run of blanks (spaces or tabs).
    Whitespace,
}

impl Delimiter {
    pub(crate) fn split(self, line: &str) -> Vec<&str> {
        match self {
            Delimiter::Tab => line.split('\t').collect(),
            Delimiter::Comma => line.split(',').collect(),
            Delimiter::Whitespace => line.split_whitespace().collect(),
        }
    }
}

/// Numeric data below a header: columns of values and the line of each row.
#[derive(Debug)]
pub(crate) struct NumericBlock {
    /// One vector per header field.
    pub(crate) columns: Vec<Vec<f64>>,
    /// 1-based line of each row.
    pub(crate) row_lines: Vec<usize>,
}

/// Parse one data row into `out` (one value per `header` name). A single
/// trailing empty field (a trailing delimiter) is tolerated; any other
/// field-count difference is [`GaitDataError::RaggedRow`].
pub(crate) fn parse_row(
    path: &Path,
    header: &[String],
    line_no: usize,
    line: &str,
    delimiter: Delimiter,
    out: &mut Vec<f64>,
) -> Result<()> {
    let mut fields = delimiter.split(line);
    if fields.len() == header.len() + 1 && fields.last().is_some_and(|f| f.trim().is_empty()) {
        fields.pop();
    }
    if fields.len() != header.len() {
        return Err(GaitDataError::RaggedRow {
            path: path.to_owned(),
            line: line_no,
            expected: header.len(),
            found: fields.len(),
        });
    }
    out.clear();
    for (k, (cell, name)) in fields.iter().zip(header).enumerate() {
        let at = CellAt { path, line: line_no, column: name, field: k + 1 };
        out.push(parse_cell(cell, at)?);
    }
    Ok(())
}

/// Parse every non-blank line of `lines` as one row with one field per
/// `header` name ([`parse_row`]).
pub(crate) fn parse_numeric_block<'a>(
    path: &Path,
    header: &[String],
    lines: impl Iterator<Item = (usize, &'a str)>,
    delimiter: Delimiter,
) -> Result<NumericBlock> {
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    let mut row_lines = Vec::new();
    let mut row = Vec::with_capacity(header.len());
    for (line_no, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        parse_row(path, header, line_no, line, delimiter, &mut row)?;
        for (c, v) in columns.iter_mut().zip(&row) {
            c.push(*v);
        }
        row_lines.push(line_no);
    }
    if row_lines.is_empty() {
        return Err(GaitDataError::NoData { path: path.to_owned() });
    }
    Ok(NumericBlock { columns, row_lines })
}

/// The frame windows a windowed read keeps ([`csu::read_csu_trial_windows`],
/// [`trc::read_trc_trial_windows`]): sorted, disjoint, non-empty ranges of
/// data rows (counted from 0), or every row.
#[derive(Debug)]
pub(crate) struct RowWindows<'a> {
    windows: Option<&'a [Range<usize>]>,
    next: usize,
}

impl<'a> RowWindows<'a> {
    /// Every row, as one window.
    pub(crate) fn all() -> Self {
        Self { windows: None, next: 0 }
    }

    /// The rows of `windows`.
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] for an empty, unsorted or
    /// overlapping window.
    pub(crate) fn of(windows: &'a [Range<usize>]) -> Result<Self> {
        for (k, w) in windows.iter().enumerate() {
            let after_previous = k == 0 || windows[k - 1].end <= w.start;
            if w.is_empty() || !after_previous {
                return Err(GaitDataError::InvalidParameter {
                    parameter: "windows",
                    value: w.start as f64,
                    reason: format!(
                        "frame window {}..{} is empty or not after the one before: windows must be sorted, disjoint and non-empty",
                        w.start, w.end
                    ),
                });
            }
        }
        Ok(Self { windows: Some(windows), next: 0 })
    }

    /// Number of windows (1 for every row).
    pub(crate) fn len(&self) -> usize {
        self.windows.map_or(1, <[_]>::len)
    }

    /// The window holding data row `row`; rows must come in increasing order.
    pub(crate) fn window_of(&mut self, row: usize) -> Option<usize> {
        let Some(windows) = self.windows else { return Some(0) };
        while let Some(w) = windows.get(self.next) {
            if row < w.start {
                return None;
            }
            if row < w.end {
                return Some(self.next);
            }
            self.next += 1;
        }
        None
    }

    /// Whether no row after `row` is wanted.
    pub(crate) fn done_after(&self, row: usize) -> bool {
        self.windows.is_some_and(|w| w.last().is_none_or(|last| row + 1 >= last.end))
    }

    /// Checks that the record's `rows` data rows reach the end of every window.
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] for a window past the last row.
    pub(crate) fn check_within(&self, rows: usize) -> Result<()> {
        if let Some(w) = self.windows.and_then(|w| w.iter().find(|w| w.end > rows)) {
            return Err(GaitDataError::InvalidParameter {
                parameter: "windows",
                value: w.end as f64,
                reason: format!(
                    "frame window {}..{} ends past the record's {rows} frames",
                    w.start, w.end
                ),
            });
        }
        Ok(())
    }
}

/// Header names split and trimmed; a single trailing empty name is dropped.
pub(crate) fn split_header(line: &str, delimiter: Delimiter) -> Vec<String> {
    let mut names: Vec<String> =
        delimiter.split(line).iter().map(|s| s.trim().to_owned()).collect();
    if names.len() > 1 && names.last().is_some_and(String::is_empty) {
        names.pop();
    }
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_ends_lf_crlf_and_lone_cr() {
        let lines: Vec<(usize, &str)> = numbered_lines("a\r\nb\rc\nd").collect();
        assert_eq!(lines, vec![(1, "a"), (2, "b"), (3, "c"), (4, "d")]);
        let lines: Vec<(usize, &str)> = numbered_lines("a\r\r\nb\n").collect();
        assert_eq!(lines, vec![(1, "a"), (2, ""), (3, "b")]);
    }

    #[test]
    fn invalid_utf8_names_offset_and_line() {
        let e = decode_utf8(Path::new("f.txt"), b"ab\ncd\r\xE9x".to_vec()).unwrap_err();
        assert!(matches!(e, GaitDataError::Encoding { byte_offset: 6, line: 3, .. }), "{e}");
        assert!(e.to_string().contains("byte 6"), "{e}");
        let e = decode_utf8(Path::new("f.txt"), vec![0xFF, 0xFE, b'a', 0]).unwrap_err();
        assert!(e.to_string().contains("UTF-16"), "{e}");
    }

    #[test]
    fn cells() {
        let at = CellAt { path: Path::new("f"), line: 3, column: "c", field: 2 };
        assert!(parse_cell(" NaN", at).unwrap().is_nan());
        assert!((parse_cell(" 1.13969", at).unwrap() - 1.13969).abs() < 1e-15);
        assert!(matches!(
            parse_cell("inf", at),
            Err(GaitDataError::NonNumericCell { line: 3, field: 2, .. })
        ));
        assert!(matches!(parse_cell("", at), Err(GaitDataError::NonNumericCell { .. })));
        assert!(matches!(parse_cell("1,5", at), Err(GaitDataError::NonNumericCell { .. })));
    }
}
