//! Tests of the 2-D marker IK (thesis (2.7)-(2.18)) and the subject
//! dimensions (2.1)-(2.6).
//!
//! - The rotation form of the forward kinematics equals the literal
//!   homogeneous-transform product (2.7)-(2.17) (1e-14 m).
//! - The analytic Jacobian matches central differences (1e-8).
//! - FK of known q, then IK, recovers q to 1e-6 rad (both solvers, both
//!   walking directions, from the thesis' standing start).
//! - On the bundled CSU trial, Nelder-Mead (tight tolerances) and
//!   Levenberg-Marquardt reach the same minimum (q within 1e-6, cost within
//!   1e-12 m² relative 1e-6).
//! - Subject dimensions: (2.1)-(2.6) on a synthetic standing pose give the
//!   construction values; walking forms are rotation invariant.

use std::f64::consts::{FRAC_PI_2, PI};

use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
use gait_data::error::GaitDataError;
use gait_data::ik::{
    IkCoordinates, IkMethod, InitialGuess, MarkerModel, SimplexPlacement, WalkingDirection,
    solve_frame, solve_trial,
};
use gait_data::readers::csu::read_csu_trial;
use gait_data::subject::{DimensionMethod, LegMarkerFrame, LegMarkers, Point2, SubjectDimensions};

fn dims() -> SubjectDimensions {
    SubjectDimensions {
        thigh_length_m: 0.41,
        shank_length_m: 0.43,
        foot_length_m: 0.2,
        ankle_to_toe_m: 0.15,
        ankle_to_heel_m: 0.075,
        ankle_height_m: 0.06,
    }
}

fn frame_from(points: [Point2; 5]) -> LegMarkerFrame {
    LegMarkerFrame {
        gtro: points[0],
        lek: points[1],
        lm: points[2],
        hee: points[3],
        mt5: points[4],
    }
}

/// A gait-like IK trajectory for a +x walker (hip forward motion, thigh
/// swinging around -π/2, knee flexing (negative), foot rotating).
fn gait_q(k: usize, n: usize) -> IkCoordinates {
    let phase = 2.0 * PI * k as f64 / n as f64;
    [
        0.3 + 0.05 * phase.sin(),
        0.92 + 0.02 * (2.0 * phase).cos(),
        -FRAC_PI_2 + 0.4 * phase.sin(),
        -0.6 * (0.5 - 0.5 * phase.cos()).powi(2),
        FRAC_PI_2 + 0.25 * (phase + 0.5).sin(),
    ]
}

/// The same pose seen by a lab where the subject walks toward -x: mirror x.
fn mirror_q(q: &IkCoordinates) -> IkCoordinates {
    [-q[0], q[1], PI - q[2], -q[3], -q[4]]
}

#[test]
fn fk_equals_the_literal_transform_product() {
    for direction in [WalkingDirection::PositiveX, WalkingDirection::NegativeX] {
        let model = MarkerModel::new(&dims(), direction).unwrap();
        for k in 0..20 {
            let q = gait_q(k, 20);
            let a = model.forward_kinematics(&q);
            let b = model.forward_kinematics_by_transforms(&q);
            for (p, r) in a.iter().zip(&b) {
                assert!((p[0] - r[0]).abs() < 1e-14 && (p[1] - r[1]).abs() < 1e-14);
            }
        }
    }
    // Geometry of (2.16)-(2.17): heel and toe at the model distances from the ankle,
    // and for a +x walker standing with a level foot, |ah| below it, heel behind.
    let model = MarkerModel::new(&dims(), WalkingDirection::PositiveX).unwrap();
    let p = model.forward_kinematics(&[0.0, 1.0, -FRAC_PI_2, 0.0, FRAC_PI_2]);
    let d = dims();
    assert!(((p[3][0] - p[2][0]).hypot(p[3][1] - p[2][1]) - d.ankle_to_heel_m).abs() < 1e-14);
    assert!(((p[4][0] - p[2][0]).hypot(p[4][1] - p[2][1]) - d.ankle_to_toe_m).abs() < 1e-14);
    assert!((p[2][1] - p[3][1] - d.ankle_height_m).abs() < 1e-14, "heel ah below ankle");
    assert!((p[2][1] - p[4][1] - d.ankle_height_m).abs() < 1e-14, "toe ah below ankle");
    assert!(p[3][0] < p[2][0] && p[4][0] > p[2][0], "heel behind, toe ahead");
    assert!((p[2][1] - (1.0 - 0.41 - 0.43)).abs() < 1e-14);
}

#[test]
fn jacobian_matches_central_differences() {
    let model = MarkerModel::new(&dims(), WalkingDirection::NegativeX).unwrap();
    for k in 0..7 {
        let q = gait_q(k, 7);
        let j = model.jacobian(&q);
        let h = 1e-6;
        for c in 0..5 {
            let (mut qp, mut qm) = (q, q);
            qp[c] += h;
            qm[c] -= h;
            let (fp, fm) = (model.forward_kinematics(&qp), model.forward_kinematics(&qm));
            for r in 0..10 {
                let fd = (fp[r / 2][r % 2] - fm[r / 2][r % 2]) / (2.0 * h);
                // Truncation h^2/6 * |f'''| ~ 1e-13; round-off ~ 1e-16 / h ~ 1e-10.
                assert!(
                    (fd - j[(r, c)]).abs() < 1e-8,
                    "J[{r},{c}] at frame {k}: {fd} vs {}",
                    j[(r, c)]
                );
            }
        }
    }
}

/// |a - b| for positions (k < 2), modulo 2π for the angles.
fn angle_aware_difference(k: usize, a: f64, b: f64) -> f64 {
    let d = a - b;
    if k < 2 { d.abs() } else { (d - 2.0 * PI * (d / (2.0 * PI)).round()).abs() }
}

fn round_trip(method: &IkMethod, direction: WalkingDirection) -> f64 {
    let model = MarkerModel::new(&dims(), direction).unwrap();
    let n = 40;
    let truth: Vec<IkCoordinates> = (0..n)
        .map(|k| {
            let q = gait_q(k, n);
            match direction {
                WalkingDirection::PositiveX => q,
                WalkingDirection::NegativeX => mirror_q(&q),
            }
        })
        .collect();
    let markers = LegMarkers {
        time_s: (0..n).map(|k| k as f64 / 100.0).collect(),
        frames: truth.iter().map(|q| frame_from(model.forward_kinematics(q))).collect(),
    };
    let ik = solve_trial(&model, &markers, method, InitialGuess::ThesisStanding).unwrap();
    assert_eq!(ik.unconverged_frames, 0);
    let mut worst = 0.0_f64;
    for (f, t) in ik.frames.iter().zip(&truth) {
        for (c, (got, want)) in f.q.iter().zip(t).enumerate() {
            // Angles may come back a whole turn away; compare modulo 2π.
            worst = worst.max(angle_aware_difference(c, *got, *want));
        }
    }
    worst
}

#[test]
fn round_trip_levenberg_marquardt_recovers_q() {
    for direction in [WalkingDirection::PositiveX, WalkingDirection::NegativeX] {
        let worst = round_trip(&IkMethod::levenberg_marquardt(), direction);
        eprintln!("LM round trip {direction:?}: max |q - q_true| = {worst:.2e}");
        assert!(worst < 1e-6, "{direction:?}: {worst}");
    }
}

#[test]
fn round_trip_nelder_mead_recovers_q() {
    for direction in [WalkingDirection::PositiveX, WalkingDirection::NegativeX] {
        let worst = round_trip(&IkMethod::precise_nelder_mead(), direction);
        eprintln!("NM round trip {direction:?}: max |q - q_true| = {worst:.2e}");
        assert!(worst < 1e-6, "{direction:?}: {worst}");
    }
}

fn csu_markers() -> LegMarkers {
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let (markers, dropped) = LegMarkers::from_trial_complete_frames(&trial, "R").unwrap();
    assert!(dropped.len() < 15, "CSU trial has short gaps only: {dropped:?}");
    markers
}

#[test]
fn nelder_mead_and_levenberg_marquardt_reach_the_same_minimum_on_csu_data() {
    let all = csu_markers();
    assert_eq!(WalkingDirection::detect(&all), WalkingDirection::PositiveX);
    let est = SubjectDimensions::from_walking(&all).unwrap();
    assert_eq!(est.method, DimensionMethod::WalkingMedian);
    let model = MarkerModel::new(&est.dimensions, WalkingDirection::PositiveX).unwrap();
    // Every 10th frame keeps the Nelder-Mead part of the test short.
    let markers = LegMarkers {
        time_s: all.time_s.iter().step_by(10).copied().collect(),
        frames: all.frames.iter().step_by(10).copied().collect(),
    };
    let lm = solve_trial(
        &model,
        &markers,
        &IkMethod::levenberg_marquardt(),
        InitialGuess::ThesisStanding,
    )
    .unwrap();
    let nm = solve_trial(
        &model,
        &markers,
        &IkMethod::precise_nelder_mead(),
        InitialGuess::ThesisStanding,
    )
    .unwrap();
    let thesis_nm = solve_trial(
        &model,
        &markers,
        &IkMethod::thesis_nelder_mead(),
        InitialGuess::ThesisStanding,
    )
    .unwrap();
    assert_eq!(lm.unconverged_frames, 0);
    let (mut dq, mut dq_thesis) = (0.0_f64, 0.0_f64);
    for ((a, b), c) in lm.frames.iter().zip(&nm.frames).zip(&thesis_nm.frames) {
        // LM is a local Newton-type method: NM never finds a lower cost.
        assert!(b.cost_m2 >= a.cost_m2 - 1e-15, "NM {} below LM {}", b.cost_m2, a.cost_m2);
        assert!(b.cost_m2 - a.cost_m2 < 1e-12 + 1e-6 * a.cost_m2, "{} vs {}", b.cost_m2, a.cost_m2);
        for k in 0..5 {
            dq = dq.max(angle_aware_difference(k, a.q[k], b.q[k]));
            dq_thesis = dq_thesis.max(angle_aware_difference(k, a.q[k], c.q[k]));
        }
    }
    let evals =
        |s: &gait_data::ik::IkSolution| s.frames.iter().map(|f| f.evaluations).sum::<usize>();
    eprintln!(
        "CSU every 10th frame ({} frames): max |q_NM - q_LM| = {dq:.2e} (tight NM), {dq_thesis:.2e} (fminsearch defaults); \
         evaluations LM {} / NM tight {} / NM defaults {}; RMS residual LM {:.4} m",
        markers.len(),
        evals(&lm),
        evals(&nm),
        evals(&thesis_nm),
        lm.rms_m
    );
    assert!(dq < 1e-6, "{dq}");
    // The residual is the skin-marker misfit of a rigid 3-segment model: millimetres, not metres.
    assert!(lm.rms_m > 1e-4 && lm.rms_m < 0.03, "RMS {}", lm.rms_m);
}

#[test]
fn thesis_start_and_marker_start_agree_on_the_first_frame() {
    let all = csu_markers();
    let est = SubjectDimensions::from_walking(&all).unwrap();
    let model = MarkerModel::new(&est.dimensions, WalkingDirection::PositiveX).unwrap();
    let m = &all.frames[0];
    let method = IkMethod::levenberg_marquardt();
    let a = solve_frame(&model, m, &model.thesis_standing_guess(), &method).unwrap();
    let b = solve_frame(&model, m, &model.geometric_guess(m), &method).unwrap();
    for k in 0..5 {
        assert!((a.q[k] - b.q[k]).abs() < 1e-8, "coordinate {k}: {} vs {}", a.q[k], b.q[k]);
    }
    // The geometric guess is already near the minimum.
    let g = model.geometric_guess(m);
    assert!(
        (g[2] - a.q[2]).abs() < 0.1 && (g[3] - a.q[3]).abs() < 0.1 && (g[4] - a.q[4]).abs() < 0.2
    );
}

#[test]
fn standing_dimensions_recover_the_construction() {
    // A standing +x pose built from the dimensions: thigh and shank vertical, foot level.
    let d = dims();
    let model = MarkerModel::new(&d, WalkingDirection::PositiveX).unwrap();
    let pose = frame_from(model.forward_kinematics(&[0.1, 0.95, -FRAC_PI_2, 0.0, FRAC_PI_2]));
    let markers = LegMarkers { time_s: vec![0.0, 0.01], frames: vec![pose, pose] };
    let est = SubjectDimensions::from_standing(&markers).unwrap();
    let got = est.dimensions;
    let heel_x = (d.ankle_to_heel_m.powi(2) - d.ankle_height_m.powi(2)).sqrt();
    let toe_x = (d.ankle_to_toe_m.powi(2) - d.ankle_height_m.powi(2)).sqrt();
    for (g, want) in [
        (got.thigh_length_m, d.thigh_length_m),
        (got.shank_length_m, d.shank_length_m),
        (got.foot_length_m, heel_x + toe_x),
        (got.ankle_to_toe_m, d.ankle_to_toe_m),
        (got.ankle_to_heel_m, d.ankle_to_heel_m),
        (got.ankle_height_m, d.ankle_height_m),
    ] {
        assert!((g - want).abs() < 1e-12, "{g} vs {want}");
    }
    assert!(est.spread.iter().all(|s| s.mad_m.abs() < 1e-15));
    // The walking forms agree on a level foot and do not change when the leg rotates.
    let rotated = frame_from(model.forward_kinematics(&[0.1, 0.95, -1.2, -0.7, 1.9]));
    let a = SubjectDimensions::walking_frame(&pose).as_array();
    let b = SubjectDimensions::walking_frame(&rotated).as_array();
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-12);
    }
    for (x, y) in a.iter().zip(&SubjectDimensions::standing_frame(&pose).as_array()) {
        assert!((x - y).abs() < 1e-12);
    }
}

#[test]
fn csu_walking_dimensions_are_plausible_and_spread_is_reported() {
    let est = SubjectDimensions::from_walking(&csu_markers()).unwrap();
    let d = est.dimensions;
    for (name, s) in gait_data::subject::DIMENSION_NAMES.iter().zip(&est.spread) {
        eprintln!(
            "{name}: median {:.4} m, MAD {:.4} m, IQR {:.4} m, range {:.4}..{:.4} m",
            s.median_m, s.mad_m, s.iqr_m, s.min_m, s.max_m
        );
    }
    // Adult leg (Winter: thigh ~0.245 H, shank ~0.246 H for H ~ 1.75 m); loose anatomical bounds.
    assert!((0.3..0.55).contains(&d.thigh_length_m), "{d:?}");
    assert!((0.3..0.55).contains(&d.shank_length_m), "{d:?}");
    assert!((0.1..0.3).contains(&d.foot_length_m), "{d:?}");
    assert!(d.ankle_height_m < d.ankle_to_heel_m && d.ankle_height_m > 0.0);
    // Rigid foot markers vary little; the thigh (skin over the trochanter) more.
    assert!(est.spread[3].mad_m < 0.005 && est.spread[4].mad_m < 0.005, "{:?}", est.spread);
}

#[test]
fn bad_input_is_a_typed_error() {
    let mut bad = dims();
    bad.ankle_height_m = 0.2; // above aH: the foot points of (2.16) do not exist
    assert!(matches!(
        MarkerModel::new(&bad, WalkingDirection::PositiveX),
        Err(GaitDataError::InvalidParameter { parameter: "ah", .. })
    ));
    let model = MarkerModel::new(&dims(), WalkingDirection::PositiveX).unwrap();
    let mut frame = frame_from(model.forward_kinematics(&gait_q(0, 10)));
    frame.lm[1] = f64::NAN;
    assert!(matches!(
        solve_frame(&model, &frame, &gait_q(0, 10), &IkMethod::levenberg_marquardt()),
        Err(GaitDataError::NonFiniteValue { .. })
    ));
    let empty = LegMarkers { time_s: vec![], frames: vec![] };
    assert!(matches!(
        solve_trial(&model, &empty, &IkMethod::levenberg_marquardt(), InitialGuess::FromMarkers),
        Err(GaitDataError::TooFewSamples { .. })
    ));
    assert!(matches!(
        SubjectDimensions::from_walking(&empty),
        Err(GaitDataError::TooFewSamples { .. })
    ));
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    assert!(matches!(
        LegMarkers::from_trial(&trial, "L"),
        Err(GaitDataError::MissingColumn { .. })
    ));
    // The right-leg markers have short NaN gaps: the strict constructor names the first.
    assert!(matches!(
        LegMarkers::from_trial(&trial, "R"),
        Err(GaitDataError::MissingSample { .. })
    ));
}

#[test]
fn relative_fminsearch_simplex_freezes_a_near_zero_coordinate() {
    // Warm start exactly at the previous pose, whose knee angle is ~0: the
    // fminsearch simplex edge in the knee is 5 % of 1e-11 rad, so the knee
    // cannot follow the 0.1 rad flexion of the next frame.
    let model = MarkerModel::new(&dims(), WalkingDirection::PositiveX).unwrap();
    let start = [0.3, 0.94, -FRAC_PI_2, 1e-11, FRAC_PI_2];
    let target = [0.3, 0.94, -FRAC_PI_2 + 0.05, -0.1, FRAC_PI_2 + 0.05];
    let frame = frame_from(model.forward_kinematics(&target));
    let precise = IkMethod::precise_nelder_mead();
    let IkMethod::NelderMead { options, .. } = precise.clone() else { unreachable!() };
    let relative = IkMethod::NelderMead { options, simplex: SimplexPlacement::Relative };
    let a = solve_frame(&model, &frame, &start, &relative).unwrap();
    let b = solve_frame(&model, &frame, &start, &precise).unwrap();
    eprintln!("knee after relative simplex {:.3e}, absolute {:.6}", a.q[3], b.q[3]);
    assert!((a.q[3] - target[3]).abs() > 0.01, "relative simplex reached the knee: {:?}", a.q);
    assert!((b.q[3] - target[3]).abs() < 1e-8, "absolute simplex: {:?}", b.q);
}
