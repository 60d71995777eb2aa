//! Cleveland Clinic Orthotrak stride exports (`ccf-orthotrak/`), and the
//! thesis' own "CC" stride.
//!
//! Each `orthotrak_sub{n}_{slow,normal,fast}_walk.csv` holds one right stride
//! at 60 Hz; the moments are internal, **extensor (hip, knee) / plantarflexor
//! (ankle) positive** despite their `flex` label (shared data README §4), and
//! per kg. Body masses are in `orthotrak_trials_summary.csv`.
//!
//! [`read_cc_knee_stride`] loads the stride the thesis used in §2.1 and
//! Chapter III (docs/thesis-reading.md: `orthotrak_sub1_fast_walk.csv`, 55 samples,
//! 78.0 kg): the knee flexion angle φ_k (rad, flexion positive) and the knee
//! moment M_k = column × body mass (N m, the column's sign: extensor
//! positive), which with Table IV reproduces the thesis' charge gain.

use std::path::{Path, PathBuf};

use super::csv::{CsvOptions, read_csv_records, read_csv_table};
use crate::error::{GaitDataError, Result};
use crate::table::{TimeSeriesTable, Unit};

/// Knee-angle column (deg, flexion positive).
pub const KNEE_ANGLE_COLUMN: &str = "knee_angle_deg";
/// Knee-moment column (N m/kg, extensor positive).
pub const KNEE_MOMENT_COLUMN: &str = "knee_flex_moment_Nm_per_kg";
/// Knee-power column (W/kg).
pub const KNEE_POWER_COLUMN: &str = "knee_power_W_per_kg";

/// One row of `orthotrak_trials_summary.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct OrthotrakTrialInfo {
    /// `sub1`, `sub2`, `sub3`.
    pub subject: String,
    /// Orthotrak subject ID (`1_1`).
    pub orthotrak_id: String,
    /// Body mass (kg).
    pub mass_kg: f64,
    /// Height (m).
    pub height_m: f64,
    /// `slow`, `normal` or `fast`.
    pub speed: String,
    /// Sheet label (`Fast Walk - 6`).
    pub trial_label: String,
    /// Number of frames in the stride file.
    pub frames: usize,
    /// `+x` or `-x`.
    pub walking_direction: String,
}

impl OrthotrakTrialInfo {
    /// File name of the stride: `orthotrak_{subject}_{speed}_walk.csv`.
    pub fn file_name(&self) -> String {
        format!("orthotrak_{}_{}_walk.csv", self.subject, self.speed)
    }
}

/// Read `orthotrak_trials_summary.csv`.
///
/// # Errors
/// [`GaitDataError::Io`], [`GaitDataError::MissingColumn`],
/// [`GaitDataError::NonNumericCell`], [`GaitDataError::RaggedRow`].
pub fn read_orthotrak_summary(path: &Path) -> Result<Vec<OrthotrakTrialInfo>> {
    let rec = read_csv_records(path)?;
    let col = |name: &str| rec.index(path, name);
    let (i_sub, i_id, i_mass, i_height, i_speed, i_label, i_frames, i_dir) = (
        col("subject")?,
        col("orthotrak_id")?,
        col("mass_kg")?,
        col("height_m")?,
        col("speed")?,
        col("trial_label")?,
        col("frames")?,
        col("walking_direction")?,
    );
    let number = |line: usize, k: usize, cell: &str| -> Result<f64> {
        let at = super::CellAt { path, line, column: &rec.header[k], field: k + 1 };
        let v = super::parse_cell(cell, at)?;
        if v.is_nan() {
            return Err(GaitDataError::NonNumericCell {
                path: path.to_owned(),
                line,
                column: rec.header[k].clone(),
                field: k + 1,
                cell: cell.to_owned(),
            });
        }
        Ok(v)
    };
    rec.rows
        .iter()
        .map(|(line, f)| {
            let frames =
                f[i_frames].parse::<usize>().map_err(|_| GaitDataError::NonNumericCell {
                    path: path.to_owned(),
                    line: *line,
                    column: "frames".into(),
                    field: i_frames + 1,
                    cell: f[i_frames].clone(),
                })?;
            Ok(OrthotrakTrialInfo {
                subject: f[i_sub].clone(),
                orthotrak_id: f[i_id].clone(),
                mass_kg: number(*line, i_mass, &f[i_mass])?,
                height_m: number(*line, i_height, &f[i_height])?,
                speed: f[i_speed].clone(),
                trial_label: f[i_label].clone(),
                frames,
                walking_direction: f[i_dir].clone(),
            })
        })
        .collect()
}

/// Read one Orthotrak stride file as a table (time `time_s`; values in the
/// units of the column names).
///
/// # Errors
/// Those of [`read_csv_table`].
pub fn read_orthotrak_table(path: &Path) -> Result<TimeSeriesTable> {
    read_csv_table(path, &CsvOptions::with_header("time_s"))
}

/// A knee stride as a record holds it (its file, the power column, the body
/// mass), in SI units; the studies build the stride Chapter III consumes from it.
#[derive(Debug, Clone, PartialEq)]
pub struct KneeStrideRecord {
    /// Stride file.
    pub source: PathBuf,
    /// Time from heel strike (s).
    pub time_s: Vec<f64>,
    /// Knee flexion angle φ_k (rad, flexion positive).
    pub knee_angle_rad: Vec<f64>,
    /// Knee moment M_k (N m): the file's per-kg moment × body mass, sign as
    /// in the file (internal, extensor positive).
    pub knee_moment_nm: Vec<f64>,
    /// Knee power from the file × body mass (W; generation positive).
    pub knee_power_w: Vec<f64>,
    /// Body mass used (kg).
    pub body_mass_kg: f64,
}

/// Read the knee angle and moment of an Orthotrak stride, with the body mass
/// looked up by file name in `summary_path`.
///
/// # Errors
/// Those of [`read_orthotrak_table`] and [`read_orthotrak_summary`];
/// [`GaitDataError::Malformed`] when the summary has no row for the file or
/// its frame count differs; [`GaitDataError::UnitMismatch`] if the angle is
/// not in degrees; [`GaitDataError::MissingSample`] for a NaN sample.
pub fn read_orthotrak_knee_stride(
    stride_path: &Path,
    summary_path: &Path,
) -> Result<KneeStrideRecord> {
    let summary = read_orthotrak_summary(summary_path)?;
    let file_name = stride_path.file_name().and_then(|s| s.to_str()).unwrap_or("");
    let info = summary.iter().find(|i| i.file_name() == file_name).ok_or_else(|| {
        GaitDataError::Malformed {
            path: summary_path.to_owned(),
            line: 0,
            format: "CSV",
            reason: format!("no row for `{file_name}`"),
        }
    })?;
    let table = read_orthotrak_table(stride_path)?;
    if table.len() != info.frames {
        return Err(GaitDataError::Malformed {
            path: stride_path.to_owned(),
            line: 0,
            format: "CSV",
            reason: format!("{} frames, summary says {}", table.len(), info.frames),
        });
    }
    let knee_angle_rad = table.values_in(KNEE_ANGLE_COLUMN, &Unit::Radian)?;
    let per_kg = |name: &str, unit: Unit| -> Result<Vec<f64>> {
        let v = table.values_in(name, &unit)?;
        Ok(v.iter().map(|m| m * info.mass_kg).collect())
    };
    let stride = KneeStrideRecord {
        source: stride_path.to_owned(),
        time_s: table.time_s().to_vec(),
        knee_angle_rad,
        knee_moment_nm: per_kg(KNEE_MOMENT_COLUMN, Unit::NewtonMetrePerKg)?,
        knee_power_w: per_kg(KNEE_POWER_COLUMN, Unit::WattPerKg)?,
        body_mass_kg: info.mass_kg,
    };
    for (name, v) in [
        (KNEE_ANGLE_COLUMN, &stride.knee_angle_rad),
        (KNEE_MOMENT_COLUMN, &stride.knee_moment_nm),
        (KNEE_POWER_COLUMN, &stride.knee_power_w),
    ] {
        if let Some(i) = v.iter().position(|x| x.is_nan()) {
            return Err(GaitDataError::MissingSample {
                path: stride_path.to_owned(),
                line: table.line_of_row(i),
                column: name.into(),
                time_s: stride.time_s[i],
            });
        }
    }
    Ok(stride)
}

/// The thesis' CC stride: `ccf-orthotrak/orthotrak_sub1_fast_walk.csv` under
/// the shared data folder `data_dir` (docs/thesis-reading.md).
///
/// # Errors
/// Those of [`read_orthotrak_knee_stride`].
pub fn read_cc_knee_stride(data_dir: &Path) -> Result<KneeStrideRecord> {
    let dir = data_dir.join("ccf-orthotrak");
    read_orthotrak_knee_stride(
        &dir.join("orthotrak_sub1_fast_walk.csv"),
        &dir.join("orthotrak_trials_summary.csv"),
    )
}
