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

/// Time read on each side of a stride selected by [`load_strides`] (s), at
/// least one stride's length: the record around a stride that its
/// processing sees. The 6 Hz inverse-dynamics filter of the knee stride
/// forgets the part's edges within it (a second-order Butterworth, run
/// forward and back, decays as exp(-26 t/s)), the contact fit's 0.3 s
/// filter lead-in and the next toe off of a toe-off stride lie inside it,
/// and the not-a-knot spline that fills a short gap sees the same
/// neighbours. What still depends on the frames read: the segments'
/// inertias of the inverse dynamics (from their mean length, `leg2d`'s
/// model) and the subject dimensions of the IK (medians over the frames).
pub const STRIDE_WINDOW_MARGIN_S: f64 = 2.0;

/// The heel-strike strides a study asked for ([`load_strides`]), each in
/// the part of the record read around it.
#[derive(Debug, Clone)]
pub struct SelectedStrides {
    /// The parts of the record read: each selected stride with
    /// [`STRIDE_WINDOW_MARGIN_S`] on each side, overlapping parts merged;
    /// each read, checked and gap-filled as [`load`] does the whole record,
    /// with [`LoadedTrial::window`] set.
    pub windows: Vec<LoadedTrial>,
    /// The selected strides, in the record's order.
    pub strides: Vec<SelectedStride>,
    /// The record's gait events (record frames), from its whole force plate.
    pub events: GaitEvents,
    /// Frames of the whole record.
    pub record_frames: usize,
}

/// One stride of [`SelectedStrides`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelectedStride {
    /// Its number among the record's heel-strike strides (from 1).
    pub number: usize,
    /// Index of its part in [`SelectedStrides::windows`].
    pub window: usize,
    /// The stride at the frames of its part.
    pub stride: Stride,
    /// The stride at the record's frames.
    pub record_stride: Stride,
}

/// `e` moved by `-by` frames.
fn shift_event(e: GaitEvent, by: usize) -> GaitEvent {
    GaitEvent { index: e.index - by, ..e }
}

/// `s` moved by `-by` frames.
fn shift_stride(s: Stride, by: usize) -> Stride {
    Stride {
        start: shift_event(s.start, by),
        end: shift_event(s.end, by),
        inner: s.inner.map(|e| shift_event(e, by)),
    }
}

/// Reads only the heel-strike strides `numbers` (from 1, the record's
/// numbering) of the trial of `spec`, each with [`STRIDE_WINDOW_MARGIN_S`]
/// of record on each side, so that a trial of any length costs what its
/// selected strides cost. A CSU or `.trc` file is first read without its
/// markers ([`gait_data::readers::scan_trial2d`]: every row checked; the
/// sampling rate and the force plate of the whole record checked, its
/// events detected on the whole plate, [`gait_events`]), then only the
/// selected parts' rows are read
/// ([`gait_data::readers::read_trial2d_windows`]) and each part goes
/// through the checks and the gap filling of [`load`] (the marker checks
/// and warnings, then, cover the parts read). A C3D file or Winter's
/// Appendix A trial is read whole.
///
/// # Errors
/// The reader's and [`load`]'s errors; [`StudyError::Option`] naming
/// `--strides` for an empty selection, a trial without force plate, a
/// stride number the record does not have, or a stride left out for a
/// marker gap (with the reason).
///
/// # Example
/// ```
/// use studies::trial::{TrialSpec, load_strides};
/// let selected = load_strides(&TrialSpec::bundled(), &[2])?;
/// let s = &selected.strides[0];
/// assert_eq!(s.number, 2);
/// let part = &selected.windows[s.window];
/// assert_eq!(part.first_frame() + s.stride.start.index, s.record_stride.start.index);
/// # Ok::<(), studies::StudyError>(())
/// ```
pub fn load_strides(spec: &TrialSpec, numbers: &[usize]) -> Result<SelectedStrides, StudyError> {
    spec.validate()?;
    let bad = |reason: String| StudyError::Option { option: "--strides", reason };
    if numbers.is_empty() {
        return Err(bad("names no stride".into()));
    }
    let no_plate = || bad("the trial has no force plate, so no strides to select".into());
    let mut numbers = numbers.to_vec();
    numbers.sort_unstable();
    numbers.dedup();
    let path = spec.resolved_path();
    let winter =
        path.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("winter_A1"));
    let record = if is_c3d(&path) || winter {
        None
    } else {
        refuse_c3d_options(spec, &path)?;
        gait_data::readers::scan_trial2d(&path, spec.body_mass_kg)?
    };
    let Some(record) = record else {
        // Read whole: one part, the record.
        let mut loaded = load(spec)?;
        let events = gait_events(&loaded)?.ok_or_else(no_plate)?;
        let n = loaded.trial.len();
        let windows = [Range { start: 0, end: n }];
        check_numbers(&events, &numbers, &bad)?;
        loaded.window = Some(record_window(&events, 0..n, n));
        return select(vec![loaded], &windows, events, n, &numbers, &bad);
    };
    gait_data::plausibility::check_sampling_rate(&record)?;
    gait_data::plausibility::check_force_plate(&record)?;
    let fp = record.force_plate.as_ref().ok_or_else(no_plate)?;
    let events = detect_events(&path, &record.time_s, &fp.fy_n, &EventConfig::default_50n())?;
    let all = check_numbers(&events, &numbers, &bad)?;
    let n = record.len();
    let rate = 1.0 / record.median_step_s()?;
    let margin = ((STRIDE_WINDOW_MARGIN_S * rate).ceil() as usize).max(spec.max_gap_frames + 1);
    let mut windows: Vec<Range<usize>> = Vec::new();
    for &k in &numbers {
        let w = all[k - 1].samples();
        let m = margin.max(w.len());
        let part = w.start.saturating_sub(m)..(w.end + m).min(n);
        match windows.last_mut() {
            Some(last) if part.start <= last.end => last.end = last.end.max(part.end),
            _ => windows.push(part),
        }
    }
    let trials = gait_data::readers::read_trial2d_windows(&path, spec.body_mass_kg, &windows)?;
    let mut parts = Vec::with_capacity(trials.len());
    for (w, trial) in windows.iter().zip(trials) {
        if trial.time_s[..] != record.time_s[w.clone()] {
            return Err(StudyError::Trial {
                path: path.clone(),
                reason: format!(
                    "frames {}..{} read a second time differ from the first reading: the file changed while it was read",
                    w.start, w.end
                ),
            });
        }
        let names = leg_marker_names(spec, &trial)?;
        let window = record_window(&events, w.clone(), n);
        parts.push(finish_load(spec, path.clone(), trial, None, Vec::new(), names, Some(window))?);
    }
    select(parts, &windows, events, n, &numbers, &bad)
}

/// The record's heel-strike strides, with every number of `numbers` one of
/// them.
fn check_numbers(
    events: &GaitEvents,
    numbers: &[usize],
    bad: &dyn Fn(String) -> StudyError,
) -> Result<Vec<Stride>, StudyError> {
    let all = strides(events, StrideBoundary::HeelStrike);
    if let Some(k) = numbers.iter().find(|&&k| k == 0 || k > all.len()) {
        return Err(bad(format!(
            "stride {k}: the trial has {} heel-strike strides (counted from 1)",
            all.len()
        )));
    }
    Ok(all)
}

/// Where the frames `w` sit in a record of `n` frames with `events`.
fn record_window(events: &GaitEvents, w: Range<usize>, n: usize) -> RecordWindow {
    let before = |kind: GaitEventKind| {
        events.events.iter().filter(|e| e.kind == kind && e.index < w.start).count()
    };
    RecordWindow {
        first_frame: w.start,
        record_frames: n,
        events: GaitEvents {
            events: events
                .events
                .iter()
                .filter(|e| w.contains(&e.index))
                .map(|e| shift_event(*e, w.start))
                .collect(),
        },
        heel_strikes_before: before(GaitEventKind::HeelStrike),
        toe_offs_before: before(GaitEventKind::ToeOff),
        record_heel_strike_strides: strides(events, StrideBoundary::HeelStrike).len(),
    }
}

/// The selected strides in their parts, each kept by [`usable_strides`]
/// (or the `--strides` error naming why it was left out).
fn select(
    parts: Vec<LoadedTrial>,
    windows: &[Range<usize>],
    events: GaitEvents,
    record_frames: usize,
    numbers: &[usize],
    bad: &dyn Fn(String) -> StudyError,
) -> Result<SelectedStrides, StudyError> {
    let all = strides(&events, StrideBoundary::HeelStrike);
    let mut chosen = Vec::with_capacity(numbers.len());
    for &k in numbers {
        let record_stride = all[k - 1];
        let window = windows
            .iter()
            .position(|w| w.start <= record_stride.start.index && record_stride.end.index < w.end)
            .ok_or_else(|| bad(format!("stride {k}: in no part of the record read")))?;
        let part = &parts[window];
        let stride = shift_stride(record_stride, windows[window].start);
        let part_events =
            gait_events(part)?.ok_or_else(|| bad(format!("stride {k}: no events")))?;
        let (kept, excluded) = usable_strides(part, &part_events);
        if !kept.contains(&stride) {
            let why = excluded
                .iter()
                .find(|d| d.message.contains(&format!("stride {k} (")))
                .map_or_else(|| "left out for a marker gap".to_owned(), |d| d.message.clone());
            return Err(bad(format!("stride {k}: {why}")));
        }
        chosen.push(SelectedStride { number: k, window, stride, record_stride });
    }
    Ok(SelectedStrides { windows: parts, strides: chosen, events, record_frames })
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

/// Whether `path` names a C3D file (extension `.c3d`, any case).
pub fn is_c3d(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
}

/// Trunk markers tried for a C3D trial, `{S}` the side letter: the shoulder
/// (acromion) marker that `leg2d.m`'s trunk segment runs to.
const C3D_TRUNK_NAMES: [&str; 3] = ["{S}SHO", "{S}.SHO", "{S}SHOULDER"];

type LegNames = (String, [String; 5], String);

/// The C3D route: the marker set (map file, `--markers`, or detected), the
/// substitutes asked for, [`read_leg`] on the side (given, or the first of
/// right and left whose roles resolve), the trunk marker projected beside
/// the five roles, and the diagnostics of the substitutes used.
fn load_c3d(
    spec: &TrialSpec,
    path: &Path,
) -> Result<(Trial2d, C3dLeg, Vec<Diagnostic>, LegNames), StudyError> {
    let c3d = read_c3d(path)?;
    let mut set = if let Some(map) = &spec.marker_map {
        MarkerSet::from_json_file(map)?
    } else if let Some(m) = &spec.markers {
        MarkerSet {
            name: "--markers".into(),
            names: std::array::from_fn(|i| vec![m[i].clone()]),
            hip_substitute: None,
            heel_substitute: None,
        }
    } else {
        MarkerSet::detect(&c3d).ok_or_else(|| StudyError::Trial {
            path: path.to_owned(),
            reason: "its marker names are neither the CSU set (RLEK/LLEK) nor Plug-in Gait (RKNE/LKNE); give a JSON map with --marker-map FILE.json".into(),
        })?
    };
    if let Some(HipSubstituteSpec::Harrington2007) = spec.hip_substitute {
        set = set.with_hip_substitute(HipSubstitute::Harrington2007);
    }
    if let Some(h) = spec.heel_substitute {
        set = set
            .with_heel_substitute(HeelSubstitute::FootFrame { along_m: h.along_m, up_m: h.up_m });
    }
    let sides: Vec<Side> = match spec.side.as_deref() {
        Some("R") => vec![Side::Right],
        Some("L") => vec![Side::Left],
        _ => vec![Side::Right, Side::Left],
    };
    let mut diagnostics = Vec::new();
    let mut first_err = None;
    let mut found = None;
    for side in sides {
        match read_leg_with_phases(&c3d, spec.body_mass_kg, side, &set, &mut diagnostics) {
            Ok(leg) => {
                found = Some(leg);
                break;
            }
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    let Some(leg) = found else {
        return Err(match first_err {
            Some(e) => with_flag_hint(e).into(),
            None => StudyError::Trial { path: path.to_owned(), reason: "no side to read".into() },
        });
    };
    let s = leg.side.letter();
    let mut trial = leg.trial;
    let trunk = format!("{s}SHO");
    let found_trunk = match &spec.trunk_marker {
        Some(name) => {
            let (full, m) = c3d.marker(name).ok_or_else(|| StudyError::Trial {
                path: path.to_owned(),
                reason: format!("no marker `{name}` (named with --trunk-marker)"),
            })?;
            if !C3D_TRUNK_NAMES.iter().any(|p| p.replace("{S}", s) == name.as_str()) {
                diagnostics.push(Diagnostic::new(
                    Severity::Warning,
                    "trunk_substitute",
                    format!(
                        "{}: the trunk segment of the inverse dynamics runs from the hip to {full}, not to a shoulder marker: the hip angle and hip power are relative to that line; the knee and ankle kinetics do not depend on it",
                        path.display()
                    ),
                ));
            }
            Some(m)
        }
        None => {
            C3D_TRUNK_NAMES.iter().find_map(|p| c3d.marker(&p.replace("{S}", s)).map(|(_, m)| m))
        }
    };
    if let Some(m) = found_trunk {
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        trial.markers.insert(
            trunk.clone(),
            gait_data::table::Marker2d {
                x_m: m.xyz_m.iter().map(|p| dot(*p, leg.plane.forward)).collect(),
                y_m: m.xyz_m.iter().map(|p| dot(*p, leg.plane.up)).collect(),
            },
        );
    }
    for (role, source) in Role::ALL.iter().zip(&leg.sources) {
        if let RoleSource::Substitute(what) = source {
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "marker_substitute",
                format!(
                    "{}: the {} {} is not a marker of the file but a substitute: {what}",
                    path.display(),
                    leg.side.name(),
                    role.name()
                ),
            ));
        }
    }
    let names = (s.to_owned(), Role::ALL.map(|r| format!("{s}{}", r.csu_name())), trunk);
    let info = C3dLeg {
        marker_set: set.name.clone(),
        grf_known: leg.grf_known,
        events: leg.events,
        phase_source: leg.phase_source,
        plate_stances: leg.plate_stances,
        known_toe_off_strides: leg.known_toe_off_strides,
        sources: leg.sources,
    };
    Ok((trial, info, diagnostics, names))
}

/// [`read_leg`] with the file's events or kinematics off the plates
/// ([`PhaseSource::Auto`]); when that gives no toe-off stride with the GRF
/// known throughout and the marker kinematics
/// ([`PhaseSource::Kinematics`], Zeni et al. 2008) do, the latter, with a
/// note: a file's `EVENT` group often lacks the foot off before a plate
/// stance.
fn read_leg_with_phases(
    c3d: &gait_data::c3d::C3dTrial,
    mass_kg: f64,
    side: Side,
    set: &MarkerSet,
    diagnostics: &mut Vec<Diagnostic>,
) -> Result<gait_data::c3d::overground::LegTrial, gait_data::error::GaitDataError> {
    let auto = read_leg(c3d, mass_kg, side, set, &LegOptions::default())?;
    if !auto.known_toe_off_strides.is_empty() || auto.phase_source == PhaseSource::Kinematics {
        return Ok(auto);
    }
    let opts = LegOptions { phases: PhaseSource::Kinematics, ..LegOptions::default() };
    match read_leg(c3d, mass_kg, side, set, &opts) {
        Ok(kin) if !kin.known_toe_off_strides.is_empty() => {
            diagnostics.push(Diagnostic::new(
                Severity::Note,
                "phases_from_kinematics",
                format!(
                    "{}: the file's EVENT group gives the {} foot no toe-off to toe-off stride with the GRF known throughout; the phases off the plates come from the markers (Zeni et al. 2008)",
                    c3d.source.display(),
                    side.name()
                ),
            ));
            Ok(kin)
        }
        _ => Ok(auto),
    }
}

/// A missing marker role, with the command-line flag that supplies a
/// substitute (or a map) added to its hint.
fn with_flag_hint(e: gait_data::error::GaitDataError) -> gait_data::error::GaitDataError {
    use gait_data::error::GaitDataError;
    match e {
        GaitDataError::MarkerRoleMissing { path, role, side, looked_for, hint } => {
            let flag = match role {
                "hip" => {
                    "--hip-substitute harrington2007 (or name the marker in --marker-map FILE.json)"
                }
                "heel" => {
                    "--heel-substitute ALONG_M,UP_M with the subject's measured offsets (or name the marker in --marker-map FILE.json)"
                }
                _ => "--marker-map FILE.json naming the lab's marker",
            };
            GaitDataError::MarkerRoleMissing {
                path,
                role,
                side,
                looked_for,
                hint: format!("{hint}; on the command line: {flag}"),
            }
        }
        other => other,
    }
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
