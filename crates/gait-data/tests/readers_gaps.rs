//! Gap detection and filling on the bundled CSU trial.
//!
//! The README of the shared data gives the gaps: RSHO 1 frame, RGTRO 2,
//! RLEK 3 and RLM 5 (single frames or short runs); RHEE and RMT5 complete.

use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
use gait_data::error::GaitDataError;
use gait_data::gaps::{FillMethod, GapPolicy, fill_trial_gaps, find_trial_gaps};
use gait_data::readers::csu::read_csu_trial;

#[test]
fn bundled_trial_gaps_found_filled_and_reported() {
    let raw = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let gaps = find_trial_gaps(&raw, true);
    let total = |m: &str| gaps.iter().filter(|g| g.column == m).map(|g| g.len).sum::<usize>();
    assert_eq!([total("RSHO"), total("RGTRO"), total("RLEK"), total("RLM")], [1, 2, 3, 5]);
    assert_eq!(total("RHEE") + total("RMT5"), 0);
    // Line 40 of the file has RLM = NaN (t = 7.38 s).
    assert!(
        gaps.iter()
            .any(|g| g.column == "RLM" && g.line == 40 && (g.start_time_s - 7.38).abs() < 1e-9)
    );

    let mut by_spline = raw.clone();
    let report = fill_trial_gaps(&mut by_spline, &[], &GapPolicy::default_for_markers()).unwrap();
    assert_eq!(report.filled_samples(), 11);
    assert_eq!(report.filled.len(), gaps.len());
    assert!(report.longest_gap() <= 4);
    by_spline.require_complete(&[]).unwrap();
    let text = report.to_string();
    assert!(text.contains("RLM"), "{text}");

    // Linear and spline fills of these short gaps agree to a few mm (markers
    // move < 2 m/s, gaps are < 50 ms) and untouched frames are bit-identical.
    let mut by_line = raw.clone();
    let policy = GapPolicy { method: FillMethod::Linear, ..GapPolicy::default_for_markers() };
    fill_trial_gaps(&mut by_line, &[], &policy).unwrap();
    for (name, m) in &by_spline.markers {
        let l = &by_line.markers[name];
        let r = &raw.markers[name];
        for i in 0..raw.len() {
            assert!((m.x_m[i] - l.x_m[i]).abs() < 5e-3, "{name} frame {i}");
            assert!((m.y_m[i] - l.y_m[i]).abs() < 5e-3, "{name} frame {i}");
            if r.x_m[i].is_finite() {
                assert_eq!(m.x_m[i].to_bits(), r.x_m[i].to_bits());
            }
        }
    }
    // A limit of 2 frames rejects RLEK's 3-frame gap, naming file, line, column.
    let mut strict = raw.clone();
    let policy = GapPolicy { max_gap_samples: 2, ..GapPolicy::default_for_markers() };
    let e = fill_trial_gaps(&mut strict, &[], &policy).unwrap_err();
    assert!(matches!(e, GaitDataError::GapTooLong { gap_samples: 3.., .. }), "{e}");
    assert!(e.to_string().contains("rawdata.txt:"), "{e}");
}

/// OpenSim's walking trial is complete; knock out frames of the heel (as
/// NaN) and the toe (as exact zeros), fill them, and compare with the truth.
/// Markers on the foot move up to ~4 m/s in swing; a 4-frame (67 ms) spline
/// fill at 60 Hz must stay within 5 mm, and the spline must beat the line
/// on average.
#[test]
fn opensim_trc_knocked_out_frames_are_recovered() {
    use gait_data::data_dirs::shared_data_dir_or_skip;
    use gait_data::gaps::GapKind;
    use gait_data::readers::trc::{read_trc, trc_to_trial2d};
    let Some(dir) = shared_data_dir_or_skip("opensim_trc_knocked_out_frames_are_recovered") else {
        return;
    };
    let trc = read_trc(&dir.join("opensim-subject01/subject01_walk1.trc")).unwrap();
    let truth = trc_to_trial2d(&trc, 72.6).unwrap();
    assert!(find_trial_gaps(&truth, true).is_empty());
    let stat = trc_to_trial2d(
        &read_trc(&dir.join("opensim-subject01/subject01_static.trc")).unwrap(),
        72.6,
    )
    .unwrap();
    assert!(find_trial_gaps(&stat, true).is_empty());

    let starts = [20, 50, 80, 110];
    let mut holed = truth.clone();
    for &s in &starts {
        for f in s..s + 4 {
            let heel = holed.markers.get_mut("R.Heel").unwrap();
            heel.x_m[f] = f64::NAN;
            let toe = holed.markers.get_mut("R.Toe.Tip").unwrap();
            toe.x_m[f] = 0.0;
            toe.y_m[f] = 0.0;
        }
    }
    let gaps = find_trial_gaps(&holed, true);
    assert_eq!(gaps.len(), 8);
    assert!(gaps.iter().all(|g| g.len == 4));
    assert!(gaps.iter().any(|g| g.column == "R.Toe.Tip" && g.kind == GapKind::Zero));
    let mut errors = Vec::new();
    for method in [FillMethod::Spline, FillMethod::Linear] {
        let mut t = holed.clone();
        let policy = GapPolicy { method, ..GapPolicy::default_for_markers() };
        let report = fill_trial_gaps(&mut t, &[], &policy).unwrap();
        assert_eq!(report.filled_samples(), 32);
        let (mut worst, mut sum2, mut count) = (0.0f64, 0.0, 0);
        for name in ["R.Heel", "R.Toe.Tip"] {
            let (a, b) = (&t.markers[name], &truth.markers[name]);
            for &s in &starts {
                for f in s..s + 4 {
                    let e = (a.x_m[f] - b.x_m[f]).hypot(a.y_m[f] - b.y_m[f]);
                    worst = worst.max(e);
                    sum2 += e * e;
                    count += 1;
                }
            }
        }
        let rms = (sum2 / count as f64).sqrt();
        eprintln!("{method:?}: worst {:.2} mm, rms {:.2} mm", worst * 1e3, rms * 1e3);
        errors.push((worst, rms));
    }
    assert!(errors[0].0 < 0.005, "spline worst {}", errors[0].0);
    assert!(errors[0].1 < errors[1].1, "spline rms {} vs linear {}", errors[0].1, errors[1].1);
}
