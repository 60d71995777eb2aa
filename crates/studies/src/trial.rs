//! The user's trial as every study takes it: which file (or the bundled
//! trial), the subject's body mass, which leg, and the names of its five
//! leg markers; read by any `gait-data` reader and gap-filled once.
//!
//! # The gap rule
//! [`load`] fills every gap of the leg's markers (and the trunk marker) of
//! at most [`TrialSpec::max_gap_frames`] frames by a not-a-knot spline
//! ([`gait_data::gaps::fill_short_gaps`]). A longer gap, or one at the
//! start or end of the record, is left missing (NaN) and listed in
//! [`LoadedTrial::gaps`]`.unfilled`: it does not stop the trial. The
//! strides (heel strike to heel strike, from the force plate) that hold an
//! unfilled frame are left out by [`usable_strides`], each with a
//! [`Diagnostic`] naming the stride, the marker, the frames and times and
//! the reason; the others are processed. Only a trial with no complete
//! stride left is an error ([`StudyError::NoCompleteStride`]).
//! [`complete_segments`] gives the frame ranges free of unfilled gaps, on
//! which IK and inverse dynamics run.
//!
//! ```
//! use studies::trial::{TrialSpec, load};
//! let loaded = load(&TrialSpec::bundled())?;
//! assert_eq!(loaded.leg_markers[0], "RGTRO");
//! # Ok::<(), studies::StudyError>(())
//! ```

use std::ops::Range;
use std::path::{Path, PathBuf};

use gait_data::events::{EventConfig, GaitEvents, Stride, StrideBoundary, detect_events, strides};
use gait_data::gaps::{GapPolicy, GapReport, fill_short_gaps};
use gait_data::subject::MARKER_NAMES;
use gait_data::table::Trial2d;
use serde::{Deserialize, Serialize};

use crate::{Diagnostic, Severity, StudyError};

/// Body mass of the bundled CSU trial's subject (kg), from its test script.
pub const BUNDLED_BODY_MASS_KG: f64 = 67.2;

/// Body masses a study accepts (kg): a human subject.
pub const BODY_MASS_RANGE_KG: (f64, f64) = (20.0, 300.0);

/// Winter's Table A.1 names of the five leg markers and the trunk marker.
const WINTER_NAMES: [&str; 6] = ["gtro_hip", "lek_knee", "lm_ankle", "heel", "mt5", "ribcage"];

/// Which trial a study runs on and how to read it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialSpec {
    /// The trial file; `None` is the bundled CSU trial.
    pub path: Option<PathBuf>,
    /// The subject's body mass (kg).
    pub body_mass_kg: f64,
    /// Side prefix of the leg's markers (`"R"`, `"L"`); `None` detects it.
    pub side: Option<String>,
    /// The trial's own names of the five leg markers in model order
    /// (greater trochanter, lateral knee, lateral malleolus, heel, fifth
    /// metatarsal), with an optional sixth trunk marker; overrides `side`.
    pub markers: Option<Vec<String>>,
    /// Longest marker gap that is filled (frames); a longer one leaves the
    /// strides it touches out (see the module docs, "The gap rule").
    pub max_gap_frames: usize,
}

impl TrialSpec {
    /// The bundled CSU treadmill trial, right leg, 67.2 kg.
    pub fn bundled() -> Self {
        Self {
            path: None,
            body_mass_kg: BUNDLED_BODY_MASS_KG,
            side: Some("R".into()),
            markers: None,
            max_gap_frames: GapPolicy::default_for_markers().max_gap_samples,
        }
    }

    /// A trial file with the subject's body mass; side detected.
    pub fn file(path: impl Into<PathBuf>, body_mass_kg: f64) -> Self {
        Self { path: Some(path.into()), side: None, body_mass_kg, ..Self::bundled() }
    }

    /// The file this spec reads.
    pub fn resolved_path(&self) -> PathBuf {
        self.path.clone().unwrap_or_else(gait_data::data_dirs::bundled_csu_trial)
    }

    /// Checks the values a user gives.
    ///
    /// # Errors
    /// [`StudyError::Option`] naming the option out of range.
    pub fn validate(&self) -> Result<(), StudyError> {
        let (lo, hi) = BODY_MASS_RANGE_KG;
        if !(self.body_mass_kg.is_finite() && (lo..=hi).contains(&self.body_mass_kg)) {
            return Err(StudyError::Option {
                option: "--mass",
                reason: format!("{} kg is not a human body mass ({lo}-{hi} kg)", self.body_mass_kg),
            });
        }
        if let Some(side) = &self.side
            && !matches!(side.as_str(), "R" | "L" | "")
        {
            return Err(StudyError::Option {
                option: "--side",
                reason: format!("`{side}` is not R or L"),
            });
        }
        if let Some(m) = &self.markers
            && !(m.len() == 5 || m.len() == 6)
        {
            return Err(StudyError::Option {
                option: "--markers",
                reason: format!(
                    "needs 5 or 6 names (hip, knee, ankle, heel, toe[, trunk]), got {}",
                    m.len()
                ),
            });
        }
        Ok(())
    }
}

/// A trial read and gap-filled, with the names of its leg's markers. Frames
/// of a gap left unfilled (`gaps.unfilled`) are NaN.
#[derive(Debug, Clone)]
pub struct LoadedTrial {
    /// The trial, SI units, gaps of the leg's markers filled.
    pub trial: Trial2d,
    /// Where it came from.
    pub path: PathBuf,
    /// `"R"`, `"L"`, `"named"` (markers given) or `"Winter"`.
    pub side_label: String,
    /// The trial's names of the five leg markers in model order.
    pub leg_markers: [String; 5],
    /// The trunk marker's name, when the trial has one.
    pub trunk_marker: Option<String>,
    /// What the gap filling did, with the gaps it left missing.
    pub gaps: GapReport,
}

impl LoadedTrial {
    /// The leg's five marker names and the trunk marker's, when present:
    /// the markers whose gaps were filled and whose unfilled gaps count.
    pub fn used_markers(&self) -> Vec<&str> {
        let mut m: Vec<&str> = self.leg_markers.iter().map(String::as_str).collect();
        if let Some(t) = &self.trunk_marker {
            m.push(t);
        }
        m
    }

    /// Whether every frame of every used marker is present.
    pub fn is_complete(&self) -> bool {
        self.gaps.unfilled.is_empty()
    }
}

/// Reads a trial in any supported format: Winter's Table A.1 CSV (with the
/// A.5 forces beside it) by file name, otherwise
/// [`gait_data::readers::read_trial2d`].
///
/// # Errors
/// The reader's [`gait_data::error::GaitDataError`].
pub fn read_any_trial(path: &Path, body_mass_kg: f64) -> Result<Trial2d, StudyError> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name.starts_with("winter_A1") {
        let a5 = path.with_file_name("winter_A5_reaction_forces_moments.csv");
        let mut trial = gait_data::readers::winter::read_winter_trial(path, &a5)?;
        trial.body_mass_kg = body_mass_kg;
        return Ok(trial);
    }
    Ok(gait_data::readers::read_trial2d(path, body_mass_kg)?)
}

/// Reads the trial of `spec`, finds its leg's markers and fills their gaps
/// up to `spec.max_gap_frames`; longer gaps stay missing (the module docs,
/// "The gap rule").
///
/// # Errors
/// [`StudyError::Option`] for values out of range, the reader's errors, and
/// [`StudyError::Trial`] when no side has the five leg markers.
pub fn load(spec: &TrialSpec) -> Result<LoadedTrial, StudyError> {
    spec.validate()?;
    let path = spec.resolved_path();
    let mut trial = read_any_trial(&path, spec.body_mass_kg)?;
    let (side_label, leg_markers, trunk) = leg_marker_names(spec, &trial)?;
    let trunk_marker = trial.markers.contains_key(&trunk).then_some(trunk);
    let mut fill: Vec<&str> = leg_markers.iter().map(String::as_str).collect();
    if let Some(t) = &trunk_marker {
        fill.push(t);
    }
    let policy =
        GapPolicy { max_gap_samples: spec.max_gap_frames, ..GapPolicy::default_for_markers() };
    let gaps = fill_short_gaps(&mut trial, &fill, &policy)?;
    Ok(LoadedTrial { trial, path, side_label, leg_markers, trunk_marker, gaps })
}

/// `(label, five leg-marker names, trunk name)` for the trial.
fn leg_marker_names(
    spec: &TrialSpec,
    trial: &Trial2d,
) -> Result<(String, [String; 5], String), StudyError> {
    if let Some(m) = &spec.markers {
        let names: [String; 5] = std::array::from_fn(|i| m[i].clone());
        for n in &names {
            if !trial.markers.contains_key(n) {
                return Err(StudyError::Trial {
                    path: trial.source.clone(),
                    reason: format!("no marker `{n}` (named with --markers)"),
                });
            }
        }
        return Ok(("named".into(), names, m.get(5).cloned().unwrap_or_default()));
    }
    let has = |n: &str| trial.markers.contains_key(n);
    let sides: Vec<String> = match &spec.side {
        Some(s) => vec![s.clone()],
        None => vec!["R".into(), "L".into(), String::new()],
    };
    for s in &sides {
        if MARKER_NAMES.iter().all(|m| has(&format!("{s}{m}"))) {
            return Ok((s.clone(), MARKER_NAMES.map(|m| format!("{s}{m}")), format!("{s}SHO")));
        }
    }
    if spec.side.is_none() && WINTER_NAMES[..5].iter().all(|m| has(m)) {
        return Ok((
            "Winter".into(),
            std::array::from_fn(|i| WINTER_NAMES[i].to_owned()),
            WINTER_NAMES[5].into(),
        ));
    }
    Err(StudyError::Trial {
        path: trial.source.clone(),
        reason: format!(
            "no side ({}) has all of the leg markers {MARKER_NAMES:?}; name them with --markers",
            sides.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", ")
        ),
    })
}

/// Gait events of the trial from its force plate's vertical force (50 N
/// threshold, ±20 N hysteresis: [`EventConfig::default_50n`]); `None`
/// without a force plate.
///
/// # Errors
/// [`gait_data::error::GaitDataError`] of [`detect_events`] (a NaN force).
pub fn gait_events(loaded: &LoadedTrial) -> Result<Option<GaitEvents>, StudyError> {
    let Some(fp) = &loaded.trial.force_plate else { return Ok(None) };
    Ok(Some(detect_events(
        &loaded.trial.source,
        &loaded.trial.time_s,
        &fp.fy_n,
        &EventConfig::default_50n(),
    )?))
}

/// The heel-strike strides of `events` that hold no unfilled marker frame
/// (their closed windows, [`Stride::samples`]), and one
/// [`Severity::Excluded`] diagnostic (`stride_excluded_gap`) per stride left
/// out, naming the stride (1-based, in the order of all heel-strike
/// strides), its times and frames, each unfilled gap inside it (marker,
/// frames, times, file line) and why that gap was not filled.
///
/// # Example
/// ```
/// use studies::trial::{TrialSpec, gait_events, load, usable_strides};
/// let loaded = load(&TrialSpec::bundled())?;
/// let events = gait_events(&loaded)?.expect("the bundled trial has a force plate");
/// let (strides, diagnostics) = usable_strides(&loaded, &events);
/// assert_eq!((strides.len(), diagnostics.len()), (2, 0));
/// # Ok::<(), studies::StudyError>(())
/// ```
pub fn usable_strides(loaded: &LoadedTrial, events: &GaitEvents) -> (Vec<Stride>, Vec<Diagnostic>) {
    let mut kept = Vec::new();
    let mut diagnostics = Vec::new();
    let t = &loaded.trial.time_s;
    for (k, stride) in strides(events, StrideBoundary::HeelStrike).into_iter().enumerate() {
        let window = stride.samples();
        let inside: Vec<String> = loaded
            .gaps
            .unfilled
            .iter()
            .filter(|u| u.frames().start < window.end && window.start < u.frames().end)
            .map(|u| {
                let f = u.frames();
                format!(
                    "marker {} missing for {} frames ({}..={}, {:.3}-{:.3} s, file line {}): {}",
                    u.gap.column,
                    u.gap.len,
                    f.start,
                    f.end - 1,
                    t[f.start],
                    t[f.end - 1],
                    u.gap.line,
                    u.reason
                )
            })
            .collect();
        if inside.is_empty() {
            kept.push(stride);
        } else {
            diagnostics.push(Diagnostic::new(
                Severity::Excluded,
                "stride_excluded_gap",
                format!(
                    "{}: heel-strike stride {} ({:.3}-{:.3} s, frames {}..={}) left out: {}",
                    loaded.path.display(),
                    k + 1,
                    stride.start.time_s,
                    stride.end.time_s,
                    window.start,
                    window.end - 1,
                    inside.join("; ")
                ),
            ));
        }
    }
    (kept, diagnostics)
}

/// [`usable_strides`], and an error when none is left.
///
/// # Errors
/// [`StudyError::NoCompleteStride`] naming the trial, how many strides it
/// has and why each was left out.
pub fn require_usable_strides(
    loaded: &LoadedTrial,
    events: &GaitEvents,
) -> Result<(Vec<Stride>, Vec<Diagnostic>), StudyError> {
    let (kept, diagnostics) = usable_strides(loaded, events);
    if kept.is_empty() {
        return Err(StudyError::NoCompleteStride {
            path: loaded.path.clone(),
            strides: diagnostics.len(),
            reasons: diagnostics.iter().map(|d| d.message.clone()).collect(),
        });
    }
    Ok((kept, diagnostics))
}

/// The maximal frame ranges in which every used marker
/// ([`LoadedTrial::used_markers`]) is present: the whole trial when no gap
/// was left unfilled.
pub fn complete_segments(loaded: &LoadedTrial) -> Vec<Range<usize>> {
    let n = loaded.trial.len();
    let mut missing = vec![false; n];
    for u in &loaded.gaps.unfilled {
        for k in u.frames() {
            missing[k] = true;
        }
    }
    let mut out = Vec::new();
    let mut k = 0;
    while k < n {
        if missing[k] {
            k += 1;
            continue;
        }
        let start = k;
        while k < n && !missing[k] {
            k += 1;
        }
        out.push(start..k);
    }
    out
}

/// The complete segment ([`complete_segments`]) holding the closed window
/// of `stride`, if one does.
pub fn segment_of(loaded: &LoadedTrial, stride: &Stride) -> Option<Range<usize>> {
    let w = stride.samples();
    complete_segments(loaded).into_iter().find(|s| s.start <= w.start && w.end <= s.end)
}
