//! Chapter 2 reproduction: raw gait-lab recordings in, robot-frame reference
//! trajectories, moments and powers out (thesis Ch. II).
//!
//! ```text
//! reproduce chapter2 [--input FILE --mass KG] [--side R|L | --markers GTRO,LEK,LM,HEE,MT5[,SHO]] [--decimation N]
//! ```
//!
//! Without `--input` it runs on the bundled CSU trial (67.2 kg). The
//! pipeline: read (any format `gait_data::readers::read_trial2d` accepts),
//! fill short marker gaps, subject dimensions (2.1)-(2.6) from robust
//! statistics over the walking trial, IK (2.7)-(2.18) by Levenberg-Marquardt
//! (with the thesis' Nelder-Mead run alongside for comparison), alignment to
//! the hip-robot coordinates (§2.2.3), decimate-by-3 spline derivatives
//! (§2.2.4), heel and toe (2.19)-(2.22), gait events and strides from the
//! vertical GRF, and Winter/`leg2d` inverse dynamics for the knee and ankle
//! moments and powers. When the shared data folder is available
//! (`REGEN_LEG_DATA_DIR`), the CC stride of §2.1 is processed as well
//! (Figure 3).
//!
//! Outputs (atomic) under `target/reproduce/chapter2/`:
//! `reference_trajectories.csv`, `kinetics.csv`, `ik_residuals.csv`,
//! `events.json`, `subject.json`, `ik.json`, `summary.json`,
//! `figure7_reference_trajectories.svg`, `figure_kinetics.svg`, and with the
//! shared data `cc_knee_reference.csv`, `figure3_cc_spline.svg`.

use std::error::Error;
use std::path::{Path, PathBuf};
use std::time::Instant;

use gait_data::alignment::{AlignmentOptions, ReferenceTrajectories, align};
use gait_data::data_dirs::{bundled_csu_trial, shared_data_dir};
use gait_data::events::{EventConfig, StrideBoundary, detect_events, strides};
use gait_data::foot::RobotLeg;
use gait_data::gaps::{GapPolicy, fill_trial_gaps};
use gait_data::ik::{
    IkMethod, IkSolution, InitialGuess, MarkerModel, WalkingDirection, solve_trial,
};
use gait_data::inverse_dynamics::{InverseDynamicsConfig, inverse_dynamics_2d};
use gait_data::readers::orthotrak::read_cc_knee_stride;
use gait_data::readers::read_trial2d;
use gait_data::readers::winter::read_winter_trial;
use gait_data::resample::{THESIS_DECIMATION_FACTOR, resample_signal};
use gait_data::spline::SplineDerivatives;
use gait_data::subject::{DIMENSION_NAMES, LegMarkers, MARKER_NAMES, SubjectDimensions};
use serde::Serialize;
use studies::report::{CsvTable, Figure, LinePlot, output_dir, write_json};

/// Body mass of the bundled CSU trial's subject (kg), from its test script.
const BUNDLED_MASS_KG: f64 = 67.2;
/// Low-pass cutoff of the inverse dynamics (Hz), as the CSU lab's test uses.
const ID_CUTOFF_HZ: f64 = 6.0;

struct Args {
    input: PathBuf,
    mass_kg: f64,
    side: Option<String>,
    markers: Option<Vec<String>>,
    decimation: usize,
}

fn parse_args(args: &[String]) -> Result<Args, Box<dyn Error>> {
    let mut input = None;
    let mut mass = None;
    let mut side = None;
    let mut markers = None;
    let mut decimation = THESIS_DECIMATION_FACTOR;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value =
            |name: &str| it.next().cloned().ok_or_else(|| format!("`{name}` needs a value"));
        match a.as_str() {
            "--input" => input = Some(PathBuf::from(value("--input")?)),
            "--mass" => {
                let v = value("--mass")?;
                mass =
                    Some(v.parse::<f64>().map_err(|_| format!("--mass: `{v}` is not a number"))?);
            }
            "--side" => side = Some(value("--side")?),
            "--markers" => {
                let v: Vec<String> =
                    value("--markers")?.split(',').map(|s| s.trim().to_owned()).collect();
                if !(v.len() == 5 || v.len() == 6) {
                    return Err(format!("--markers needs 5 or 6 comma-separated names (GTRO,LEK,LM,HEE,MT5[,SHO]), got {}", v.len()).into());
                }
                markers = Some(v);
            }
            "--decimation" => {
                let v = value("--decimation")?;
                decimation =
                    v.parse().map_err(|_| format!("--decimation: `{v}` is not a whole number"))?;
            }
            "-h" | "--help" => {
                return Err("usage: reproduce chapter2 [--input FILE --mass KG] [--side R|L | --markers GTRO,LEK,LM,HEE,MT5[,SHO]] [--decimation N]".into());
            }
            other => return Err(format!("chapter2: unknown argument `{other}`").into()),
        }
    }
    let (input, mass_kg) = match (input, mass) {
        (None, None) => (bundled_csu_trial(), BUNDLED_MASS_KG),
        (Some(i), Some(m)) => (i, m),
        (Some(_), None) => return Err("--input needs --mass KG (the subject's body mass)".into()),
        (None, Some(_)) => return Err("--mass is only meaningful with --input FILE".into()),
    };
    if !(mass_kg.is_finite() && mass_kg > 0.0) {
        return Err(format!("--mass must be positive, got {mass_kg}").into());
    }
    Ok(Args { input, mass_kg, side, markers, decimation })
}

/// One solver's run over the whole trial, for the comparison in `ik.json`.
#[derive(Serialize)]
struct SolverRun {
    method: &'static str,
    rms_residual_m: f64,
    rms_per_marker_m: [f64; 5],
    total_evaluations: usize,
    unconverged_frames: usize,
    wall_time_s: f64,
    max_abs_difference_from_lm: [f64; 5],
}

#[derive(Serialize)]
struct Summary {
    input: String,
    body_mass_kg: f64,
    frames: usize,
    side: String,
    walking_direction: WalkingDirection,
    strides: usize,
    strides_toe_off_to_toe_off: usize,
    ik_rms_residual_m: f64,
    ik_rms_per_marker_m: [f64; 5],
    ik_marker_order: [&'static str; 5],
    ik_solver: &'static str,
    decimation_factor: usize,
    gap_samples_filled: usize,
    dimensions: SubjectDimensions,
    knee_angle_range_deg: [f64; 2],
    knee_peak_extensor_moment_n_m_per_kg: Option<f64>,
    knee_angle_rms_difference_ik_vs_leg2d_deg: Option<f64>,
    knee_net_work_per_stride_j_per_kg: Vec<f64>,
    cc_stride_processed: bool,
}

fn angle_difference(k: usize, a: f64, b: f64) -> f64 {
    let d = a - b;
    if k < 2 {
        d.abs()
    } else {
        (d - std::f64::consts::TAU * (d / std::f64::consts::TAU).round()).abs()
    }
}

fn run_solver(
    name: &'static str,
    model: &MarkerModel,
    markers: &LegMarkers,
    method: &IkMethod,
    reference: Option<&IkSolution>,
) -> Result<(IkSolution, SolverRun), Box<dyn Error>> {
    let start = Instant::now();
    let sol = solve_trial(model, markers, method, InitialGuess::ThesisStanding)?;
    let wall_time_s = start.elapsed().as_secs_f64();
    let mut diff = [0.0_f64; 5];
    if let Some(r) = reference {
        for (a, b) in sol.frames.iter().zip(&r.frames) {
            for (k, d) in diff.iter_mut().enumerate() {
                *d = d.max(angle_difference(k, a.q[k], b.q[k]));
            }
        }
    }
    let run = SolverRun {
        method: name,
        rms_residual_m: sol.rms_m,
        rms_per_marker_m: sol.rms_per_marker_m,
        total_evaluations: sol.frames.iter().map(|f| f.evaluations).sum(),
        unconverged_frames: sol.unconverged_frames,
        wall_time_s,
        max_abs_difference_from_lm: diff,
    };
    Ok((sol, run))
}

pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
    let mut args = parse_args(args)?;
    args.input = args.input.canonicalize().unwrap_or(args.input);
    let out = output_dir("chapter2");
    std::fs::create_dir_all(&out)?;
    let out = out.canonicalize().unwrap_or(out);
    eprintln!("chapter2: reading {}", args.input.display());
    let mut trial = read_any_trial(&args.input, args.mass_kg)?;

    // The leg's markers: named with --markers, or a side prefix (given or
    // detected) on GTRO, LEK, LM, HEE, MT5 (+ SHO), or Winter's names.
    let (label, leg_names, shoulder) = leg_marker_names(&args, &trial)?;
    let mut fill_names: Vec<&str> = leg_names.iter().map(String::as_str).collect();
    if trial.markers.contains_key(&shoulder) {
        fill_names.push(&shoulder);
    }
    let gaps = fill_trial_gaps(&mut trial, &fill_names, &GapPolicy::default_for_markers())?;
    eprint!("chapter2: {gaps}");
    let markers = LegMarkers::from_trial_named(&trial, &leg_names.each_ref().map(String::as_str))?;
    let side = label;

    // §2.2.1 subject dimensions (no standing trial: robust walking statistics).
    let subject = SubjectDimensions::from_walking(&markers)?;
    let dims = subject.dimensions;
    let direction = WalkingDirection::detect(&markers);
    let model = MarkerModel::new(&dims, direction)?;

    // §2.2.2 IK: LM (used), the thesis' fminsearch, and a tight Nelder-Mead.
    eprintln!("chapter2: IK of {} frames ({direction:?})", markers.len());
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

    // §2.2.3 alignment and §2.2.4 resampling.
    let aligned = align(&ik, direction, AlignmentOptions::lab_origin())?;
    let reference = ReferenceTrajectories::from_aligned(&aligned, args.decimation)?;
    let leg = RobotLeg::from_dimensions(&dims)?;
    let t = &reference.time_s;
    let n = t.len();
    let col = |f: &dyn Fn(usize) -> f64| (0..n).map(f).collect::<Vec<f64>>();
    let heel: Vec<[f64; 2]> = (0..n).map(|k| leg.heel(&reference.position(k))).collect();
    let toe: Vec<[f64; 2]> = (0..n).map(|k| leg.toe(&reference.position(k))).collect();

    let names = ["q1_hip_height", "q2_hip_angle", "q3_knee_angle", "q4_ankle_angle"];
    let units = [
        ("m", "m_per_s", "m_per_s2"),
        ("rad", "rad_per_s", "rad_per_s2"),
        ("rad", "rad_per_s", "rad_per_s2"),
        ("rad", "rad_per_s", "rad_per_s2"),
    ];
    let mut csv = CsvTable::new().column("time_s", t)?;
    for (j, (name, (u, du, ddu))) in names.iter().zip(units).enumerate() {
        csv = csv.column(&format!("{name}_{u}"), &reference.joints[j].position)?;
        csv = csv.column(&format!("{name}_velocity_{du}"), &reference.joints[j].velocity)?;
        csv =
            csv.column(&format!("{name}_acceleration_{ddu}"), &reference.joints[j].acceleration)?;
    }
    csv = csv
        .column("heel_x_m", &col(&|k| heel[k][0]))?
        .column("heel_z_m", &col(&|k| heel[k][1]))?
        .column("toe_x_m", &col(&|k| toe[k][0]))?
        .column("toe_z_m", &col(&|k| toe[k][1]))?
        .column("discarded_hip_x_m", &aligned.discarded_hip_x_m)?;
    csv.write(&out.join("reference_trajectories.csv"))?;

    let mut res = CsvTable::new().column("time_s", &ik.time_s)?;
    for (i, m) in MARKER_NAMES.iter().enumerate() {
        res =
            res.column(&format!("{m}_residual_m"), &col(&|k| ik.frames[k].marker_residuals_m[i]))?;
    }
    res = res.column("cost_m2", &col(&|k| ik.frames[k].cost_m2))?;
    res.write(&out.join("ik_residuals.csv"))?;

    write_json(
        &out.join("subject.json"),
        &serde_json::json!({
            "method": subject.method,
            "frames": subject.frames,
            "dimensions_m": dims,
            "spread": DIMENSION_NAMES.iter().zip(&subject.spread).map(|(n, s)| (n.to_string(), s)).collect::<std::collections::BTreeMap<_, _>>(),
            "robot_leg": leg,
            "walking_direction": direction,
            "note": "no standing trial: medians over the walking trial of rotation-invariant forms of (2.1)-(2.6); l4 = |MT5-HEE|, ah = distance of LM from the HEE-MT5 line",
        }),
    )?;
    write_json(
        &out.join("ik.json"),
        &serde_json::json!({
            "marker_order": MARKER_NAMES,
            "used": "levenberg_marquardt",
            "solvers": [&lm_run, &nm_thesis_run, &nm_precise_run],
            "initial_guess": "thesis standing q = [0 1 -pi/2 0 pi/2] (foot -pi/2 for a -x walker), then warm start",
        }),
    )?;

    // Gait events and strides from the vertical GRF.
    let (mut n_strides, mut n_to_strides, mut stride_list) = (0, 0, Vec::new());
    let mut events_json = serde_json::json!({ "force_plate": false });
    if let Some(fp) = &trial.force_plate {
        let ev =
            detect_events(&trial.source, &trial.time_s, &fp.fy_n, &EventConfig::default_50n())?;
        let hs = strides(&ev, StrideBoundary::HeelStrike);
        let to = strides(&ev, StrideBoundary::ToeOff);
        n_strides = hs.len();
        n_to_strides = to.len();
        stride_list = hs.clone();
        events_json = serde_json::json!({
            "force_plate": true,
            "threshold_n": 50.0,
            "events": ev.events.iter().map(|e| serde_json::json!({"kind": format!("{:?}", e.kind), "time_s": e.time_s, "index": e.index})).collect::<Vec<_>>(),
            "strides_heel_strike": hs,
            "strides_toe_off": to,
        });
    }
    write_json(&out.join("events.json"), &events_json)?;

    // Inverse dynamics (knee/ankle moment and power) when the shoulder and the force plate exist.
    let mut kin_plot = None;
    let mut peak_ext = None;
    let mut knee_rms_diff = None;
    let mut knee_work = Vec::new();
    if trial.force_plate.is_some() && trial.markers.contains_key(&shoulder) {
        let [gtro, lek, lm, hee, mt5] = leg_names.each_ref().map(String::as_str);
        let config =
            InverseDynamicsConfig::leg2d(ID_CUTOFF_HZ, [&shoulder, gtro, lek, lm, hee, mt5]);
        let id = inverse_dynamics_2d(&trial, &config)?;
        let fp = trial.force_plate.as_ref().ok_or("force plate vanished")?;
        let mass = args.mass_kg;
        CsvTable::new()
            .column("time_s", &id.time_s)?
            .column("knee_moment_flexion_positive_N_m_per_kg", &id.knee.moment_nm_per_kg)?
            .column(
                "knee_moment_flexion_positive_N_m",
                &id.knee.moment_nm_per_kg.iter().map(|v| v * mass).collect::<Vec<_>>(),
            )?
            .column("knee_power_W_per_kg", &id.knee.power_w_per_kg)?
            .column("ankle_moment_plantarflexion_positive_N_m_per_kg", &id.ankle.moment_nm_per_kg)?
            .column(
                "ankle_moment_plantarflexion_positive_N_m",
                &id.ankle.moment_nm_per_kg.iter().map(|v| v * mass).collect::<Vec<_>>(),
            )?
            .column("ankle_power_W_per_kg", &id.ankle.power_w_per_kg)?
            .column("knee_flexion_angle_leg2d_rad", &id.knee.angle_rad)?
            .column("grf_forward_N", &fp.fx_n)?
            .column("grf_vertical_N", &fp.fy_n)?
            .column("grf_moment_z_about_lab_origin_N_m", &fp.mz_nm)?
            .write(&out.join("kinetics.csv"))?;
        let sq: f64 = id
            .knee
            .angle_rad
            .iter()
            .zip(&reference.joints[2].position)
            .map(|(a, q3)| (a + q3).powi(2))
            .sum();
        knee_rms_diff = Some((sq / n as f64).sqrt().to_degrees());
        peak_ext = Some(-id.knee.moment_nm_per_kg.iter().fold(f64::INFINITY, |a, &v| a.min(v)));
        for s in &stride_list {
            let r = s.samples();
            let w: f64 = r
                .clone()
                .skip(1)
                .map(|k| {
                    0.5 * (id.knee.power_w_per_kg[k] + id.knee.power_w_per_kg[k - 1])
                        * (id.time_s[k] - id.time_s[k - 1])
                })
                .sum();
            knee_work.push(w);
        }
        kin_plot = Some(
            Figure::new(2)
                .panel(LinePlot::new("Knee moment (flexion +)", "time (s)", "N m/kg").series(
                    "knee",
                    &id.time_s,
                    &id.knee.moment_nm_per_kg,
                ))
                .panel(LinePlot::new("Knee power", "time (s)", "W/kg").series(
                    "knee",
                    &id.time_s,
                    &id.knee.power_w_per_kg,
                ))
                .panel(
                    LinePlot::new("Ankle moment (plantarflexion +)", "time (s)", "N m/kg").series(
                        "ankle",
                        &id.time_s,
                        &id.ankle.moment_nm_per_kg,
                    ),
                )
                .panel(LinePlot::new("Ankle power", "time (s)", "W/kg").series(
                    "ankle",
                    &id.time_s,
                    &id.ankle.power_w_per_kg,
                ))
                .panel(
                    LinePlot::new("Ground reaction force", "time (s)", "N")
                        .series("vertical", &trial.time_s, &fp.fy_n)
                        .series("forward", &trial.time_s, &fp.fx_n),
                )
                .panel(
                    LinePlot::new("Knee flexion: IK (-q3) vs leg2d", "time (s)", "rad")
                        .series(
                            "-q3 (IK, spline)",
                            t,
                            &reference.joints[2].position.iter().map(|v| -v).collect::<Vec<_>>(),
                        )
                        .dashed_series("leg2d (6 Hz)", &id.time_s, &id.knee.angle_rad),
                ),
        );
    } else {
        eprintln!("chapter2: no force plate or no {shoulder} marker: kinetics skipped");
    }
    if let Some(f) = &kin_plot {
        f.write(&out.join("figure_kinetics.svg"))?;
    }

    // Figure 7: q, q', q'' of each joint, with the IK samples behind the spline.
    let mut fig7 = Figure::new(3);
    let titles = ["q1 hip height", "q2 hip angle", "q3 knee angle", "q4 ankle angle"];
    let u = ["m", "rad"];
    for j in 0..4 {
        let unit = if j == 0 { u[0] } else { u[1] };
        let raw: Vec<f64> = aligned.q.iter().map(|q| q[j]).collect();
        fig7 = fig7
            .panel(
                LinePlot::new(&format!("{} (position)", titles[j]), "time (s)", unit)
                    .dashed_series("IK", t, &raw)
                    .series("spline (decimated)", t, &reference.joints[j].position),
            )
            .panel(
                LinePlot::new(
                    &format!("{} (velocity)", titles[j]),
                    "time (s)",
                    &format!("{unit}/s"),
                )
                .series("spline", t, &reference.joints[j].velocity),
            )
            .panel(
                LinePlot::new(
                    &format!("{} (acceleration)", titles[j]),
                    "time (s)",
                    &format!("{unit}/s²"),
                )
                .series("spline", t, &reference.joints[j].acceleration),
            );
    }
    fig7.write(&out.join("figure7_reference_trajectories.svg"))?;

    // §2.1: the CC stride (Figure 3), when the shared data is there.
    let cc = match shared_data_dir() {
        Some(dir) => {
            cc_stride(&dir, &out)?;
            true
        }
        None => {
            eprintln!("chapter2: REGEN_LEG_DATA_DIR not set: the CC stride (Figure 3) is skipped");
            false
        }
    };

    let knee_deg: Vec<f64> = reference.joints[2].position.iter().map(|v| -v.to_degrees()).collect();
    let summary = Summary {
        input: args.input.display().to_string(),
        body_mass_kg: args.mass_kg,
        frames: n,
        side,
        walking_direction: direction,
        strides: n_strides,
        strides_toe_off_to_toe_off: n_to_strides,
        ik_rms_residual_m: ik.rms_m,
        ik_rms_per_marker_m: ik.rms_per_marker_m,
        ik_marker_order: MARKER_NAMES,
        ik_solver: "levenberg_marquardt",
        decimation_factor: args.decimation,
        gap_samples_filled: gaps.filled_samples(),
        dimensions: dims,
        knee_angle_range_deg: [
            knee_deg.iter().copied().fold(f64::INFINITY, f64::min),
            knee_deg.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ],
        knee_peak_extensor_moment_n_m_per_kg: peak_ext,
        knee_angle_rms_difference_ik_vs_leg2d_deg: knee_rms_diff,
        knee_net_work_per_stride_j_per_kg: knee_work.clone(),
        cc_stride_processed: cc,
    };
    write_json(&out.join("summary.json"), &summary)?;
    print_summary(&summary, &subject.spread, [&lm_run, &nm_thesis_run, &nm_precise_run], &out);
    Ok(())
}

/// Winter's Table A.1 names of the five leg markers and the trunk marker.
const WINTER_NAMES: [&str; 6] = ["gtro_hip", "lek_knee", "lm_ankle", "heel", "mt5", "ribcage"];

/// Reads a trial in any supported format: Winter's Table A.1 CSV (with the
/// A.5 forces beside it) by file name, otherwise `read_trial2d` (CSU
/// tab-separated, OpenSim `.trc`).
fn read_any_trial(path: &Path, mass_kg: f64) -> Result<gait_data::table::Trial2d, Box<dyn Error>> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name.starts_with("winter_A1") {
        let a5 = path.with_file_name("winter_A5_reaction_forces_moments.csv");
        let mut trial = read_winter_trial(path, &a5)?;
        trial.body_mass_kg = mass_kg;
        return Ok(trial);
    }
    Ok(read_trial2d(path, mass_kg)?)
}

/// `(label, [GTRO, LEK, LM, HEE, MT5] names, shoulder name)` for the trial.
fn leg_marker_names(
    args: &Args,
    trial: &gait_data::table::Trial2d,
) -> Result<(String, [String; 5], String), Box<dyn Error>> {
    if let Some(m) = &args.markers {
        let names = [m[0].clone(), m[1].clone(), m[2].clone(), m[3].clone(), m[4].clone()];
        return Ok(("named".into(), names, m.get(5).cloned().unwrap_or_default()));
    }
    let has = |n: &str| trial.markers.contains_key(n);
    let sides: Vec<String> = match &args.side {
        Some(s) => vec![s.clone()],
        None => vec!["R".into(), "L".into()],
    };
    for s in sides {
        if MARKER_NAMES.iter().all(|m| has(&format!("{s}{m}"))) {
            return Ok((s.clone(), MARKER_NAMES.map(|m| format!("{s}{m}")), format!("{s}SHO")));
        }
    }
    if args.side.is_none() && WINTER_NAMES[..5].iter().all(|m| has(m)) {
        return Ok((
            "Winter".into(),
            std::array::from_fn(|i| WINTER_NAMES[i].to_owned()),
            WINTER_NAMES[5].into(),
        ));
    }
    Err(format!(
        "{}: no side has all of the markers {:?} (R or L prefix); name them with --markers",
        trial.source.display(),
        MARKER_NAMES
    )
    .into())
}

/// Thesis §2.1: spline the CC knee angle, derive velocity and acceleration by
/// the coefficient-matrix product, spline the moment; evaluate on a 1 ms grid.
fn cc_stride(dir: &Path, out: &Path) -> Result<(), Box<dyn Error>> {
    let s = read_cc_knee_stride(dir)?;
    let angle = SplineDerivatives::fit(&s.time_s, &s.knee_angle_rad)?;
    let moment = SplineDerivatives::fit(&s.time_s, &s.knee_moment_nm)?;
    let (t0, t1) = angle.position.domain();
    let steps = ((t1 - t0) / 1e-3).round() as usize;
    let fine: Vec<f64> = (0..=steps).map(|k| t0 + (t1 - t0) * k as f64 / steps as f64).collect();
    CsvTable::new()
        .column("time_s", &fine)?
        .column("knee_angle_flexion_positive_rad", &angle.position.evaluate_many(&fine))?
        .column("knee_angular_velocity_rad_per_s", &angle.velocity.evaluate_many(&fine))?
        .column("knee_angular_acceleration_rad_per_s2", &angle.acceleration.evaluate_many(&fine))?
        .column("knee_moment_extensor_positive_N_m", &moment.position.evaluate_many(&fine))?
        .write(&out.join("cc_knee_reference.csv"))?;
    // Also the samples themselves, resampled with factor 1 (the §2.1 processing).
    let at_samples = resample_signal(&s.time_s, &s.knee_angle_rad, 1)?;
    Figure::new(2)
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
        )
        .write(&out.join("figure3_cc_spline.svg"))?;
    eprintln!(
        "chapter2: CC stride {} ({} samples, {} pieces)",
        s.source.display(),
        s.time_s.len(),
        angle.position.pieces()
    );
    Ok(())
}

#[expect(clippy::print_stdout, reason = "the reproduction prints its summary table")]
fn print_summary(
    s: &Summary,
    spread: &[gait_data::subject::DimensionSpread; 6],
    solvers: [&SolverRun; 3],
    out: &Path,
) {
    println!(
        "chapter2: {} ({} frames, {} leg, walking {:?})",
        s.input, s.frames, s.side, s.walking_direction
    );
    println!("  complete strides (HS->HS)   {}", s.strides);
    println!("  strides (TO->TO)            {}", s.strides_toe_off_to_toe_off);
    println!("  marker samples gap-filled   {}", s.gap_samples_filled);
    println!("  subject dimensions (median over walking, MAD, IQR):");
    for (name, d) in DIMENSION_NAMES.iter().zip(spread) {
        println!(
            "    {name:<3} {:>7.4} m   MAD {:.4} m   IQR {:.4} m",
            d.median_m, d.mad_m, d.iqr_m
        );
    }
    println!("  IK RMS residual             {:.4} m", s.ik_rms_residual_m);
    for (m, r) in MARKER_NAMES.iter().zip(s.ik_rms_per_marker_m) {
        println!("    {m:<4} {:.4} m", r);
    }
    println!("  IK solvers                  RMS (m)   evaluations   time (s)   max |dq| vs LM");
    for r in solvers {
        let dq = r.max_abs_difference_from_lm.iter().copied().fold(0.0, f64::max);
        println!(
            "    {:<36} {:.6}  {:>10}   {:>8.4}   {:.2e}",
            r.method, r.rms_residual_m, r.total_evaluations, r.wall_time_s, dq
        );
    }
    println!(
        "  knee flexion range          {:.1} .. {:.1} deg",
        s.knee_angle_range_deg[0], s.knee_angle_range_deg[1]
    );
    if let Some(p) = s.knee_peak_extensor_moment_n_m_per_kg {
        println!("  knee peak extensor moment   {p:.3} N m/kg");
    }
    if let Some(d) = s.knee_angle_rms_difference_ik_vs_leg2d_deg {
        println!("  knee angle, IK vs leg2d     {d:.2} deg RMS");
    }
    for (k, w) in s.knee_net_work_per_stride_j_per_kg.iter().enumerate() {
        println!("  knee net work, stride {}     {w:.3} J/kg", k + 1);
    }
    println!("  outputs in {}", out.display());
}
