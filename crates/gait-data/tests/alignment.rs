//! Tests of the §2.2.3 alignment and the §2.2.5 foot model.
//!
//! - (2.19)-(2.22) as printed, with the signed sole height, equal the IK
//!   model's heel and toe (2.16)-(2.17) relative to the hip (1e-12 m).
//! - The Appendix H Jacobians match central differences of (2.19)-(2.22).
//! - On the bundled CSU trial, robot-frame heel and toe computed from the
//!   aligned q match the measured heel and toe markers relative to the hip
//!   to within the IK residual of those markers (frame by frame).
//! - The same trial mirrored (x → -x, a subject walking toward -x) aligns
//!   to the same robot trajectories (1e-8).

use std::f64::consts::{FRAC_PI_2, PI};

use gait_data::alignment::{
    AlignmentOptions, ReferenceTrajectories, align, align_frame, markers_in_robot_frame,
};
use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
use gait_data::error::GaitDataError;
use gait_data::foot::RobotLeg;
use gait_data::ik::{
    IkMethod, IkSolution, InitialGuess, MarkerModel, WalkingDirection, solve_trial,
};
use gait_data::readers::csu::read_csu_trial;
use gait_data::subject::{LegMarkerFrame, LegMarkers, SubjectDimensions};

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

#[test]
fn printed_foot_kinematics_equal_the_ik_model_relative_to_the_hip() {
    let d = dims();
    let leg = RobotLeg::from_dimensions(&d).unwrap();
    assert!(leg.foot.sole_height_m < 0.0, "robot-frame sole height is negative");
    for direction in [WalkingDirection::PositiveX, WalkingDirection::NegativeX] {
        let model = MarkerModel::new(&d, direction).unwrap();
        for k in 0..24 {
            let ph = 2.0 * PI * f64::from(k) / 24.0;
            let mut q_ik = [
                0.2,
                0.9,
                -FRAC_PI_2 + 0.4 * ph.sin(),
                -0.5 * ph.cos().powi(2),
                FRAC_PI_2 + 0.3 * ph.cos(),
            ];
            if direction == WalkingDirection::NegativeX {
                q_ik = [-q_ik[0], q_ik[1], PI - q_ik[2], -q_ik[3], -q_ik[4]];
            }
            let f = model.forward_kinematics(&q_ik);
            let frame = LegMarkerFrame { gtro: f[0], lek: f[1], lm: f[2], hee: f[3], mt5: f[4] };
            let rel = markers_in_robot_frame(&frame, q_ik[0], direction, 0.0);
            let q = align_frame(&q_ik, direction, 0.0);
            for (got, want) in [
                (leg.knee(&q), rel[1]),
                (leg.ankle(&q), rel[2]),
                (leg.heel(&q), rel[3]),
                (leg.toe(&q), rel[4]),
            ] {
                assert!(
                    (got[0] - want[0]).abs() < 1e-12 && (got[1] - want[1]).abs() < 1e-12,
                    "{direction:?} {k}: {got:?} vs {want:?}"
                );
            }
        }
    }
    // Standing with a level foot: q = [h, -π/2, 0, π/2]; heel behind, toe ahead, both |ah| below the ankle.
    let q = [0.95, -FRAC_PI_2, 0.0, FRAC_PI_2];
    let (a, h, t) = (leg.ankle(&q), leg.heel(&q), leg.toe(&q));
    assert!(h[0] < a[0] && t[0] > a[0]);
    assert!(
        (a[1] - h[1] - d.ankle_height_m).abs() < 1e-12
            && (a[1] - t[1] - d.ankle_height_m).abs() < 1e-12
    );
}

#[test]
fn appendix_h_jacobians_match_central_differences() {
    let leg = RobotLeg::from_dimensions(&dims()).unwrap();
    let h = 1e-6;
    for k in 0..9 {
        let ph = f64::from(k);
        let q = [
            0.9 + 0.01 * ph,
            -FRAC_PI_2 + 0.1 * ph.sin(),
            -0.3 * ph.cos().abs(),
            FRAC_PI_2 + 0.2 * ph.sin(),
        ];
        for (jac, point) in [
            (
                leg.heel_jacobian(&q),
                &(|q: &[f64; 4]| leg.heel(q)) as &dyn Fn(&[f64; 4]) -> [f64; 2],
            ),
            (leg.toe_jacobian(&q), &|q: &[f64; 4]| leg.toe(q)),
        ] {
            for c in 0..4 {
                let (mut qp, mut qm) = (q, q);
                qp[c] += h;
                qm[c] -= h;
                let (p, m) = (point(&qp), point(&qm));
                for r in 0..2 {
                    let fd = (p[r] - m[r]) / (2.0 * h);
                    assert!((fd - jac[r][c]).abs() < 1e-8, "J[{r}][{c}]: {fd} vs {}", jac[r][c]);
                }
            }
        }
    }
}

fn csu() -> (LegMarkers, SubjectDimensions) {
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let (markers, _) = LegMarkers::from_trial_complete_frames(&trial, "R").unwrap();
    let d = SubjectDimensions::from_walking(&markers).unwrap().dimensions;
    (markers, d)
}

fn ik(markers: &LegMarkers, d: &SubjectDimensions, direction: WalkingDirection) -> IkSolution {
    let model = MarkerModel::new(d, direction).unwrap();
    solve_trial(&model, markers, &IkMethod::levenberg_marquardt(), InitialGuess::ThesisStanding)
        .unwrap()
}

#[test]
fn robot_heel_and_toe_match_measured_markers_within_the_ik_residual() {
    let (markers, d) = csu();
    let direction = WalkingDirection::detect(&markers);
    let sol = ik(&markers, &d, direction);
    let aligned = align(&sol, direction, AlignmentOptions::lab_origin()).unwrap();
    let leg = RobotLeg::from_dimensions(&d).unwrap();
    let (mut sum_heel, mut sum_toe, mut worst_excess) = (0.0, 0.0, f64::NEG_INFINITY);
    for ((q, frame), s) in aligned.q.iter().zip(&markers.frames).zip(&sol.frames) {
        // Measured markers relative to the IK hip (its horizontal position is what alignment drops) ...
        let rel = markers_in_robot_frame(frame, s.q[0], direction, 0.0);
        let (heel, toe) = (leg.heel(q), leg.toe(q));
        let e_heel = (heel[0] - rel[3][0]).hypot(heel[1] - rel[3][1]);
        let e_toe = (toe[0] - rel[4][0]).hypot(toe[1] - rel[4][1]);
        // ... differ from the model's heel and toe by exactly the IK residual of those markers.
        assert!(
            (e_heel - s.marker_residuals_m[3]).abs() < 1e-9,
            "{e_heel} vs {}",
            s.marker_residuals_m[3]
        );
        assert!((e_toe - s.marker_residuals_m[4]).abs() < 1e-9);
        // Relative to the measured trochanter instead, the hip residual adds at most.
        let rel_gtro = markers_in_robot_frame(frame, frame.gtro[0], direction, 0.0);
        let e = (heel[0] - rel_gtro[3][0]).hypot(heel[1] - rel_gtro[3][1]);
        worst_excess =
            f64::max(worst_excess, e - s.marker_residuals_m[3] - s.marker_residuals_m[0]);
        sum_heel += e_heel * e_heel;
        sum_toe += e_toe * e_toe;
    }
    let n = aligned.q.len() as f64;
    eprintln!(
        "CSU heel RMS {:.4} m, toe RMS {:.4} m (IK residuals {:.4}, {:.4}); worst excess over heel+hip residual {worst_excess:.2e} m",
        (sum_heel / n).sqrt(),
        (sum_toe / n).sqrt(),
        sol.rms_per_marker_m[3],
        sol.rms_per_marker_m[4]
    );
    assert!(worst_excess <= 1e-9, "{worst_excess}");
    assert!(((sum_heel / n).sqrt() - sol.rms_per_marker_m[3]).abs() < 1e-9);
    // Standing-like unwrapping: thigh around -π/2, knee flexion negative, ankle around +π/2.
    for q in &aligned.q {
        assert!((-FRAC_PI_2 - 1.0..-FRAC_PI_2 + 1.0).contains(&q[1]), "{q:?}");
        assert!((-1.4..0.3).contains(&q[2]), "{q:?}");
        assert!((FRAC_PI_2 - 0.8..FRAC_PI_2 + 0.8).contains(&q[3]), "{q:?}");
        assert!((0.7..1.1).contains(&q[0]), "hip height {q:?}");
    }
}

#[test]
fn mirrored_trial_aligns_to_the_same_robot_trajectories() {
    let (markers, d) = csu();
    let mirrored = LegMarkers {
        time_s: markers.time_s.clone(),
        frames: markers
            .frames
            .iter()
            .map(|f| {
                let m = |p: [f64; 2]| [-p[0], p[1]];
                LegMarkerFrame {
                    gtro: m(f.gtro),
                    lek: m(f.lek),
                    lm: m(f.lm),
                    hee: m(f.hee),
                    mt5: m(f.mt5),
                }
            })
            .collect(),
    };
    assert_eq!(WalkingDirection::detect(&mirrored), WalkingDirection::NegativeX);
    let a = align(
        &ik(&markers, &d, WalkingDirection::PositiveX),
        WalkingDirection::PositiveX,
        AlignmentOptions::lab_origin(),
    )
    .unwrap();
    let b = align(
        &ik(&mirrored, &d, WalkingDirection::NegativeX),
        WalkingDirection::NegativeX,
        AlignmentOptions::lab_origin(),
    )
    .unwrap();
    for (qa, qb) in a.q.iter().zip(&b.q) {
        for k in 0..4 {
            assert!((qa[k] - qb[k]).abs() < 1e-8, "{qa:?} vs {qb:?}");
        }
    }
    // The datum shifts q1 only.
    let c = align(
        &ik(&markers, &d, WalkingDirection::PositiveX),
        WalkingDirection::PositiveX,
        AlignmentOptions { vertical_datum_m: 0.1 },
    )
    .unwrap();
    assert!((a.q[5][0] - c.q[5][0] - 0.1).abs() < 1e-12 && (a.q[5][1] - c.q[5][1]).abs() < 1e-12);
}

#[test]
fn reference_trajectories_have_consistent_derivatives() {
    let (markers, d) = csu();
    let sol = ik(&markers, &d, WalkingDirection::PositiveX);
    let aligned = align(&sol, WalkingDirection::PositiveX, AlignmentOptions::lab_origin()).unwrap();
    let r = ReferenceTrajectories::from_aligned(&aligned, 3).unwrap();
    // On each step between samples the position is one cubic (the breaks are samples), so
    // the trapezoid rule with its end correction is exact:
    //   q(t_k) - q(t_{k-1}) = h/2 (v_k + v_{k-1}) - h^2/12 (a_k - a_{k-1}).
    // Integrating velocity and acceleration must give back the position to round-off.
    for j in 0..4 {
        let s = &r.joints[j];
        let mut integral = s.position[0];
        for k in 1..s.time_s.len() {
            let h = s.time_s[k] - s.time_s[k - 1];
            integral += 0.5 * h * (s.velocity[k] + s.velocity[k - 1])
                - h * h / 12.0 * (s.acceleration[k] - s.acceleration[k - 1]);
        }
        let last = s.position[s.time_s.len() - 1];
        assert!((integral - last).abs() < 1e-10, "joint {j}: {integral} vs {last}");
    }
    // Spline positions stay within a few IK-noise millimetres/milliradians of the aligned data.
    let worst = aligned
        .q
        .iter()
        .enumerate()
        .map(|(k, q)| (r.position(k)[2] - q[2]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "knee spline vs data {worst}");
    assert!(matches!(
        align(
            &IkSolution {
                time_s: vec![],
                frames: vec![],
                rms_per_marker_m: [0.0; 5],
                rms_m: 0.0,
                unconverged_frames: 0
            },
            WalkingDirection::PositiveX,
            AlignmentOptions::lab_origin()
        ),
        Err(GaitDataError::TooFewSamples { .. })
    ));
}
