//! The gap rule on the bundled CSU trial with a hip marker lost for 23
//! samples (0.23 s, an arm swing hiding it): the frames stay missing, the
//! heel-strike stride holding them is left out and named, the other stride
//! is processed by Chapter II and gives Chapter III its knee stride; with
//! both strides hit the trial is a typed error.
//!
//! The trial is a temporary copy of the bundled file with the hip marker's
//! cells set to `NaN` (the lab's own code for a lost marker); the bundled
//! file is never written. Stride boundaries (heel strikes at 7.22, 8.42 and
//! 9.61 s) are from the data's documentation.

mod common;

use studies::StudyError;
use studies::chapter2::{Config, run};
use studies::knee_stride::{KneeStrideError, knee_stride_from_trial};
use studies::trial::{TrialSpec, complete_segments, gait_events, load, usable_strides};

#[test]
fn a_23_sample_hip_gap_leaves_out_only_its_stride() {
    // Frames 60..83: t = 7.60-7.82 s, inside stride 1 (7.22-8.42 s).
    let path = common::trial_with_hip_gap("one", &[(60, 83)]);
    let loaded = load(&common::bundled_subject_right_leg(&path)).unwrap();
    assert_eq!(loaded.gaps.unfilled.len(), 1, "{}", loaded.gaps);
    assert_eq!(loaded.gaps.unfilled[0].gap.column, "RGTRO");
    assert_eq!(loaded.gaps.unfilled[0].frames(), 60..83);
    assert!(loaded.trial.markers["RGTRO"].x_m[70].is_nan());
    assert!(matches!(
        loaded.require_complete(),
        Err(StudyError::GaitData(gait_data::error::GaitDataError::GapTooLong {
            gap_samples: 23,
            max_samples: 10,
            ..
        }))
    ));
    assert!(load(&TrialSpec::bundled()).unwrap().require_complete().is_ok());
    let events = gait_events(&loaded).unwrap().unwrap();
    let (kept, excluded) = usable_strides(&loaded, &events);
    assert_eq!(kept.len(), 1);
    assert!((kept[0].start.time_s - 8.42).abs() <= 0.01, "stride 2 is kept: {:?}", kept[0]);
    assert_eq!(excluded.len(), 1);
    let message = &excluded[0].message;
    for part in ["heel-strike stride 1 ", "RGTRO", "23 frames", "60..=82", "7.600-7.820 s"] {
        assert!(message.contains(part), "`{part}` not in: {message}");
    }
    assert_eq!(complete_segments(&loaded), vec![0..60, 83..loaded.trial.len()]);

    // Chapter II processes stride 2 and names stride 1.
    let report =
        run(&Config { trial: common::bundled_subject_right_leg(&path), ..Config::bundled() })
            .unwrap();
    let s = &report.summary;
    assert_eq!((s.strides, s.strides_excluded), (1, 1));
    assert_eq!(s.segments, vec![[83, 301]]);
    assert_eq!(s.strides_used, vec![2]);
    assert_eq!(s.gap_samples_unfilled, 23);
    assert!(s.diagnostics.iter().any(|d| d.code == "stride_excluded_gap"
        && d.message.contains("heel-strike stride 1 ")));
    assert!(s.ik_rms_residual_m > 0.0 && s.ik_rms_residual_m < 0.01);
    assert_eq!(s.knee_net_work_per_stride_j_per_kg.len(), 1);
    // The kept stride's knee work agrees with the complete trial's stride 2
    // to the inverse dynamics' filter edge effect (the segment starts 0.6 s
    // before the stride).
    let full = run(&Config::bundled()).unwrap();
    assert_eq!(full.summary.strides_used, vec![1, 2]);
    let (w, w_full) =
        (s.knee_net_work_per_stride_j_per_kg[0], full.summary.knee_net_work_per_stride_j_per_kg[1]);
    assert!((w - w_full).abs() < 0.02 * w_full.abs(), "stride 2 knee work {w} vs {w_full} J/kg");
    let dir = path.parent().unwrap().join("out");
    report.write(&dir).unwrap();
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(summary.contains("stride_excluded_gap") && summary.contains("heel-strike stride 1 "));

    // Chapter III's knee stride from this trial: stride 2 by default; asking
    // for stride 1 is an error that says why.
    let (knee, excluded) = knee_stride_from_trial(&loaded, None).unwrap();
    assert_eq!(excluded.len(), 1);
    assert!(knee.source.contains("heel-strike stride 2"), "{}", knee.source);
    assert!(matches!(
        knee_stride_from_trial(&loaded, Some(1)),
        Err(StudyError::KneeStride(KneeStrideError::StrideExcluded { stride: 1, .. }))
    ));
    assert!(matches!(
        knee_stride_from_trial(&loaded, Some(3)),
        Err(StudyError::KneeStride(KneeStrideError::NoSuchStride { stride: 3, available: 2, .. }))
    ));
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn a_gap_in_every_stride_is_a_typed_error() {
    let path = common::trial_with_hip_gap("both", &[(60, 83), (180, 203)]);
    let err = run(&Config { trial: common::bundled_subject_right_leg(&path), ..Config::bundled() })
        .unwrap_err();
    assert!(matches!(err, StudyError::NoCompleteStride { strides: 2, .. }), "{err}");
    assert!(err.to_string().contains("--max-gap"), "{err}");
    // A limit above the gaps fills them, and both strides are back.
    let lenient = TrialSpec { max_gap_frames: 23, ..common::bundled_subject_right_leg(&path) };
    let report = run(&Config { trial: lenient, ..Config::bundled() }).unwrap();
    assert_eq!((report.summary.strides, report.summary.strides_excluded), (2, 0));
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}
