//! OpenSim storage files: `.mot` (motions, ground reactions) and `.sto`
//! (inverse-dynamics results).
//!
//! Layout: header lines up to `endheader` (a title, then `key=value` lines:
//! `version`, `nRows`, `nColumns`, `inDegrees`), then a tab-separated line of
//! column names starting with `time`, then one whitespace-separated row per
//! sample.
//!
//! Units are inferred from OpenSim's column names and converted to SI:
//! * `*_force_v[xyz]`, `*_force` → N; `*_force_p[xyz]`, `*_t[xyz]` → m;
//!   `*torque*`, `*_moment` → N m;
//! * any other column is a rotational coordinate: degrees when
//!   `inDegrees=yes` (converted to rad), radians otherwise.
//!
//! [`grf_to_force_plate2d`] turns a per-foot ground-reaction `.mot` into the
//! sagittal load on the foot about the lab origin.

use std::collections::BTreeMap;
use std::path::Path;

use super::{
    CellAt, Delimiter, numbered_lines, parse_cell, parse_numeric_block, read_text, split_header,
};
use crate::error::{GaitDataError, Result};
use crate::table::{Column, ForcePlate2d, TimeSeriesTable, Unit};

const FORMAT: &str = "MOT";

/// A storage file: the header's `key=value` pairs and the table (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct MotData {
    /// Title line (line 1).
    pub title: String,
    /// Header `key=value` pairs.
    pub header: BTreeMap<String, String>,
    /// Whether rotational columns were in degrees in the file.
    pub in_degrees: bool,
    /// Time (s) and columns in SI units.
    pub table: TimeSeriesTable,
}

/// Unit of an OpenSim column in the file (before conversion).
pub fn mot_unit(name: &str, in_degrees: bool) -> Unit {
    let last = name.rsplit('_').next().unwrap_or("");
    if name.contains("torque") || name.ends_with("_moment") {
        Unit::NewtonMetre
    } else if name.contains("force_v") || name.ends_with("_force") {
        Unit::Newton
    } else if name.contains("force_p") || matches!(last, "tx" | "ty" | "tz") {
        Unit::Metre
    } else if in_degrees {
        Unit::Degree
    } else {
        Unit::Radian
    }
}

/// Read a `.mot` or `.sto` file.
///
/// # Errors
/// [`GaitDataError::Io`]; [`GaitDataError::Malformed`] (no `endheader`, no
/// `time` column, `nRows`/`nColumns` disagreeing with the data, `inDegrees`
/// neither yes nor no); [`GaitDataError::NonNumericCell`];
/// [`GaitDataError::RaggedRow`]; [`GaitDataError::NonIncreasingTime`].
pub fn read_mot(path: &Path) -> Result<MotData> {
    let text = read_text(path)?;
    let mut lines = numbered_lines(&text);
    let mut header = BTreeMap::new();
    let mut title = String::new();
    let mut end = None;
    for (n, line) in lines.by_ref() {
        let l = line.trim();
        if l == "endheader" {
            end = Some(n);
            break;
        }
        if n == 1 && !l.contains('=') {
            title = l.to_owned();
        } else if let Some((k, v)) = l.split_once('=') {
            header.insert(k.trim().to_owned(), v.trim().to_owned());
        }
    }
    let Some(end_line) = end else {
        return Err(GaitDataError::Malformed {
            path: path.to_owned(),
            line: 0,
            format: FORMAT,
            reason: "no `endheader` line".into(),
        });
    };
    let in_degrees = match header.get("inDegrees").map(String::as_str) {
        None | Some("no") => false,
        Some("yes") => true,
        Some(other) => {
            return Err(GaitDataError::UnitMismatch {
                path: path.to_owned(),
                line: 0,
                column: "inDegrees".into(),
                expected: "yes or no".into(),
                found: other.to_owned(),
            });
        }
    };
    let Some((names_line, names)) = lines.by_ref().find(|(_, l)| !l.trim().is_empty()) else {
        return Err(GaitDataError::NoData { path: path.to_owned() });
    };
    let names = split_header(names, Delimiter::Tab);
    let names: Vec<String> =
        if names.len() == 1 { split_header(&names[0], Delimiter::Whitespace) } else { names };
    if names.first().map(String::as_str) != Some("time") {
        return Err(GaitDataError::MissingColumn {
            path: path.to_owned(),
            line: names_line,
            column: "time".into(),
        });
    }
    let mut block = parse_numeric_block(path, &names, lines, Delimiter::Whitespace)?;
    let declared = |key: &str, found: usize| -> Result<()> {
        if let Some(v) = header.get(key) {
            let at = CellAt { path, line: end_line, column: key, field: 1 };
            let d = parse_cell(v, at)?;
            if (d - found as f64).abs() > 0.5 {
                return Err(GaitDataError::Malformed {
                    path: path.to_owned(),
                    line: 0,
                    format: FORMAT,
                    reason: format!("{key}={v}, but the data has {found}"),
                });
            }
        }
        Ok(())
    };
    declared("nRows", block.row_lines.len())?;
    declared("nColumns", names.len())?;
    let time_s = std::mem::take(&mut block.columns[0]);
    let columns = names
        .iter()
        .zip(block.columns)
        .skip(1)
        .map(|(name, values)| {
            let (unit, factor) = mot_unit(name, in_degrees).to_si();
            Column { name: name.clone(), unit, values: values.iter().map(|v| v * factor).collect() }
        })
        .collect();
    let table = TimeSeriesTable::new(
        path.to_owned(),
        names_line,
        "time".into(),
        time_s,
        block.row_lines,
        columns,
    )?;
    Ok(MotData { title, header, in_degrees, table })
}

/// Sagittal load on one foot from an OpenSim ground-reaction `.mot`:
/// columns `{prefix}ground_force_v{x,y}`, `{prefix}ground_force_p{x,y}` and
/// `{prefix}ground_torque_z` (prefix `""` = first foot, `"1_"` = second).
///
/// OpenSim gives the force applied at the point p plus a free torque T; the
/// moment about the lab origin is Mz = T_z + p_x·F_y − p_y·F_x.
///
/// # Errors
/// [`GaitDataError::MissingColumn`].
pub fn grf_to_force_plate2d(mot: &MotData, prefix: &str) -> Result<ForcePlate2d> {
    let t = &mot.table;
    let v = |name: &str| t.values(&format!("{prefix}{name}"));
    let (fx, fy, px, py, tz) = (
        v("ground_force_vx")?,
        v("ground_force_vy")?,
        v("ground_force_px")?,
        v("ground_force_py")?,
        v("ground_torque_z")?,
    );
    let mz_nm = (0..t.len()).map(|i| tz[i] + px[i] * fy[i] - py[i] * fx[i]).collect();
    Ok(ForcePlate2d { fx_n: fx.to_vec(), fy_n: fy.to_vec(), mz_nm })
}
