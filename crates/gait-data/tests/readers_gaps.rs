//! Gap detection and filling on the bundled CSU trial.
//!
//! The README of the shared data gives the gaps: RSHO 1 frame, RGTRO 2,
//! RLEK 3 and RLM 5 (single frames or short runs); RHEE and RMT5 complete.

use gait_data::data_dirs::bundled_csu_trial;
use gait_data::error::GaitDataError;
use gait_data::gaps::{FillMethod, GapPolicy, fill_trial_gaps, find_trial_gaps};
use gait_data::readers::csu::read_csu_trial;

#[test]
fn bundled_trial_gaps_found_filled_and_reported() {
    let raw = read_csu_trial(&bundled_csu_trial(), 67.2).unwrap();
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
