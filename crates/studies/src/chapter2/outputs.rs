//! The per-segment part of a Chapter II run and what is built from it: IK
//! of the three solvers (thesis §2.2.2), alignment (§2.2.3), resampling
//! (§2.2.4) and inverse dynamics per segment, then the reference and
//! residual tables, the subject, IK and event JSON, the kinetics table and
//! figure, and Figure 7, each joined over the segments.

use std::ops::Range;

use gait_data::alignment::{AlignedTrajectory, AlignmentOptions, ReferenceTrajectories, align};
use gait_data::events::{GaitEvents, Stride, StrideBoundary, strides};
use gait_data::foot::RobotLeg;
use gait_data::ik::{IkMethod, IkSolution, MarkerModel, WalkingDirection};
use gait_data::inverse_dynamics::{
    InverseDynamics, InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d,
};
use gait_data::resample::ResampledSignal;
use gait_data::subject::{DIMENSION_NAMES, LegMarkers, MARKER_NAMES, SubjectEstimate};
use gait_data::table::Trial2d;

use super::ik::run_solver;
use super::summary::SolverRun;
use crate::StudyError;
use crate::report::{CsvTable, Figure, LinePlot};

/// Per-segment results.
pub(super) struct Segment {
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

/// `f(k)` for `k` in `0..len`, as a table column.
fn col(f: &dyn Fn(usize) -> f64, len: usize) -> Vec<f64> {
    (0..len).map(f).collect()
}

/// Each trial's leg markers (named `names`), and all of them joined (the
/// frames the subject dimensions and the walking direction come from).
pub(super) fn leg_markers(
    trials: &[Trial2d],
    names: &[&str; 5],
) -> Result<(Vec<LegMarkers>, LegMarkers), StudyError> {
    let markers: Vec<LegMarkers> =
        trials.iter().map(|t| LegMarkers::from_trial_named(t, names)).collect::<Result<_, _>>()?;
    let all_markers = if let [one] = &markers[..] {
        one.clone()
    } else {
        LegMarkers {
            time_s: markers.iter().flat_map(|m| m.time_s.iter().copied()).collect(),
            frames: markers.iter().flat_map(|m| m.frames.iter().cloned()).collect(),
        }
    };
    Ok((markers, all_markers))
}

/// §2.2.2 IK with the three solvers: Levenberg-Marquardt (the solution
/// used), the thesis' fminsearch, and a tight Nelder-Mead, the last two
/// compared with the first.
pub(super) fn solve_ik(
    model: &MarkerModel,
    markers: &[LegMarkers],
) -> Result<(Vec<IkSolution>, [SolverRun; 3]), StudyError> {
    let (ik, lm_run) =
        run_solver("levenberg_marquardt", model, markers, &IkMethod::levenberg_marquardt(), None)?;
    let (_, nm_thesis_run) = run_solver(
        "nelder_mead_fminsearch_defaults",
        model,
        markers,
        &IkMethod::thesis_nelder_mead(),
        Some(&ik),
    )?;
    let (_, nm_precise_run) = run_solver(
        "nelder_mead_tight_absolute_simplex",
        model,
        markers,
        &IkMethod::precise_nelder_mead(),
        Some(&ik),
    )?;
    Ok((ik, [lm_run, nm_thesis_run, nm_precise_run]))
}

/// §2.2.3 alignment, §2.2.4 resampling, and the Winter/`leg2d` inverse
/// dynamics of each segment; the inverse dynamics only where the force
/// plate is known throughout and the trunk marker `trunk` is there.
pub(super) fn process_segments(
    decimation: usize,
    ranges: &[Range<usize>],
    trials: Vec<Trial2d>,
    ik: &[IkSolution],
    direction: WalkingDirection,
    names: [&str; 5],
    trunk: &Option<String>,
) -> Result<Vec<Segment>, StudyError> {
    let mut segments = Vec::with_capacity(trials.len());
    for ((range, trial), sol) in ranges.iter().zip(trials).zip(ik) {
        let aligned = align(sol, direction, AlignmentOptions::lab_origin())?;
        let reference = ReferenceTrajectories::from_aligned(&aligned, decimation)?;
        let grf_known = trial
            .force_plate
            .as_ref()
            .is_some_and(|p| p.fx_n.iter().chain(&p.fy_n).chain(&p.mz_nm).all(|v| v.is_finite()));
        let id = match (&trial.force_plate, trunk) {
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
    Ok(segments)
}

/// The reference samples of all segments one after the other: their time
/// column and each segment's length, for joined columns and pen-up plots.
pub(super) struct Joined<'a> {
    segments: &'a [Segment],
    /// Time of each reference sample (s).
    pub(super) t: Vec<f64>,
    lens: Vec<usize>,
}

impl<'a> Joined<'a> {
    /// The segments' reference samples joined.
    pub(super) fn new(segments: &'a [Segment]) -> Self {
        let t = concat(segments.iter().map(|s| s.reference.time_s.clone()));
        let lens = segments.iter().map(|s| s.reference.time_s.len()).collect();
        Self { segments, t, lens }
    }

    /// `v` with the pen lifted between segments ([`pen_up`]).
    fn pr(&self, v: &[f64]) -> Vec<f64> {
        pen_up(v, &self.lens)
    }

    /// Joint `j`'s signal `f` (position, velocity or acceleration), joined.
    fn joint(&self, j: usize, f: fn(&ResampledSignal) -> &Vec<f64>) -> Vec<f64> {
        concat(self.segments.iter().map(|s| f(&s.reference.joints[j]).clone()))
    }

    /// Joint `j`'s spline position, joined.
    pub(super) fn position(&self, j: usize) -> Vec<f64> {
        self.joint(j, |s| &s.position)
    }
}

/// `reference.csv`: time, q, q', q'' of each joint, heel and toe (thesis
/// (2.19)-(2.22)) and the discarded hip x, joined over the segments.
pub(super) fn reference_csv(joined: &Joined, leg: &RobotLeg) -> Result<CsvTable, StudyError> {
    let segments = joined.segments;
    let n = joined.t.len();
    let heel: Vec<[f64; 2]> = segments
        .iter()
        .flat_map(|s| (0..s.reference.time_s.len()).map(|k| leg.heel(&s.reference.position(k))))
        .collect();
    let toe: Vec<[f64; 2]> = segments
        .iter()
        .flat_map(|s| (0..s.reference.time_s.len()).map(|k| leg.toe(&s.reference.position(k))))
        .collect();
    let joint_names = ["q1_hip_height", "q2_hip_angle", "q3_knee_angle", "q4_ankle_angle"];
    let units = [
        ("m", "m_per_s", "m_per_s2"),
        ("rad", "rad_per_s", "rad_per_s2"),
        ("rad", "rad_per_s", "rad_per_s2"),
        ("rad", "rad_per_s", "rad_per_s2"),
    ];
    let mut reference_csv = CsvTable::new().column("time_s", &joined.t)?;
    for (j, (name, (u, du, ddu))) in joint_names.iter().zip(units).enumerate() {
        reference_csv = reference_csv
            .column(&format!("{name}_{u}"), &joined.position(j))?
            .column(&format!("{name}_velocity_{du}"), &joined.joint(j, |s| &s.velocity))?
            .column(&format!("{name}_acceleration_{ddu}"), &joined.joint(j, |s| &s.acceleration))?;
    }
    Ok(reference_csv
        .column("heel_x_m", &col(&|k| heel[k][0], n))?
        .column("heel_z_m", &col(&|k| heel[k][1], n))?
        .column("toe_x_m", &col(&|k| toe[k][0], n))?
        .column("toe_z_m", &col(&|k| toe[k][1], n))?
        .column(
            "discarded_hip_x_m",
            &concat(segments.iter().map(|s| s.aligned.discarded_hip_x_m.clone())),
        )?)
}

/// The IK residual table: each marker's residual and the cost per frame.
pub(super) fn residuals_csv(ik: &[IkSolution]) -> Result<CsvTable, StudyError> {
    let ik_frames: Vec<&gait_data::ik::FrameSolution> = ik.iter().flat_map(|s| &s.frames).collect();
    let mut residuals =
        CsvTable::new().column("time_s", &concat(ik.iter().map(|s| s.time_s.clone())))?;
    for (i, m) in MARKER_NAMES.iter().enumerate() {
        residuals = residuals.column(
            &format!("{m}_residual_m"),
            &col(&|k| ik_frames[k].marker_residuals_m[i], ik_frames.len()),
        )?;
    }
    Ok(residuals.column("cost_m2", &col(&|k| ik_frames[k].cost_m2, ik_frames.len()))?)
}

/// `subject.json`: the §2.2.1 dimensions, their spread and the robot leg.
pub(super) fn subject_json(
    subject: &SubjectEstimate,
    leg: &RobotLeg,
    direction: WalkingDirection,
) -> serde_json::Value {
    serde_json::json!({
        "method": subject.method,
        "frames": subject.frames,
        "dimensions_m": subject.dimensions,
        "spread": DIMENSION_NAMES.iter().zip(&subject.spread).map(|(n, s)| (n.to_string(), s)).collect::<std::collections::BTreeMap<_, _>>(),
        "robot_leg": leg,
        "walking_direction": direction,
        "note": "no standing trial: medians over the walking trial of rotation-invariant forms of (2.1)-(2.6); l4 = |MT5-HEE|, ah = distance of LM from the HEE-MT5 line",
    })
}

/// `ik.json`: the three solvers' runs.
pub(super) fn ik_json(runs: [&SolverRun; 3]) -> serde_json::Value {
    serde_json::json!({
        "marker_order": MARKER_NAMES,
        "used": "levenberg_marquardt",
        "solvers": runs,
        "initial_guess": "thesis standing q = [0 1 -pi/2 0 pi/2] (foot -pi/2 for a -x walker), then warm start",
    })
}

/// `events.json` (gait events and strides from the vertical GRF) and the
/// number of toe-off strides inside the processed ranges; the heel-strike
/// strides used are listed when `list_used`.
pub(super) fn events_json(
    events: Option<&GaitEvents>,
    ranges: &[Range<usize>],
    used: &[Stride],
    list_used: bool,
) -> (serde_json::Value, usize) {
    let Some(ev) = events else {
        return (serde_json::json!({ "force_plate": false }), 0);
    };
    let hs = strides(ev, StrideBoundary::HeelStrike);
    let to: Vec<Stride> = strides(ev, StrideBoundary::ToeOff)
        .into_iter()
        .filter(|s| ranges.iter().any(|r| r.start <= s.samples().start && s.samples().end <= r.end))
        .collect();
    let n_to_strides = to.len();
    let mut events_json = serde_json::json!({
        "force_plate": true,
        "threshold_n": crate::events::EVENT_LEVEL_N,
        "events": ev.events.iter().map(|e| serde_json::json!({"kind": format!("{:?}", e.kind), "time_s": e.time_s, "index": e.index})).collect::<Vec<_>>(),
        "strides_heel_strike": hs,
        "strides_toe_off": to,
    });
    if list_used {
        events_json["strides_heel_strike_used"] = serde_json::json!(used);
    }
    (events_json, n_to_strides)
}

/// The kinetics of a run: its table and figure and the knee numbers of
/// the summary.
pub(super) struct Kinetics {
    /// `kinetics.csv` and its figure.
    pub(super) files: (CsvTable, Figure),
    /// Peak knee extensor moment (N m/kg).
    pub(super) peak_extensor: f64,
    /// RMS difference of the IK knee angle from the `leg2d` one (deg).
    pub(super) knee_rms_difference_deg: f64,
    /// Knee net work of each stride used (J/kg).
    pub(super) knee_work: Vec<f64>,
}

/// The inverse-dynamics columns joined over the segments.
struct KineticsColumns {
    id_t: Vec<f64>,
    knee_m: Vec<f64>,
    knee_p: Vec<f64>,
    knee_a: Vec<f64>,
    ankle_m: Vec<f64>,
    ankle_p: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    id_lens: Vec<usize>,
}

/// Knee and ankle moment and power (inverse dynamics) when every segment
/// has them, `None` otherwise.
pub(super) fn kinetics(
    joined: &Joined,
    used: &[Stride],
    mass: f64,
) -> Result<Option<Kinetics>, StudyError> {
    let segments = joined.segments;
    if !segments.iter().all(|s| s.id.is_some()) {
        return Ok(None);
    }
    let ids: Vec<&InverseDynamics> = segments.iter().filter_map(|s| s.id.as_ref()).collect();
    let id_t = concat(ids.iter().map(|id| id.time_s.clone()));
    let knee_m = concat(ids.iter().map(|id| id.knee.moment_nm_per_kg.clone()));
    let knee_p = concat(ids.iter().map(|id| id.knee.power_w_per_kg.clone()));
    let knee_a = concat(ids.iter().map(|id| id.knee.angle_rad.clone()));
    let ankle_m = concat(ids.iter().map(|id| id.ankle.moment_nm_per_kg.clone()));
    let ankle_p = concat(ids.iter().map(|id| id.ankle.power_w_per_kg.clone()));
    let fp = |f: fn(&gait_data::table::ForcePlate2d) -> &Vec<f64>| {
        concat(segments.iter().filter_map(|s| s.trial.force_plate.as_ref().map(|p| f(p).clone())))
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
    let q3 = joined.position(2);
    let sq: f64 = knee_a.iter().zip(&q3).map(|(a, q3)| (a + q3).powi(2)).sum();
    let knee_rms_difference_deg = (sq / joined.t.len() as f64).sqrt().to_degrees();
    let peak_extensor = -knee_m.iter().fold(f64::INFINITY, |a, &v| a.min(v));
    let knee_work = knee_work_per_stride(segments, used);
    let id_lens: Vec<usize> = ids.iter().map(|id| id.time_s.len()).collect();
    let columns =
        KineticsColumns { id_t, knee_m, knee_p, knee_a, ankle_m, ankle_p, fx, fy, id_lens };
    let figure = kinetics_figure(joined, &columns, &q3);
    Ok(Some(Kinetics { files: (csv, figure), peak_extensor, knee_rms_difference_deg, knee_work }))
}

/// Knee net work of each stride used (J/kg): the trapezoidal integral of
/// the knee power over the stride, in the segment holding it.
fn knee_work_per_stride(segments: &[Segment], used: &[Stride]) -> Vec<f64> {
    let mut knee_work = Vec::new();
    for s in used {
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
    knee_work
}

/// The kinetics figure: knee and ankle moment and power, the GRF, and the
/// IK knee flexion (`-q3`) against the `leg2d` one.
fn kinetics_figure(joined: &Joined, c: &KineticsColumns, q3: &[f64]) -> Figure {
    let pk = |v: &[f64]| pen_up(v, &c.id_lens);
    let pr = |v: &[f64]| joined.pr(v);
    let t = &joined.t;
    Figure::new(2)
        .panel(LinePlot::new("Knee moment (flexion +)", "time (s)", "N m/kg").series(
            "knee",
            &pk(&c.id_t),
            &pk(&c.knee_m),
        ))
        .panel(LinePlot::new("Knee power", "time (s)", "W/kg").series(
            "knee",
            &pk(&c.id_t),
            &pk(&c.knee_p),
        ))
        .panel(LinePlot::new("Ankle moment (plantarflexion +)", "time (s)", "N m/kg").series(
            "ankle",
            &pk(&c.id_t),
            &pk(&c.ankle_m),
        ))
        .panel(LinePlot::new("Ankle power", "time (s)", "W/kg").series(
            "ankle",
            &pk(&c.id_t),
            &pk(&c.ankle_p),
        ))
        .panel(
            LinePlot::new("Ground reaction force", "time (s)", "N")
                .series("vertical", &pk(&c.id_t), &pk(&c.fy))
                .series("forward", &pk(&c.id_t), &pk(&c.fx)),
        )
        .panel(
            LinePlot::new("Knee flexion: IK (-q3) vs leg2d", "time (s)", "rad")
                .series("-q3 (IK, spline)", &pr(t), &pr(&q3.iter().map(|v| -v).collect::<Vec<_>>()))
                .dashed_series(
                    &format!("leg2d ({LEG2D_CUTOFF_HZ} Hz)"),
                    &pk(&c.id_t),
                    &pk(&c.knee_a),
                ),
        )
}

/// Figure 7: q, q', q'' of each joint, with the IK samples behind the spline.
pub(super) fn figure7(joined: &Joined) -> Figure {
    let pr = |v: &[f64]| joined.pr(v);
    let t = &joined.t;
    let mut figure7 = Figure::new(3);
    let titles = ["q1 hip height", "q2 hip angle", "q3 knee angle", "q4 ankle angle"];
    for (j, title) in titles.iter().enumerate() {
        let unit = if j == 0 { "m" } else { "rad" };
        let raw: Vec<f64> =
            joined.segments.iter().flat_map(|s| s.aligned.q.iter().map(|q| q[j])).collect();
        figure7 = figure7
            .panel(
                LinePlot::new(&format!("{title} (position)"), "time (s)", unit)
                    .dashed_series("IK", &pr(t), &pr(&raw))
                    .series("spline (decimated)", &pr(t), &pr(&joined.position(j))),
            )
            .panel(
                LinePlot::new(&format!("{title} (velocity)"), "time (s)", &format!("{unit}/s"))
                    .series("spline", &pr(t), &pr(&joined.joint(j, |s| &s.velocity))),
            )
            .panel(
                LinePlot::new(
                    &format!("{title} (acceleration)"),
                    "time (s)",
                    &format!("{unit}/s²"),
                )
                .series(
                    "spline",
                    &pr(t),
                    &pr(&joined.joint(j, |s| &s.acceleration)),
                ),
            );
    }
    figure7
}
