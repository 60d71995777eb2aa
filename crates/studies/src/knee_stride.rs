//! A knee stride (time, knee angle, knee moment) from any source, and the
//! one bridge from it to the actuator's [`StrideReference`] (thesis §2.1 and
//! §3.2: the Chapter III input).
//!
//! Three sources give the same [`KneeStride`]: a user's CSV file
//! ([`read_user_csv`]), the thesis' Cleveland Clinic stride
//! ([`KneeStride::from_gait_data`] on
//! [`gait_data::readers::orthotrak::read_cc_knee_stride`]), and one stride
//! of a marker-and-force trial through its 2-D inverse dynamics
//! ([`knee_stride_from_trial`]). The last takes the stride's closed sample
//! window, its closing heel-strike sample included
//! ([`gait_data::events::Stride::samples`]), of the gap-filled trial
//! ([`crate::trial::load`]): the charge a design gains over a stride is then
//! that of one whole gait cycle, and `reproduce chapter3` and a library user
//! get the same number.
//!
//! Conventions (those of the CC stride): time in s from the first sample,
//! knee flexion angle in rad (flexion positive), knee moment in N m
//! (internal, **extensor positive**).
//!
//! # Example
//! ```
//! use studies::knee_stride::knee_stride_from_trial;
//! use studies::trial::{TrialSpec, load};
//! let loaded = load(&TrialSpec::bundled())?;
//! let (stride, excluded) = knee_stride_from_trial(&loaded, None)?;
//! assert!(excluded.is_empty());
//! let reference = stride.reference(16)?; // RK4 grid: 16 steps per data interval
//! assert_eq!(reference.steps(), 16 * (stride.time_s.len() - 1));
//! # Ok::<(), studies::StudyError>(())
//! ```

use std::path::{Path, PathBuf};

use actuator::reference::{KneeSample, StrideReference};
use gait_data::inverse_dynamics::{InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d};
use gait_data::spline::{SplineDerivatives, spline};

use crate::trial::{LoadedTrial, gait_events, segment_of, usable_strides};
use crate::{Diagnostic, StudyError};

/// Fewest samples of a stride Chapter III takes (a not-a-knot spline needs
/// 4; 20 is a third of the thesis' 60 Hz stride, so a real gait cycle has
/// many more).
pub const MIN_STRIDE_SAMPLES: usize = 20;

/// Shortest stride Chapter III takes (s): a walking gait cycle lasts about
/// 0.8-1.5 s; a shorter record is a step, a stance phase or a truncated file.
pub const MIN_STRIDE_DURATION_S: f64 = 0.4;

/// Relative tolerance of the uniform-sampling check: steps may differ from
/// the median step by 1 % (times rounded to 0.1 ms at 60 Hz differ by 0.3 %).
pub const SAMPLING_TOLERANCE: f64 = 0.01;

/// A knee stride in the CC stride's conventions (module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct KneeStride {
    /// Where it came from, for a person (file, stride, processing).
    pub source: String,
    /// Whether the thesis' printed Chapter III numbers apply (the CC stride only).
    pub comparable_with_thesis: bool,
    /// Time from the first sample (s), uniformly sampled.
    pub time_s: Vec<f64>,
    /// Knee flexion angle φ_k (rad, flexion positive).
    pub knee_angle_rad: Vec<f64>,
    /// Knee moment M_k (N m, internal, extensor positive).
    pub knee_moment_nm: Vec<f64>,
}

/// What can be wrong with a knee stride's input.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KneeStrideError {
    /// The file cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file's text cannot be read (not UTF-8, with the byte offset).
    #[error(transparent)]
    Text(#[from] gait_data::error::GaitDataError),
    /// A row has more fields than the header.
    #[error("{}:{line}: {found} fields, but the header has {expected} (a field too many, or a decimal comma?)", path.display())]
    ExtraFields {
        /// The file.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Fields of the header.
        expected: usize,
        /// Fields of the row.
        found: usize,
    },
    /// No header line.
    #[error("{}: empty file (need a header `time_s,knee_angle_rad,knee_moment_nm`)", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The header lacks a column.
    #[error("{}:{line}: no column `{column}` in the header (need time_s, knee_angle_rad, knee_moment_nm)", path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The header's line (1-based).
        line: usize,
        /// The column.
        column: &'static str,
    },
    /// A row is shorter than the header.
    #[error("{}:{line}: no field for column {column} (`{name}`)", path.display())]
    MissingField {
        /// The file.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// Its header name.
        name: &'static str,
    },
    /// A field is not a number.
    #[error("{}:{line}:{column}: `{text}` is not a number (`{name}`)", path.display())]
    NotANumber {
        /// The file.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// Its header name.
        name: &'static str,
        /// The field.
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("{}:{line}:{column}: {value} is not finite (`{name}`)", path.display())]
    NotFinite {
        /// The file.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// Its header name.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// Time does not increase by a uniform step.
    #[error("{}:{line}: time step {} s differs from the median step {median_step_s} s by more than {:.0} % (the stride must be uniformly sampled)", path.display(), crate::report::short_number(*step_s), 100.0 * SAMPLING_TOLERANCE)]
    NonUniform {
        /// The file (or the stride's source).
        path: PathBuf,
        /// Line (1-based) of the sample ending the step (0 when not from a file).
        line: usize,
        /// The step (s).
        step_s: f64,
        /// The median step (s).
        median_step_s: f64,
    },
    /// Too few samples or too short for the study.
    #[error(
        "{source_name}: stride of {samples} samples over {duration_s:.3} s is too short for Chapter III (need at least {MIN_STRIDE_SAMPLES} samples and {MIN_STRIDE_DURATION_S} s: one whole gait cycle)"
    )]
    TooShort {
        /// The stride's source.
        source_name: String,
        /// Its samples.
        samples: usize,
        /// Its duration (s).
        duration_s: f64,
    },
    /// `--stride K` names no stride of the trial.
    #[error("{}: --stride {stride}: the trial has {available} heel-strike strides (counted from 1)", path.display())]
    NoSuchStride {
        /// The trial.
        path: PathBuf,
        /// The stride asked for (1-based).
        stride: usize,
        /// Heel-strike strides in the trial.
        available: usize,
    },
    /// `--stride K` names a stride left out for a marker gap.
    #[error("--stride {stride}: {reason}")]
    StrideExcluded {
        /// The stride asked for (1-based).
        stride: usize,
        /// Why it was left out (the diagnostic's message).
        reason: String,
    },
}

impl KneeStride {
    /// A stride read by `gait-data` (the CC stride, an inverse-dynamics
    /// stride), with a description of its source.
    pub fn from_gait_data(
        stride: gait_data::readers::orthotrak::KneeStrideRecord,
        source: impl Into<String>,
        comparable_with_thesis: bool,
    ) -> Self {
        Self {
            source: source.into(),
            comparable_with_thesis,
            time_s: stride.time_s,
            knee_angle_rad: stride.knee_angle_rad,
            knee_moment_nm: stride.knee_moment_nm,
        }
    }

    /// Duration (s).
    pub fn duration_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Checks that the stride is long enough for Chapter III
    /// ([`MIN_STRIDE_SAMPLES`], [`MIN_STRIDE_DURATION_S`]).
    ///
    /// # Errors
    /// [`KneeStrideError::TooShort`].
    pub fn check_length(&self) -> Result<(), KneeStrideError> {
        let samples = self.time_s.len();
        let duration_s = self.duration_s();
        if samples < MIN_STRIDE_SAMPLES || duration_s.is_nan() || duration_s < MIN_STRIDE_DURATION_S
        {
            return Err(KneeStrideError::TooShort {
                source_name: self.source.clone(),
                samples,
                duration_s,
            });
        }
        Ok(())
    }

    /// The stride splined as thesis §2.1 (not-a-knot; the angle with two
    /// derivatives, the moment without) and sampled on the RK4 grid of
    /// `substeps` steps per data interval: the actuator's reference.
    ///
    /// # Errors
    /// [`KneeStrideError::TooShort`], the spline's
    /// [`gait_data::error::GaitDataError`], and
    /// [`actuator::ActuatorError::InvalidReference`].
    pub fn reference(&self, substeps: usize) -> Result<StrideReference, StudyError> {
        self.check_length()?;
        let angle = SplineDerivatives::fit(&self.time_s, &self.knee_angle_rad)?;
        let moment = spline(&self.time_s, &self.knee_moment_nm)?;
        let (t0, t1) = (self.time_s[0], self.time_s[self.time_s.len() - 1]);
        Ok(StrideReference::from_fn(t0, t1, self.time_s.len() - 1, substeps, |t| KneeSample {
            knee_angle_rad: angle.position.evaluate(t),
            knee_velocity_rad_per_s: angle.velocity.evaluate(t),
            knee_acceleration_rad_per_s2: angle.acceleration.evaluate(t),
            knee_moment_nm: moment.evaluate(t),
        })?)
    }
}

/// Reads a user's knee stride: a comma-separated file whose header names
/// the columns `time_s`, `knee_angle_rad` (flexion positive) and
/// `knee_moment_nm` (internal, extensor positive), in any order among
/// others; one sample per line, uniformly sampled. The text is read as
/// every `gait-data` reader reads it ([`gait_data::readers::read_text`]):
/// UTF-8 (an invalid byte is an error with its offset), a byte-order mark
/// dropped, LF, CRLF or lone-CR line ends; blank lines are skipped.
///
/// # Errors
/// [`KneeStrideError`] naming the file, line and column: unreadable,
/// empty, a missing column or field, a field that is not a number or not
/// finite, non-uniform or non-increasing time, or a stride too short
/// ([`KneeStrideError::TooShort`]).
///
/// # Example
/// ```
/// # let dir = std::env::temp_dir().join(format!("knee-csv-doc-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir)?;
/// let path = dir.join("stride.csv");
/// std::fs::write(&path, "time_s,knee_angle_rad,knee_moment_nm\r\n0.0,0.1,nan\r\n")?;
/// let err = studies::knee_stride::read_user_csv(&path).unwrap_err();
/// assert!(err.to_string().contains("stride.csv:2:3"), "{err}");
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn read_user_csv(path: &Path) -> Result<KneeStride, KneeStrideError> {
    let text = gait_data::readers::read_text(path).map_err(|e| match e {
        gait_data::error::GaitDataError::Io { path, source } => {
            KneeStrideError::Io { path, source }
        }
        other => KneeStrideError::Text(other),
    })?;
    let mut lines = gait_data::readers::numbered_lines(&text).filter(|(_, l)| !l.trim().is_empty());
    let (header_line, header) =
        lines.next().ok_or_else(|| KneeStrideError::Empty { path: path.to_owned() })?;
    let names: Vec<&str> = header.split(',').map(|h| h.trim().trim_matches('"')).collect();
    const COLUMNS: [&str; 3] = ["time_s", "knee_angle_rad", "knee_moment_nm"];
    let mut index = [0_usize; 3];
    for (slot, column) in index.iter_mut().zip(COLUMNS) {
        *slot = names.iter().position(|h| *h == column).ok_or(KneeStrideError::MissingColumn {
            path: path.to_owned(),
            line: header_line,
            column,
        })?;
    }
    let mut values: [Vec<f64>; 3] = Default::default();
    let mut lines_of_rows = Vec::new();
    for (line, row) in lines {
        let mut fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() == names.len() + 1 && fields.last().is_some_and(|f| f.is_empty()) {
            fields.pop();
        }
        if fields.len() > names.len() {
            return Err(KneeStrideError::ExtraFields {
                path: path.to_owned(),
                line,
                expected: names.len(),
                found: fields.len(),
            });
        }
        for ((&i, name), out) in index.iter().zip(COLUMNS).zip(values.iter_mut()) {
            let column = i + 1;
            let raw = fields.get(i).ok_or(KneeStrideError::MissingField {
                path: path.to_owned(),
                line,
                column,
                name,
            })?;
            let v: f64 = raw.parse().map_err(|_| KneeStrideError::NotANumber {
                path: path.to_owned(),
                line,
                column,
                name,
                text: (*raw).to_owned(),
            })?;
            if !v.is_finite() {
                return Err(KneeStrideError::NotFinite {
                    path: path.to_owned(),
                    line,
                    column,
                    name,
                    value: v,
                });
            }
            out.push(v);
        }
        lines_of_rows.push(line);
    }
    let [time_s, knee_angle_rad, knee_moment_nm] = values;
    let stride = KneeStride {
        source: format!("user CSV {}", path.display()),
        comparable_with_thesis: false,
        time_s,
        knee_angle_rad,
        knee_moment_nm,
    };
    check_uniform(path, &stride.time_s, &lines_of_rows)?;
    stride.check_length()?;
    Ok(stride)
}

/// Time strictly increasing with steps within [`SAMPLING_TOLERANCE`] of
/// the median step; `lines` gives each sample's file line (empty: none).
fn check_uniform(path: &Path, time_s: &[f64], lines: &[usize]) -> Result<(), KneeStrideError> {
    if time_s.len() < 2 {
        return Ok(());
    }
    let mut steps: Vec<f64> = time_s.windows(2).map(|w| w[1] - w[0]).collect();
    let raw = steps.clone();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    for (k, &step) in raw.iter().enumerate() {
        if !(median > 0.0 && (step - median).abs() <= SAMPLING_TOLERANCE * median) {
            return Err(KneeStrideError::NonUniform {
                path: path.to_owned(),
                line: lines.get(k + 1).copied().unwrap_or(0),
                step_s: step,
                median_step_s: median,
            });
        }
    }
    Ok(())
}

/// The knee stride `stride` (or the first usable one) of the trial of
/// `spec`, on a trial of any length: only the record around it is read
/// ([`crate::trial::load_heel_strike_stride`]), then
/// [`knee_stride_from_trial`] on that part. Without `stride`, when none of
/// the first [`crate::trial::FIRST_STRIDES_READ`] strides is usable, the
/// whole record is read and its first usable stride taken. A record no
/// longer than the part is read whole, so the stride is then that of
/// [`knee_stride_from_trial`] on [`crate::trial::load`]`(spec)`.
///
/// # Errors
/// As [`crate::trial::load_heel_strike_stride`] and [`knee_stride_from_trial`].
pub fn knee_stride_of_trial(
    spec: &crate::trial::TrialSpec,
    stride: Option<usize>,
) -> Result<(KneeStride, Vec<Diagnostic>), StudyError> {
    let part = crate::trial::load_heel_strike_stride(spec, stride)?;
    match knee_stride_from_trial(&part, stride) {
        Err(StudyError::NoCompleteStride { .. }) if stride.is_none() && part.window.is_some() => {
            knee_stride_from_trial(&crate::trial::load(spec)?, None)
        }
        other => other,
    }
}

/// The knee stride of one heel-strike stride of a trial, by its 2-D inverse
/// dynamics (`leg2d`'s model, [`LEG2D_CUTOFF_HZ`] low-pass, the trial's body
/// mass): the stride's closed sample window
/// ([`gait_data::events::Stride::samples`], the closing heel strike's sample
/// included) of the gap-filled trial, time from its first sample, moment
/// extensor positive. `stride` counts the trial's heel-strike strides from
/// 1 (the record's numbers for a part of a record,
/// [`crate::trial::load_strides`]); `None` takes the first one free of
/// unfilled marker gaps. The inverse dynamics runs on the complete segment
/// holding the stride ([`crate::trial::segment_of`]), the whole trial (or
/// part) when no gap was left.
///
/// Returns the stride and the diagnostics of the strides left out for a gap.
///
/// # Errors
/// [`StudyError::Trial`] (no force plate, no trunk marker),
/// [`StudyError::NoCompleteStride`], [`KneeStrideError::NoSuchStride`],
/// [`KneeStrideError::StrideExcluded`], [`KneeStrideError::TooShort`], and
/// the inverse dynamics' [`gait_data::error::GaitDataError`].
pub fn knee_stride_from_trial(
    loaded: &LoadedTrial,
    stride: Option<usize>,
) -> Result<(KneeStride, Vec<Diagnostic>), StudyError> {
    let trial_error = |reason: String| StudyError::Trial { path: loaded.path.clone(), reason };
    let events = gait_events(loaded)?.ok_or_else(|| {
        trial_error("no force plate: the knee moment needs the ground reaction force".into())
    })?;
    let trunk = loaded.trunk_marker.as_deref().ok_or_else(|| {
        trial_error(
            "no trunk marker: the inverse dynamics needs one (name it as the sixth of --markers)"
                .into(),
        )
    })?;
    let all = gait_data::events::strides(&events, gait_data::events::StrideBoundary::HeelStrike);
    let (kept, excluded) = usable_strides(loaded, &events);
    // A part of a record numbers its strides as the record does.
    let first = loaded.first_heel_strike_stride();
    let (number, chosen) = match stride {
        Some(k) => {
            let s = *k.checked_sub(first).and_then(|i| all.get(i)).ok_or(
                KneeStrideError::NoSuchStride {
                    path: loaded.path.clone(),
                    stride: k,
                    available: loaded
                        .window
                        .as_ref()
                        .map_or(all.len(), |w| w.record_heel_strike_strides),
                },
            )?;
            if !kept.contains(&s) {
                let reason = excluded
                    .iter()
                    .find(|d| d.message.contains(&format!("stride {k} (")))
                    .map_or_else(|| "left out for a marker gap".to_owned(), |d| d.message.clone());
                return Err(KneeStrideError::StrideExcluded { stride: k, reason }.into());
            }
            (k, s)
        }
        None => {
            let s = *kept.first().ok_or_else(|| StudyError::NoCompleteStride {
                path: loaded.path.clone(),
                strides: all.len(),
                reasons: excluded.iter().map(|d| d.message.clone()).collect(),
            })?;
            (all.iter().position(|a| *a == s).map_or(first, |i| i + first), s)
        }
    };
    let segment = segment_of(loaded, &chosen)
        .ok_or_else(|| trial_error("the stride lies in no complete segment".into()))?;
    let whole = segment.start == 0 && segment.end == loaded.trial.len();
    let part;
    let trial = if whole {
        &loaded.trial
    } else {
        part = loaded.trial.slice_frames(segment.clone())?;
        &part
    };
    let [gtro, lek, lm, hee, mt5] = loaded.leg_markers.each_ref().map(String::as_str);
    let config = InverseDynamicsConfig::leg2d(LEG2D_CUTOFF_HZ, [trunk, gtro, lek, lm, hee, mt5]);
    let id = inverse_dynamics_2d(trial, &config)?;
    let window = chosen.samples();
    let frames = window.start - segment.start..window.end - segment.start;
    let knee = id.knee_stride(frames, loaded.trial.body_mass_kg, &loaded.trial.source)?;
    let bundled = loaded.path == gait_data::data_dirs::bundled_csu_trial()
        || loaded.path.canonicalize().ok()
            == gait_data::data_dirs::bundled_csu_trial().canonicalize().ok();
    let which = if number == 1 {
        "first heel-strike stride".to_owned()
    } else {
        format!("heel-strike stride {number}")
    };
    let description = format!(
        "{} {} ({which}, {:.3} s; knee moment from 2-D inverse dynamics at {LEG2D_CUTOFF_HZ} Hz, {} kg). NOT the thesis' stride: the thesis' numbers are not comparable",
        if bundled { "bundled CSU trial" } else { "trial" },
        loaded.path.display(),
        chosen.duration_s(),
        loaded.trial.body_mass_kg,
    );
    let knee = KneeStride::from_gait_data(knee, description, false);
    check_uniform(&loaded.trial.source, &knee.time_s, &[])?;
    knee.check_length()?;
    // The trial's own findings (substituted markers) come first.
    let mut diagnostics = loaded.diagnostics.clone();
    diagnostics.extend(excluded);
    Ok((knee, diagnostics))
}
