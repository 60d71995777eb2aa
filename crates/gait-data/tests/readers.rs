//! Reader tests: the bundled CSU trial, every real file in the shared data
//! folder that a reader claims to read (gated by `shared_data_dir_or_skip`),
//! and one small bad input per error kind, written to a temporary folder.

use std::path::{Path, PathBuf};

use gait_data::data_dirs::{bundled_csu_trial, shared_data_dir_or_skip};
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
    let trial = read_csu_trial(&bundled_csu_trial(), 67.2).unwrap();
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
