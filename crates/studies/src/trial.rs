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

use gait_data::c3d::markerset::{HeelSubstitute, HipSubstitute, MarkerSet, Role, RoleSource, Side};
use gait_data::c3d::overground::{LegOptions, PhaseSource, PlateStance, read_leg};
use gait_data::c3d::read_c3d;
use gait_data::events::{
    EventConfig, GaitEvent, GaitEventKind, GaitEvents, Stride, StrideBoundary, detect_events,
    strides,
};
use gait_data::gaps::{GapPolicy, GapReport, fill_short_gaps};
use gait_data::subject::MARKER_NAMES;
use gait_data::table::Trial2d;
use serde::{Deserialize, Serialize};

use crate::{Diagnostic, Severity, StudyError};

mod c3d;
mod strides;
mod toe_off;

pub use c3d::is_c3d;
use c3d::load_c3d;
pub use strides::{
    FIRST_STRIDES_READ, STRIDE_WINDOW_MARGIN_S, ScannedRecord, SelectedStride, SelectedStrides,
    heel_strike_strides_of_record, load_heel_strike_stride, load_stride_block, load_strides,
    scan_record,
};
pub use toe_off::{TOE_OFF_STRIDE_MARGIN_S, ToeOffStridePart, load_toe_off_stride};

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
    /// C3D only: a JSON marker map
    /// ([`gait_data::c3d::markerset::MarkerSet::from_json_file`]); `None`
    /// detects a built-in set (CSU or Plug-in Gait) from the file's names.
    #[serde(default)]
    pub marker_map: Option<PathBuf>,
    /// C3D only: the stand-in for a missing hip (trochanter) marker, used
    /// only when asked for and reported as a warning.
    #[serde(default)]
    pub hip_substitute: Option<HipSubstituteSpec>,
    /// C3D only: the stand-in for a missing heel marker, a point fixed in
    /// the ankle-toe foot line at the user's measured offsets; reported as
    /// a warning.
    #[serde(default)]
    pub heel_substitute: Option<HeelOffsets>,
    /// C3D only: the marker that stands for the trunk in the inverse
    /// dynamics (`--trunk-marker NAME`), for a file without a shoulder
    /// marker (`{S}SHO`). It sets only the trunk segment's direction, so the
    /// hip angle and hip power, not the knee's; one that is not a shoulder
    /// marker is reported as a warning.
    #[serde(default)]
    pub trunk_marker: Option<String>,
}

/// The hip substitutes a C3D trial can ask for (`--hip-substitute`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HipSubstituteSpec {
    /// The hip joint centre of Harrington et al. (2007, J. Biomech.
    /// 40:595-602) from the ASIS and PSIS (or SACR) markers.
    Harrington2007,
}

impl HipSubstituteSpec {
    /// Parses the command-line value (`harrington2007`, any case).
    pub fn parse(text: &str) -> Option<Self> {
        text.eq_ignore_ascii_case("harrington2007").then_some(Self::Harrington2007)
    }
}

/// Offsets of a heel point fixed in the ankle-toe foot line
/// (`--heel-substitute ALONG_M,UP_M`): heel = ankle + `along_m` u + `up_m` w,
/// u the unit vector from ankle to toe, w perpendicular to it toward the
/// vertical ([`gait_data::c3d::markerset::HeelSubstitute::FootFrame`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeelOffsets {
    /// Along the ankle-toe line (m; negative = behind the ankle).
    pub along_m: f64,
    /// Perpendicular to it, toward the vertical (m; negative = below).
    pub up_m: f64,
}

impl HeelOffsets {
    /// Parses the command-line value `ALONG_M,UP_M` (two finite numbers,
    /// metres).
    pub fn parse(text: &str) -> Option<Self> {
        let (a, u) = text.split_once(',')?;
        let (along_m, up_m) = (a.trim().parse::<f64>().ok()?, u.trim().parse::<f64>().ok()?);
        (along_m.is_finite() && up_m.is_finite()).then_some(Self { along_m, up_m })
    }
}

/// What `--heel-substitute` expects, for error messages.
pub const HEEL_SUBSTITUTE_FORMAT: &str = "ALONG_M,UP_M (metres, e.g. -0.07,-0.03)";

/// What the C3D route ([`gait_data::c3d::overground::read_leg`]) knows
/// about the leg beyond its [`Trial2d`]: where the foot's GRF is known, its
/// events and their source, its plate stances and the toe-off strides whose
/// GRF is known throughout, and where each marker role came from.
#[derive(Debug, Clone, PartialEq)]
pub struct C3dLeg {
    /// The marker set used (its name).
    pub marker_set: String,
    /// Per frame: is this foot's GRF known (on a clean plate stance, or in
    /// swing)? The trial's force plate is NaN where it is not.
    pub grf_known: Vec<bool>,
    /// The foot's events: plate events on the plates, the phase source off
    /// them (marker frame indices).
    pub events: GaitEvents,
    /// Where the events off the plates came from.
    pub phase_source: PhaseSource,
    /// Every plate stance of this foot; `clean` ones feed the contact fit.
    pub plate_stances: Vec<PlateStance>,
    /// Toe-off to toe-off strides with the GRF known at every frame (swing
    /// plus a clean plate stance): the Chapter V strides.
    pub known_toe_off_strides: Vec<Stride>,
    /// Source of each role (hip, knee, ankle, heel, toe): a marker, or a
    /// flagged substitute.
    pub sources: [RoleSource; 5],
}

impl TrialSpec {
    /// The bundled CSU treadmill trial, right leg,
    /// [`gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG`].
    pub fn bundled() -> Self {
        Self {
            path: None,
            body_mass_kg: gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG,
            side: Some("R".into()),
            markers: None,
            max_gap_frames: GapPolicy::default_for_markers().max_gap_samples,
            marker_map: None,
            hip_substitute: None,
            heel_substitute: None,
            trunk_marker: None,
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
                reason: format!(
                    "{} kg is not a human body mass ({lo}-{hi} kg)",
                    crate::report::short_number(self.body_mass_kg)
                ),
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
    /// For a C3D trial: what [`gait_data::c3d::overground::read_leg`] knows
    /// (events, GRF mask, plate stances, marker sources); `None` otherwise.
    pub c3d: Option<C3dLeg>,
    /// What reading the trial found worth reporting (a substitute marker, a
    /// fallback phase source): every study copies these into its report.
    pub diagnostics: Vec<Diagnostic>,
    /// For a part of the record read on its own ([`load_strides`]): where it
    /// sits in the record; `None` for the whole record ([`load`]).
    pub window: Option<RecordWindow>,
}

/// Where a trial read by [`load_strides`] sits in its record: its first
/// frame, and the record's gait events inside it, so that its strides keep
/// the record's numbers and its frames the record's indices in messages.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordWindow {
    /// The record's index of the window's first frame.
    pub first_frame: usize,
    /// Frames of the whole record.
    pub record_frames: usize,
    /// The record's events that fall inside the window (window frames),
    /// detected on the whole record's force plate.
    pub events: GaitEvents,
    /// Heel strikes of the record before the window.
    pub heel_strikes_before: usize,
    /// Toe offs of the record before the window.
    pub toe_offs_before: usize,
    /// Heel-strike strides of the whole record.
    pub record_heel_strike_strides: usize,
}

impl LoadedTrial {
    /// The record's index of frame 0 of [`LoadedTrial::trial`] (0 for the
    /// whole record).
    pub fn first_frame(&self) -> usize {
        self.window.as_ref().map_or(0, |w| w.first_frame)
    }

    /// The record's number (from 1) of the first heel-strike stride of
    /// [`gait_events`] (1 for the whole record).
    pub fn first_heel_strike_stride(&self) -> usize {
        1 + self.window.as_ref().map_or(0, |w| w.heel_strikes_before)
    }

    /// The record's number (from 1) of the first toe-off stride of
    /// [`gait_events`] (1 for the whole record).
    pub fn first_toe_off_stride(&self) -> usize {
        1 + self.window.as_ref().map_or(0, |w| w.toe_offs_before)
    }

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

    /// For a study that needs the whole record: an error for the first gap
    /// left unfilled (as [`gait_data::gaps::fill_trial_gaps`] would have
    /// failed), `Ok` when there is none.
    ///
    /// # Errors
    /// [`gait_data::error::GaitDataError::GapTooLong`] or
    /// [`gait_data::error::GaitDataError::GapAtEdge`] naming the file, line
    /// and marker.
    pub fn require_complete(&self) -> Result<(), StudyError> {
        use gait_data::error::GaitDataError;
        use gait_data::gaps::UnfilledReason;
        let Some(u) = self.gaps.unfilled.first() else { return Ok(()) };
        let g = &u.gap;
        Err(match u.reason {
            UnfilledReason::TooLong { max_samples } => GaitDataError::GapTooLong {
                path: self.trial.source.clone(),
                line: g.line,
                column: g.column.clone(),
                start_time_s: g.start_time_s,
                gap_samples: g.len,
                max_samples,
            },
            UnfilledReason::AtEdge => GaitDataError::GapAtEdge {
                path: self.trial.source.clone(),
                line: g.line,
                column: g.column.clone(),
                edge: if g.start == 0 { "start" } else { "end" },
                gap_samples: g.len,
            },
        }
        .into())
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
    if is_c3d(&path) {
        let (trial, leg, diagnostics, names) = load_c3d(spec, &path)?;
        return finish_load(spec, path, trial, Some(leg), diagnostics, names, None);
    }
    refuse_c3d_options(spec, &path)?;
    let trial = read_any_trial(&path, spec.body_mass_kg)?;
    let names = leg_marker_names(spec, &trial)?;
    finish_load(spec, path, trial, None, Vec::new(), names, None)
}

/// A leg's side label, its five leg-marker names and its trunk marker.
type LegNames = (String, [String; 5], String);

/// The C3D-only options are refused for another format.
fn refuse_c3d_options(spec: &TrialSpec, path: &Path) -> Result<(), StudyError> {
    if spec.marker_map.is_some() || spec.hip_substitute.is_some() || spec.heel_substitute.is_some()
    {
        return Err(StudyError::Option {
            option: "--marker-map/--hip-substitute/--heel-substitute/--trunk-marker",
            reason: format!("apply to C3D files only, not {}", path.display()),
        });
    }
    Ok(())
}

/// The checks and the gap filling of [`load`] on a trial read, with its
/// leg's names.
fn finish_load(
    spec: &TrialSpec,
    path: PathBuf,
    mut trial: Trial2d,
    c3d: Option<C3dLeg>,
    mut diagnostics: Vec<Diagnostic>,
    (side_label, leg_markers, trunk): LegNames,
    window: Option<RecordWindow>,
) -> Result<LoadedTrial, StudyError> {
    let trunk_marker = trial.markers.contains_key(&trunk).then_some(trunk);
    let mut fill: Vec<&str> = leg_markers.iter().map(String::as_str).collect();
    if let Some(t) = &trunk_marker {
        fill.push(t);
    }
    let policy =
        GapPolicy { max_gap_samples: spec.max_gap_frames, ..GapPolicy::default_for_markers() };
    gait_data::plausibility::check_marker_coordinates(&trial, &fill)?;
    gait_data::plausibility::check_force_plate(&trial)?;
    let gaps = fill_short_gaps(&mut trial, &fill, &policy)?;
    let first_frame = window.as_ref().map_or(0, |w| w.first_frame);
    check_plausible(&trial, &leg_markers, &fill, first_frame, &mut diagnostics)?;
    Ok(LoadedTrial {
        trial,
        path,
        side_label,
        leg_markers,
        trunk_marker,
        gaps,
        c3d,
        diagnostics,
        window,
    })
}

/// Shortest run of frames a marker may keep exactly one position before it
/// is flagged as frozen (s).
pub const FROZEN_MARKER_MIN_S: f64 = 0.2;

/// The plausibility checks of [`gait_data::plausibility`] on the
/// gap-filled trial (coordinates and plate values are checked before the
/// filling, on the values as read): sampling rate, marker speed of the used
/// markers, thigh and shank lengths (errors), and a
/// `marker_frozen` warning for each used marker that keeps one position for
/// [`FROZEN_MARKER_MIN_S`] or longer.
fn check_plausible(
    trial: &Trial2d,
    leg: &[String; 5],
    used: &[&str],
    first_frame: usize,
    diagnostics: &mut Vec<Diagnostic>,
) -> Result<(), StudyError> {
    use gait_data::plausibility as p;
    let rate = p::check_sampling_rate(trial)?;
    p::check_marker_speed(trial, used)?;
    p::check_segment_length(trial, &leg[0], &leg[1], "thigh (hip-knee marker)")?;
    p::check_segment_length(trial, &leg[1], &leg[2], "shank (knee-ankle marker)")?;
    let min_frames = ((FROZEN_MARKER_MIN_S * rate).ceil() as usize).max(5);
    for name in used {
        for run in p::frozen_runs(trial, name, min_frames) {
            let (a, b) = (run.start, run.end - 1);
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "marker_frozen",
                format!(
                    "{}: marker {name} keeps exactly one position for {} frames ({}..={}, {:.3}-{:.3} s, file lines {}-{}): a marker lost by the tracker and held, or a copied value; its joint angles there are not measured",
                    trial.source.display(),
                    run.len(),
                    first_frame + a,
                    first_frame + b,
                    trial.time_s[a],
                    trial.time_s[b],
                    trial.row_lines.get(a).copied().unwrap_or(0),
                    trial.row_lines.get(b).copied().unwrap_or(0),
                ),
            ));
        }
    }
    Ok(())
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
/// without a force plate. A C3D trial's are those of its leg
/// ([`C3dLeg::events`]: plate events on the plates, the file's events or
/// the marker kinematics off them). A part of a record ([`load_strides`])
/// has the record's events inside it ([`RecordWindow::events`]).
///
/// # Errors
/// [`gait_data::error::GaitDataError`] of [`detect_events`] (a NaN force).
pub fn gait_events(loaded: &LoadedTrial) -> Result<Option<GaitEvents>, StudyError> {
    if let Some(w) = &loaded.window {
        return Ok(Some(w.events.clone()));
    }
    if let Some(c3d) = &loaded.c3d {
        return Ok(Some(c3d.events.clone()));
    }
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
/// out, naming the stride (its number among the record's heel-strike
/// strides, from 1), its times and frames (the record's), each unfilled gap
/// inside it (marker, frames, times, file line) and why that gap was not
/// filled.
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
    let (first_number, off) = (loaded.first_heel_strike_stride(), loaded.first_frame());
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
                    off + f.start,
                    off + f.end - 1,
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
                    first_number + k,
                    stride.start.time_s,
                    stride.end.time_s,
                    off + window.start,
                    off + window.end - 1,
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
