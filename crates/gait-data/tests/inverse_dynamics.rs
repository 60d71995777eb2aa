//! 2-D inverse dynamics against two references we did not write:
//!
//! 1. `csu-leg2d/leg2d_port_reference_6Hz.csv`: the output of the current
//!    `leg2d.m` algorithm (6 Hz, correct inertias, 67.2 kg) on `rawdata.txt`
//!    — what a faithful port must give (to the file's 6 significant digits).
//! 2. `csu-leg2d/refresults.csv`: the lab's own 2013 `leg2d` output (4 Hz and
//!    the old inertia bug, per the data README), reproduced to 6 digits too.
//! 3. Winter's Appendix A: raw markers (A.1) and ground reaction (A.5) in,
//!    his moments (A.5) and powers (A.7) out. Winter filtered and defined
//!    the foot differently, so only a bound on the RMS difference is asserted;
//!    the numbers are printed (`cargo test -- --nocapture`).

use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial, shared_data_dir_or_skip};
use gait_data::error::GaitDataError;
use gait_data::inverse_dynamics::{
    InverseDynamics, InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d,
};
use gait_data::readers::csu::read_csu_trial;
use gait_data::readers::csv::{CsvOptions, read_csv_table};
use gait_data::table::TimeSeriesTable;

fn rms(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// The reference files have 6 significant digits: every value must agree to
/// within half a unit of its last printed digit (plus 1e-12).
#[track_caller]
fn assert_equal_to_printed_digits(name: &str, ours: &[f64], reference: &[f64]) {
    assert_eq!(ours.len(), reference.len());
    for (i, (o, v)) in ours.iter().zip(reference).enumerate() {
        let half_digit =
            if v.abs() > 0.0 { 0.5 * 10f64.powf(v.abs().log10().floor() - 5.0) } else { 0.0 };
        assert!((o - v).abs() <= half_digit * 1.0001 + 1e-12, "{name} row {i}: {o} vs {v}");
    }
}

fn max_abs(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// Columns of the reference file and the matching output.
fn columns(id: &InverseDynamics) -> Vec<(&'static str, &[f64])> {
    vec![
        ("hip_flexion_angle_rad", &id.hip.angle_rad),
        ("knee_flexion_angle_rad", &id.knee.angle_rad),
        ("ankle_plantarflexion_angle_rad", &id.ankle.angle_rad),
        ("hip_flexion_velocity_rad_per_s", &id.hip.velocity_rad_per_s),
        ("knee_flexion_velocity_rad_per_s", &id.knee.velocity_rad_per_s),
        ("ankle_plantarflexion_velocity_rad_per_s", &id.ankle.velocity_rad_per_s),
        ("hip_flexion_moment_Nm_per_kg", &id.hip.moment_nm_per_kg),
        ("knee_flexion_moment_Nm_per_kg", &id.knee.moment_nm_per_kg),
        ("ankle_plantarflexion_moment_Nm_per_kg", &id.ankle.moment_nm_per_kg),
        ("hip_force_x_N_per_kg", &id.hip.force_x_n_per_kg),
        ("hip_force_y_N_per_kg", &id.hip.force_y_n_per_kg),
        ("knee_force_x_N_per_kg", &id.knee.force_x_n_per_kg),
        ("knee_force_y_N_per_kg", &id.knee.force_y_n_per_kg),
        ("ankle_force_x_N_per_kg", &id.ankle.force_x_n_per_kg),
        ("ankle_force_y_N_per_kg", &id.ankle.force_y_n_per_kg),
        ("knee_power_W_per_kg", &id.knee.power_w_per_kg),
    ]
}

#[test]
fn matches_leg2d_port_reference() {
    let Some(dir) = shared_data_dir_or_skip("matches_leg2d_port_reference") else { return };
    let trial =
        read_csu_trial(&dir.join("csu-leg2d/rawdata.txt"), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let id = inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ))
        .unwrap();
    let reference = read_csv_table(
        &dir.join("csu-leg2d/leg2d_port_reference_6Hz.csv"),
        &CsvOptions::with_header("time_s"),
    )
    .unwrap();
    assert_eq!(reference.len(), id.time_s.len());
    for (name, ours) in columns(&id) {
        let r = reference.values(name).unwrap();
        let scale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (e_rms, e_max) = (rms(ours, r), max_abs(ours, r));
        eprintln!("leg2d {name:42} rms {e_rms:.2e} max {e_max:.2e} (scale {scale:.3})");
        assert_equal_to_printed_digits(name, ours, r);
    }
}

#[test]
fn bundled_trial_gives_readme_knee_checks() {
    // README §2.3 checks of the 6 Hz leg2d output: knee flexion 4.6°–65.2°,
    // knee moment −0.62 … +0.26 N m/kg, net knee work per stride −0.133 and
    // −0.156 J/kg (HS 7.22→8.42 s and 8.42→9.61 s).
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let id = inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ))
        .unwrap();
    let knee_deg: Vec<f64> = id.knee.angle_rad.iter().map(|a| a.to_degrees()).collect();
    let (lo, hi) =
        knee_deg.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    assert!((lo - 4.6).abs() < 0.05 && (hi - 65.2).abs() < 0.05, "{lo} {hi}");
    let m = &id.knee.moment_nm_per_kg;
    let (mlo, mhi) =
        m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    assert!((mlo + 0.62).abs() < 0.005 && (mhi - 0.26).abs() < 0.005, "{mlo} {mhi}");
    let work = |t0: f64, t1: f64| {
        let t = &id.time_s;
        let p = &id.knee.power_w_per_kg;
        (1..t.len())
            .filter(|&i| t[i - 1] >= t0 - 1e-9 && t[i] <= t1 + 1e-9)
            .map(|i| 0.5 * (p[i] + p[i - 1]) * (t[i] - t[i - 1]))
            .sum::<f64>()
    };
    let (w1, w2) = (work(7.22, 8.42), work(8.42, 9.61));
    eprintln!("net knee work {w1:.4} {w2:.4} J/kg");
    assert!((w1 + 0.133).abs() < 0.002 && (w2 + 0.156).abs() < 0.002, "{w1} {w2}");
    // Segment lengths are rigid to within leg2d's 0.1 m warning level.
    for s in &id.segment_lengths {
        assert!(s.max_deviation_m < 0.1, "{s:?}");
    }
}

#[test]
fn errors_are_typed() {
    let mut trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let config = InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ);
    let strict = InverseDynamicsConfig { max_gap_samples: 2, ..config.clone() };
    assert!(matches!(inverse_dynamics_2d(&trial, &strict), Err(GaitDataError::GapTooLong { .. })));
    let bad_cut = InverseDynamicsConfig { cutoff_hz: -1.0, ..config.clone() };
    assert!(matches!(
        inverse_dynamics_2d(&trial, &bad_cut),
        Err(GaitDataError::InvalidParameter { .. })
    ));
    let renamed = InverseDynamicsConfig::leg2d(
        LEG2D_CUTOFF_HZ,
        ["LSHO", "LGTRO", "LLEK", "LLM", "LHEE", "LMT5"],
    );
    assert!(matches!(
        inverse_dynamics_2d(&trial, &renamed),
        Err(GaitDataError::MissingColumn { .. })
    ));
    trial.markers.get_mut("RLM").unwrap().x_m[0] = f64::NAN;
    assert!(matches!(
        inverse_dynamics_2d(&trial, &config),
        Err(GaitDataError::GapAtEdge { edge: "start", line: 2, .. })
    ));
    trial.force_plate = None;
    assert!(matches!(
        inverse_dynamics_2d(&trial, &config),
        Err(GaitDataError::MissingColumn { .. })
    ));
}

/// Winter's trial through our pipeline, on uniform time (frame − 1)/69.9 s:
/// the file's time column is rounded to 1 ms (steps 0.014/0.015 s), which
/// would put ±3.5 % noise on every step of the filter's derivatives.
type WinterRun = (InverseDynamics, TimeSeriesTable, TimeSeriesTable);

fn winter_id(foot_axis_from_ankle: bool, filter_force_plate: bool) -> Option<WinterRun> {
    use gait_data::readers::winter::{read_winter_table, read_winter_trial};
    let dir = shared_data_dir_or_skip("winter_inverse_dynamics")?;
    let w = dir.join("winter");
    let mut trial = read_winter_trial(
        &w.join("winter_A1_raw_marker_coordinates_cm.csv"),
        &w.join("winter_A5_reaction_forces_moments.csv"),
    )
    .unwrap();
    trial.time_s = (0..trial.len())
        .map(|i| i as f64 / gait_data::readers::winter::WINTER_FRAME_RATE_HZ)
        .collect();
    let mut config = InverseDynamicsConfig::leg2d(
        LEG2D_CUTOFF_HZ,
        ["ribcage", "gtro_hip", "lek_knee", "lm_ankle", "heel", "mt5"],
    );
    config.filter_force_plate = filter_force_plate;
    if foot_axis_from_ankle {
        // Winter's Table 4.1 foot: lateral malleolus -> metatarsal head.
        config.foot.proximal_marker = "lm_ankle".into();
    }
    let id = inverse_dynamics_2d(&trial, &config).unwrap();
    let a5 = read_winter_table(&w.join("winter_A5_reaction_forces_moments.csv")).unwrap();
    let a7 = read_winter_table(&w.join("winter_A7_power_and_transfer.csv")).unwrap();
    Some((id, a5, a7))
}

#[test]
fn winter_appendix_moments_and_powers() {
    let mass = gait_data::readers::winter::WINTER_BODY_MASS_KG;
    // Bounds on the interior RMS (N m/kg, W/kg). With Winter's own choices
    // (foot axis malleolus -> MT5, unfiltered ground force) the method must
    // reproduce his moments closely; leg2d's choices (heel -> MT5 foot axis,
    // ground force low-passed like the markers, which smears the heel-strike
    // impact) are bounded more loosely. The ankle power bound is loose for
    // the malleolus foot axis because A.7's ankle power uses a foot ω that
    // differs from A.3's by up to 0.9 rad/s in push-off (data README §1.2).
    for (foot_from_ankle, filter_fp, moment_bound, power_bound) in [
        (false, true, 0.1, 0.15),
        (true, true, 0.1, 0.25),
        (false, false, 0.07, 0.12),
        (true, false, 0.05, 0.22),
    ] {
        let Some((id, a5, a7)) = winter_id(foot_from_ankle, filter_fp) else { return };
        // Winter's A.5 moments act on the named segment, counter-clockwise +:
        // hip flexion + = +thigh_hip; knee flexion + = -leg_knee; ankle
        // plantarflexion + = -foot_ankle (data README §1.2).
        let per_kg = |name: &str, sign: f64| -> Vec<f64> {
            a5.values(name).unwrap().iter().map(|m| sign * m / mass).collect()
        };
        let refs = [
            ("hip", per_kg("thigh_hip_moment_Nm", 1.0), &id.hip),
            ("knee", per_kg("leg_knee_moment_Nm", -1.0), &id.knee),
            ("ankle", per_kg("foot_ankle_moment_Nm", -1.0), &id.ankle),
        ];
        // Interior frames 11..=96 (1-based; 10 frames = 0.14 s from each end) avoid
        // the filter's end transients.
        let interior = 10..96;
        let label = format!(
            "{}{}",
            if foot_from_ankle { "foot LM->MT5" } else { "foot HEE->MT5" },
            if filter_fp { ", GRF filtered" } else { ", GRF raw" }
        );
        for (joint, r, ours) in &refs {
            let all = rms(&ours.moment_nm_per_kg, r);
            let mid = rms(&ours.moment_nm_per_kg[interior.clone()], &r[interior.clone()]);
            let range = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            eprintln!(
                "Winter A.5 {label:28} {joint:5} moment rms {all:.3} N m/kg (frames 11-96: {mid:.3}; peak |M| {range:.2})"
            );
            assert!(mid < moment_bound, "{label} {joint} moment: rms {mid}");
        }
        // A.7 muscle powers, frames 2-70 (rows 1..=69 of the trial).
        for (joint, column, ours) in [
            ("hip", "hip_muscle_power_W", &id.hip),
            ("knee", "knee_muscle_power_W", &id.knee),
            ("ankle", "ankle_muscle_power_W", &id.ankle),
        ] {
            let r: Vec<f64> = a7.values(column).unwrap().iter().map(|p| p / mass).collect();
            let o = &ours.power_w_per_kg[1..70];
            let all = rms(o, &r);
            let mid = rms(&o[9..], &r[9..]);
            let range = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            eprintln!(
                "Winter A.7 {label:28} {joint:5} power  rms {all:.3} W/kg (frames 11-70: {mid:.3}; peak |P| {range:.2})"
            );
            assert!(mid < power_bound, "{label} {joint} power: rms {mid}");
        }
    }
}

/// A static leg hanging in the air (no ground load): Newton–Euler must reduce
/// to statics, derived by hand. Gravity on each segment, m_i g at its centre of
/// mass c_i, is held by the joint above: the hip carries Σ m_i g upward and the
/// moment Σ m_i g (c_ix − x_hip); a centre of mass forward of a joint needs a
/// flexor (hip) / extensor (knee) / dorsiflexor (ankle) moment.
#[test]
fn static_hanging_leg_matches_hand_statics() {
    use gait_data::inverse_dynamics::{WINTER_FOOT, WINTER_SHANK, WINTER_THIGH};
    use gait_data::table::{ForcePlate2d, Marker2d, Trial2d};
    let n = 200;
    let pos = [
        ("SHO", 0.0, 1.5),
        ("GTRO", 0.0, 1.0),
        ("LEK", 0.3, 0.6),
        ("LM", 0.3, 0.2),
        ("HEE", 0.25, 0.1),
        ("MT5", 0.45, 0.1),
    ];
    let markers = pos
        .iter()
        .map(|(name, x, y)| ((*name).to_owned(), Marker2d { x_m: vec![*x; n], y_m: vec![*y; n] }))
        .collect();
    let trial = Trial2d {
        source: "synthetic".into(),
        time_s: (0..n).map(|i| 5.0 + i as f64 * 0.01).collect(),
        row_lines: Vec::new(),
        markers,
        force_plate: Some(ForcePlate2d {
            fx_n: vec![0.0; n],
            fy_n: vec![0.0; n],
            mz_nm: vec![0.0; n],
        }),
        body_mass_kg: 70.0,
    };
    let config =
        InverseDynamicsConfig::leg2d(LEG2D_CUTOFF_HZ, ["SHO", "GTRO", "LEK", "LM", "HEE", "MT5"]);
    let id = inverse_dynamics_2d(&trial, &config).unwrap();
    let g = 9.81;
    let (mt, ms, mf) =
        (WINTER_THIGH.mass_fraction, WINTER_SHANK.mass_fraction, WINTER_FOOT.mass_fraction);
    let c_thigh_x = 0.433 * 0.3;
    let (c_shank_x, c_foot_x) = (0.3, 0.35);
    let hip = g * (mt * c_thigh_x + ms * c_shank_x + mf * c_foot_x);
    let knee = -g * (ms * (c_shank_x - 0.3) + mf * (c_foot_x - 0.3));
    let ankle = -g * mf * (c_foot_x - 0.3);
    for f in 0..n {
        assert!((id.hip.moment_nm_per_kg[f] - hip).abs() < 1e-9, "hip {f}");
        assert!((id.knee.moment_nm_per_kg[f] - knee).abs() < 1e-9, "knee {f}");
        assert!((id.ankle.moment_nm_per_kg[f] - ankle).abs() < 1e-9, "ankle {f}");
        assert!((id.hip.force_y_n_per_kg[f] - g * (mt + ms + mf)).abs() < 1e-9);
        assert!((id.knee.force_y_n_per_kg[f] - g * (ms + mf)).abs() < 1e-9);
        assert!((id.ankle.force_y_n_per_kg[f] - g * mf).abs() < 1e-9);
        assert!(id.hip.force_x_n_per_kg[f].abs() < 1e-9);
        assert!(id.knee.power_w_per_kg[f].abs() < 1e-9);
    }
    assert!(hip > 0.0 && knee < 0.0 && ankle < 0.0);
    // Knee angle: thigh axis vs shank axis, flexion positive.
    let thigh = (-0.4f64).atan2(0.3);
    let shank = -std::f64::consts::FRAC_PI_2;
    assert!((id.knee.angle_rad[0] - (thigh - shank)).abs() < 1e-12);
}

/// The knee of each CSU stride in the CC convention (extensor-positive N m):
/// M_k = −(flexion moment) × mass, power × mass, and the CC sign relation
/// P = −M_k · dφ_k/dt holds sample by sample.
#[test]
fn csu_knee_strides_in_cc_convention() {
    use gait_data::events::{EventConfig, StrideBoundary, detect_events, strides};
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let id = inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ))
        .unwrap();
    let fy = &trial.force_plate().unwrap().fy_n;
    let ev = detect_events(&trial.source, &trial.time_s, fy, &EventConfig::default_50n()).unwrap();
    let s = strides(&ev, StrideBoundary::HeelStrike);
    assert_eq!(s.len(), 2);
    for stride in &s {
        let k = id.knee_stride(stride.samples(), BUNDLED_CSU_BODY_MASS_KG, &trial.source).unwrap();
        assert!(k.time_s[0].abs() < 1e-15);
        // README: knee extensor peak 0.62 N m/kg = 41.7 N m at 67.2 kg.
        let peak = k.knee_moment_nm.iter().fold(0.0f64, |a, &m| a.max(m));
        assert!(
            peak > 0.5 * BUNDLED_CSU_BODY_MASS_KG && peak < 0.65 * BUNDLED_CSU_BODY_MASS_KG,
            "{peak}"
        );
        for (i, f) in stride.samples().enumerate() {
            let p = -k.knee_moment_nm[i] * id.knee.velocity_rad_per_s[f];
            assert!((p - k.knee_power_w[i]).abs() < 1e-9);
        }
        let sub = trial.slice_frames(stride.samples()).unwrap();
        assert_eq!(sub.len(), k.time_s.len());
        assert_eq!(sub.line_of_frame(0), trial.line_of_frame(stride.start.index));
    }
    assert!(matches!(
        id.knee_stride(0..1000, BUNDLED_CSU_BODY_MASS_KG, &trial.source),
        Err(GaitDataError::InvalidParameter { .. })
    ));
    assert!(matches!(trial.slice_frames(5..5), Err(GaitDataError::InvalidParameter { .. })));
}

/// The angular velocities come from the filter states, not from differencing:
/// they must still agree with a central difference of the output angles
/// in the form the trapezoidal filter implies: for its states,
/// `y_{k+1} − y_{k−1} = h (ẏ_{k+1} + 2ẏ_k + ẏ_{k−1})/2` exactly, so the
/// central difference of the angle should equal `(ω_{k+1} + 2ω_k + ω_{k−1})/4`
/// up to the curvature of atan2,
/// away from the record's ends and from bridged marker gaps (there, as in
/// `leg2d`, filtered position and velocity are interpolated independently,
/// so they need not be consistent: up to 0.09 rad/s at the RLEK gap).
#[test]
fn velocities_match_central_differences_of_angles() {
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let id = inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ))
        .unwrap();
    let t = &id.time_s;
    let near_gap =
        |i: usize| trial.markers.values().any(|m| (i - 2..=i + 2).any(|k| m.x_m[k].is_nan()));
    for (name, j) in [("hip", &id.hip), ("knee", &id.knee), ("ankle", &id.ankle)] {
        let (mut raw, mut worst) = (0.0f64, 0.0f64);
        let w = &j.velocity_rad_per_s;
        for i in (20..t.len() - 20).filter(|&i| !near_gap(i)) {
            let h = 0.5 * (t[i + 1] - t[i - 1]);
            let fd = (j.angle_rad[i + 1] - j.angle_rad[i - 1]) / (2.0 * h);
            raw = raw.max((fd - w[i]).abs());
            worst = worst.max((fd - 0.25 * (w[i + 1] + 2.0 * w[i] + w[i - 1])).abs());
        }
        eprintln!(
            "{name}: max |central difference - velocity| = {raw:.2e} rad/s, {worst:.2e} against the trapezoidal mean"
        );
        assert!(worst < 1e-2, "{name}: {worst}"); // 10x below the naive mismatch
    }
}

/// `refresults.csv` is the lab's own `leg2d` output from December 2013 (not
/// a re-implementation). The data README found it was made with a 4 Hz
/// cutoff and the old inertia bug (every segment with the foot's mass
/// fraction 0.0145 and radius of gyration 0.475); with those settings our
/// port must reproduce it to the file's 6 significant digits.
#[test]
fn matches_legacy_refresults_with_4hz_and_old_inertia_bug() {
    use gait_data::inverse_dynamics::WINTER_FOOT;
    let Some(dir) =
        shared_data_dir_or_skip("matches_legacy_refresults_with_4hz_and_old_inertia_bug")
    else {
        return;
    };
    let trial =
        read_csu_trial(&dir.join("csu-leg2d/rawdata.txt"), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let mut config = InverseDynamicsConfig::leg2d_csu_right(4.0);
    for seg in [&mut config.thigh, &mut config.shank] {
        seg.parameters.mass_fraction = WINTER_FOOT.mass_fraction;
        seg.parameters.gyration_fraction = WINTER_FOOT.gyration_fraction;
    }
    let id = inverse_dynamics_2d(&trial, &config).unwrap();
    let reference =
        read_csv_table(&dir.join("csu-leg2d/refresults.csv"), &CsvOptions::with_header("time_s"))
            .unwrap();
    for (name, ours) in columns(&id) {
        let r = reference.values(name).unwrap();
        let (e_rms, e_max) = (rms(ours, r), max_abs(ours, r));
        eprintln!("refresults {name:42} rms {e_rms:.2e} max {e_max:.2e}");
        assert_equal_to_printed_digits(name, ours, r);
    }
}

/// The bundled trial mirrored `x -> -x` (every marker's x, the plate's Fx and
/// its moment about the out-of-plane axis negated) is the same walk seen from
/// a lab whose x axis points the other way: angles, velocities, moments and
/// powers in the walker's frame are unchanged, the joint forces' x flips. A
/// foot axis with no x extent is a typed error, not a guessed direction.
#[test]
fn a_walk_toward_minus_x_has_the_same_joint_angles_and_moments() {
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let config = InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ);
    let mut mirrored = trial.clone();
    for marker in mirrored.markers.values_mut() {
        marker.x_m.iter_mut().for_each(|x| *x = -*x);
    }
    let plate = mirrored.force_plate.as_mut().unwrap();
    plate.fx_n.iter_mut().for_each(|f| *f = -*f);
    plate.mz_nm.iter_mut().for_each(|m| *m = -*m);
    let forward = inverse_dynamics_2d(&trial, &config).unwrap();
    let backward = inverse_dynamics_2d(&mirrored, &config).unwrap();
    assert!(forward.knee.angle_rad.iter().any(|a| *a > 0.5), "the knee flexes in swing");
    for ((name, f), (_, b)) in columns(&forward).into_iter().zip(columns(&backward)) {
        let sign = if name.contains("force_x") { -1.0 } else { 1.0 };
        let flipped: Vec<f64> = b.iter().map(|v| sign * v).collect();
        let worst = max_abs(f, &flipped);
        let scale = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(worst <= 1e-9 * scale.max(1.0), "{name}: mirrored differs by {worst}");
    }

    let mut no_extent = trial.clone();
    let heel_x = no_extent.markers["RHEE"].x_m.clone();
    no_extent.markers.get_mut("RMT5").unwrap().x_m = heel_x;
    assert!(matches!(
        inverse_dynamics_2d(&no_extent, &config),
        Err(GaitDataError::Implausible { column, .. }) if column.contains("RMT5")
    ));
}
