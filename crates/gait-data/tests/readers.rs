//! Reader tests: the bundled CSU trial, every real file in the shared data
//! folder that a reader claims to read (gated by `shared_data_dir_or_skip`),
//! and one small bad input per error kind, written to a temporary folder.
#![allow(clippy::disallowed_methods, reason = "the tests write their own input files")]

use std::path::{Path, PathBuf};

use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial, shared_data_dir_or_skip};
use gait_data::error::GaitDataError;
use gait_data::readers::csu::{CSU_RIGHT_LEG_MARKERS, read_csu_table, read_csu_trial};

/// A fresh temporary folder for one test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gait-data-readers-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Write `content` to `dir/name` and return the path.
fn write(dir: &Path, name: &str, content: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, content).unwrap();
    p
}

// ----- CSU -------------------------------------------------------------------

#[test]
fn csu_bundled_trial_shape_and_values() {
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    assert_eq!(trial.len(), 301);
    assert!((trial.time_s[0] - 7.00).abs() < 1e-12);
    assert!((trial.time_s[300] - 10.00).abs() < 1e-12);
    assert!((trial.median_step_s().unwrap() - 0.01).abs() < 1e-9);
    for m in CSU_RIGHT_LEG_MARKERS.iter().chain(&["RSHO"]) {
        assert!(trial.markers.contains_key(*m), "missing {m}");
    }
    // First data row (line 2), copied by hand from the file.
    let lek = trial.marker("RLEK").unwrap();
    assert!((lek.x_m[0] - 0.83456).abs() < 1e-15 && (lek.y_m[0] - 0.55776).abs() < 1e-15);
    let fp = trial.force_plate().unwrap();
    assert!((fp.fx_n[0] + 2.55215).abs() < 1e-12);
    assert!((fp.fy_n[1] - 1.13969).abs() < 1e-12); // cell " 1.13969" with a blank
    assert!((fp.mz_nm[0] + 1.90854).abs() < 1e-12);
    assert_eq!(trial.line_of_frame(0), 2);
    // README: NaN gaps RSHO 1 frame, RGTRO 2, RLEK 3, RLM 5; RHEE and RMT5 complete.
    let nan_count =
        |name: &str| trial.marker(name).unwrap().x_m.iter().filter(|v| v.is_nan()).count();
    assert_eq!(nan_count("RSHO"), 1);
    assert_eq!(nan_count("RGTRO"), 2);
    assert_eq!(nan_count("RLEK"), 3);
    assert_eq!(nan_count("RLM"), 5);
    assert_eq!(nan_count("RHEE"), 0);
    assert_eq!(nan_count("RMT5"), 0);
    assert!(matches!(trial.require_complete(&["RLEK"]), Err(GaitDataError::MissingSample { .. })));
    trial.require_complete(&["RHEE", "RMT5"]).unwrap();
    // Centre of pressure x = Mz/Fy in stance lies on the belt, 0.42-0.93 m (README).
    let cop = fp.cop_x_m(0.0, 200.0);
    let (lo, hi) = cop
        .iter()
        .filter(|c| c.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &c| (a.min(c), b.max(c)));
    assert!(lo > 0.3 && hi < 1.0, "CoP range {lo}..{hi}");
}

#[test]
fn csu_shared_copy_equals_bundled() {
    let Some(dir) = shared_data_dir_or_skip("csu_shared_copy_equals_bundled") else { return };
    let shared = read_csu_table(&dir.join("csu-leg2d/rawdata.txt")).unwrap();
    let bundled = read_csu_table(&bundled_csu_trial()).unwrap();
    assert_eq!(shared.len(), bundled.len());
    assert_eq!(shared.column_names().count(), 15);
    for (a, b) in shared.columns().iter().zip(bundled.columns()) {
        assert_eq!(a.name, b.name);
        for (x, y) in a.values.iter().zip(&b.values) {
            assert!((x.is_nan() && y.is_nan()) || (x - y).abs() < 1e-15);
        }
    }
}

#[test]
fn csu_errors_name_file_line_column() {
    let dir = temp_dir("csu_errors");
    let head = "% TimeStamp\tRLEK.PosX\tRLEK.PosY\n";
    // Non-numeric cell on line 3, field 3.
    let p = write(&dir, "nonnum.txt", &format!("{head}0.00\t1\t2\n0.01\t1\tabc\n"));
    let e = read_csu_table(&p).unwrap_err();
    assert!(
        matches!(&e, GaitDataError::NonNumericCell { line: 3, field: 3, column, cell, .. }
            if column == "RLEK.PosY" && cell == "abc"),
        "{e}"
    );
    assert!(e.to_string().contains("nonnum.txt:3"), "{e}");
    // Non-increasing time on line 4.
    let p = write(&dir, "time.txt", &format!("{head}0.00\t1\t2\n0.01\t1\t2\n0.01\t1\t2\n"));
    assert!(matches!(read_csu_table(&p), Err(GaitDataError::NonIncreasingTime { line: 4, .. })));
    // NaN time is non-increasing too.
    let p = write(&dir, "nantime.txt", &format!("{head}0.00\t1\t2\nNaN\t1\t2\n"));
    assert!(matches!(read_csu_table(&p), Err(GaitDataError::NonIncreasingTime { line: 3, .. })));
    // Missing time column.
    let p = write(&dir, "notime.txt", "% Time\tRLEK.PosX\tRLEK.PosY\n0\t1\t2\n");
    assert!(matches!(
        read_csu_table(&p),
        Err(GaitDataError::MissingColumn { line: 1, column, .. }) if column == "TimeStamp"
    ));
    // Ragged row.
    let p = write(&dir, "ragged.txt", &format!("{head}0.00\t1\n"));
    assert!(matches!(
        read_csu_table(&p),
        Err(GaitDataError::RaggedRow { line: 2, expected: 3, found: 2, .. })
    ));
    // Marker with PosX but no PosY.
    let p = write(&dir, "nopos.txt", "% TimeStamp\tRLEK.PosX\n0.00\t1\n0.01\t1\n");
    assert!(matches!(
        read_csu_trial(&p, 70.0),
        Err(GaitDataError::MissingColumn { column, .. }) if column == "RLEK.PosY"
    ));
    // Header only.
    let p = write(&dir, "empty.txt", head);
    assert!(matches!(read_csu_table(&p), Err(GaitDataError::NoData { .. })));
    // Missing file.
    assert!(matches!(read_csu_table(&dir.join("absent.txt")), Err(GaitDataError::Io { .. })));
    // Bad mass.
    let p = write(&dir, "ok.txt", &format!("{head}0.00\t1\t2\n0.01\t1\t2\n"));
    assert!(matches!(
        read_csu_trial(&p, -1.0),
        Err(GaitDataError::InvalidParameter { parameter: "body_mass_kg", .. })
    ));
    let t = read_csu_trial(&p, 70.0).unwrap();
    assert!(t.force_plate.is_none());
    // Two plates and none named.
    let p = write(
        &dir,
        "twoplates.txt",
        "% TimeStamp\tFP1.ForX\tFP1.ForY\tFP1.MomZ\tFP2.ForX\tFP2.ForY\tFP2.MomZ\n0\t1\t2\t3\t4\t5\t6\n",
    );
    assert!(matches!(read_csu_trial(&p, 70.0), Err(GaitDataError::Malformed { .. })));
    let _ = std::fs::remove_dir_all(&dir);
}

// ----- every real file in the shared data folder ------------------------------

use gait_data::readers::csv::{CsvOptions, read_csv_table};
use gait_data::readers::mot::{grf_to_force_plate2d, read_mot};
use gait_data::readers::orthotrak::{
    read_cc_knee_stride, read_orthotrak_knee_stride, read_orthotrak_summary, read_orthotrak_table,
};
use gait_data::readers::read_trial2d;
use gait_data::readers::trc::{read_trc, trc_to_trial2d};
use gait_data::readers::winter::{
    WINTER_BODY_MASS_KG, read_winter_a1, read_winter_normal, read_winter_table, read_winter_trial,
};
use gait_data::table::Unit;

fn max_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}
fn min_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

#[test]
fn winter_tables_all_read() {
    let Some(dir) = shared_data_dir_or_skip("winter_tables_all_read") else { return };
    let w = dir.join("winter");
    let a1 = read_winter_a1(&w.join("winter_A1_raw_marker_coordinates_cm.csv")).unwrap();
    assert_eq!(a1.len(), 106);
    assert_eq!(a1.column("heel_x_cm").unwrap().unit, Unit::Centimetre);
    // Expected row counts from the data README §1.2.
    for (name, rows) in [
        ("winter_A2_filtered_marker_kinematics.csv", 106),
        ("winter_A3_segment_kinematics.csv", 106),
        ("winter_A4_joint_angular_kinematics.csv", 106),
        ("winter_A5_reaction_forces_moments.csv", 106),
        ("winter_A7_power_and_transfer.csv", 69),
    ] {
        let t = read_winter_table(&w.join(name)).unwrap();
        assert_eq!(t.len(), rows, "{name}");
    }
    let a6 = read_csv_table(
        &w.join("winter_A6_segment_energies.csv"),
        &CsvOptions::with_header("time_s"),
    )
    .unwrap();
    assert_eq!(a6.len(), 106);
    // Events: TOR at frames 1 and 70, HCR at 28 and 97 (README).
    let a5 = read_winter_table(&w.join("winter_A5_reaction_forces_moments.csv")).unwrap();
    let ev = a5.text("event").unwrap();
    let frames: Vec<(usize, &str)> = ev
        .iter()
        .enumerate()
        .filter(|(_, e)| !e.is_empty())
        .map(|(i, e)| (i + 1, e.as_str()))
        .collect();
    assert_eq!(frames, vec![(1, "TOR"), (28, "HCR"), (70, "TOR"), (97, "HCR")]);
    // The stride file: 70 rows; README peak knee flexion 66.6 deg in swing.
    let stride = read_csv_table(
        &w.join("winter_stride_HCR28_to_HCR97.csv"),
        &CsvOptions::with_header("time_s").text(&["event", "power_source"]),
    )
    .unwrap();
    assert_eq!(stride.len(), 70);
    assert!((max_of(stride.values("knee_flexion_deg").unwrap()) - 66.6).abs() < 1e-9);
    // Trial: A1 markers in m, A5 ground force; README: vertical GRF peaks 604.5 and 612.1 N.
    let trial = read_winter_trial(
        &w.join("winter_A1_raw_marker_coordinates_cm.csv"),
        &w.join("winter_A5_reaction_forces_moments.csv"),
    )
    .unwrap();
    assert!((trial.body_mass_kg - WINTER_BODY_MASS_KG).abs() < 1e-12);
    assert!((trial.marker("heel").unwrap().x_m[0] - 0.0295).abs() < 1e-12);
    assert!((max_of(&trial.force_plate().unwrap().fy_n) - 612.1).abs() < 1e-9);
    // Ensemble average: 51 samples over 1.1396 s; knee flexion peak 64.86 deg (README).
    let normal = read_winter_normal(&w.join("Winter_normal.csv")).unwrap();
    assert_eq!(normal.len(), 51);
    assert!((normal.time_s()[50] - 1.1396).abs() < 1e-12);
    assert_eq!(normal.column("knee angle").unwrap().unit, Unit::Degree);
    assert_eq!(normal.column("knee moment").unwrap().unit, Unit::NewtonMetrePerKg);
    assert!((max_of(normal.values("knee angle").unwrap()) - 64.86).abs() < 1e-9);
    assert!((max_of(normal.values("vertical GRF").unwrap()) - 10.82).abs() < 1e-9);
}

#[test]
fn winter_a1_csv_equals_student_site_text_file() {
    // Independent copy of Table A.1 (WinterTableA1.txt, space separated, 2
    // header lines): every number must agree with the CSV (README §1.2).
    let Some(dir) = shared_data_dir_or_skip("winter_a1_csv_equals_student_site_text_file") else {
        return;
    };
    let a1 = read_winter_a1(&dir.join("winter/winter_A1_raw_marker_coordinates_cm.csv")).unwrap();
    let text = std::fs::read_to_string(dir.join("winter/WinterTableA1.txt")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(2)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 106);
    for (i, row) in rows.iter().enumerate() {
        assert!((row[1] - a1.time_s()[i]).abs() < 1e-12);
        for (k, c) in a1.columns().iter().enumerate() {
            // CSV columns: frame, then 16 coordinates; text: frame, time, 16 coordinates.
            let v = if c.name == "frame" { row[0] } else { row[k + 1] };
            assert!((v - c.values[i]).abs() < 1e-12, "row {i} {}", c.name);
        }
    }
}

#[test]
fn orthotrak_all_strides_read() {
    let Some(dir) = shared_data_dir_or_skip("orthotrak_all_strides_read") else { return };
    let o = dir.join("ccf-orthotrak");
    let summary = read_orthotrak_summary(&o.join("orthotrak_trials_summary.csv")).unwrap();
    assert_eq!(summary.len(), 9);
    for info in &summary {
        let path = o.join(info.file_name());
        let t = read_orthotrak_table(&path).unwrap();
        assert_eq!(t.len(), info.frames, "{}", path.display());
        assert_eq!(t.columns().len(), 32);
        assert!((t.median_step_s().unwrap() - 1.0 / 60.0).abs() < 1e-9);
        assert_eq!(t.column("R_Hip_z_mm").unwrap().unit, Unit::Millimetre);
        let k = read_orthotrak_knee_stride(&path, &o.join("orthotrak_trials_summary.csv")).unwrap();
        assert!((k.body_mass_kg - info.mass_kg).abs() < 1e-12);
    }
    // The CC stride: 55 samples, 78.0 kg; summary: knee max 72.1 deg, moment
    // extremes 1.392 / -0.530 N m/kg (×78 kg).
    let cc = read_cc_knee_stride(&dir).unwrap();
    assert_eq!(cc.time_s.len(), 55);
    assert!((cc.body_mass_kg - 78.0).abs() < 1e-12);
    assert!((max_of(&cc.knee_angle_rad).to_degrees() - 72.1).abs() < 0.05);
    assert!((max_of(&cc.knee_moment_nm) - 1.392 * 78.0).abs() < 0.001 * 78.0);
    assert!((min_of(&cc.knee_moment_nm) + 0.530 * 78.0).abs() < 0.001 * 78.0);
}

#[test]
fn csu_csv_files_read() {
    let Some(dir) = shared_data_dir_or_skip("csu_csv_files_read") else { return };
    let c = dir.join("csu-leg2d");
    let grf = read_csv_table(
        &c.join("example_vertical_grf.csv"),
        &CsvOptions::headerless(&["time_s", "vertical_grf_N"], "time_s"),
    )
    .unwrap();
    assert_eq!(grf.len(), 5559);
    assert!((grf.time_s()[0] - 534.133513).abs() < 1e-9);
    for name in ["leg2d_port_reference_6Hz.csv", "refresults.csv"] {
        let t = read_csv_table(&c.join(name), &CsvOptions::with_header("time_s")).unwrap();
        assert_eq!(t.len(), 301, "{name}");
        assert_eq!(t.columns().len(), 16, "{name}");
        assert_eq!(t.column("knee_flexion_moment_Nm_per_kg").unwrap().unit, Unit::NewtonMetrePerKg);
    }
}

#[test]
fn opensim_files_read() {
    let Some(dir) = shared_data_dir_or_skip("opensim_files_read") else { return };
    let o = dir.join("opensim-subject01");
    let walk = read_trc(&o.join("subject01_walk1.trc")).unwrap();
    assert_eq!(walk.table.len(), 151);
    assert_eq!(walk.marker_names.len(), 41);
    assert_eq!(walk.file_unit, Unit::Millimetre);
    assert!((walk.data_rate_hz - 60.0).abs() < 1e-12);
    // First row, R.ASIS X = 617.247620 mm.
    assert!((walk.table.values("R.ASIS.X").unwrap()[0] - 0.61724762).abs() < 1e-12);
    let trial = trc_to_trial2d(&walk, 72.6).unwrap();
    assert!(
        (trial.marker("R.Heel").unwrap().y_m[0] - walk.table.values("R.Heel.Y").unwrap()[0]).abs()
            < 1e-15
    );
    let via_dispatch = read_trial2d(&o.join("subject01_walk1.trc"), 72.6).unwrap();
    assert_eq!(via_dispatch, trial);
    let stat = read_trc(&o.join("subject01_static.trc")).unwrap();
    assert_eq!(stat.table.len(), 300);
    assert_eq!(stat.marker_names.len(), 49);
    assert!(stat.marker_names.iter().any(|m| m == "R.Knee.Lat"));

    let grf = read_mot(&o.join("subject01_walk1_grf.mot")).unwrap();
    assert_eq!(grf.table.len(), 1501);
    assert_eq!(grf.table.columns().len(), 18);
    // README: right stance 0.618-1.410 s; vertical force is large mid-stance.
    let fp = grf_to_force_plate2d(&grf, "").unwrap();
    let i = grf.table.time_s().iter().position(|&t| t >= 1.0).unwrap();
    assert!(fp.fy_n[i] > 400.0);
    // The CoP recovered from Mz about the origin equals the file's p_x.
    let cop = fp.cop_x_m(-0.0075, 50.0); // ground_force_py = -0.0075 m in this file
    let px = grf.table.values("ground_force_px").unwrap();
    let tz = grf.table.values("ground_torque_z").unwrap();
    for k in (0..fp.fy_n.len()).filter(|&k| fp.fy_n[k] > 50.0) {
        assert!((cop[k] - (px[k] + tz[k] / fp.fy_n[k])).abs() < 1e-9);
    }
    let ik = read_mot(&o.join("gait10dof18musc_subject01_walk_IK.mot")).unwrap();
    assert!(ik.in_degrees);
    assert_eq!(ik.table.len(), 151);
    assert_eq!(ik.table.column("knee_angle_r").unwrap().unit, Unit::Radian);
    assert_eq!(ik.table.column("pelvis_tx").unwrap().unit, Unit::Metre);
    // README: right knee flexion peak -69.4 deg.
    assert!((min_of(ik.table.values("knee_angle_r").unwrap()).to_degrees() + 69.4).abs() < 0.05);
    let id = read_mot(&o.join("gait10dof18musc_subject01_walk_ID.sto")).unwrap();
    assert_eq!(id.table.len(), 151);
    assert_eq!(id.table.column("knee_angle_r_moment").unwrap().unit, Unit::NewtonMetre);
    // README: -64.8 ... +41.1 N m.
    let km = id.table.values("knee_angle_r_moment").unwrap();
    assert!((min_of(km) + 64.8).abs() < 0.05 && (max_of(km) - 41.1).abs() < 0.05);
    let ik3 = read_mot(&o.join("gait2354_subject01_walk1_ik.mot")).unwrap();
    assert_eq!(ik3.table.len(), 73);
    let id3 = read_mot(&o.join("gait2354_inverse_dynamics.sto")).unwrap();
    assert_eq!(id3.table.len(), 73);
    let km3 = id3.table.values("knee_angle_r_moment").unwrap();
    assert!((min_of(km3) + 59.0).abs() < 0.05 && (max_of(km3) - 36.2).abs() < 0.05);
}

// ----- error kinds of the other readers, on small bad files -------------------

#[test]
fn csv_errors_name_file_line_column() {
    let dir = temp_dir("csv_errors");
    let opts = CsvOptions::with_header("time_s");
    let p = write(&dir, "a.csv", "time_s,knee_deg\n0,1\n0.1,x\n");
    assert!(matches!(
        read_csv_table(&p, &opts),
        Err(GaitDataError::NonNumericCell { line: 3, field: 2, column, .. }) if column == "knee_deg"
    ));
    let p = write(&dir, "b.csv", "t,knee_deg\n0,1\n");
    assert!(matches!(
        read_csv_table(&p, &opts),
        Err(GaitDataError::MissingColumn { line: 1, column, .. }) if column == "time_s"
    ));
    let p = write(&dir, "c.csv", "time_s,knee_deg\n0,1\n0.2,1\n0.1,1\n");
    assert!(matches!(
        read_csv_table(&p, &opts),
        Err(GaitDataError::NonIncreasingTime { line: 4, .. })
    ));
    let p = write(&dir, "d.csv", "time_s,knee_deg\n0,1,2,3\n");
    assert!(matches!(read_csv_table(&p, &opts), Err(GaitDataError::RaggedRow { line: 2, .. })));
    // Empty cells: an error by default, a missing sample when asked.
    let p = write(&dir, "e.csv", "time_s,knee_deg\n0,1\n0.1,\n0.2,3\n");
    assert!(matches!(
        read_csv_table(&p, &opts),
        Err(GaitDataError::NonNumericCell { line: 3, .. })
    ));
    let t = read_csv_table(&p, &CsvOptions { empty_is_missing: true, ..opts.clone() }).unwrap();
    assert!(t.values("knee_deg").unwrap()[1].is_nan());
    // A declared unit that does not convert.
    let p = write(&dir, "f.csv", "time_s,knee_deg\n0,1\n");
    let t = read_csv_table(&p, &opts).unwrap();
    assert!(matches!(
        t.values_in("knee_deg", &Unit::Metre),
        Err(GaitDataError::UnitMismatch { .. })
    ));
    // Winter markers that are not lengths.
    let a1 = write(&dir, "a1.csv", "frame,time_s,heel_x_cm\n1,0,1\n");
    let a5 = write(&dir, "a5.csv", "event,frame,time_s\n,1,0\n");
    assert!(matches!(read_winter_trial(&a1, &a5), Err(GaitDataError::MissingColumn { .. })));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn orthotrak_errors() {
    let dir = temp_dir("orthotrak_errors");
    let summary = write(
        &dir,
        "orthotrak_trials_summary.csv",
        "subject,orthotrak_id,mass_kg,height_m,speed,trial_label,frames,walking_direction\n\
         sub9,9_1,heavy,1.8,fast,Fast Walk - 1,2,-x\n",
    );
    assert!(matches!(
        read_orthotrak_summary(&summary),
        Err(GaitDataError::NonNumericCell { line: 2, field: 3, .. })
    ));
    let summary = write(
        &dir,
        "orthotrak_trials_summary.csv",
        "subject,orthotrak_id,mass_kg,height_m,speed,trial_label,frames,walking_direction\n\
         sub9,9_1,80,1.8,fast,Fast Walk - 1,3,-x\n",
    );
    let stride = write(
        &dir,
        "orthotrak_sub9_fast_walk.csv",
        "time_s,knee_angle_deg,knee_flex_moment_Nm_per_kg,knee_power_W_per_kg\n0,1,0.5,0\n0.0167,2,0.6,0\n",
    );
    assert!(matches!(
        read_orthotrak_knee_stride(&stride, &summary),
        Err(GaitDataError::Malformed { .. }) // 2 frames, summary says 3
    ));
    let other = write(&dir, "orthotrak_sub8_fast_walk.csv", "time_s\n0\n");
    assert!(matches!(
        read_orthotrak_knee_stride(&other, &summary),
        Err(GaitDataError::Malformed { .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}

const TRC_HEAD: &str = "PathFileType\t4\t(X/Y/Z)\tx.trc\n\
DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n";

#[test]
fn trc_errors_and_units() {
    let dir = temp_dir("trc_errors");
    let names = "Frame#\tTime\tHEE\t\t\n\t\tX1\tY1\tZ1\n\n";
    let ok = format!("{TRC_HEAD}60\t60\t2\t1\tmm\n{names}1\t0\t1000\t20\t3\n2\t0.017\t\t\t\n");
    let t = read_trc(&write(&dir, "ok.trc", &ok)).unwrap();
    let x = t.table.values("HEE.X").unwrap();
    assert!((x[0] - 1.0).abs() < 1e-15 && x[1].is_nan(), "mm -> m, empty cell -> NaN");
    let cm = ok.replace("\tmm\n", "\tcm\n");
    let t = read_trc(&write(&dir, "cm.trc", &cm)).unwrap();
    assert!((t.table.values("HEE.X").unwrap()[0] - 10.0).abs() < 1e-12);
    let bad_unit = ok.replace("\tmm\n", "\tinch\n");
    assert!(matches!(
        read_trc(&write(&dir, "unit.trc", &bad_unit)),
        Err(GaitDataError::UnitMismatch { line: 3, column, found, .. }) if column == "Units" && found == "inch"
    ));
    let bad_frames = ok.replace("60\t60\t2\t1", "60\t60\t3\t1");
    assert!(matches!(
        read_trc(&write(&dir, "frames.trc", &bad_frames)),
        Err(GaitDataError::Malformed { .. })
    ));
    let bad_cell = ok.replace("1000\t20", "1000\tabc");
    assert!(matches!(
        read_trc(&write(&dir, "cell.trc", &bad_cell)),
        Err(GaitDataError::NonNumericCell { line: 7, field: 4, column, .. }) if column == "HEE.Y"
    ));
    let bad_time = ok.replace("2\t0.017", "2\t0");
    assert!(matches!(
        read_trc(&write(&dir, "time.trc", &bad_time)),
        Err(GaitDataError::NonIncreasingTime { line: 8, .. })
    ));
    assert!(matches!(
        read_trc(&write(&dir, "junk.trc", "hello\n")),
        Err(GaitDataError::Malformed { .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mot_errors_and_units() {
    let dir = temp_dir("mot_errors");
    let ok = "Coordinates\nversion=1\nnRows=2\nnColumns=3\ninDegrees=yes\nendheader\n\
              time\tknee_angle_r\tpelvis_tx\n0\t90\t1.5\n0.01\t-45\t1.6\n";
    let m = read_mot(&write(&dir, "ok.mot", ok)).unwrap();
    let k = m.table.values("knee_angle_r").unwrap();
    assert!((k[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15, "deg -> rad");
    assert!((m.table.values("pelvis_tx").unwrap()[1] - 1.6).abs() < 1e-15, "translation untouched");
    let rad =
        read_mot(&write(&dir, "rad.mot", &ok.replace("inDegrees=yes", "inDegrees=no"))).unwrap();
    assert!((rad.table.values("knee_angle_r").unwrap()[0] - 90.0).abs() < 1e-12);
    assert!(matches!(
        read_mot(&write(&dir, "deg.mot", &ok.replace("inDegrees=yes", "inDegrees=maybe"))),
        Err(GaitDataError::UnitMismatch { .. })
    ));
    assert!(matches!(
        read_mot(&write(&dir, "noend.mot", &ok.replace("endheader", "end"))),
        Err(GaitDataError::Malformed { .. })
    ));
    assert!(matches!(
        read_mot(&write(&dir, "rows.mot", &ok.replace("nRows=2", "nRows=5"))),
        Err(GaitDataError::Malformed { .. })
    ));
    assert!(matches!(
        read_mot(&write(&dir, "cell.mot", &ok.replace("-45", "--45"))),
        Err(GaitDataError::NonNumericCell { line: 9, field: 2, .. })
    ));
    assert!(matches!(
        read_mot(&write(&dir, "time.mot", &ok.replace("time\t", "t\t"))),
        Err(GaitDataError::MissingColumn { line: 7, .. })
    ));
    assert!(matches!(
        read_mot(&write(&dir, "ragged.mot", &ok.replace("0.01\t-45\t1.6", "0.01\t-45"))),
        Err(GaitDataError::RaggedRow { line: 9, .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The bundled trial written as a `.trc` file (mm, X forward, Y up, Z = 0).
fn bundled_as_trc() -> String {
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let names: Vec<&String> = trial.markers.keys().collect();
    let mut s = format!("{TRC_HEAD}100\t100\t{}\t{}\tmm\nFrame#\tTime", trial.len(), names.len());
    for n in &names {
        s.push_str(&format!("\t{n}\t\t"));
    }
    s.push_str("\n\t");
    for k in 0..names.len() {
        s.push_str(&format!("\tX{k}\tY{k}\tZ{k}"));
    }
    s.push_str("\n\n");
    for (i, t) in trial.time_s.iter().enumerate() {
        s.push_str(&format!("{}\t{t}", i + 1));
        for n in &names {
            let m = &trial.markers[*n];
            let cell = |v: f64| if v.is_nan() { String::new() } else { format!("{}", v * 1000.0) };
            s.push_str(&format!("\t{}\t{}\t0", cell(m.x_m[i]), cell(m.y_m[i])));
        }
        s.push('\n');
    }
    s
}

/// `a` and `b` equal, NaN equal to NaN (a missing sample).
fn same(a: &gait_data::table::Trial2d, b: &gait_data::table::Trial2d) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Frame windows read on their own equal the whole trial's slices, for CSU
/// and `.trc`; the scan holds the record's time, lines and plate and no
/// marker; bad windows are typed errors.
#[test]
fn windowed_reads_equal_slices_of_the_whole_trial() {
    use gait_data::readers::{read_trial2d_windows, scan_trial2d};
    let csu = bundled_csu_trial();
    let whole = read_csu_trial(&csu, BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let windows = [0..5, 40..60, 120..301];
    let parts = read_trial2d_windows(&csu, BUNDLED_CSU_BODY_MASS_KG, &windows).unwrap();
    assert_eq!(parts.len(), 3);
    for (w, part) in windows.iter().zip(&parts) {
        assert!(same(part, &whole.slice_frames(w.clone()).unwrap()), "{w:?}");
    }
    let record = scan_trial2d(&csu, BUNDLED_CSU_BODY_MASS_KG).unwrap().expect("a CSU file scans");
    assert!(record.markers.is_empty());
    assert_eq!(record.time_s, whole.time_s);
    assert_eq!(record.row_lines, whole.row_lines);
    assert_eq!(record.force_plate, whole.force_plate);
    let nan = |t: &gait_data::table::Trial2d| {
        t.markers.values().any(|m| m.x_m.iter().any(|v| v.is_nan()))
    };
    assert!(nan(&parts[1]), "a window holds missing samples, compared as read");

    let dir = temp_dir("windowed_reads");
    let trc = write(&dir, "bundled.trc", &bundled_as_trc());
    let via_table = trc_to_trial2d(&read_trc(&trc).unwrap(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let direct = read_trial2d(&trc, BUNDLED_CSU_BODY_MASS_KG).unwrap();
    assert!(same(&direct, &via_table));
    let parts = read_trial2d_windows(&trc, BUNDLED_CSU_BODY_MASS_KG, &windows).unwrap();
    for (w, part) in windows.iter().zip(&parts) {
        assert!(same(part, &direct.slice_frames(w.clone()).unwrap()), "{w:?}");
    }
    let record = scan_trial2d(&trc, BUNDLED_CSU_BODY_MASS_KG).unwrap().expect("a .trc file scans");
    assert!(record.markers.is_empty() && record.force_plate.is_none());
    assert_eq!(record.time_s, direct.time_s);

    let w = |start: usize, end: usize| start..end;
    for bad in
        [vec![w(5, 3)], vec![w(0, 10), w(5, 20)], vec![w(10, 20), w(0, 5)], vec![w(290, 302)]]
    {
        assert!(
            matches!(
                read_trial2d_windows(&csu, BUNDLED_CSU_BODY_MASS_KG, &bad),
                Err(GaitDataError::InvalidParameter { parameter: "windows", .. })
            ),
            "{bad:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A windowed read stops after its last window: a bad row after it is not
/// read, one inside it is the reader's typed error with its line.
#[test]
fn windowed_read_parses_only_its_rows() {
    use gait_data::readers::read_trial2d_windows;
    let dir = temp_dir("windowed_rows");
    let text = std::fs::read_to_string(bundled_csu_trial()).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[251] = "junk";
    let path = write(&dir, "bad_row_250.txt", &(lines.join("\n") + "\n"));
    let range = |start: usize, end: usize| start..end;
    let w = |start, end| vec![range(start, end)];
    assert_eq!(
        read_trial2d_windows(&path, BUNDLED_CSU_BODY_MASS_KG, &w(10, 20)).unwrap()[0].len(),
        10
    );
    assert!(matches!(
        read_trial2d_windows(&path, BUNDLED_CSU_BODY_MASS_KG, &w(245, 260)),
        Err(GaitDataError::RaggedRow { line: 252, .. })
    ));
    assert!(matches!(
        read_csu_trial(&path, BUNDLED_CSU_BODY_MASS_KG),
        Err(GaitDataError::RaggedRow { line: 252, .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}
