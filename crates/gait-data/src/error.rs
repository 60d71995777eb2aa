//! The one error type of `gait-data`: [`GaitDataError`].
//!
//! Every variant that comes from a file names the file, the 1-based line and
//! the column (by header name, and by 1-based field index where the field
//! position matters), so that a user can open the file at the offending cell.
//! Variants for in-memory inputs name the parameter and the value.
//!
//! The enum is `#[non_exhaustive]`: modules add variants as they grow
//! (readers, gaps, events, filtering and inverse dynamics are grouped first;
//! splines, resampling, subject dimensions, IK and alignment follow).

use std::path::PathBuf;

/// Result alias used throughout the crate.
pub type Result<T, E = GaitDataError> = std::result::Result<T, E>;

/// Everything that can go wrong while reading and processing gait data.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GaitDataError {
    // ----- files and readers -------------------------------------------------
    /// The shared data folder variable names no folder.
    #[error("{variable}={} is set but is not a folder", path.display())]
    SharedDataDirMissing {
        /// The environment variable.
        variable: &'static str,
        /// What it names.
        path: PathBuf,
    },

    /// The file could not be opened or read.
    #[error("{}: cannot read file: {source}", path.display())]
    Io {
        /// File that failed.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },

    /// The file is not UTF-8 text.
    #[error("{}:{line}: byte {byte_offset} (from 0): not UTF-8 text: {reason}", path.display())]
    Encoding {
        /// File.
        path: PathBuf,
        /// Offset of the first invalid byte from the start of the file.
        byte_offset: usize,
        /// Line holding it (1-based).
        line: usize,
        /// What the byte is and what to do.
        reason: String,
    },

    /// The file's format is not one this reader (or route) takes.
    #[error("{}: unsupported format {format}: {reason}", path.display())]
    UnsupportedFormat {
        /// File.
        path: PathBuf,
        /// The format it has (by extension or content).
        format: String,
        /// Why it is not read here, and what to give instead.
        reason: String,
    },

    /// The file ends inside its last data row (no line end, fewer fields
    /// than the header): a copy cut short, not a row to pad.
    #[error("{}:{line}: the file ends inside this row ({found} of {expected} fields, no line end): truncated file", path.display())]
    TruncatedRow {
        /// File.
        path: PathBuf,
        /// Line of the cut row (1-based).
        line: usize,
        /// Fields the header declares.
        expected: usize,
        /// Fields present.
        found: usize,
    },

    /// A value is outside the range a human gait recording can have in
    /// the units the file declares (a length in mm in a metre column, time
    /// in ms, a stray huge number); built by [`crate::plausibility`].
    #[error("{}:{line}: column `{column}`: {detail}", path.display())]
    Implausible {
        /// File.
        path: PathBuf,
        /// Line of the offending value (1-based; 0 when it is a statistic of the whole column).
        line: usize,
        /// Column (or columns) the value comes from.
        column: String,
        /// The value (in the unit the message names).
        value: f64,
        /// What the value is, the accepted range and the likely cause.
        detail: String,
    },

    /// A column that the caller needs is not in the header.
    #[error("{}:{line}: missing column `{column}`", path.display())]
    MissingColumn {
        /// File (or table source) that lacks the column.
        path: PathBuf,
        /// Line of the header that was searched (1-based; 0 when unknown).
        line: usize,
        /// Name of the missing column.
        column: String,
    },

    /// The same column name appears twice in a header.
    #[error("{}:{line}: column `{column}` appears twice (fields {first_field} and {second_field})", path.display())]
    DuplicateColumn {
        /// File.
        path: PathBuf,
        /// Header line (1-based).
        line: usize,
        /// Repeated column name.
        column: String,
        /// 1-based field index of the first occurrence.
        first_field: usize,
        /// 1-based field index of the second occurrence.
        second_field: usize,
    },

    /// A data cell is not a number (the text `NaN` is accepted as a missing sample).
    #[error("{}:{line}: column `{column}` (field {field}): not a number: `{cell}`", path.display())]
    NonNumericCell {
        /// File.
        path: PathBuf,
        /// Line of the cell (1-based).
        line: usize,
        /// Column name from the header.
        column: String,
        /// 1-based field index within the line.
        field: usize,
        /// The offending text.
        cell: String,
    },

    /// A data row has a different number of fields than the header.
    #[error("{}:{line}: {found} fields, but the header has {expected}", path.display())]
    RaggedRow {
        /// File.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Fields in the header.
        expected: usize,
        /// Fields on this line.
        found: usize,
    },

    /// The file's structure is not what the format requires (e.g. a `.trc`
    /// without its `Units` field, a `.mot` without `endheader`).
    #[error("{}:{line}: malformed {format} file: {reason}", path.display())]
    Malformed {
        /// File.
        path: PathBuf,
        /// Line (1-based; 0 for the whole file).
        line: usize,
        /// Format being read (`"CSU"`, `"CSV"`, `"TRC"`, `"MOT"`).
        format: &'static str,
        /// What is wrong.
        reason: String,
    },

    /// A file has a header but no data rows.
    #[error("{}: no data rows", path.display())]
    NoData {
        /// File.
        path: PathBuf,
    },

    /// Time does not strictly increase (or is not finite).
    #[error(
        "{}:{line}: column `{column}`: time {time_s} s does not increase (previous sample {previous_s} s)",
        path.display()
    )]
    NonIncreasingTime {
        /// File.
        path: PathBuf,
        /// Line of the offending sample (1-based).
        line: usize,
        /// Name of the time column.
        column: String,
        /// Time of the previous sample (s).
        previous_s: f64,
        /// Time of this sample (s); may be NaN.
        time_s: f64,
    },

    /// A column's unit is not the one required, or cannot be converted.
    #[error("{}:{line}: column `{column}`: unit `{found}`, expected {expected}", path.display())]
    UnitMismatch {
        /// File.
        path: PathBuf,
        /// Line where the unit is declared (1-based; 0 when implied by the format).
        line: usize,
        /// Column (or, for a file-wide unit such as the `.trc` `Units`, the field name).
        column: String,
        /// What was expected (e.g. `"a length (m, cm or mm)"`).
        expected: String,
        /// What the file says.
        found: String,
    },

    // ----- gaps --------------------------------------------------------------
    /// A run of missing samples (NaN or exact zeros) is longer than allowed.
    #[error(
        "{}:{line}: column `{column}`: gap of {gap_samples} samples starting at t = {start_time_s} s \
         exceeds the limit of {max_samples} samples",
        path.display()
    )]
    GapTooLong {
        /// File (or table source).
        path: PathBuf,
        /// Line of the first missing sample (1-based; 0 when not from a file).
        line: usize,
        /// Column with the gap.
        column: String,
        /// Time of the first missing sample (s).
        start_time_s: f64,
        /// Number of consecutive missing samples.
        gap_samples: usize,
        /// Largest gap that may be filled.
        max_samples: usize,
    },

    /// A gap touches the start or end of the record, so it cannot be interpolated.
    #[error(
        "{}:{line}: column `{column}`: {gap_samples} missing samples at the {edge} of the record cannot be interpolated",
        path.display()
    )]
    GapAtEdge {
        /// File (or table source).
        path: PathBuf,
        /// Line of the first missing sample (1-based; 0 when not from a file).
        line: usize,
        /// Column with the gap.
        column: String,
        /// `"start"` or `"end"`.
        edge: &'static str,
        /// Number of missing samples.
        gap_samples: usize,
    },

    /// A column or marker still holds a missing sample where a complete record is required.
    #[error("{}:{line}: column `{column}`: missing sample at t = {time_s} s (fill gaps first)", path.display())]
    MissingSample {
        /// File (or table source).
        path: PathBuf,
        /// Line (1-based; 0 when not from a file).
        line: usize,
        /// Column.
        column: String,
        /// Time of the sample (s).
        time_s: f64,
    },

    // ----- in-memory arguments -----------------------------------------------
    /// A parameter is out of its valid range.
    #[error("invalid parameter `{parameter}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        parameter: &'static str,
        /// Offending value.
        value: f64,
        /// Valid range or reason.
        reason: String,
    },

    /// Two sequences that must have the same length do not.
    #[error("length mismatch: `{what}` has {found} samples, expected {expected}")]
    LengthMismatch {
        /// What was measured.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        found: usize,
    },

    /// Too few samples for the requested operation.
    #[error("`{what}`: {found} samples, at least {required} needed")]
    TooFewSamples {
        /// What was short.
        what: String,
        /// Samples needed.
        required: usize,
        /// Samples present.
        found: usize,
    },

    /// No gait events (or not enough) were found for the requested slicing.
    #[error("{}: {reason}", path.display())]
    NoGaitEvents {
        /// Source of the force record.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    // ----- splines, resampling, subject, IK, alignment (added by their modules) -----
    /// Spline sites (knots, breaks, times) do not strictly increase.
    #[error("`{what}`[{index}] = {value} does not exceed the previous site {previous}")]
    NonIncreasingKnots {
        /// Which sequence (e.g. `"x"`, `"breaks"`).
        what: String,
        /// 0-based index of the first offending entry.
        index: usize,
        /// The entry before it.
        previous: f64,
        /// The offending entry.
        value: f64,
    },

    /// An in-memory input holds a NaN or infinite value where a finite one is required.
    #[error("`{what}`[{index}] = {value} is not finite")]
    NonFiniteValue {
        /// Which input.
        what: String,
        /// 0-based index of the first offending entry.
        index: usize,
        /// The offending value.
        value: f64,
    },

    // ----- C3D files ---------------------------------------------------------
    /// A C3D file is shorter than its header and parameters say.
    #[error("{}: truncated C3D file: the {section} needs {needed_bytes} bytes, the file has {found_bytes}", path.display())]
    C3dTruncated {
        /// File.
        path: PathBuf,
        /// Section that runs past the end (`"header"`, `"parameter section"`, `"data section"`).
        section: &'static str,
        /// Bytes the section needs, counted from the start of the file.
        needed_bytes: usize,
        /// Bytes in the file.
        found_bytes: usize,
    },

    /// A C3D group that the reader needs is not in the parameter section.
    #[error("{}: C3D parameter group `{group}` is missing", path.display())]
    C3dMissingGroup {
        /// File.
        path: PathBuf,
        /// Group name (e.g. `"POINT"`).
        group: String,
    },

    /// A C3D parameter that the reader needs is not in its group.
    #[error("{}: C3D parameter `{group}:{parameter}` is missing", path.display())]
    C3dMissingParameter {
        /// File.
        path: PathBuf,
        /// Group name.
        group: String,
        /// Parameter name.
        parameter: String,
    },

    /// A C3D parameter (or the header) holds a value the reader cannot use.
    #[error("{}: C3D parameter `{group}:{parameter}`: {reason}", path.display())]
    C3dBadParameter {
        /// File.
        path: PathBuf,
        /// Group name (`"HEADER"` for the 512-byte header).
        group: String,
        /// Parameter name (or header word).
        parameter: String,
        /// What is wrong, with the offending value.
        reason: String,
    },

    /// A force plate of a type the reader does not convert (only TYPE-2 and TYPE-4 are).
    #[error(
        "{}: C3D parameter `FORCE_PLATFORM:TYPE`: plate {plate} has type {plate_type}; supported types are 2 and 4",
        path.display()
    )]
    C3dUnsupportedPlateType {
        /// File.
        path: PathBuf,
        /// 1-based plate number.
        plate: usize,
        /// The type in the file.
        plate_type: i64,
    },

    /// The `c3dio` parser rejected the file.
    #[error("{}: C3D parser: {source}", path.display())]
    C3dParse {
        /// File.
        path: PathBuf,
        /// The parser's error.
        #[source]
        source: Box<c3dio::C3dParseError>,
    },

    /// Writing a C3D file failed.
    #[error("{}: cannot write C3D file: {source}", path.display())]
    C3dWrite {
        /// File.
        path: PathBuf,
        /// The writer's error.
        #[source]
        source: Box<c3dio::C3dWriteError>,
    },

    /// A marker role that the leg model needs (hip, knee, ankle, heel, toe) has no
    /// marker in the trial under any of the names of the marker set.
    #[error(
        "{}: no marker for the {side} {role} (looked for {}){}",
        path.display(),
        looked_for.join(", "),
        if hint.is_empty() { String::new() } else { format!("; {hint}") }
    )]
    MarkerRoleMissing {
        /// File.
        path: PathBuf,
        /// Role (`"hip"`, `"knee"`, `"ankle"`, `"heel"`, `"toe"`, or a substitute's input).
        role: &'static str,
        /// `"left"` or `"right"`.
        side: &'static str,
        /// Marker names that were tried.
        looked_for: Vec<String>,
        /// What the user can do (a substitute that exists, a user map).
        hint: String,
    },

    /// A marker-set map file is not valid.
    #[error("{}: marker map: {reason}", path.display())]
    MarkerMap {
        /// File.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_file_line_and_column() {
        let e = GaitDataError::NonNumericCell {
            path: PathBuf::from("trial.txt"),
            line: 12,
            column: "RLEK.PosX".into(),
            field: 6,
            cell: "abc".into(),
        };
        assert_eq!(
            e.to_string(),
            "trial.txt:12: column `RLEK.PosX` (field 6): not a number: `abc`"
        );
    }

    #[test]
    fn error_is_send_sync() {
        fn check<T: Send + Sync + 'static>() {}
        check::<GaitDataError>();
    }
}
