//! Long trials through `--strides` (`trial::load_strides`): a trial of
//! repeated real strides (the bundled trial's first heel-strike stride, 40
//! times, 4800 frames at 100 Hz) read only around the strides asked for.
//! A selected stride keeps the record's number and frames, and its knee
//! stride is the one of the whole record read at once: the knee angle to
//! 1e-9 rad (the margin read around it is wide enough for the inverse
//! dynamics' filter and the gap filling), the knee moment to 1e-3 of its
//! peak (the segments' inertias use the mean segment length of the frames
//! read); chapters III and IV run on the selected strides only and write
//! their per-stride outputs in one CSV per kind.

mod common;

use studies::knee_stride::knee_stride_from_trial;
use studies::trial::{TrialSpec, gait_events, load, load_strides};

const REPEATS: usize = 40;

fn spec(path: &std::path::Path) -> TrialSpec {
    common::bundled_subject_right_leg(path)
}

/// Rows of a CSV file without its header, and the header.
fn csv_rows(path: &std::path::Path) -> (String, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("a header").to_owned();
    (header, lines.map(|l| l.split(',').map(str::to_owned).collect()).collect())
}

/// Largest |a - b| over two series.
fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn a_selected_stride_is_the_whole_records_stride() {
    let path = common::repeated_stride_trial("select", REPEATS);
    let whole = load(&spec(&path)).expect("the whole record loads");
    let events = gait_events(&whole).unwrap().expect("a force plate");
    let all = gait_data::events::strides(&events, gait_data::events::StrideBoundary::HeelStrike);
    assert!(all.len() >= REPEATS - 2, "{} strides", all.len());

    let selected = load_strides(&spec(&path), &[30, 5, 6]).expect("strides 5, 6, 30");
    let numbers: Vec<usize> = selected.strides.iter().map(|s| s.number).collect();
    assert_eq!(numbers, [5, 6, 30], "sorted, in the record's order");
    // Strides 5 and 6 share a part; 30 lies far from them.
    assert_eq!(selected.windows.len(), 2);
    assert_eq!(selected.record_frames, whole.trial.len());
    let read: usize = selected.windows.iter().map(|w| w.trial.len()).sum();
    assert!(read < whole.trial.len() / 3, "{read} of {} frames read", whole.trial.len());
    for s in &selected.strides {
        assert_eq!(s.record_stride, all[s.number - 1]);
        let part = &selected.windows[s.window];
        assert_eq!(part.first_frame() + s.stride.start.index, s.record_stride.start.index);
        assert_eq!(
            part.trial.time_s[s.stride.start.index].to_bits(),
            whole.trial.time_s[s.record_stride.start.index].to_bits()
        );

        let (alone, _) = knee_stride_from_trial(part, Some(s.number)).expect("its knee stride");
        let (in_whole, _) = knee_stride_from_trial(&whole, Some(s.number)).expect("the same");
        assert_eq!(alone.time_s, in_whole.time_s);
        let worst = largest_difference(&alone.knee_moment_nm, &in_whole.knee_moment_nm);
        // The segments' inertias use their mean length over the frames
        // the inverse dynamics sees (leg2d's model): the part's, not the
        // record's, which moves the moment by a few 1e-5 of its peak.
        let peak = in_whole.knee_moment_nm.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        assert!(worst < 1e-3 * peak, "stride {}: knee moment differs by {worst} N m", s.number);
        let worst = alone
            .knee_angle_rad
            .iter()
            .zip(&in_whole.knee_angle_rad)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // The filter (6 Hz, forward and back) forgets the part's edges.
        assert!(worst < 1e-9, "stride {}: knee angle differs by {worst} rad", s.number);
        assert!(
            alone.source.contains(&format!("heel-strike stride {}", s.number)),
            "{}",
            alone.source
        );
    }
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn bad_selections_are_option_errors() {
    let path = common::repeated_stride_trial("bad", 8);
    let message = |numbers: &[usize]| match load_strides(&spec(&path), numbers) {
        Err(studies::StudyError::Option { option: "--strides", reason }) => reason,
        other => panic!("{numbers:?}: {other:?}"),
    };
    assert!(message(&[]).contains("names no stride"));
    assert!(message(&[0]).contains("stride 0: the trial has"));
    let m = message(&[2, 99]);
    assert!(m.contains("stride 99: the trial has") && m.contains("heel-strike strides"), "{m}");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn chapter4_fits_only_the_selected_strides_into_one_csv_per_kind() {
    let path = common::repeated_stride_trial("ch4", REPEATS);
    let config = studies::chapter4::Config {
        trial: Some(spec(&path)),
        seeds: 1,
        strides: Some(vec![4, 25]),
        ..studies::chapter4::Config::default()
    };
    let report = studies::chapter4::run(&config).expect("chapter 4 on two strides");
    let s = &report.summary;
    // Two parts, each an IK and a marker dataset, with the record's frames.
    assert_eq!(s.datasets.len(), 4);
    assert!(s.datasets.iter().all(|d| d.frames.is_some()));
    let hs: Vec<(&str, usize)> = s
        .fits
        .iter()
        .filter(|f| f.window == "HS-HS")
        .map(|f| (f.dataset.as_str(), f.stride))
        .collect();
    assert_eq!(hs, [("long", 4), ("long-markers", 4), ("long", 25), ("long-markers", 25)]);
    // The TO-TO fit of a selected stride starts at its toe off.
    for to in s.fits.iter().filter(|f| f.window == "TO-TO") {
        let inside = s.fits.iter().any(|h| {
            h.window == "HS-HS"
                && h.dataset == to.dataset
                && h.start_s < to.start_s
                && to.start_s < h.end_s
        });
        assert!(inside, "TO-TO {} of {} starts in no selected stride", to.stride, to.dataset);
    }
    assert_eq!(s.fits.len(), 8, "HS-HS and TO-TO of two strides, two datasets");

    let dir = path.parent().unwrap().join("out");
    report.write(&dir).expect("written");
    let (header, rows) = csv_rows(&dir.join("fit_curves.csv"));
    assert!(
        header.starts_with("fit,dataset,window,stride,time_s,measured_vertical_grf_N"),
        "{header}"
    );
    assert_eq!(rows.len(), s.fits.iter().map(|f| f.samples).sum::<usize>());
    let ids: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert!(ids.contains("long_hshs25") && ids.contains("long-markers_hshs4"), "{ids:?}");
    let (header, rows) = csv_rows(&dir.join("fit_convergence.csv"));
    assert!(header.starts_with("fit,dataset,window,stride,generation"), "{header}");
    assert_eq!(rows.len(), 8 * (evo_opt::PsoSettings::thesis_contact().generations + 1));
    assert!(dir.join("fits/long_hshs4_vertical.svg").is_file());
    assert!(!dir.join("fits/long_hshs4.csv").exists(), "no CSV per fit");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn chapter3_runs_on_each_selected_stride() {
    let path = common::repeated_stride_trial("ch3", 12);
    let dir = path.parent().unwrap().join("out");
    std::fs::create_dir_all(&dir).unwrap();
    let config = studies::chapter3::StridesConfig {
        trial: spec(&path),
        strides: vec![9, 3],
        quick: true,
        seed: 1,
    };
    let report = studies::chapter3::run_strides(&config, &dir).expect("chapter 3 on two strides");
    report.write(&dir).expect("written");
    let s = &report.summary;
    let numbers: Vec<usize> = s.strides.iter().map(|x| x.stride).collect();
    assert_eq!(numbers, [3, 9]);
    // One-stride run on stride 3 of the whole record: the same thesis
    // design's charge, to the knee moment's difference (the segments'
    // inertias from the part's mean lengths, see above).
    let one = studies::chapter3::run(&studies::chapter3::Config {
        stride: studies::chapter3::StrideSource::Trial { trial: spec(&path), stride: Some(3) },
        quick: true,
        seed: 1,
    })
    .expect("one stride");
    let q = |name: &str| s.strides[0].charge_gain_c[name];
    let expected = one.summary.basic_table_iv.charge_gain_c.expect("feasible");
    assert!(
        (q("basic_table_iv") - expected).abs() < 1e-3 * expected.abs(),
        "{} vs {expected}",
        q("basic_table_iv")
    );

    let (header, rows) = csv_rows(&dir.join("knee_strides.csv"));
    assert_eq!(header, "stride,time_s,knee_angle_rad,knee_moment_nm");
    let stride3: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == "3").collect();
    assert_eq!(stride3.len(), one.stride.time_s.len());
    assert_eq!(rows.len() - stride3.len(), stride3.len(), "stride 9 as long as stride 3");
    let (header, rows) = csv_rows(&dir.join("simulation_totals.csv"));
    assert!(header.starts_with("stride,simulation,charge_gain_C"), "{header}");
    let basic: Vec<&Vec<String>> = rows.iter().filter(|r| r[1] == "basic_table_iv").collect();
    assert_eq!(basic.len(), 2);
    let (_, sims) = csv_rows(&dir.join("simulations.csv"));
    let per_stride = sims.iter().filter(|r| r[0] == "3" && r[1] == "basic_table_iv").count();
    assert_eq!(per_stride, 16 * (one.stride.time_s.len() - 1) + 1, "one row per RK4 step");
    assert!(dir.join("bbo_histories.csv").is_file() && dir.join("summary.json").is_file());
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn chapter4_on_a_whole_long_record_in_blocks_fits_what_the_whole_record_fits() {
    let path = common::repeated_stride_trial("ch4-blocks", 12);
    let config = studies::chapter4::Config {
        trial: Some(spec(&path)),
        seeds: 1,
        whole_record_block_strides: 4,
        ..studies::chapter4::Config::default()
    };
    let whole = studies::chapter4::run(&config).expect("the whole record at once").summary;
    let dir = path.parent().unwrap().join("out-blocks");
    let blocks = studies::chapter4::run_into(&config, &dir).expect("the record in blocks");
    // Three or more blocks, each an IK and a marker dataset of its part.
    assert!(blocks.datasets.len() >= 6, "{} datasets", blocks.datasets.len());
    assert!(blocks.datasets.iter().all(|d| d.frames.is_some()), "parts of the record");
    // The fits are written one per line as they come, not held.
    assert!(blocks.fits.is_empty());
    let file = blocks.fits_file.as_ref().expect("the fits' file");
    let text = std::fs::read_to_string(dir.join(file.file)).unwrap();
    let lines: Vec<serde_json::Value> =
        text.lines().map(|l| serde_json::from_str(l).expect("one fit per line")).collect();
    assert_eq!(lines.len(), file.fits);
    let key = |f: &serde_json::Value| {
        (
            f["dataset"].as_str().unwrap().to_owned(),
            f["window"].as_str().unwrap().to_owned(),
            f["stride"].as_u64().unwrap() as usize,
        )
    };
    let mut a: Vec<_> =
        whole.fits.iter().map(|f| (f.dataset.clone(), f.window.to_owned(), f.stride)).collect();
    let mut b: Vec<_> = lines.iter().map(key).collect();
    a.sort();
    b.sort();
    assert_eq!(a, b, "the same fits, with the record's numbers");
    for f in &lines {
        let (dataset, window, stride) = key(f);
        let w = whole
            .fits
            .iter()
            .find(|w| w.dataset == dataset && w.window == window && w.stride == stride)
            .unwrap();
        assert_eq!(
            f["start_s"].as_f64().unwrap().to_bits(),
            w.start_s.to_bits(),
            "the record's times"
        );
        let polished = f["polished"]["cost_N"].as_f64().unwrap();
        let rel = (polished - w.polished.cost_n).abs() / w.polished.cost_n;
        if dataset.ends_with("-markers") {
            // Measured markers: the same data in a part as in the record.
            assert!(
                rel < 1e-9,
                "{dataset} {window} {stride}: {polished} vs {} N",
                w.polished.cost_n
            );
        } else {
            // IK heel and toe: the part's subject dimensions.
            assert!(
                rel < 1e-2,
                "{dataset} {window} {stride}: {polished} vs {} N",
                w.polished.cost_n
            );
        }
    }
    let (_, rows) = csv_rows(&dir.join("fit_curves.csv"));
    assert_eq!(
        rows.len(),
        lines.iter().map(|f| f["samples"].as_u64().unwrap() as usize).sum::<usize>()
    );
    let (_, table_rows) = csv_rows(&dir.join("table_ix.csv"));
    assert_eq!(table_rows.len(), 2 * file.fits, "a PSO and a PSO+NM row per fit");
    assert!(dir.join("summary.json").is_file());
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

/// Column `name` of a CSV file written by a study (empty cells: NaN).
fn csv_column(path: &std::path::Path, name: &str) -> Vec<f64> {
    let (header, rows) = csv_rows(path);
    let k = header.split(',').position(|h| h == name).unwrap_or_else(|| panic!("{name}"));
    rows.iter().map(|r| r[k].parse().unwrap_or(f64::NAN)).collect()
}

#[test]
fn chapter2_on_a_whole_long_record_in_blocks_writes_what_the_whole_record_gives() {
    let path = common::repeated_stride_trial("ch2-blocks", 12);
    let config =
        studies::chapter2::Config { trial: spec(&path), ..studies::chapter2::Config::bundled() };
    let at_once = path.parent().unwrap().join("at-once");
    let in_blocks = path.parent().unwrap().join("in-blocks");
    let whole = studies::chapter2::run(&config).expect("the whole record at once");
    whole.write(&at_once).expect("written");
    let blocks = studies::chapter2::run_into(&config, &in_blocks, 4).expect("in blocks").summary;
    let whole = whole.summary;
    assert!(blocks.blocks.len() >= 3, "{} blocks", blocks.blocks.len());
    assert!(whole.blocks.is_empty());
    assert_eq!(blocks.strides_used, whole.strides_used);
    assert_eq!(blocks.frames, whole.frames);
    assert_eq!(blocks.strides_toe_off_to_toe_off, whole.strides_toe_off_to_toe_off);
    // Each stride's kinetics far from the block edges: the neighbour strides
    // read around each block carry the filters' edges.
    for (a, b) in blocks
        .knee_net_work_per_stride_j_per_kg
        .iter()
        .zip(&whole.knee_net_work_per_stride_j_per_kg)
    {
        assert!((a - b).abs() < 1e-4, "knee work {a} vs {b} J/kg");
    }
    assert!((blocks.ik_rms_residual_m - whole.ik_rms_residual_m).abs() < 1e-5);
    for (file, column, tolerance) in [
        ("reference_trajectories.csv", "q3_knee_angle_rad", 1e-3),
        ("kinetics.csv", "knee_moment_flexion_positive_N_m", 1e-2),
    ] {
        let (ta, tb) = (
            csv_column(&at_once.join(file), "time_s"),
            csv_column(&in_blocks.join(file), "time_s"),
        );
        assert_eq!(ta, tb, "{file}: every row once, in order");
        let (a, b) =
            (csv_column(&at_once.join(file), column), csv_column(&in_blocks.join(file), column));
        let worst = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst < tolerance, "{file} {column}: {worst:.2e}");
    }
    assert!(blocks.diagnostics.iter().any(|d| d.code == "whole_record_in_blocks"));
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn chapter3s_one_stride_of_a_long_record_is_read_alone() {
    let path = common::repeated_stride_trial("ch3-one", REPEATS);
    let whole = load(&spec(&path)).expect("the whole record");
    for stride in [Some(30), None] {
        let part = studies::trial::load_heel_strike_stride(&spec(&path), stride).expect("a part");
        assert!(part.window.is_some(), "{stride:?}: a part of the record");
        assert!(part.trial.len() < whole.trial.len() / 3, "{} frames read", part.trial.len());
        let (alone, _) =
            studies::knee_stride::knee_stride_of_trial(&spec(&path), stride).expect("its stride");
        let (in_whole, _) = knee_stride_from_trial(&whole, stride).expect("the same");
        assert_eq!(alone.time_s, in_whole.time_s, "{stride:?}: the record's stride and times");
        let peak = in_whole.knee_moment_nm.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let worst = largest_difference(&alone.knee_moment_nm, &in_whole.knee_moment_nm);
        assert!(worst < 1e-3 * peak, "{stride:?}: knee moment differs by {worst} of {peak} N m");
    }
    match studies::knee_stride::knee_stride_of_trial(&spec(&path), Some(10_000)) {
        Err(studies::StudyError::KneeStride(
            studies::knee_stride::KneeStrideError::NoSuchStride { available, .. },
        )) => assert!(available >= REPEATS - 2, "the record's {available} strides"),
        other => panic!("expected NoSuchStride, got {other:?}"),
    }
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}
