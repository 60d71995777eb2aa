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
use std::path::Path;

use super::{Delimiter, numbered_lines, parse_numeric_block, read_text, split_header};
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

/// Read a CSU tab-separated file as a table (time in s, columns in file units:
/// m, N, N m).
///
/// # Errors
/// [`GaitDataError::Io`], [`GaitDataError::MissingColumn`] (no `TimeStamp`),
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
    let text = read_text(path)?;
    let mut lines = numbered_lines(&text).skip_while(|(_, l)| l.trim().is_empty());
    let Some((header_line, header_text)) = lines.next() else {
        return Err(GaitDataError::NoData { path: path.to_owned() });
    };
    let header_text = header_text.trim_start().strip_prefix('%').unwrap_or(header_text);
    let header = split_header(header_text, Delimiter::Tab);
    if header.len() == 1 {
        let one = &header[0];
        let sep = [(',', "commas"), (';', "semicolons"), (' ', "spaces")]
            .into_iter()
            .find(|(c, _)| one.contains(*c));
        if let Some((_, name)) = sep {
            return Err(GaitDataError::Malformed {
                path: path.to_owned(),
                line: header_line,
                format: "CSU",
                reason: format!(
                    "the header's fields are separated by {name}, not tabs: a CSU / D-Flow export is tab-separated (`TimeStamp<TAB>RLEK.PosX<TAB>...`)"
                ),
            });
        }
    }
    let time_index = header.iter().position(|h| h == CSU_TIME_COLUMN).ok_or_else(|| {
        GaitDataError::MissingColumn {
            path: path.to_owned(),
            line: header_line,
            column: CSU_TIME_COLUMN.into(),
        }
    })?;
    let mut block = parse_numeric_block(path, &header, lines, Delimiter::Tab)?;
    let time_s = std::mem::take(&mut block.columns[time_index]);
    let columns = header
        .iter()
        .zip(block.columns)
        .enumerate()
        .filter(|(k, _)| *k != time_index)
        .map(|(_, (name, values))| Column { name: name.clone(), unit: csu_unit(name), values })
        .collect();
    TimeSeriesTable::new(
        path.to_owned(),
        header_line,
        CSU_TIME_COLUMN.into(),
        time_s,
        block.row_lines,
        columns,
    )
}

/// Read a CSU file as a sagittal [`Trial2d`]: every `NAME.PosX`/`NAME.PosY`
/// pair becomes marker `NAME`, and the single force plate with
/// `ForX`/`ForY`/`MomZ` columns becomes [`Trial2d::force_plate`].
///
/// `body_mass_kg` is not in the file and must be supplied
/// ([`crate::data_dirs::BUNDLED_CSU_BODY_MASS_KG`] for the bundled trial).
///
/// # Errors
/// Those of [`read_csu_table`], plus [`GaitDataError::InvalidParameter`] for a
/// non-positive mass and [`GaitDataError::Malformed`] when several force plates
/// are present (use [`trial_from_csu_table`] to pick one).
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
    let table = read_csu_table(path)?;
    trial_from_csu_table(&table, body_mass_kg, None)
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
