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

use gait_data::alignment::{AlignedTrajectory, AlignmentOptions, ReferenceTrajectories, align};
use gait_data::data_dirs::shared_data_dir_checked;
use gait_data::events::{Stride, StrideBoundary, strides};
use gait_data::foot::RobotLeg;
use gait_data::gaps::GapPolicy;
use gait_data::ik::{IkMethod, MarkerModel, WalkingDirection};
use gait_data::inverse_dynamics::{
    InverseDynamics, InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d,
};
use gait_data::resample::THESIS_DECIMATION_FACTOR;
use gait_data::subject::{DIMENSION_NAMES, DimensionSpread, LegMarkers, MARKER_NAMES};
use gait_data::table::Trial2d;
use serde::{Deserialize, Serialize};

use crate::report::{CsvTable, Figure, LinePlot};
use crate::trial::{LoadedTrial, SelectedStrides, TrialSpec, load, load_strides};
use crate::{Diagnostic, StudyError};

mod blocks;
mod files;
mod ik;
mod selection;
mod summary;

use files::cc_stride;
use ik::{ik_residual_diagnostics, knee_range_diagnostic, run_solver};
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
                let c =
                    InverseDynamicsConfig::leg2d(LEG2D_CUTOFF_HZ, [sho, gtro, lek, lm, hee, mt5]);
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
            "threshold_n": crate::events::EVENT_LEVEL_N,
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
        _ if !with_cc => None,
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
            kinetics,
            figure7,
            cc,
        },
    })
}
