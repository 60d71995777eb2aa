//! David Winter's gait data (shared data folder `winter/`): Appendix A of
//! *Biomechanics and Motor Control of Human Movement* (4th ed., 2009), and
//! the normal-cadence ensemble average.
//!
//! * [`read_winter_trial`]: Table A.1 raw marker coordinates (cm → m) and
//!   Table A.5 ground reaction (Rx, Ry, CoP x) as a [`Trial2d`] with
//!   [`WINTER_BODY_MASS_KG`]. The force plate moment about the lab origin is
//!   built as Mz = x_cop·Fy (CoP on the floor, y = 0).
//! * [`read_winter_normal`]: `Winter_normal.csv` with time from the percent
//!   column and the cycle duration printed on its second line.
//!
//! # References
//! * Winter, D.A. (2009), *Biomechanics and Motor Control of Human Movement*,
//!   4th ed., Wiley, Appendix A, Tables A.1–A.7.

use std::collections::BTreeMap;
use std::path::Path;

use super::csv::{CsvOptions, read_csv_table};
use super::{CellAt, numbered_lines, parse_cell, read_text};
use crate::error::{GaitDataError, Result};
use crate::table::{ForcePlate2d, Marker2d, TimeSeriesTable, Trial2d, Unit};

/// Body mass of Winter's subject (kg).
pub const WINTER_BODY_MASS_KG: f64 = 56.7;

/// Frame rate of Winter's film data (frames/s). The tables' time column is
/// rounded to 1 ms (steps of 0.014 and 0.015 s); for derivatives use the
/// uniform time `(frame − 1) / WINTER_FRAME_RATE_HZ` instead
/// ([`read_winter_trial`] keeps the file's column).
pub const WINTER_FRAME_RATE_HZ: f64 = 69.9;

/// Marker names of Table A.1, as in the CSV column prefixes.
pub const WINTER_MARKERS: [&str; 8] =
    ["ribcage", "gtro_hip", "lek_knee", "fibula_head", "lm_ankle", "heel", "mt5", "toe"];

/// Read Table A.1 (`winter_A1_raw_marker_coordinates_cm.csv`).
///
/// # Errors
/// Those of [`read_csv_table`].
pub fn read_winter_a1(path: &Path) -> Result<TimeSeriesTable> {
    read_csv_table(path, &CsvOptions::with_header("time_s"))
}

/// Read any of Tables A.2–A.5 and A.7 (they carry an `event` label column).
///
/// # Errors
/// Those of [`read_csv_table`].
pub fn read_winter_table(path: &Path) -> Result<TimeSeriesTable> {
    read_csv_table(path, &CsvOptions::with_header("time_s").text(&["event"]))
}

/// Markers of Table A.1 (m) and ground reaction of Table A.5 as a trial.
///
/// # Errors
/// Reader errors; [`GaitDataError::UnitMismatch`] if a marker column is not a
/// length; [`GaitDataError::LengthMismatch`] if the tables differ in frames.
pub fn read_winter_trial(a1_path: &Path, a5_path: &Path) -> Result<Trial2d> {
    let a1 = read_winter_a1(a1_path)?;
    let a5 = read_winter_table(a5_path)?;
    if a1.len() != a5.len() {
        return Err(GaitDataError::LengthMismatch {
            what: a5_path.display().to_string(),
            expected: a1.len(),
            found: a5.len(),
        });
    }
    let mut markers = BTreeMap::new();
    for m in WINTER_MARKERS {
        let x = length_m(&a1, &format!("{m}_x_cm"))?;
        let y = length_m(&a1, &format!("{m}_y_cm"))?;
        markers.insert(m.to_owned(), Marker2d { x_m: x, y_m: y });
    }
    let fx_n = a5.values_in("foot_ground_Rx_N", &Unit::Newton)?;
    let fy_n = a5.values_in("foot_ground_Ry_N", &Unit::Newton)?;
    let cop = a5.values_in("ground_cop_x_m", &Unit::Metre)?;
    let mz_nm = cop.iter().zip(&fy_n).map(|(x, fy)| x * fy).collect();
    Ok(Trial2d {
        source: a1_path.to_owned(),
        time_s: a1.time_s().to_vec(),
        row_lines: a1.row_lines().to_vec(),
        markers,
        force_plate: Some(ForcePlate2d { fx_n, fy_n, mz_nm }),
        body_mass_kg: WINTER_BODY_MASS_KG,
    })
}

fn length_m(table: &TimeSeriesTable, name: &str) -> Result<Vec<f64>> {
    let c = table.column(name)?;
    if !c.unit.is_length() {
        return Err(GaitDataError::UnitMismatch {
            path: table.source().to_owned(),
            line: table.header_line(),
            column: name.to_owned(),
            expected: "a length (m, cm or mm)".into(),
            found: c.unit.symbol().to_owned(),
        });
    }
    table.values_in(name, &Unit::Metre)
}

/// Read `Winter_normal.csv`: 51 samples over one gait cycle; time (s) =
/// percent × duration / 100, the duration read from line 2
/// (`Gait cycle duration:,,1.1396,s.`). Columns keep their names (`hip angle`,
/// `knee moment`, ...) and the units of the units row (deg, N/kg, N m/kg).
///
/// # Errors
/// Reader errors, and [`GaitDataError::Malformed`] if line 2 has no duration.
pub fn read_winter_normal(path: &Path) -> Result<TimeSeriesTable> {
    let text = read_text(path)?;
    let (line, second) = numbered_lines(&text)
        .nth(1)
        .ok_or_else(|| GaitDataError::NoData { path: path.to_owned() })?;
    let fields: Vec<&str> = second.split(',').collect();
    if !fields.first().is_some_and(|f| f.starts_with("Gait cycle duration")) || fields.len() < 3 {
        return Err(GaitDataError::Malformed {
            path: path.to_owned(),
            line,
            format: "CSV",
            reason: "line 2 should read `Gait cycle duration:,,<seconds>,s.`".into(),
        });
    }
    let duration_s =
        parse_cell(fields[2], CellAt { path, line, column: "Gait cycle duration", field: 3 })?;
    let options = CsvOptions {
        skip_lines: 4,
        units_row: true,
        time_scale_s: duration_s / 100.0,
        ..CsvOptions::with_header("%gait cycle")
    };
    read_csv_table(path, &options)
}
