//! Chapter II: raw gait-lab recordings in, robot-frame reference
//! trajectories, moments and powers out (thesis Ch. II), on any trial.
//!
//! The pipeline: read (any format [`crate::trial::read_any_trial`] takes),
//! fill short marker gaps ([`crate::trial::load`]), subject dimensions
//! (2.1)-(2.6) from robust statistics over the walking trial, IK
//! (2.7)-(2.18) by Levenberg-Marquardt (with the thesis' Nelder-Mead run
//! alongside for comparison), alignment to the hip-robot coordinates
//! (§2.2.3), decimate-by-N spline derivatives (§2.2.4), heel and toe
//! (2.19)-(2.22), gait events and strides from the vertical GRF, and
//! Winter/`leg2d` inverse dynamics for the knee and ankle moments and
//! powers. When the shared data folder is set (`REGEN_LEG_DATA_DIR`), the
//! CC stride of §2.1 is processed as well (Figure 3).
//!
//! **Gaps.** A marker gap longer than [`crate::trial::TrialSpec::max_gap_frames`]
//! does not stop the run: the heel-strike strides holding it are left out
//! (a `stride_excluded_gap` diagnostic each, in `summary.json` and on
//! stderr), and IK, alignment, splines and inverse dynamics run on each
//! complete segment ([`crate::trial::complete_segments`]) that holds a
//! usable stride; the subject's dimensions come from all frames of those
//! segments. The CSV files then hold the segments' rows one after the other
//! (the time column jumps over what was left out). Only a trial with no
//! complete stride left is an error ([`StudyError::NoCompleteStride`]).
//!
//! # Example
//! ```no_run
//! use studies::chapter2::{Config, run};
//! let report = run(&Config::default())?;
//! assert_eq!(report.summary.strides, 2);
//! report.write(std::path::Path::new("out/chapter2"))?;
//! # Ok::<(), studies::StudyError>(())
//! ```

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

use gait_data::alignment::{AlignedTrajectory, AlignmentOptions, ReferenceTrajectories, align};
use gait_data::data_dirs::shared_data_dir_checked;
use gait_data::events::{Stride, StrideBoundary, strides};
use gait_data::foot::RobotLeg;
use gait_data::ik::{
    IkMethod, IkSolution, InitialGuess, MarkerModel, WalkingDirection, solve_trial,
};
use gait_data::inverse_dynamics::{InverseDynamics, InverseDynamicsConfig, inverse_dynamics_2d};
use gait_data::readers::orthotrak::read_cc_knee_stride;
use gait_data::resample::{THESIS_DECIMATION_FACTOR, resample_signal};
use gait_data::spline::SplineDerivatives;
use gait_data::subject::{
    DIMENSION_NAMES, DimensionSpread, LegMarkers, MARKER_NAMES, SubjectDimensions,
};
use gait_data::table::Trial2d;
use serde::{Deserialize, Serialize};

use crate::report::{CsvTable, Figure, LinePlot, write_json};
use crate::trial::{LoadedTrial, TrialSpec, complete_segments, gait_events, load, usable_strides};
use crate::{Diagnostic, Severity, StudyError};

/// Low-pass cutoff of the inverse dynamics (Hz), as the CSU lab's test uses.
pub const ID_CUTOFF_HZ: f64 = 6.0;

/// The vertical force of the gait events (N), [`gait_data::events::EventConfig::default_50n`].
const STANCE_LEVEL_N: f64 = 50.0;

/// Fewest samples of a stride (or of a segment without force plate) after
/// the §2.2.4 decimation: fewer make the spline reference a near-straight
/// line through a few points.
pub const MIN_DECIMATED_SAMPLES_PER_STRIDE: usize = 10;

/// IK residual above which a frame is flagged (m, RMS over the five
/// markers): a good marker trial fits within a few millimetres.
pub const IK_FRAME_RESIDUAL_LIMIT_M: f64 = 0.015;

/// Knee flexion a human knee reaches in walking (deg): hyperextension
/// beyond -15 deg or flexion beyond 120 deg is flagged.
pub const KNEE_FLEXION_RANGE_DEG: (f64, f64) = (-15.0, 120.0);

/// Shortest complete segment of a trial without force plate that is
/// processed (frames): shorter ones are too short for the splines.
pub const MIN_SEGMENT_FRAMES: usize = 30;

/// A Chapter II run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// The trial.
    pub trial: TrialSpec,
    /// Decimation factor of the §2.2.4 resampling.
    pub decimation: usize,
    /// Heel-strike strides to process (from 1, `--strides`); `None`
    /// processes the whole record. With a selection, IK, splines and
    /// inverse dynamics run only on the selected strides' windows (adjacent
    /// strides as one segment), so a long trial costs what its selected
    /// strides cost; the inverse dynamics' filter then starts at each
    /// segment's edge, so a stride's kinetics differ slightly from those of
    /// the whole-record run.
    #[serde(default)]
    pub strides: Option<Vec<usize>>,
}

impl Default for Config {
    /// `reproduce chapter2` without options: the bundled trial, decimation 3.
    fn default() -> Self {
        Self::bundled()
    }
}

impl Config {
    /// The bundled CSU trial (67.2 kg, right leg), decimation 3.
    pub fn bundled() -> Self {
        Self { trial: TrialSpec::bundled(), decimation: THESIS_DECIMATION_FACTOR, strides: None }
    }
}

/// One solver's run over the whole trial, for the comparison in `ik.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolverRun {
    /// The solver.
    pub method: &'static str,
    /// RMS residual over markers and frames (m).
    pub rms_residual_m: f64,
    /// RMS residual per marker (m).
    pub rms_per_marker_m: [f64; 5],
    /// Cost evaluations over all frames.
    pub total_evaluations: usize,
    /// Frames that stopped at a limit.
    pub unconverged_frames: usize,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Largest |q - q_LM| per coordinate (angles modulo 2π).
    pub max_abs_difference_from_lm: [f64; 5],
}

/// `summary.json` of Chapter II.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The trial file.
    pub input: String,
    /// Body mass (kg).
    pub body_mass_kg: f64,
    /// Frames of the reference trajectories.
    pub frames: usize,
    /// Leg: `R`, `L`, `named` or `Winter`.
    pub side: String,
    /// Walking direction.
    pub walking_direction: WalkingDirection,
    /// Heel-strike strides processed (free of unfilled gaps).
    pub strides: usize,
    /// Toe-off strides free of unfilled gaps.
    pub strides_toe_off_to_toe_off: usize,
    /// Heel-strike strides left out for an unfilled marker gap.
    pub strides_excluded: usize,
    /// Numbers (from 1, among all heel-strike strides of the trial) of the
    /// strides processed, in the order of the per-stride values.
    pub strides_used: Vec<usize>,
    /// IK RMS residual (m).
    pub ik_rms_residual_m: f64,
    /// IK RMS residual per marker (m).
    pub ik_rms_per_marker_m: [f64; 5],
    /// Marker order of the per-marker values.
    pub ik_marker_order: [&'static str; 5],
    /// The IK solver used.
    pub ik_solver: &'static str,
    /// Decimation factor.
    pub decimation_factor: usize,
    /// Marker samples gap-filled.
    pub gap_samples_filled: usize,
    /// Marker samples left missing (gaps too long or at the edge).
    pub gap_samples_unfilled: usize,
    /// Frame ranges `[start, end)` processed.
    pub segments: Vec<[usize; 2]>,
    /// Subject dimensions.
    pub dimensions: SubjectDimensions,
    /// Knee flexion range (deg).
    pub knee_angle_range_deg: [f64; 2],
    /// Peak knee extensor moment (N m/kg); `"not computed: ..."` in
    /// `summary.json` without inverse dynamics.
    #[serde(serialize_with = "crate::report::none_without_kinetics")]
    pub knee_peak_extensor_moment_n_m_per_kg: Option<f64>,
    /// RMS of IK (−q3) minus `leg2d` knee angle (deg); `"not computed:
    /// ..."` in `summary.json` without inverse dynamics.
    #[serde(serialize_with = "crate::report::none_without_kinetics")]
    pub knee_angle_rms_difference_ik_vs_leg2d_deg: Option<f64>,
    /// Knee net work of each processed stride, over its closed window (J/kg).
    pub knee_net_work_per_stride_j_per_kg: Vec<f64>,
    /// Whether the CC stride (Figure 3) was processed.
    pub cc_stride_processed: bool,
    /// What the run left out or found doubtful.
    pub diagnostics: Vec<Diagnostic>,
}

/// A Chapter II run: its summary and the tables and figures
/// [`Report::write`] writes.
#[derive(Debug, Serialize)]
pub struct Report {
    /// `summary.json`.
    pub summary: Summary,
    /// The three IK solvers' runs (`ik.json`).
    pub solvers: [SolverRun; 3],
    /// Spread of each subject dimension over the walking frames.
    #[serde(skip)]
    pub spread: [DimensionSpread; 6],
    #[serde(skip)]
    files: Files,
}

/// What [`Report::write`] writes besides `summary.json`.
#[derive(Debug)]
struct Files {
    reference: CsvTable,
    residuals: CsvTable,
    subject: serde_json::Value,
    ik: serde_json::Value,
    events: serde_json::Value,
    kinetics: Option<(CsvTable, Figure)>,
    figure7: Figure,
    cc: Option<(CsvTable, Figure)>,
}

fn angle_difference(k: usize, a: f64, b: f64) -> f64 {
    let d = a - b;
    if k < 2 {
        d.abs()
    } else {
        (d - std::f64::consts::TAU * (d / std::f64::consts::TAU).round()).abs()
    }
}

/// IK of each segment with one solver, merged over the segments.
fn run_solver(
    name: &'static str,
    model: &MarkerModel,
    segments: &[LegMarkers],
    method: &IkMethod,
    reference: Option<&[IkSolution]>,
) -> Result<(Vec<IkSolution>, SolverRun), StudyError> {
    let start = Instant::now();
    let mut sols = Vec::with_capacity(segments.len());
    for m in segments {
        sols.push(solve_trial(model, m, method, InitialGuess::ThesisStanding)?);
    }
    let wall_time_s = start.elapsed().as_secs_f64();
    let mut diff = [0.0_f64; 5];
    if let Some(r) = reference {
        for (sol, r) in sols.iter().zip(r) {
            for (a, b) in sol.frames.iter().zip(&r.frames) {
                for (k, d) in diff.iter_mut().enumerate() {
                    *d = d.max(angle_difference(k, a.q[k], b.q[k]));
                }
            }
        }
    }
    let (rms_m, rms_per_marker_m) = merged_rms(&sols);
    let run = SolverRun {
        method: name,
        rms_residual_m: rms_m,
        rms_per_marker_m,
        total_evaluations: sols.iter().flat_map(|s| &s.frames).map(|f| f.evaluations).sum(),
        unconverged_frames: sols.iter().map(|s| s.unconverged_frames).sum(),
        wall_time_s,
        max_abs_difference_from_lm: diff,
    };
    Ok((sols, run))
}

/// RMS over all frames of all segments (each segment's RMS weighted by its
/// frames); one segment's own values when there is one.
fn merged_rms(sols: &[IkSolution]) -> (f64, [f64; 5]) {
    if let [one] = sols {
        return (one.rms_m, one.rms_per_marker_m);
    }
    let n: usize = sols.iter().map(|s| s.frames.len()).sum();
    let per: [f64; 5] = std::array::from_fn(|i| {
        (sols.iter().map(|s| s.rms_per_marker_m[i].powi(2) * s.frames.len() as f64).sum::<f64>()
            / n as f64)
            .sqrt()
    });
    ((per.iter().map(|r| r * r).sum::<f64>() / 5.0).sqrt(), per)
}

/// What [`plan`] decides: the frame ranges processed, the events, the
/// heel-strike strides used and the diagnostics.
struct Plan {
    ranges: Vec<Range<usize>>,
    events: Option<gait_data::events::GaitEvents>,
    used: Vec<Stride>,
    diagnostics: Vec<Diagnostic>,
}

/// The frame ranges processed, the strides used and the diagnostics.
fn plan(loaded: &LoadedTrial) -> Result<Plan, StudyError> {
    let n = loaded.trial.len();
    let events = gait_events(loaded)?;
    let (used, mut diagnostics) = match &events {
        Some(ev) => usable_strides(loaded, ev),
        None => (Vec::new(), Vec::new()),
    };
    diagnostics.splice(0..0, loaded.diagnostics.iter().cloned());
    if let Some(c3d) = &loaded.c3d {
        let known = c3d.grf_known.iter().filter(|k| **k).count();
        if known < c3d.grf_known.len() {
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "grf_partly_unknown",
                format!(
                    "{}: the {} foot's GRF is known on {known} of {} frames (clean plate stances and swing); the inverse dynamics needs it at every frame, so the knee and ankle kinetics are left out (Chapter V computes the reference knee power on the stride whose GRF is known)",
                    loaded.path.display(),
                    loaded.side_label,
                    c3d.grf_known.len()
                ),
            ));
        }
    }
    if let (Some(ev), Some(fp)) = (&events, &loaded.trial.force_plate) {
        let peak = fp.fy_n.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
        if ev.events.is_empty() && peak < STANCE_LEVEL_N {
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "no_stride_found",
                format!(
                    "{}: the force plate's vertical force peaks at {peak:.1} N, below the {STANCE_LEVEL_N} N event level: no gait event, no per-stride result; is the force in kN, or the plate not the one under this leg?",
                    loaded.path.display()
                ),
            ));
        }
    }
    if loaded.is_complete() {
        return Ok(Plan { ranges: std::iter::once(0..n).collect(), events, used, diagnostics });
    }
    for u in &loaded.gaps.unfilled {
        diagnostics.push(Diagnostic::new(
            Severity::Note,
            "gap_unfilled",
            format!(
                "{}: marker {} missing for {} frames from t = {:.3} s (file line {}): {}",
                loaded.path.display(),
                u.gap.column,
                u.gap.len,
                u.gap.start_time_s,
                u.gap.line,
                u.reason
            ),
        ));
    }
    let segments: Vec<Range<usize>> = match &events {
        Some(ev) => {
            if used.is_empty() {
                return Err(StudyError::NoCompleteStride {
                    path: loaded.path.clone(),
                    strides: strides(ev, StrideBoundary::HeelStrike).len(),
                    reasons: diagnostics
                        .iter()
                        .filter(|d| d.code == "stride_excluded_gap")
                        .map(|d| d.message.clone())
                        .collect(),
                });
            }
            complete_segments(loaded)
                .into_iter()
                .filter(|s| {
                    used.iter().any(|st| s.start <= st.samples().start && st.samples().end <= s.end)
                })
                .collect()
        }
        None => complete_segments(loaded)
            .into_iter()
            .filter(|s| s.len() >= MIN_SEGMENT_FRAMES)
            .collect(),
    };
    if segments.is_empty() {
        return Err(StudyError::NoCompleteStride {
            path: loaded.path.clone(),
            strides: 0,
            reasons: vec![format!("no gap-free segment of {MIN_SEGMENT_FRAMES} frames")],
        });
    }
    Ok(Plan { ranges: segments, events, used, diagnostics })
}

/// Per-segment results.
struct Segment {
    range: Range<usize>,
    trial: Trial2d,
    aligned: AlignedTrajectory,
    reference: ReferenceTrajectories,
    id: Option<InverseDynamics>,
}

fn concat(parts: impl Iterator<Item = Vec<f64>>) -> Vec<f64> {
    parts.flatten().collect()
}

/// `v` (segments of `lens` samples one after the other) with a NaN after
/// each segment but the last, so that a plot lifts its pen over what was
/// left out.
fn pen_up(v: &[f64], lens: &[usize]) -> Vec<f64> {
    let mut out = Vec::with_capacity(v.len() + lens.len());
    let mut at = 0;
    for (k, &n) in lens.iter().enumerate() {
        out.extend_from_slice(&v[at..(at + n).min(v.len())]);
        at += n;
        if k + 1 < lens.len() {
            out.push(f64::NAN);
        }
    }
    out
}

/// Runs Chapter II on the trial of `config` (module docs); progress on stderr.
///
/// # Errors
/// The trial's reader and gap errors, [`StudyError::NoCompleteStride`], and
/// the IK, alignment, spline and inverse-dynamics errors.
pub fn run(config: &Config) -> Result<Report, StudyError> {
    let spec = &config.trial;
    eprintln!("chapter2: reading {}", spec.resolved_path().display());
    let loaded = load(spec)?;
    eprint!("chapter2: {}", loaded.gaps);
    let Plan { mut ranges, events, mut used, mut diagnostics } = plan(&loaded)?;
    if let Some(selection) = &config.strides {
        (ranges, used) = select_strides(events.as_ref(), &used, selection, &diagnostics)?;
    }
    check_decimation(&loaded.path, config.decimation, &ranges, &used)?;
    crate::diagnostic::print_all("chapter2", &diagnostics);
    let input = loaded.path.canonicalize().unwrap_or_else(|_| loaded.path.clone());
    let whole = ranges.len() == 1 && ranges[0] == (0..loaded.trial.len());
    let trials: Vec<Trial2d> = if whole {
        vec![loaded.trial.clone()]
    } else {
        ranges.iter().map(|r| loaded.trial.slice_frames(r.clone())).collect::<Result<_, _>>()?
    };
    let names = loaded.leg_markers.each_ref().map(String::as_str);
    let markers: Vec<LegMarkers> =
        trials.iter().map(|t| LegMarkers::from_trial_named(t, &names)).collect::<Result<_, _>>()?;
    let all_markers = if let [one] = &markers[..] {
        one.clone()
    } else {
        LegMarkers {
            time_s: markers.iter().flat_map(|m| m.time_s.iter().copied()).collect(),
            frames: markers.iter().flat_map(|m| m.frames.iter().cloned()).collect(),
        }
    };

    // §2.2.1 subject dimensions (no standing trial: robust walking statistics).
    let subject = gait_data::subject::SubjectDimensions::from_walking(&all_markers)?;
    let dims = subject.dimensions;
    let direction = WalkingDirection::detect(&all_markers);
    let model = MarkerModel::new(&dims, direction)?;

    // §2.2.2 IK: LM (used), the thesis' fminsearch, and a tight Nelder-Mead.
    eprintln!("chapter2: IK of {} frames ({direction:?})", all_markers.len());
    let (ik, lm_run) = run_solver(
        "levenberg_marquardt",
        &model,
        &markers,
        &IkMethod::levenberg_marquardt(),
        None,
    )?;
    let (_, nm_thesis_run) = run_solver(
        "nelder_mead_fminsearch_defaults",
        &model,
        &markers,
        &IkMethod::thesis_nelder_mead(),
        Some(&ik),
    )?;
    let (_, nm_precise_run) = run_solver(
        "nelder_mead_tight_absolute_simplex",
        &model,
        &markers,
        &IkMethod::precise_nelder_mead(),
        Some(&ik),
    )?;

    ik_residual_diagnostics(&loaded, &ik, &mut diagnostics);

    // §2.2.3 alignment, §2.2.4 resampling, and the inverse dynamics, per segment.
    let leg = RobotLeg::from_dimensions(&dims)?;
    let trunk = loaded.trunk_marker.clone();
    let mut segments = Vec::with_capacity(trials.len());
    for ((range, trial), sol) in ranges.iter().zip(trials).zip(&ik) {
        let aligned = align(sol, direction, AlignmentOptions::lab_origin())?;
        let reference = ReferenceTrajectories::from_aligned(&aligned, config.decimation)?;
        let grf_known = trial
            .force_plate
            .as_ref()
            .is_some_and(|p| p.fx_n.iter().chain(&p.fy_n).chain(&p.mz_nm).all(|v| v.is_finite()));
        let id = match (&trial.force_plate, &trunk) {
            (Some(_), Some(sho)) if grf_known => {
                let [gtro, lek, lm, hee, mt5] = names;
                let c = InverseDynamicsConfig::leg2d(ID_CUTOFF_HZ, [sho, gtro, lek, lm, hee, mt5]);
                Some(inverse_dynamics_2d(&trial, &c)?)
            }
            _ => None,
        };
        segments.push(Segment { range: range.clone(), trial, aligned, reference, id });
    }
    let t = concat(segments.iter().map(|s| s.reference.time_s.clone()));
    let lens: Vec<usize> = segments.iter().map(|s| s.reference.time_s.len()).collect();
    let pr = |v: &[f64]| pen_up(v, &lens);
    let n = t.len();
    let joint = |j: usize, f: fn(&gait_data::resample::ResampledSignal) -> &Vec<f64>| {
        concat(segments.iter().map(|s| f(&s.reference.joints[j]).clone()))
    };
    let heel: Vec<[f64; 2]> = segments
        .iter()
        .flat_map(|s| (0..s.reference.time_s.len()).map(|k| leg.heel(&s.reference.position(k))))
        .collect();
    let toe: Vec<[f64; 2]> = segments
        .iter()
        .flat_map(|s| (0..s.reference.time_s.len()).map(|k| leg.toe(&s.reference.position(k))))
        .collect();
    let col = |f: &dyn Fn(usize) -> f64, len: usize| (0..len).map(f).collect::<Vec<f64>>();

    let joint_names = ["q1_hip_height", "q2_hip_angle", "q3_knee_angle", "q4_ankle_angle"];
    let units = [
        ("m", "m_per_s", "m_per_s2"),
        ("rad", "rad_per_s", "rad_per_s2"),
        ("rad", "rad_per_s", "rad_per_s2"),
        ("rad", "rad_per_s", "rad_per_s2"),
    ];
    let position = |j| joint(j, |s| &s.position);
    let mut reference_csv = CsvTable::new().column("time_s", &t)?;
    for (j, (name, (u, du, ddu))) in joint_names.iter().zip(units).enumerate() {
        reference_csv = reference_csv
            .column(&format!("{name}_{u}"), &position(j))?
            .column(&format!("{name}_velocity_{du}"), &joint(j, |s| &s.velocity))?
            .column(&format!("{name}_acceleration_{ddu}"), &joint(j, |s| &s.acceleration))?;
    }
    reference_csv = reference_csv
        .column("heel_x_m", &col(&|k| heel[k][0], n))?
        .column("heel_z_m", &col(&|k| heel[k][1], n))?
        .column("toe_x_m", &col(&|k| toe[k][0], n))?
        .column("toe_z_m", &col(&|k| toe[k][1], n))?
        .column(
            "discarded_hip_x_m",
            &concat(segments.iter().map(|s| s.aligned.discarded_hip_x_m.clone())),
        )?;

    let ik_frames: Vec<&gait_data::ik::FrameSolution> = ik.iter().flat_map(|s| &s.frames).collect();
    let mut residuals =
        CsvTable::new().column("time_s", &concat(ik.iter().map(|s| s.time_s.clone())))?;
    for (i, m) in MARKER_NAMES.iter().enumerate() {
        residuals = residuals.column(
            &format!("{m}_residual_m"),
            &col(&|k| ik_frames[k].marker_residuals_m[i], ik_frames.len()),
        )?;
    }
    residuals = residuals.column("cost_m2", &col(&|k| ik_frames[k].cost_m2, ik_frames.len()))?;

    let subject_json = serde_json::json!({
        "method": subject.method,
        "frames": subject.frames,
        "dimensions_m": dims,
        "spread": DIMENSION_NAMES.iter().zip(&subject.spread).map(|(n, s)| (n.to_string(), s)).collect::<std::collections::BTreeMap<_, _>>(),
        "robot_leg": leg,
        "walking_direction": direction,
        "note": "no standing trial: medians over the walking trial of rotation-invariant forms of (2.1)-(2.6); l4 = |MT5-HEE|, ah = distance of LM from the HEE-MT5 line",
    });
    let ik_json = serde_json::json!({
        "marker_order": MARKER_NAMES,
        "used": "levenberg_marquardt",
        "solvers": [&lm_run, &nm_thesis_run, &nm_precise_run],
        "initial_guess": "thesis standing q = [0 1 -pi/2 0 pi/2] (foot -pi/2 for a -x walker), then warm start",
    });

    // Gait events and strides from the vertical GRF.
    let mut n_to_strides = 0;
    let mut events_json = serde_json::json!({ "force_plate": false });
    if let Some(ev) = &events {
        let hs = strides(ev, StrideBoundary::HeelStrike);
        let to: Vec<Stride> = strides(ev, StrideBoundary::ToeOff)
            .into_iter()
            .filter(|s| {
                ranges.iter().any(|r| r.start <= s.samples().start && s.samples().end <= r.end)
            })
            .collect();
        n_to_strides = to.len();
        events_json = serde_json::json!({
            "force_plate": true,
            "threshold_n": 50.0,
            "events": ev.events.iter().map(|e| serde_json::json!({"kind": format!("{:?}", e.kind), "time_s": e.time_s, "index": e.index})).collect::<Vec<_>>(),
            "strides_heel_strike": hs,
            "strides_toe_off": to,
        });
        if !loaded.is_complete() || config.strides.is_some() {
            events_json["strides_heel_strike_used"] = serde_json::json!(used);
        }
    }

    // Inverse dynamics: knee/ankle moment and power.
    let mut kinetics = None;
    let mut peak_ext = None;
    let mut knee_rms_diff = None;
    let mut knee_work = Vec::new();
    if segments.iter().all(|s| s.id.is_some()) {
        let ids: Vec<&InverseDynamics> = segments.iter().filter_map(|s| s.id.as_ref()).collect();
        let mass = loaded.trial.body_mass_kg;
        let id_t = concat(ids.iter().map(|id| id.time_s.clone()));
        let knee_m = concat(ids.iter().map(|id| id.knee.moment_nm_per_kg.clone()));
        let knee_p = concat(ids.iter().map(|id| id.knee.power_w_per_kg.clone()));
        let knee_a = concat(ids.iter().map(|id| id.knee.angle_rad.clone()));
        let ankle_m = concat(ids.iter().map(|id| id.ankle.moment_nm_per_kg.clone()));
        let ankle_p = concat(ids.iter().map(|id| id.ankle.power_w_per_kg.clone()));
        let fp = |f: fn(&gait_data::table::ForcePlate2d) -> &Vec<f64>| {
            concat(
                segments.iter().filter_map(|s| s.trial.force_plate.as_ref().map(|p| f(p).clone())),
            )
        };
        let (fx, fy, mz) = (fp(|p| &p.fx_n), fp(|p| &p.fy_n), fp(|p| &p.mz_nm));
        let csv = CsvTable::new()
            .column("time_s", &id_t)?
            .column("knee_moment_flexion_positive_N_m_per_kg", &knee_m)?
            .column(
                "knee_moment_flexion_positive_N_m",
                &knee_m.iter().map(|v| v * mass).collect::<Vec<_>>(),
            )?
            .column("knee_power_W_per_kg", &knee_p)?
            .column("ankle_moment_plantarflexion_positive_N_m_per_kg", &ankle_m)?
            .column(
                "ankle_moment_plantarflexion_positive_N_m",
                &ankle_m.iter().map(|v| v * mass).collect::<Vec<_>>(),
            )?
            .column("ankle_power_W_per_kg", &ankle_p)?
            .column("knee_flexion_angle_leg2d_rad", &knee_a)?
            .column("grf_forward_N", &fx)?
            .column("grf_vertical_N", &fy)?
            .column("grf_moment_z_about_lab_origin_N_m", &mz)?;
        let q3 = position(2);
        let sq: f64 = knee_a.iter().zip(&q3).map(|(a, q3)| (a + q3).powi(2)).sum();
        knee_rms_diff = Some((sq / n as f64).sqrt().to_degrees());
        peak_ext = Some(-knee_m.iter().fold(f64::INFINITY, |a, &v| a.min(v)));
        for s in &used {
            let Some(seg) = segments
                .iter()
                .find(|g| g.range.start <= s.samples().start && s.samples().end <= g.range.end)
            else {
                continue;
            };
            let Some(id) = &seg.id else { continue };
            let r = s.samples();
            let r = r.start - seg.range.start..r.end - seg.range.start;
            let w: f64 = r
                .skip(1)
                .map(|k| {
                    0.5 * (id.knee.power_w_per_kg[k] + id.knee.power_w_per_kg[k - 1])
                        * (id.time_s[k] - id.time_s[k - 1])
                })
                .sum();
            knee_work.push(w);
        }
        let id_lens: Vec<usize> = ids.iter().map(|id| id.time_s.len()).collect();
        let pk = |v: &[f64]| pen_up(v, &id_lens);
        let figure = Figure::new(2)
            .panel(LinePlot::new("Knee moment (flexion +)", "time (s)", "N m/kg").series(
                "knee",
                &pk(&id_t),
                &pk(&knee_m),
            ))
            .panel(LinePlot::new("Knee power", "time (s)", "W/kg").series(
                "knee",
                &pk(&id_t),
                &pk(&knee_p),
            ))
            .panel(LinePlot::new("Ankle moment (plantarflexion +)", "time (s)", "N m/kg").series(
                "ankle",
                &pk(&id_t),
                &pk(&ankle_m),
            ))
            .panel(LinePlot::new("Ankle power", "time (s)", "W/kg").series(
                "ankle",
                &pk(&id_t),
                &pk(&ankle_p),
            ))
            .panel(
                LinePlot::new("Ground reaction force", "time (s)", "N")
                    .series("vertical", &pk(&id_t), &pk(&fy))
                    .series("forward", &pk(&id_t), &pk(&fx)),
            )
            .panel(
                LinePlot::new("Knee flexion: IK (-q3) vs leg2d", "time (s)", "rad")
                    .series(
                        "-q3 (IK, spline)",
                        &pr(&t),
                        &pr(&q3.iter().map(|v| -v).collect::<Vec<_>>()),
                    )
                    .dashed_series("leg2d (6 Hz)", &pk(&id_t), &pk(&knee_a)),
            );
        kinetics = Some((csv, figure));
    } else {
        eprintln!(
            "chapter2: no force plate or no {} marker: kinetics skipped",
            trunk.as_deref().unwrap_or("trunk")
        );
    }

    // Figure 7: q, q', q'' of each joint, with the IK samples behind the spline.
    let mut figure7 = Figure::new(3);
    let titles = ["q1 hip height", "q2 hip angle", "q3 knee angle", "q4 ankle angle"];
    for (j, title) in titles.iter().enumerate() {
        let unit = if j == 0 { "m" } else { "rad" };
        let raw: Vec<f64> =
            segments.iter().flat_map(|s| s.aligned.q.iter().map(|q| q[j])).collect();
        figure7 = figure7
            .panel(
                LinePlot::new(&format!("{title} (position)"), "time (s)", unit)
                    .dashed_series("IK", &pr(&t), &pr(&raw))
                    .series("spline (decimated)", &pr(&t), &pr(&position(j))),
            )
            .panel(
                LinePlot::new(&format!("{title} (velocity)"), "time (s)", &format!("{unit}/s"))
                    .series("spline", &pr(&t), &pr(&joint(j, |s| &s.velocity))),
            )
            .panel(
                LinePlot::new(
                    &format!("{title} (acceleration)"),
                    "time (s)",
                    &format!("{unit}/s²"),
                )
                .series("spline", &pr(&t), &pr(&joint(j, |s| &s.acceleration))),
            );
    }

    // §2.1: the CC stride (Figure 3), when the shared data is there.
    let cc = match shared_data_dir_checked()? {
        Some(dir) => Some(cc_stride(&dir)?),
        None => {
            eprintln!("chapter2: REGEN_LEG_DATA_DIR not set: the CC stride (Figure 3) is skipped");
            None
        }
    };

    let knee_deg: Vec<f64> = position(2).iter().map(|v| -v.to_degrees()).collect();
    knee_range_diagnostic(&loaded, &t, &knee_deg, &mut diagnostics);
    for d in diagnostics
        .iter()
        .filter(|d| matches!(d.code, "ik_residual_high" | "knee_angle_implausible"))
    {
        eprintln!("chapter2: {d}");
    }
    if !(lm_run.rms_residual_m.is_finite() && knee_deg.iter().all(|v| v.is_finite())) {
        return Err(StudyError::Trial {
            path: loaded.path.clone(),
            reason: "the IK gives no finite solution (a marker value the checks did not catch): nothing is written".into(),
        });
    }
    let summary = Summary {
        input: input.display().to_string(),
        body_mass_kg: loaded.trial.body_mass_kg,
        frames: n,
        side: loaded.side_label.clone(),
        walking_direction: direction,
        strides: used.len(),
        strides_toe_off_to_toe_off: n_to_strides,
        strides_excluded: diagnostics.iter().filter(|d| d.code == "stride_excluded_gap").count(),
        strides_used: events.as_ref().map_or_else(Vec::new, |ev| {
            let all = strides(ev, StrideBoundary::HeelStrike);
            used.iter().filter_map(|u| all.iter().position(|a| a == u).map(|i| i + 1)).collect()
        }),
        ik_rms_residual_m: lm_run.rms_residual_m,
        ik_rms_per_marker_m: lm_run.rms_per_marker_m,
        ik_marker_order: MARKER_NAMES,
        ik_solver: "levenberg_marquardt",
        decimation_factor: config.decimation,
        gap_samples_filled: loaded.gaps.filled_samples(),
        gap_samples_unfilled: loaded.gaps.unfilled.iter().map(|u| u.gap.len).sum(),
        segments: ranges.iter().map(|r| [r.start, r.end]).collect(),
        dimensions: dims,
        knee_angle_range_deg: [
            knee_deg.iter().copied().fold(f64::INFINITY, f64::min),
            knee_deg.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ],
        knee_peak_extensor_moment_n_m_per_kg: peak_ext,
        knee_angle_rms_difference_ik_vs_leg2d_deg: knee_rms_diff,
        knee_net_work_per_stride_j_per_kg: knee_work,
        cc_stride_processed: cc.is_some(),
        diagnostics,
    };
    Ok(Report {
        summary,
        solvers: [lm_run, nm_thesis_run, nm_precise_run],
        spread: subject.spread,
        files: Files {
            reference: reference_csv,
            residuals,
            subject: subject_json,
            ik: ik_json,
            events: events_json,
            kinetics,
            figure7,
            cc,
        },
    })
}

/// The frame ranges and strides of a `--strides` selection: each selected
/// heel-strike stride's closed window, adjacent windows merged.
///
/// # Errors
/// [`StudyError::Option`] for an empty selection, a stride number the
/// trial does not have, a stride left out for a gap (with the reason), or
/// a trial without force plate.
fn select_strides(
    events: Option<&gait_data::events::GaitEvents>,
    used: &[Stride],
    selection: &[usize],
    diagnostics: &[Diagnostic],
) -> Result<(Vec<Range<usize>>, Vec<Stride>), StudyError> {
    let bad = |reason: String| StudyError::Option { option: "--strides", reason };
    let Some(ev) = events else {
        return Err(bad("the trial has no force plate, so no strides to select".into()));
    };
    if selection.is_empty() {
        return Err(bad("names no stride".into()));
    }
    let all = strides(ev, StrideBoundary::HeelStrike);
    let mut numbers = selection.to_vec();
    numbers.sort_unstable();
    numbers.dedup();
    let mut chosen = Vec::with_capacity(numbers.len());
    for &k in &numbers {
        let Some(s) = k.checked_sub(1).and_then(|i| all.get(i)) else {
            return Err(bad(format!(
                "stride {k}: the trial has {} heel-strike strides (counted from 1)",
                all.len()
            )));
        };
        if !used.contains(s) {
            let why = diagnostics
                .iter()
                .find(|d| d.message.contains(&format!("stride {k} (")))
                .map_or_else(|| "left out for a marker gap".to_owned(), |d| d.message.clone());
            return Err(bad(format!("stride {k}: {why}")));
        }
        chosen.push(*s);
    }
    let mut ranges: Vec<Range<usize>> = Vec::new();
    for s in &chosen {
        let w = s.samples();
        match ranges.last_mut() {
            Some(last) if w.start < last.end => last.end = last.end.max(w.end),
            _ => ranges.push(w),
        }
    }
    Ok((ranges, chosen))
}

/// `--decimation N` must leave [`MIN_DECIMATED_SAMPLES_PER_STRIDE`]
/// samples in every stride used (in every range processed without strides).
fn check_decimation(
    path: &Path,
    decimation: usize,
    ranges: &[Range<usize>],
    used: &[Stride],
) -> Result<(), StudyError> {
    if decimation == 0 {
        return Err(StudyError::Option {
            option: "--decimation",
            reason: "must be at least 1".into(),
        });
    }
    let shortest = if used.is_empty() {
        ranges.iter().map(ExactSizeIterator::len).min().unwrap_or(0)
    } else {
        used.iter().map(|s| s.samples().len()).min().unwrap_or(0)
    };
    if used.is_empty() && shortest < MIN_SEGMENT_FRAMES {
        return Err(StudyError::Trial {
            path: path.to_owned(),
            reason: format!(
                "the record has {shortest} frames and no complete stride: at least {MIN_SEGMENT_FRAMES} frames are needed"
            ),
        });
    }
    let left = shortest.div_ceil(decimation);
    if left < MIN_DECIMATED_SAMPLES_PER_STRIDE {
        let what = if used.is_empty() { "segment" } else { "stride" };
        return Err(StudyError::Option {
            option: "--decimation",
            reason: format!(
                "{decimation} leaves {left} samples of the shortest {what} ({shortest} frames); at least {MIN_DECIMATED_SAMPLES_PER_STRIDE} are needed (use at most {})",
                (shortest / MIN_DECIMATED_SAMPLES_PER_STRIDE).max(1)
            ),
        });
    }
    Ok(())
}

/// The times of the samples `idx`, the first five and a count of the rest.
fn frame_list(time_s: &[f64], idx: &[usize]) -> String {
    let shown: Vec<String> = idx.iter().take(5).map(|&k| format!("{:.3} s", time_s[k])).collect();
    let more = if idx.len() > 5 { format!(" and {} more", idx.len() - 5) } else { String::new() };
    format!("{}{more}", shown.join(", "))
}

/// An `ik_residual_high` warning naming the frames whose IK residual (RMS
/// over the five markers) exceeds [`IK_FRAME_RESIDUAL_LIMIT_M`].
fn ik_residual_diagnostics(
    loaded: &LoadedTrial,
    ik: &[IkSolution],
    diagnostics: &mut Vec<Diagnostic>,
) {
    let time_s: Vec<f64> = ik.iter().flat_map(|s| s.time_s.iter().copied()).collect();
    let frames: Vec<&gait_data::ik::FrameSolution> = ik.iter().flat_map(|s| &s.frames).collect();
    let rms = |f: &gait_data::ik::FrameSolution| {
        (f.marker_residuals_m.iter().map(|r| r * r).sum::<f64>() / 5.0).sqrt()
    };
    let bad: Vec<usize> = (0..frames.len())
        .filter(|&k| rms(frames[k]).is_nan() || rms(frames[k]) > IK_FRAME_RESIDUAL_LIMIT_M)
        .collect();
    if bad.is_empty() {
        return;
    }
    let worst = bad.iter().map(|&k| rms(frames[k])).fold(0.0, f64::max);
    diagnostics.push(Diagnostic::new(
        Severity::Warning,
        "ik_residual_high",
        format!(
            "{}: IK residual above {IK_FRAME_RESIDUAL_LIMIT_M} m on {} of {} frames (worst {worst:.4} m), at t = {}: the markers do not move as one rigid leg there (a frozen, swapped or misplaced marker); the joint angles there are not measured",
            loaded.path.display(),
            bad.len(),
            frames.len(),
            frame_list(&time_s, &bad)
        ),
    ));
}

/// A `knee_angle_implausible` warning naming the reference samples whose
/// knee flexion is outside [`KNEE_FLEXION_RANGE_DEG`].
fn knee_range_diagnostic(
    loaded: &LoadedTrial,
    time_s: &[f64],
    knee_deg: &[f64],
    diagnostics: &mut Vec<Diagnostic>,
) {
    let (lo, hi) = KNEE_FLEXION_RANGE_DEG;
    let bad: Vec<usize> =
        (0..knee_deg.len()).filter(|&k| !(lo..=hi).contains(&knee_deg[k])).collect();
    if bad.is_empty() {
        return;
    }
    let (min, max) =
        knee_deg.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    diagnostics.push(Diagnostic::new(
        Severity::Warning,
        "knee_angle_implausible",
        format!(
            "{}: knee flexion {min:.1}..{max:.1} deg leaves the human walking range {lo}..{hi} deg on {} of {} reference samples, at t = {}: check the knee and ankle markers",
            loaded.path.display(),
            bad.len(),
            knee_deg.len(),
            frame_list(time_s, &bad)
        ),
    ));
}

/// Thesis §2.1: spline the CC knee angle, derive velocity and acceleration by
/// the coefficient-matrix product, spline the moment; evaluate on a 1 ms grid.
fn cc_stride(dir: &Path) -> Result<(CsvTable, Figure), StudyError> {
    let s = read_cc_knee_stride(dir)?;
    let angle = SplineDerivatives::fit(&s.time_s, &s.knee_angle_rad)?;
    let moment = SplineDerivatives::fit(&s.time_s, &s.knee_moment_nm)?;
    let (t0, t1) = angle.position.domain();
    let steps = ((t1 - t0) / 1e-3).round() as usize;
    let fine: Vec<f64> = (0..=steps).map(|k| t0 + (t1 - t0) * k as f64 / steps as f64).collect();
    let csv = CsvTable::new()
        .column("time_s", &fine)?
        .column("knee_angle_flexion_positive_rad", &angle.position.evaluate_many(&fine))?
        .column("knee_angular_velocity_rad_per_s", &angle.velocity.evaluate_many(&fine))?
        .column("knee_angular_acceleration_rad_per_s2", &angle.acceleration.evaluate_many(&fine))?
        .column("knee_moment_extensor_positive_N_m", &moment.position.evaluate_many(&fine))?;
    // Also the samples themselves, resampled with factor 1 (the §2.1 processing).
    let at_samples = resample_signal(&s.time_s, &s.knee_angle_rad, 1)?;
    let figure = Figure::new(2)
        .panel(
            LinePlot::new("CC knee angle: data and spline", "time (s)", "rad")
                .dashed_series("data (60 Hz)", &s.time_s, &s.knee_angle_rad)
                .series("spline", &fine, &angle.position.evaluate_many(&fine)),
        )
        .panel(
            LinePlot::new("Knee angular velocity", "time (s)", "rad/s")
                .series("spline derivative", &fine, &angle.velocity.evaluate_many(&fine))
                .dashed_series("at samples", &s.time_s, &at_samples.velocity),
        )
        .panel(LinePlot::new("Knee angular acceleration", "time (s)", "rad/s²").series(
            "spline 2nd derivative",
            &fine,
            &angle.acceleration.evaluate_many(&fine),
        ))
        .panel(
            LinePlot::new("CC knee moment (extensor +)", "time (s)", "N m")
                .dashed_series("data", &s.time_s, &s.knee_moment_nm)
                .series("spline", &fine, &moment.position.evaluate_many(&fine)),
        );
    eprintln!(
        "chapter2: CC stride {} ({} samples, {} pieces)",
        s.source.display(),
        s.time_s.len(),
        angle.position.pieces()
    );
    Ok((csv, figure))
}

impl Report {
    /// Writes every file of the run into `dir`: `reference_trajectories.csv`,
    /// `kinetics.csv`, `ik_residuals.csv`, `events.json`, `subject.json`,
    /// `ik.json`, `summary.json`, `table.txt`, `figure7_reference_trajectories.svg`,
    /// `figure_kinetics.svg`, with the shared data `cc_knee_reference.csv`
    /// and `figure3_cc_spline.svg`, and last `index.html` (its path is returned).
    ///
    /// # Errors
    /// [`crate::report::ReportError`] naming the file.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, StudyError> {
        let f = &self.files;
        f.reference.write(&dir.join("reference_trajectories.csv"))?;
        f.residuals.write(&dir.join("ik_residuals.csv"))?;
        write_json(&dir.join("subject.json"), &f.subject)?;
        write_json(&dir.join("ik.json"), &f.ik)?;
        write_json(&dir.join("events.json"), &f.events)?;
        if let Some((csv, figure)) = &f.kinetics {
            csv.write(&dir.join("kinetics.csv"))?;
            figure.write(&dir.join("figure_kinetics.svg"))?;
        }
        f.figure7.write(&dir.join("figure7_reference_trajectories.svg"))?;
        if let Some((csv, figure)) = &f.cc {
            csv.write(&dir.join("cc_knee_reference.csv"))?;
            figure.write(&dir.join("figure3_cc_spline.svg"))?;
        }
        crate::report::write_summary_json(&dir.join("summary.json"), &self.summary)?;
        crate::report::write_atomic(
            &dir.join("table.txt"),
            self.table(&crate::report::final_dir(dir)).as_bytes(),
        )?;
        Ok(crate::report::write_index_html(dir, "Chapter II: reference trajectories and kinetics")?)
    }

    /// The summary table `reproduce chapter2` prints (and writes to
    /// `table.txt`), naming `dir` as where the outputs are.
    pub fn table(&self, dir: &Path) -> String {
        use std::fmt::Write as _;
        let s = &self.summary;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "chapter2: {} ({} frames, {} leg, walking {:?})",
            s.input, s.frames, s.side, s.walking_direction
        );
        let _ = writeln!(o, "  complete strides (HS->HS)   {}", s.strides);
        let _ = writeln!(o, "  strides (TO->TO)            {}", s.strides_toe_off_to_toe_off);
        let _ = writeln!(o, "  marker samples gap-filled   {}", s.gap_samples_filled);
        if s.strides_excluded > 0 || s.gap_samples_unfilled > 0 {
            let _ = writeln!(o, "  marker samples left missing {}", s.gap_samples_unfilled);
            let _ = writeln!(o, "  strides left out (gaps)     {}", s.strides_excluded);
        }
        let _ = writeln!(o, "  subject dimensions (median over walking, MAD, IQR):");
        for (name, d) in DIMENSION_NAMES.iter().zip(&self.spread) {
            let _ = writeln!(
                o,
                "    {name:<3} {:>7.4} m   MAD {:.4} m   IQR {:.4} m",
                d.median_m, d.mad_m, d.iqr_m
            );
        }
        let _ = writeln!(o, "  IK RMS residual             {:.4} m", s.ik_rms_residual_m);
        for (m, r) in MARKER_NAMES.iter().zip(s.ik_rms_per_marker_m) {
            let _ = writeln!(o, "    {m:<4} {r:.4} m");
        }
        let _ = writeln!(
            o,
            "  IK solvers                  RMS (m)   evaluations   time (s)   max |dq| vs LM"
        );
        for r in &self.solvers {
            let dq = r.max_abs_difference_from_lm.iter().copied().fold(0.0, f64::max);
            let _ = writeln!(
                o,
                "    {:<36} {:.6}  {:>10}   {:>8.4}   {:.2e}",
                r.method, r.rms_residual_m, r.total_evaluations, r.wall_time_s, dq
            );
        }
        let _ = writeln!(
            o,
            "  knee flexion range          {:.1} .. {:.1} deg",
            s.knee_angle_range_deg[0], s.knee_angle_range_deg[1]
        );
        if let Some(p) = s.knee_peak_extensor_moment_n_m_per_kg {
            let _ = writeln!(o, "  knee peak extensor moment   {p:.3} N m/kg");
        }
        if let Some(d) = s.knee_angle_rms_difference_ik_vs_leg2d_deg {
            let _ = writeln!(o, "  knee angle, IK vs leg2d     {d:.2} deg RMS");
        }
        for (k, w) in s.knee_net_work_per_stride_j_per_kg.iter().enumerate() {
            let number = s.strides_used.get(k).copied().unwrap_or(k + 1);
            let _ = writeln!(o, "  knee net work, stride {number}     {w:.3} J/kg");
        }
        for d in &s.diagnostics {
            let _ = writeln!(o, "  {d}");
        }
        let _ = writeln!(o, "  outputs in {}", dir.display());
        o
    }
}
