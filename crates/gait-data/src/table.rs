//! Time-series tables and 2-D sagittal trials.
//!
//! * [`TimeSeriesTable`]: what every reader produces first — the source file,
//!   a strictly increasing time vector (s), and named [`Column`]s with their
//!   [`Unit`]s. It remembers the file line of each row so that later stages
//!   (gap filling, event detection) can report errors at the right line.
//! * [`Trial2d`]: a sagittal-plane walking trial in SI units — markers by name
//!   (x forward, y up, m), an optional force plate ([`ForcePlate2d`]: Fx, Fy in
//!   N and Mz in N m about the lab origin), and the body mass supplied by the
//!   caller.
//!
//! Missing samples are stored as NaN in both types; [`crate::gaps`] detects
//! and fills them. Nothing downstream silently consumes a NaN: consumers that
//! need complete data call [`Trial2d::require_complete`] or check themselves.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{GaitDataError, Result};

/// Physical unit of a column, as declared by a file or implied by its format.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Unit {
    /// Second.
    Second,
    /// Metre.
    Metre,
    /// Centimetre.
    Centimetre,
    /// Millimetre.
    Millimetre,
    /// Radian.
    Radian,
    /// Degree.
    Degree,
    /// Radian per second.
    RadianPerSecond,
    /// Degree per second.
    DegreePerSecond,
    /// Radian per second squared.
    RadianPerSecondSquared,
    /// Metre per second.
    MetrePerSecond,
    /// Metre per second squared.
    MetrePerSecondSquared,
    /// Joule.
    Joule,
    /// Joule per kg of body mass.
    JoulePerKg,
    /// Newton.
    Newton,
    /// Newton metre.
    NewtonMetre,
    /// Watt.
    Watt,
    /// Newton per kg of body mass.
    NewtonPerKg,
    /// Newton metre per kg of body mass.
    NewtonMetrePerKg,
    /// Watt per kg of body mass.
    WattPerKg,
    /// Newton per newton of body weight (Orthotrak `N/N`).
    PerBodyWeight,
    /// Percent (of stride).
    Percent,
    /// Dimensionless (frame numbers, labels).
    Dimensionless,
    /// A unit text the crate does not interpret.
    Other(String),
}

impl Unit {
    /// Parse common unit spellings (`m`, `mm`, `N m`, `Nm`, `N.m`, `deg`, `W/kg`, ...).
    ///
    /// Unknown text gives [`Unit::Other`].
    pub fn parse(text: &str) -> Unit {
        let t: String = text.trim().chars().filter(|c| !c.is_whitespace()).collect();
        let t = t.replace(['·', '*'], ".");
        match t.as_str() {
            "s" | "sec" => Unit::Second,
            "m" => Unit::Metre,
            "cm" => Unit::Centimetre,
            "mm" => Unit::Millimetre,
            "rad" => Unit::Radian,
            "deg" | "degrees" | "°" => Unit::Degree,
            "rad/s" => Unit::RadianPerSecond,
            "deg/s" => Unit::DegreePerSecond,
            "rad/s2" | "rad/s^2" => Unit::RadianPerSecondSquared,
            "m/s" => Unit::MetrePerSecond,
            "m/s2" | "m/s^2" => Unit::MetrePerSecondSquared,
            "J" => Unit::Joule,
            "J/kg" => Unit::JoulePerKg,
            "N" => Unit::Newton,
            "Nm" | "N.m" | "Nm." => Unit::NewtonMetre,
            "W" => Unit::Watt,
            "N/kg" => Unit::NewtonPerKg,
            "Nm/kg" | "N.m/kg" => Unit::NewtonMetrePerKg,
            "W/kg" => Unit::WattPerKg,
            "N/N" | "BW" => Unit::PerBodyWeight,
            "%" | "percent" => Unit::Percent,
            "" | "-" | "1" => Unit::Dimensionless,
            _ => Unit::Other(text.trim().to_owned()),
        }
    }

    /// Conventional symbol.
    pub fn symbol(&self) -> &str {
        match self {
            Unit::Second => "s",
            Unit::Metre => "m",
            Unit::Centimetre => "cm",
            Unit::Millimetre => "mm",
            Unit::Radian => "rad",
            Unit::Degree => "deg",
            Unit::RadianPerSecond => "rad/s",
            Unit::DegreePerSecond => "deg/s",
            Unit::RadianPerSecondSquared => "rad/s^2",
            Unit::MetrePerSecond => "m/s",
            Unit::MetrePerSecondSquared => "m/s^2",
            Unit::Joule => "J",
            Unit::JoulePerKg => "J/kg",
            Unit::Newton => "N",
            Unit::NewtonMetre => "N m",
            Unit::Watt => "W",
            Unit::NewtonPerKg => "N/kg",
            Unit::NewtonMetrePerKg => "N m/kg",
            Unit::WattPerKg => "W/kg",
            Unit::PerBodyWeight => "N/N",
            Unit::Percent => "%",
            Unit::Dimensionless => "1",
            Unit::Other(s) => s,
        }
    }

    /// The SI unit this one converts to, and the factor (SI value = factor × value).
    ///
    /// Units that are already SI (or not convertible) map to themselves with factor 1.
    pub fn to_si(&self) -> (Unit, f64) {
        match self {
            Unit::Centimetre => (Unit::Metre, 1e-2),
            Unit::Millimetre => (Unit::Metre, 1e-3),
            Unit::Degree => (Unit::Radian, std::f64::consts::PI / 180.0),
            Unit::DegreePerSecond => (Unit::RadianPerSecond, std::f64::consts::PI / 180.0),
            u => (u.clone(), 1.0),
        }
    }

    /// True for metre, centimetre and millimetre.
    pub fn is_length(&self) -> bool {
        matches!(self, Unit::Metre | Unit::Centimetre | Unit::Millimetre)
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.symbol())
    }
}

/// One named column of samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Header name, as in the file.
    pub name: String,
    /// Unit of [`Column::values`].
    pub unit: Unit,
    /// Samples, one per row of the table; NaN marks a missing sample.
    pub values: Vec<f64>,
}

/// A time series read from a file: time (s) and named columns with units.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeriesTable {
    source: PathBuf,
    header_line: usize,
    time_column: String,
    time_s: Vec<f64>,
    row_lines: Vec<usize>,
    columns: Vec<Column>,
    text_columns: Vec<TextColumn>,
}

/// A column of labels (e.g. Winter's `event` column: `TOR`, `HCR`, empty).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TextColumn {
    /// Header name.
    pub name: String,
    /// One label per row (empty string for an empty cell).
    pub values: Vec<String>,
}

impl TimeSeriesTable {
    /// Build a table and check it: every column has one sample per time,
    /// time is finite and strictly increasing, and names are unique.
    ///
    /// `row_lines[i]` is the 1-based file line of row `i`; pass an empty
    /// vector for tables not read from a file (lines are then reported as 0).
    ///
    /// # Errors
    /// [`GaitDataError::LengthMismatch`], [`GaitDataError::NonIncreasingTime`],
    /// [`GaitDataError::DuplicateColumn`].
    ///
    /// # Example
    /// ```
    /// use gait_data::table::{Column, TimeSeriesTable, Unit};
    /// let table = TimeSeriesTable::new(
    ///     "memory".into(), 0, "time".into(), vec![0.0, 0.01, 0.02], vec![],
    ///     vec![Column { name: "knee".into(), unit: Unit::Radian, values: vec![0.1, 0.2, 0.3] }],
    /// )?;
    /// assert_eq!(table.values("knee")?, &[0.1, 0.2, 0.3]);
    /// # Ok::<(), gait_data::error::GaitDataError>(())
    /// ```
    pub fn new(
        source: PathBuf,
        header_line: usize,
        time_column: String,
        time_s: Vec<f64>,
        row_lines: Vec<usize>,
        columns: Vec<Column>,
    ) -> Result<Self> {
        let n = time_s.len();
        if !row_lines.is_empty() && row_lines.len() != n {
            return Err(GaitDataError::LengthMismatch {
                what: "row_lines".into(),
                expected: n,
                found: row_lines.len(),
            });
        }
        for c in &columns {
            if c.values.len() != n {
                return Err(GaitDataError::LengthMismatch {
                    what: c.name.clone(),
                    expected: n,
                    found: c.values.len(),
                });
            }
        }
        for (i, a) in columns.iter().enumerate() {
            if let Some(j) = columns[i + 1..].iter().position(|b| b.name == a.name) {
                return Err(GaitDataError::DuplicateColumn {
                    path: source.clone(),
                    line: header_line,
                    column: a.name.clone(),
                    first_field: i + 2,
                    second_field: i + j + 3,
                });
            }
        }
        let line_of = |i: usize| row_lines.get(i).copied().unwrap_or(0);
        for i in 0..n {
            let t = time_s[i];
            let previous = if i == 0 { f64::NEG_INFINITY } else { time_s[i - 1] };
            if !t.is_finite() || t <= previous {
                return Err(GaitDataError::NonIncreasingTime {
                    path: source,
                    line: line_of(i),
                    column: time_column,
                    previous_s: previous,
                    time_s: t,
                });
            }
        }
        Ok(Self {
            source,
            header_line,
            time_column,
            time_s,
            row_lines,
            columns,
            text_columns: Vec::new(),
        })
    }

    /// Attach label columns (one label per row).
    ///
    /// # Errors
    /// [`GaitDataError::LengthMismatch`] when a column has the wrong length.
    pub fn with_text_columns(mut self, text_columns: Vec<TextColumn>) -> Result<Self> {
        for c in &text_columns {
            if c.values.len() != self.len() {
                return Err(GaitDataError::LengthMismatch {
                    what: c.name.clone(),
                    expected: self.len(),
                    found: c.values.len(),
                });
            }
        }
        self.text_columns = text_columns;
        Ok(self)
    }

    /// Label columns, in file order.
    pub fn text_columns(&self) -> &[TextColumn] {
        &self.text_columns
    }

    /// Labels of the text column called `name`.
    ///
    /// # Errors
    /// [`GaitDataError::MissingColumn`].
    pub fn text(&self, name: &str) -> Result<&[String]> {
        self.text_columns.iter().find(|c| c.name == name).map(|c| c.values.as_slice()).ok_or_else(
            || GaitDataError::MissingColumn {
                path: self.source.clone(),
                line: self.header_line,
                column: name.to_owned(),
            },
        )
    }

    /// File the table was read from.
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// Line of the header that named the columns (1-based; 0 if not from a file).
    pub fn header_line(&self) -> usize {
        self.header_line
    }

    /// Name of the time column.
    pub fn time_column(&self) -> &str {
        &self.time_column
    }

    /// Time of each row (s), strictly increasing.
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// 1-based file line of row `row` (0 when the table is not from a file).
    pub fn line_of_row(&self, row: usize) -> usize {
        self.row_lines.get(row).copied().unwrap_or(0)
    }

    /// File lines of all rows (empty when not from a file).
    pub fn row_lines(&self) -> &[usize] {
        &self.row_lines
    }

    /// All columns except time, in file order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Mutable access to the columns (values may be edited; the length must not change).
    pub fn columns_mut(&mut self) -> &mut [Column] {
        &mut self.columns
    }

    /// Column names in file order.
    pub fn column_names(&self) -> impl Iterator<Item = &str> {
        self.columns.iter().map(|c| c.name.as_str())
    }

    /// True if a column of that name exists.
    pub fn has_column(&self, name: &str) -> bool {
        self.columns.iter().any(|c| c.name == name)
    }

    /// The column called `name`.
    ///
    /// # Errors
    /// [`GaitDataError::MissingColumn`] naming the file and header line.
    pub fn column(&self, name: &str) -> Result<&Column> {
        self.columns.iter().find(|c| c.name == name).ok_or_else(|| GaitDataError::MissingColumn {
            path: self.source.clone(),
            line: self.header_line,
            column: name.to_owned(),
        })
    }

    /// Samples of the column called `name`.
    ///
    /// # Errors
    /// [`GaitDataError::MissingColumn`].
    pub fn values(&self, name: &str) -> Result<&[f64]> {
        Ok(&self.column(name)?.values)
    }

    /// Samples of column `name` converted to `unit` (length units m/cm/mm and
    /// angles rad/deg convert; anything else must match exactly).
    ///
    /// # Errors
    /// [`GaitDataError::MissingColumn`], [`GaitDataError::UnitMismatch`].
    pub fn values_in(&self, name: &str, unit: &Unit) -> Result<Vec<f64>> {
        let c = self.column(name)?;
        let (c_si, c_factor) = c.unit.to_si();
        let (u_si, u_factor) = unit.to_si();
        if c_si != u_si {
            return Err(GaitDataError::UnitMismatch {
                path: self.source.clone(),
                line: self.header_line,
                column: name.to_owned(),
                expected: unit.symbol().to_owned(),
                found: c.unit.symbol().to_owned(),
            });
        }
        let factor = c_factor / u_factor;
        Ok(c.values.iter().map(|v| v * factor).collect())
    }

    /// Median sampling interval (s).
    ///
    /// # Errors
    /// [`GaitDataError::TooFewSamples`] with fewer than two rows.
    pub fn median_step_s(&self) -> Result<f64> {
        median_step_s(&self.time_s, &self.source)
    }
}

/// Median of the successive differences of `time_s`.
pub(crate) fn median_step_s(time_s: &[f64], source: &Path) -> Result<f64> {
    if time_s.len() < 2 {
        return Err(GaitDataError::TooFewSamples {
            what: format!("time of {}", source.display()),
            required: 2,
            found: time_s.len(),
        });
    }
    let mut d: Vec<f64> = time_s.windows(2).map(|w| w[1] - w[0]).collect();
    d.sort_by(f64::total_cmp);
    Ok(d[d.len() / 2])
}

/// A 2-D (sagittal) marker trajectory: x forward, y up, in metres; NaN = missing.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker2d {
    /// Forward coordinate (m).
    pub x_m: Vec<f64>,
    /// Upward coordinate (m).
    pub y_m: Vec<f64>,
}

/// Sagittal force-plate load on the foot, in the lab frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcePlate2d {
    /// Horizontal (forward) force on the foot (N).
    pub fx_n: Vec<f64>,
    /// Vertical (upward) force on the foot (N).
    pub fy_n: Vec<f64>,
    /// Moment about the lab z axis through the lab origin, counter-clockwise
    /// positive seen from the subject's right (N m).
    pub mz_nm: Vec<f64>,
}

impl ForcePlate2d {
    /// Centre of pressure x (m) on a plate whose surface is at y = `surface_y_m`:
    /// `x_cop = (Mz + Fx·y_s) / Fy` (moment about the origin of a force at
    /// (x_cop, y_s): Mz = x_cop·Fy − y_s·Fx). NaN where |Fy| < `min_fy_n`.
    pub fn cop_x_m(&self, surface_y_m: f64, min_fy_n: f64) -> Vec<f64> {
        self.fx_n
            .iter()
            .zip(&self.fy_n)
            .zip(&self.mz_nm)
            .map(
                |((&fx, &fy), &mz)| {
                    if fy.abs() < min_fy_n { f64::NAN } else { (mz + fx * surface_y_m) / fy }
                },
            )
            .collect()
    }
}

/// A sagittal walking trial in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial2d {
    /// File the trial was read from.
    pub source: PathBuf,
    /// Time of each frame (s), strictly increasing.
    pub time_s: Vec<f64>,
    /// 1-based file line of each frame (empty when not from a file).
    pub row_lines: Vec<usize>,
    /// Markers by name (e.g. `"RLEK"`), x forward / y up (m).
    pub markers: BTreeMap<String, Marker2d>,
    /// Force plate under the leg, if the file has one.
    pub force_plate: Option<ForcePlate2d>,
    /// Body mass (kg), supplied by the caller.
    pub body_mass_kg: f64,
}

impl Trial2d {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when the trial has no frames.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// 1-based file line of frame `i` (0 when not from a file).
    pub fn line_of_frame(&self, i: usize) -> usize {
        self.row_lines.get(i).copied().unwrap_or(0)
    }

    /// The marker called `name`.
    ///
    /// # Errors
    /// [`GaitDataError::MissingColumn`] naming `name.PosX` style marker name.
    pub fn marker(&self, name: &str) -> Result<&Marker2d> {
        self.markers.get(name).ok_or_else(|| GaitDataError::MissingColumn {
            path: self.source.clone(),
            line: 0,
            column: name.to_owned(),
        })
    }

    /// The force plate.
    ///
    /// # Errors
    /// [`GaitDataError::MissingColumn`] when the trial has none.
    pub fn force_plate(&self) -> Result<&ForcePlate2d> {
        self.force_plate.as_ref().ok_or_else(|| GaitDataError::MissingColumn {
            path: self.source.clone(),
            line: 0,
            column: "force plate (Fx, Fy, Mz)".into(),
        })
    }

    /// Median frame interval (s).
    ///
    /// # Errors
    /// [`GaitDataError::TooFewSamples`] with fewer than two frames.
    pub fn median_step_s(&self) -> Result<f64> {
        median_step_s(&self.time_s, &self.source)
    }

    /// The frames `frames` (e.g. one stride, [`crate::events::Stride::samples`])
    /// as a trial of their own; times and file lines are kept.
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] for an empty or out-of-range range.
    pub fn slice_frames(&self, frames: std::ops::Range<usize>) -> Result<Trial2d> {
        if frames.is_empty() || frames.end > self.len() {
            return Err(GaitDataError::InvalidParameter {
                parameter: "frames.end",
                value: frames.end as f64,
                reason: format!("need a non-empty range within 0..{}", self.len()),
            });
        }
        let r = frames.clone();
        Ok(Trial2d {
            source: self.source.clone(),
            time_s: self.time_s[r.clone()].to_vec(),
            row_lines: if self.row_lines.is_empty() {
                Vec::new()
            } else {
                self.row_lines[r.clone()].to_vec()
            },
            markers: self
                .markers
                .iter()
                .map(|(k, m)| {
                    (
                        k.clone(),
                        Marker2d { x_m: m.x_m[r.clone()].to_vec(), y_m: m.y_m[r.clone()].to_vec() },
                    )
                })
                .collect(),
            force_plate: self.force_plate.as_ref().map(|f| ForcePlate2d {
                fx_n: f.fx_n[r.clone()].to_vec(),
                fy_n: f.fy_n[r.clone()].to_vec(),
                mz_nm: f.mz_nm[r.clone()].to_vec(),
            }),
            body_mass_kg: self.body_mass_kg,
        })
    }

    /// Check that the named markers (all markers when `names` is empty) and
    /// the force plate hold no NaN.
    ///
    /// # Errors
    /// [`GaitDataError::MissingSample`] at the first NaN, or
    /// [`GaitDataError::MissingColumn`] for an unknown marker.
    pub fn require_complete(&self, names: &[&str]) -> Result<()> {
        let all: Vec<&str> = self.markers.keys().map(String::as_str).collect();
        let names = if names.is_empty() { &all[..] } else { names };
        for &name in names {
            let m = self.marker(name)?;
            for (axis, v) in [("x", &m.x_m), ("y", &m.y_m)] {
                self.check_finite(&format!("{name}.{axis}"), v)?;
            }
        }
        if let Some(fp) = &self.force_plate {
            for (what, v) in [("Fx", &fp.fx_n), ("Fy", &fp.fy_n), ("Mz", &fp.mz_nm)] {
                self.check_finite(what, v)?;
            }
        }
        Ok(())
    }

    fn check_finite(&self, column: &str, v: &[f64]) -> Result<()> {
        match v.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(i) => Err(GaitDataError::MissingSample {
                path: self.source.clone(),
                line: self.line_of_frame(i),
                column: column.to_owned(),
                time_s: self.time_s[i],
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn col(name: &str, values: Vec<f64>) -> Column {
        Column { name: name.into(), unit: Unit::Metre, values }
    }

    #[test]
    fn rejects_non_increasing_time_with_line() {
        let r = TimeSeriesTable::new(
            "f.csv".into(),
            1,
            "t".into(),
            vec![0.0, 0.1, 0.1],
            vec![2, 3, 4],
            vec![col("a", vec![1.0; 3])],
        );
        assert!(matches!(r, Err(GaitDataError::NonIncreasingTime { line: 4, .. })));
    }

    #[test]
    fn rejects_duplicate_and_short_columns() {
        let r = TimeSeriesTable::new(
            "f.csv".into(),
            1,
            "t".into(),
            vec![0.0, 0.1],
            vec![],
            vec![col("a", vec![1.0; 2]), col("a", vec![2.0; 2])],
        );
        assert!(matches!(
            r,
            Err(GaitDataError::DuplicateColumn { first_field: 2, second_field: 3, .. })
        ));
        let r = TimeSeriesTable::new(
            "f.csv".into(),
            1,
            "t".into(),
            vec![0.0, 0.1],
            vec![],
            vec![col("a", vec![1.0; 3])],
        );
        assert!(matches!(r, Err(GaitDataError::LengthMismatch { expected: 2, found: 3, .. })));
    }

    #[test]
    fn converts_units_and_rejects_mismatch() {
        let mut c = col("x", vec![1000.0, 20.0]);
        c.unit = Unit::Millimetre;
        let t = TimeSeriesTable::new("f".into(), 1, "t".into(), vec![0.0, 1.0], vec![], vec![c])
            .unwrap();
        let m = t.values_in("x", &Unit::Metre).unwrap();
        assert!((m[0] - 1.0).abs() < 1e-15 && (m[1] - 0.02).abs() < 1e-15);
        assert!(matches!(t.values_in("x", &Unit::Newton), Err(GaitDataError::UnitMismatch { .. })));
        assert!(matches!(t.values("y"), Err(GaitDataError::MissingColumn { line: 1, .. })));
    }

    #[test]
    fn unit_parse_spellings() {
        assert_eq!(Unit::parse("N m"), Unit::NewtonMetre);
        assert_eq!(Unit::parse("N·m/kg"), Unit::NewtonMetrePerKg);
        assert_eq!(Unit::parse(" mm "), Unit::Millimetre);
        assert_eq!(Unit::parse("furlong"), Unit::Other("furlong".into()));
    }

    #[test]
    fn cop_from_moment_about_origin() {
        // A 700 N vertical force at x = 0.5 m, y = 0 and 30 N forward: Mz = x Fy - y Fx.
        let fp = ForcePlate2d { fx_n: vec![30.0], fy_n: vec![700.0], mz_nm: vec![0.5 * 700.0] };
        assert!((fp.cop_x_m(0.0, 20.0)[0] - 0.5).abs() < 1e-12);
        let fp =
            ForcePlate2d { fx_n: vec![30.0], fy_n: vec![700.0], mz_nm: vec![350.0 - 0.1 * 30.0] };
        assert!((fp.cop_x_m(0.1, 20.0)[0] - 0.5).abs() < 1e-12);
    }
}
