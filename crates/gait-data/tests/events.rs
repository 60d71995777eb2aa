//! Gait events and strides on real records.
//!
//! Reference values are from the shared data README (found there with a raw
//! 50 N threshold): CSU trial HS 7.22, 8.42, 9.61 s and TO 7.97, 9.16 s, so 2
//! complete HS→HS strides (1.20 s, 1.19 s, stance ≈ 62 %);
//! `example_vertical_grf.csv` has 46 heel strikes, stride ≈ 1.21 s.

use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial, shared_data_dir_or_skip};
use gait_data::events::{EVENT_LEVEL_N, EventConfig, StrideBoundary, detect_events, strides};
use gait_data::readers::csu::read_csu_trial;
use gait_data::readers::csv::{CsvOptions, read_csv_table};

#[test]
fn csu_trial_events_match_readme() {
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let fy = &trial.force_plate().unwrap().fy_n;
    let ev = detect_events(&trial.source, &trial.time_s, fy, &EventConfig::default_50n()).unwrap();
    let hs: Vec<f64> = ev.heel_strikes().iter().map(|e| e.time_s).collect();
    let to: Vec<f64> = ev.toe_offs().iter().map(|e| e.time_s).collect();
    // README times are quoted to 0.01 s (one sample): tolerance one sample.
    for (got, want) in [(&hs, vec![7.22, 8.42, 9.61]), (&to, vec![7.97, 9.16])] {
        assert_eq!(got.len(), want.len(), "{got:?}");
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() <= 0.01, "{got:?} vs {want:?}");
        }
    }
    let s = strides(&ev, StrideBoundary::HeelStrike);
    assert_eq!(s.len(), 2);
    for (stride, want) in s.iter().zip([1.20, 1.19]) {
        assert!((stride.duration_s() - want).abs() <= 0.02, "{}", stride.duration_s());
        let stance = stride.stance_fraction().unwrap();
        assert!((stance - 0.62).abs() < 0.02, "stance {stance}");
        // The first sample of the stride is in stance, the last before it in swing.
        assert!(
            fy[stride.start.index] >= EVENT_LEVEL_N && fy[stride.start.index - 1] < EVENT_LEVEL_N
        );
    }
    let t = strides(&ev, StrideBoundary::ToeOff);
    assert_eq!(t.len(), 1);
    assert!((t[0].duration_s() - 1.19).abs() <= 0.02);
    assert!(t[0].samples().len() >= 119 && t[0].samples().len() <= 121);
}

#[test]
fn long_vertical_grf_record_has_46_heel_strikes() {
    let Some(dir) = shared_data_dir_or_skip("long_vertical_grf_record_has_46_heel_strikes") else {
        return;
    };
    let path = dir.join("csu-leg2d/example_vertical_grf.csv");
    let table =
        read_csv_table(&path, &CsvOptions::headerless(&["time_s", "fy_N"], "time_s")).unwrap();
    let fy = table.values("fy_N").unwrap();
    let ev = detect_events(&path, table.time_s(), fy, &EventConfig::default_50n()).unwrap();
    assert_eq!(ev.heel_strikes().len(), 46);
    // Events alternate.
    for w in ev.events.windows(2) {
        assert_ne!(w[0].kind, w[1].kind);
    }
    let s = strides(&ev, StrideBoundary::HeelStrike);
    assert_eq!(s.len(), 45);
    let mut d: Vec<f64> = s.iter().map(|x| x.duration_s()).collect();
    d.sort_by(f64::total_cmp);
    let median = d[d.len() / 2];
    assert!((median - 1.21).abs() < 0.02, "median stride {median}");
    // Plain 50 N threshold (no hysteresis) gives the same heel strikes here:
    // the record is clean at 50 N, so hysteresis only guards.
    let plain = EventConfig { threshold_n: EVENT_LEVEL_N, hysteresis_n: 0.0 };
    let ev0 = detect_events(&path, table.time_s(), fy, &plain).unwrap();
    assert_eq!(ev0.heel_strikes().len(), 46);
}

#[test]
fn opensim_grf_right_and_left_foot_events() {
    // README §3: right stance 0.618-1.410 s, next right HS 1.853 s; left
    // stance 1.247-2.018 s, left HS 2.460 s (600 Hz record). Those times
    // correspond to a 20 N threshold (the file's vy is 20.2 N at 0.6183 s and
    // 17.8 N at 1.41 s), so this test uses 20 N with ±10 N hysteresis.
    use gait_data::readers::mot::read_mot;
    let Some(dir) = shared_data_dir_or_skip("opensim_grf_right_and_left_foot_events") else {
        return;
    };
    let path = dir.join("opensim-subject01/subject01_walk1_grf.mot");
    let mot = read_mot(&path).unwrap();
    let t = mot.table.time_s();
    let config = EventConfig { threshold_n: 20.0, hysteresis_n: 10.0 };
    let right =
        detect_events(&path, t, mot.table.values("ground_force_vy").unwrap(), &config).unwrap();
    let left =
        detect_events(&path, t, mot.table.values("1_ground_force_vy").unwrap(), &config).unwrap();
    for (name, ev, hs, to) in [
        ("right", &right, vec![0.618, 1.853], vec![1.410]),
        ("left", &left, vec![1.247, 2.460], vec![2.018]),
    ] {
        let got_hs: Vec<f64> = ev.heel_strikes().iter().map(|e| e.time_s).collect();
        let got_to: Vec<f64> = ev.toe_offs().iter().map(|e| e.time_s).collect();
        eprintln!("{name}: HS {got_hs:?} TO {got_to:?}");
        // Both feet are in stance at t = 0 (right vy = 745 N, left rising), so
        // each has a toe off before its first heel strike (right 0.16 s, left
        // 0.79 s) that the README does not list: compare the later ones.
        let got_to: Vec<f64> = got_to.into_iter().filter(|&t| t > got_hs[0]).collect();
        assert_eq!(got_hs.len(), hs.len(), "{name} {got_hs:?}");
        assert_eq!(got_to.len(), to.len(), "{name} {got_to:?}");
        // README times are quoted to 1 ms; allow 10 ms for the threshold it used.
        for (g, w) in got_hs.iter().zip(&hs).chain(got_to.iter().zip(&to)) {
            assert!((g - w).abs() < 0.01, "{name}: {g} vs {w}");
        }
    }
    let s = strides(&right, StrideBoundary::HeelStrike);
    assert_eq!(s.len(), 1);
    assert!((s[0].duration_s() - (1.853 - 0.618)).abs() < 0.01);
}
