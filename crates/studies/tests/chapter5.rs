//! Chapter V through the library: the set-up on any trial
//! (`stride_from_trial`), the study's failure diagnostics, the mass-scaled
//! study against an independent ROS2 run, and a summary of failed strides
//! without `null`.

use std::path::PathBuf;

mod common;

use studies::chapter5::{
    Config, PhysicsChoice, StrideOptions, bundled_stride, run, stride_from_trial,
};
use studies::trial::{TrialSpec, load};

fn test_data(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(file)
}

/// The bundled trial named as a file, read by the CSU reader with its side
/// given, builds the same stride as `bundled_stride`, to the last bit.
#[test]
fn the_bundled_trial_as_a_file_gives_the_bundled_stride() {
    let bundled = bundled_stride(true, studies::chapter5::FRICTION_SMOOTHING_M_PER_S).unwrap();
    let spec = common::bundled_subject_right_leg(&gait_data::data_dirs::bundled_csu_trial());
    let stride = stride_from_trial(&load(&spec).unwrap(), &StrideOptions::default()).unwrap();
    assert_eq!(
        stride.setup.reference_energy_j.to_bits(),
        bundled.setup.reference_energy_j.to_bits()
    );
    assert_eq!(stride.contact_cost_n.to_bits(), bundled.contact_cost_n.to_bits());
    assert_eq!(stride.stride_s, bundled.stride_s);
    assert!(!stride.overground && stride.belt_surface_velocity_m_per_s < -0.5);
    // The bundled trial has two toe offs: one toe-off to toe-off stride.
    let err = stride_from_trial(
        &load(&spec).unwrap(),
        &StrideOptions { stride: 2, ..StrideOptions::default() },
    )
    .unwrap_err();
    assert!(err.to_string().contains("--stride 2: the trial has 1"), "{err}");
}

/// Without heel leveling the CSU foot never loads its heel and the closed
/// loop never leaves swing (thesis §4.4): every baseline is then a failure
/// with a `fsm_stuck_in_swing` diagnostic, not a finite cost that looks
/// like walking.
#[test]
fn a_closed_loop_stuck_in_swing_is_a_failure() {
    // The as-built loop has no drive limits, so every failure here is the
    // contact's, not a drive's.
    let config = Config {
        evaluate_only: true,
        stride: StrideOptions { heel_leveling: false, ..StrideOptions::default() },
        physics: PhysicsChoice::AsBuilt,
        ..Config::default()
    };
    let summary = run(&config).unwrap().summary.expect("a summary");
    let stuck: Vec<_> =
        summary.diagnostics.iter().filter(|d| d.code == "fsm_stuck_in_swing").collect();
    assert_eq!(stuck.len(), summary.baselines.len(), "{:?}", summary.diagnostics);
    for b in &summary.baselines {
        assert_eq!(b.fsm.sequence, [3, 4], "{}", b.name);
        assert!(b.failure.as_deref().is_some_and(|f| f.contains("never left swing")), "{}", b.name);
    }
    // With the heel leveled (the default) the same baselines walk.
    let leveled =
        run(&Config { evaluate_only: true, physics: PhysicsChoice::AsBuilt, ..Config::default() })
            .unwrap();
    let summary = leveled.summary.expect("a summary");
    assert!(summary.diagnostics.is_empty(), "{:?}", summary.diagnostics);
    assert!(summary.baselines.iter().all(|b| b.failure.is_none() && !b.fsm.stuck_in_swing()));
}

/// Winter's Appendix A trial (overground, one force plate, its own event
/// labels; shared data): the stride from toe off (frame 1) to toe off
/// (frame 70) has its stance on the plate, the ground is still, and the
/// time stamps, rounded to the millisecond in the file, are put on the
/// uniform 69.9 Hz clock.
#[test]
fn chapter5_sets_up_an_overground_stride() {
    let Some(dir) = gait_data::data_dirs::shared_data_dir() else {
        eprintln!("skipped: {} is not set", gait_data::data_dirs::SHARED_DATA_ENV);
        return;
    };
    let spec = TrialSpec::file(dir.join("winter/winter_A1_raw_marker_coordinates_cm.csv"), 56.7);
    let stride = stride_from_trial(&load(&spec).unwrap(), &StrideOptions::default()).unwrap();
    assert!(stride.overground);
    assert!(stride.belt_surface_velocity_m_per_s.abs() < 1e-300, "still ground");
    assert_eq!(stride.setup.reference.time_s().len(), 70, "frames 1-70");
    let dt = stride.setup.reference.time_s()[1] - stride.setup.reference.time_s()[0];
    assert!((1.0 / dt - 69.9).abs() < 0.1, "{} Hz", 1.0 / dt);
    assert!(stride.diagnostics.iter().any(|d| d.code == "time_stamps_rounded"));
    // Swing then stance: no load at the start, the plate's stance at the end.
    let grf = &stride.setup.grf_reference_n;
    assert!(
        grf[0] < studies::events::EVENT_LEVEL_N && grf.iter().copied().fold(0.0, f64::max) > 500.0
    );
    let e = stride.setup.reference_energy_j;
    assert!(e.is_finite() && e > 0.0, "the knee absorbs energy over a stride: {e} J");
}

/// `--mass-scale` reaches the plant: the study on the plant with masses and
/// inertias x 0.9 and the gains of
/// `tests/data/chapter5_ros34pw2_fails_at_mass_0.9_gains.json` (as-built
/// loop) gives the cost of an independent ROS2 run to 2e-3, with ROS34PW2
/// and no fallback (a stride whose dwell end meets a record time; see
/// `chapter5_physics.rs`).
#[test]
fn the_mass_scaled_study_matches_ros2_without_a_fallback() {
    let evaluate = |config: Config| {
        let summary = run(&Config {
            evaluate_only: true,
            mass_scale: Some(0.9),
            gains_files: vec![test_data("chapter5_ros34pw2_fails_at_mass_0.9_gains.json")],
            ..config
        })
        .unwrap()
        .summary
        .expect("a summary");
        summary.baselines.into_iter().find(|b| b.name.starts_with("gains from")).expect("reported")
    };
    let as_built = Config { physics: PhysicsChoice::AsBuilt, ..Config::default() };
    let default = evaluate(as_built.clone());
    assert!(default.failure.is_none(), "{default:?}");
    assert!(!default.fell_back_to_ros2, "{default:?}");
    let ros2 = evaluate(Config {
        method: controllers::hip::Method::Ros2,
        tolerance_scale: 0.1,
        ..as_built
    });
    assert!(!ros2.fell_back_to_ros2, "{ros2:?}");
    let (a, b) = (default.terms.cost, ros2.terms.cost);
    assert!(a.is_finite() && (a - b).abs() < 2e-3, "default {a} vs ROS2 {b}");
}

/// A C3D trial: the bundled trial written as C3D (32-bit floats, one plate)
/// and read back through the C3D route gives the same Chapter V stride
/// window, the belt speed within 5 mm/s and the reference knee energy
/// within 5 %: the C3D route keeps only this foot's GRF, known on its clean
/// plate stances and in swing, so the set-up (IK, subject dimensions,
/// inverse dynamics) runs on the stretch of known GRF around the stride,
/// not on the whole record.
/// The file is kept in the test's target folder
/// (`CARGO_TARGET_TMPDIR/bundled_csu.c3d`) for runs by hand.
#[test]
fn chapter5_sets_up_a_stride_of_a_c3d_trial() {
    let csu = gait_data::readers::csu::read_csu_trial(
        &gait_data::data_dirs::bundled_csu_trial(),
        gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG,
    )
    .unwrap();
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bundled_csu.c3d");
    gait_data::c3d::write_trial2d_c3d(&csu, &path).unwrap();
    let spec = common::bundled_subject_right_leg(&path);
    // A C3D file is taken for an overground trial unless told otherwise.
    let options = StrideOptions { overground: Some(false), ..StrideOptions::default() };
    let stride = stride_from_trial(&load(&spec).unwrap(), &options).unwrap();
    let bundled = bundled_stride(true, studies::chapter5::FRICTION_SMOOTHING_M_PER_S).unwrap();
    assert_eq!(stride.setup.reference.time_s().len(), bundled.setup.reference.time_s().len());
    assert!((stride.stride_s.0 - bundled.stride_s.0).abs() < 1e-6, "{:?}", stride.stride_s);
    let (e, e0) = (stride.setup.reference_energy_j, bundled.setup.reference_energy_j);
    assert!((e - e0).abs() < 0.05 * e0.abs(), "{e} J vs {e0} J");
    let (b, b0) = (stride.belt_surface_velocity_m_per_s, bundled.belt_surface_velocity_m_per_s);
    assert!((b - b0).abs() < 5e-3, "{b} vs {b0} m/s");
    let overground = stride_from_trial(&load(&spec).unwrap(), &StrideOptions::default()).unwrap();
    assert!(overground.overground && overground.belt_surface_velocity_m_per_s.abs() < 1e-300);
}

/// The bundled trial with its hip marker lost for 23 frames (60..83,
/// 7.60-7.82 s) before the toe-off stride (7.97-9.16 s): the gap is left
/// unfilled and the stride is set up on the complete marker segment after
/// it. The IK, the subject's dimensions and the inverse dynamics then see
/// 7.83-10.0 s instead of the whole trial, so the set-up is close to, not
/// equal to, the bundled one.
#[test]
fn a_stride_after_a_marker_gap_is_set_up_on_its_segment() {
    let path = common::trial_with_hip_gap("ch5", &[(60, 83)]);
    let spec = common::bundled_subject_right_leg(&path);
    let loaded = load(&spec).unwrap();
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
    assert!(!loaded.is_complete());
    let stride = stride_from_trial(&loaded, &StrideOptions::default()).unwrap();
    let bundled = bundled_stride(true, studies::chapter5::FRICTION_SMOOTHING_M_PER_S).unwrap();
    assert_eq!(stride.stride_s, bundled.stride_s);
    let (e, e0) = (stride.setup.reference_energy_j, bundled.setup.reference_energy_j);
    assert!((e - e0).abs() < 0.01 * e0, "{e} J vs {e0} J");
}

/// A small BBO on the default loop (one trial, 3 generations of 6): the
/// report carries each trial's drive-limit use, switch jumps and knee
/// energy split, the summary names the knee drive, and the figures include
/// the knee energy split per FSM state.
#[test]
fn a_small_bbo_on_the_default_loop_reports_limits_and_the_energy_split() {
    let report =
        run(&Config { trials: 1, generations: 3, population: 6, ..Config::default() }).unwrap();
    let summary = report.summary.as_ref().expect("a summary");
    let drive = summary.controller.knee_drive.expect("the default loop has the knee drive");
    assert!(drive.rated_axial_force_n > drive.peak_axial_force_n);
    let trial = &summary.trials[0];
    assert!(trial.terms.cost.is_finite(), "{:?}", trial.terms);
    assert!(
        trial.physics.peak_limit_use.iter().all(|&u| (0.0..=1.0 + 1e-9).contains(&u)),
        "{:?}",
        trial.physics.peak_limit_use
    );
    let split = trial.physics.knee_energy_split_j.as_ref().expect("the split of the trial");
    assert_eq!(split.per_state.len(), 5);
    assert!(split.stride.residual_j.abs() < 1e-6, "{:?}", split.stride);
    let dir = std::env::temp_dir().join(format!("regen-leg-ch5-small-{}", std::process::id()));
    report.write(&dir).unwrap();
    let svg = std::fs::read_to_string(dir.join("fig46_knee_energy_split.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("friction"), "{}", &svg[..svg.len().min(200)]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `summary.json` of a run whose strides fail holds no `null`: on a 1 kHz
/// board Table XIV's gains make the ankle outrun its drive, and their cost
/// terms are written as `"not computed: ..."` with the failure beside them;
/// the capped seeds that walk have numbers and no `failure` field; an
/// unlimited drive's cap is `"none (unlimited)"`.
#[test]
fn a_summary_of_failed_strides_holds_no_null() {
    use serde_json::Value;
    let report =
        run(&Config { evaluate_only: true, controller_rate_hz: Some(1000.0), ..Config::default() })
            .unwrap();
    let dir = std::env::temp_dir().join(format!("regen-leg-ch5-nulls-{}", std::process::id()));
    report.write(&dir).unwrap();
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let summary: Value = serde_json::from_str(&text).unwrap();
    fn nulls(v: &Value, at: &str, out: &mut Vec<String>) {
        match v {
            Value::Null => out.push(at.to_owned()),
            Value::Array(a) => {
                a.iter().enumerate().for_each(|(k, x)| nulls(x, &format!("{at}/{k}"), out))
            }
            Value::Object(o) => o.iter().for_each(|(k, x)| nulls(x, &format!("{at}/{k}"), out)),
            _ => {}
        }
    }
    let mut found = Vec::new();
    nulls(&summary, "", &mut found);
    assert!(found.is_empty(), "null at {found:?}");
    let baselines = summary["baselines"].as_array().unwrap();
    let named = |name: &str| baselines.iter().find(|b| b["name"] == name).unwrap();
    let failed = named("Table XIV candidate 1");
    assert!(failed["cost"].as_str().unwrap().starts_with("not computed"), "{failed}");
    assert!(failed["failure"].as_str().unwrap().contains("speed limit"), "{failed}");
    let walked = named("Table XIV candidate 1 capped for 1000 Hz");
    assert!(walked["cost"].as_f64().unwrap().is_finite(), "{walked}");
    assert!(walked.get("failure").is_none(), "{walked}");
    let slide = &summary["controller"]["physics"]["limits"]["joints"][0];
    assert_eq!(slide["envelope"], "none (unlimited)", "{slide}");
}
