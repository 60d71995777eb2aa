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

use gait_data::data_dirs::shared_data_dir_checked;
use gait_data::events::{Stride, StrideBoundary, strides};
use gait_data::foot::RobotLeg;
use gait_data::gaps::GapPolicy;
use gait_data::ik::{MarkerModel, WalkingDirection};
use gait_data::resample::THESIS_DECIMATION_FACTOR;
use gait_data::subject::{DimensionSpread, MARKER_NAMES};
use gait_data::table::Trial2d;
use serde::{Deserialize, Serialize};

use crate::report::{CsvTable, Figure};
use crate::trial::{LoadedTrial, SelectedStrides, TrialSpec, load, load_strides};
use crate::{Diagnostic, StudyError};

mod blocks;
mod files;
mod ik;
mod outputs;
mod selection;
mod summary;

use files::cc_stride;
use ik::{ik_residual_diagnostics, knee_range_diagnostic};
use outputs::{Joined, leg_markers, process_segments, solve_ik};
use selection::{Plan, check_decimation, plan, select_strides};

pub use blocks::{WHOLE_RECORD_BLOCK_STRIDES, Written, run_into};
pub use summary::{BlockOut, SolverRun, Summary};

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
    /// processes the whole record. With a selection, only the parts of the
    /// record around the selected strides are read
    /// ([`crate::trial::load_strides`]) and IK, splines and inverse
    /// dynamics run only on the selected strides' windows (adjacent strides
    /// as one segment), so a long trial costs what its selected strides
    /// cost; the inverse dynamics' filter then starts at each segment's
    /// edge, so a stride's kinetics differ slightly from those of the
    /// whole-record run.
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
    /// The bundled CSU trial ([`gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG`],
    /// right leg), decimation 3.
    pub fn bundled() -> Self {
        Self { trial: TrialSpec::bundled(), decimation: THESIS_DECIMATION_FACTOR, strides: None }
    }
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

/// What a run processes: the trial (for a `--strides` run, its first part
/// read, with the gaps of every part), the frame ranges (the record's
/// frames), the events (the record's), the heel-strike strides used (the
/// record's frames), the diagnostics, and the trial of each range.
struct Selection {
    loaded: LoadedTrial,
    ranges: Vec<Range<usize>>,
    events: Option<gait_data::events::GaitEvents>,
    used: Vec<Stride>,
    diagnostics: Vec<Diagnostic>,
    trials: Vec<Trial2d>,
}

/// The whole record: the frame ranges of [`plan`], each as a trial.
fn whole_record(loaded: LoadedTrial) -> Result<Selection, StudyError> {
    eprint!("chapter2: {}", loaded.gaps);
    let Plan { ranges, events, used, diagnostics } = plan(&loaded)?;
    let whole = ranges.len() == 1 && ranges[0] == (0..loaded.trial.len());
    let trials: Vec<Trial2d> = if whole {
        vec![loaded.trial.clone()]
    } else {
        ranges.iter().map(|r| loaded.trial.slice_frames(r.clone())).collect::<Result<_, _>>()?
    };
    Ok(Selection { loaded, ranges, events, used, diagnostics, trials })
}

/// The strides of a `--strides` run, each read with the record around it
/// ([`load_strides`]): each selected stride's closed window, adjacent
/// windows as one range, cut from the part of the record read around it.
fn selected_strides(selected: SelectedStrides) -> Result<Selection, StudyError> {
    selected_strides_reaching(selected, [false, false])
}

/// [`selected_strides`], with the first range reaching back to the
/// record's first frame (`to_record_edges[0]`) and the last range on to
/// its last frame (`to_record_edges[1]`) where the part read holds those
/// frames and no unfilled gap lies between: the first and last blocks of a
/// whole-record run in blocks process the record's edges as a run at once
/// does.
fn selected_strides_reaching(
    selected: SelectedStrides,
    to_record_edges: [bool; 2],
) -> Result<Selection, StudyError> {
    let mut diagnostics = Vec::new();
    let mut gaps = gait_data::gaps::GapReport {
        method: GapPolicy::default_for_markers().method,
        filled: Vec::new(),
        unfilled: Vec::new(),
    };
    for part in &selected.windows {
        eprint!("chapter2: frames {}..: {}", part.first_frame(), part.gaps);
        diagnostics.extend(plan(part)?.diagnostics);
        gaps.method = part.gaps.method;
        gaps.filled.extend(part.gaps.filled.iter().cloned());
        gaps.unfilled.extend(part.gaps.unfilled.iter().cloned());
    }
    let used: Vec<Stride> = selected.strides.iter().map(|s| s.record_stride).collect();
    let mut ranges = select_strides(&used);
    // The complete segment of the part holding record frame `k`, in record frames.
    let segment_at = |k: usize| {
        selected.windows.iter().find_map(|p| {
            let at = p.first_frame();
            crate::trial::complete_segments(p)
                .into_iter()
                .map(|g| g.start + at..g.end + at)
                .find(|g| g.start <= k && k < g.end)
        })
    };
    if let (true, Some(first)) = (to_record_edges[0], ranges.first_mut())
        && segment_at(first.start).is_some_and(|g| g.start == 0)
    {
        first.start = 0;
    }
    let record_end = selected.record_frames;
    if let (true, Some(last)) = (to_record_edges[1], ranges.last_mut())
        && segment_at(last.end - 1).is_some_and(|g| g.end == record_end)
    {
        last.end = record_end;
    }
    let mut trials = Vec::with_capacity(ranges.len());
    for r in &ranges {
        let part = selected
            .windows
            .iter()
            .find(|p| p.first_frame() <= r.start && r.end <= p.first_frame() + p.trial.len())
            .ok_or_else(|| StudyError::Trial {
                path: selected.windows[0].path.clone(),
                reason: format!("frames {}..{} lie in no part of the record read", r.start, r.end),
            })?;
        let at = part.first_frame();
        trials.push(part.trial.slice_frames(r.start - at..r.end - at)?);
    }
    let first = &selected.windows[0];
    let loaded = LoadedTrial { gaps, ..first.clone() };
    Ok(Selection { loaded, ranges, events: Some(selected.events), used, diagnostics, trials })
}

/// Runs Chapter II on the trial of `config` (module docs); progress on stderr.
///
/// # Errors
/// The trial's reader and gap errors, [`StudyError::NoCompleteStride`], and
/// the IK, alignment, spline and inverse-dynamics errors.
pub fn run(config: &Config) -> Result<Report, StudyError> {
    let spec = &config.trial;
    eprintln!("chapter2: reading {}", spec.resolved_path().display());
    let selection = match &config.strides {
        None => whole_record(load(spec)?)?,
        Some(numbers) => selected_strides(load_strides(spec, numbers)?)?,
    };
    run_selection(config, selection, true)
}

/// Chapter II on what `selection` holds; the CC stride too when `with_cc`.
fn run_selection(
    config: &Config,
    selection: Selection,
    with_cc: bool,
) -> Result<Report, StudyError> {
    let Selection { loaded, ranges, events, used, mut diagnostics, trials } = selection;
    check_decimation(&loaded.path, config.decimation, &ranges, &used)?;
    crate::diagnostic::print_all("chapter2", &diagnostics);
    let input = loaded.path.canonicalize().unwrap_or_else(|_| loaded.path.clone());
    let names = loaded.leg_markers.each_ref().map(String::as_str);
    let (markers, all_markers) = leg_markers(&trials, &names)?;

    // §2.2.1 subject dimensions (no standing trial: robust walking statistics).
    let subject = gait_data::subject::SubjectDimensions::from_walking(&all_markers)?;
    let dims = subject.dimensions;
    let direction = WalkingDirection::detect(&all_markers);
    let model = MarkerModel::new(&dims, direction)?;

    // §2.2.2 IK: LM (used), the thesis' fminsearch, and a tight Nelder-Mead.
    eprintln!("chapter2: IK of {} frames ({direction:?})", all_markers.len());
    let (ik, [lm_run, nm_thesis_run, nm_precise_run]) = solve_ik(&model, &markers)?;
    ik_residual_diagnostics(&loaded, &ik, &mut diagnostics);

    // §2.2.3 alignment, §2.2.4 resampling, and the inverse dynamics, per segment.
    let leg = RobotLeg::from_dimensions(&dims)?;
    let trunk = loaded.trunk_marker.clone();
    let segments =
        process_segments(config.decimation, &ranges, trials, &ik, direction, names, &trunk)?;
    let joined = Joined::new(&segments);
    let reference_csv = outputs::reference_csv(&joined, &leg)?;
    let residuals = outputs::residuals_csv(&ik)?;
    let subject_json = outputs::subject_json(&subject, &leg, direction);
    let ik_json = outputs::ik_json([&lm_run, &nm_thesis_run, &nm_precise_run]);

    // Gait events and strides from the vertical GRF.
    let list_used = !loaded.is_complete() || config.strides.is_some();
    let (events_json, n_to_strides) =
        outputs::events_json(events.as_ref(), &ranges, &used, list_used);

    // Inverse dynamics: knee/ankle moment and power.
    let kinetics = outputs::kinetics(&joined, &used, loaded.trial.body_mass_kg)?;
    if kinetics.is_none() {
        eprintln!(
            "chapter2: no force plate or no {} marker: kinetics skipped",
            trunk.as_deref().unwrap_or("trunk")
        );
    }
    let figure7 = outputs::figure7(&joined);

    // §2.1: the CC stride (Figure 3), when the shared data is there.
    let cc = match shared_data_dir_checked()? {
        _ if !with_cc => None,
        Some(dir) => Some(cc_stride(&dir)?),
        None => {
            eprintln!("chapter2: REGEN_LEG_DATA_DIR not set: the CC stride (Figure 3) is skipped");
            None
        }
    };

    let t = &joined.t;
    let knee_deg: Vec<f64> = joined.position(2).iter().map(|v| -v.to_degrees()).collect();
    knee_range_diagnostic(&loaded, t, &knee_deg, &mut diagnostics);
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
        frames: t.len(),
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
        knee_peak_extensor_moment_n_m_per_kg: kinetics.as_ref().map(|k| k.peak_extensor),
        knee_angle_rms_difference_ik_vs_leg2d_deg: kinetics
            .as_ref()
            .map(|k| k.knee_rms_difference_deg),
        knee_net_work_per_stride_j_per_kg: kinetics
            .as_ref()
            .map_or_else(Vec::new, |k| k.knee_work.clone()),
        cc_stride_processed: cc.is_some(),
        diagnostics,
        blocks: Vec::new(),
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
            kinetics: kinetics.map(|k| k.files),
            figure7,
            cc,
        },
    })
}
