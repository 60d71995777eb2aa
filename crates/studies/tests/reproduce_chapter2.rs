//! End-to-end tests of Chapter II on the bundled CSU trial: a smoke test of
//! the `reproduce chapter2` binary (it runs, writes its files atomically into
//! the folder it is told, and `summary.json` carries the keys scripts read),
//! and the library route `studies::chapter2::run` with its stride windows.
//!
//! The expected stride count (2 complete heel-strike-to-heel-strike strides
//! in the 3 s trial, heel strikes at 7.22, 8.42 and 9.61 s) is from the data's
//! own documentation, not from this code; the residual bound (1 cm) is what a
//! working marker IK must beat on a lab recording (a wrong link length or
//! sign gives several centimetres).

use std::path::PathBuf;
use std::process::Command;

fn run_chapter2(out_root: &PathBuf) -> serde_json::Value {
    let status = Command::new(env!("CARGO_BIN_EXE_reproduce"))
        .arg("chapter2")
        .env("REGEN_LEG_REPRODUCE_DIR", out_root)
        .env_remove("REGEN_LEG_DATA_DIR")
        .status()
        .expect("reproduce binary runs");
    assert!(status.success(), "reproduce chapter2 failed: {status}");
    let summary = std::fs::read_to_string(out_root.join("chapter2").join("summary.json"))
        .expect("summary.json written");
    serde_json::from_str(&summary).expect("summary.json is JSON")
}

#[test]
fn chapter2_on_the_bundled_trial_writes_its_summary() {
    let out_root = std::env::temp_dir().join(format!("regen-leg-ch2-{}", std::process::id()));
    let summary = run_chapter2(&out_root);
    assert_eq!(summary["strides"].as_u64(), Some(2), "summary: {summary}");
    let residual = summary["ik_rms_residual_m"].as_f64().expect("ik_rms_residual_m is a number");
    assert!(residual > 0.0 && residual < 0.01, "IK RMS residual {residual} m");
    let csv = std::fs::read_to_string(out_root.join("chapter2").join("reference_trajectories.csv"))
        .expect("reference trajectories written");
    let header = csv.lines().next().expect("a header line");
    assert!(header.contains("_rad") && header.contains("_m"), "header without units: {header}");
    let leftovers: Vec<_> = std::fs::read_dir(out_root.join("chapter2"))
        .expect("output folder")
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind: {leftovers:?}");
    std::fs::remove_dir_all(&out_root).expect("cleanup");
}

/// The library route: `studies::chapter2::run` on the bundled trial writes
/// every file of the run and an `index.html`, `summary.json` has every key
/// of the Chapter II summary, and each stride's knee work is the trapezoid
/// integral of `kinetics.csv`'s knee power over the stride's closed window
/// (`events.json`: first heel-strike sample to the next one, both included).
#[test]
fn chapter2_library_run_writes_every_file_and_integrates_closed_windows() {
    let dir = std::env::temp_dir().join(format!("regen-leg-ch2-lib-{}", std::process::id()));
    let report = studies::chapter2::run(&studies::chapter2::Config::default()).expect("runs");
    report.write(&dir).expect("written");
    for f in [
        "reference_trajectories.csv",
        "kinetics.csv",
        "ik_residuals.csv",
        "events.json",
        "subject.json",
        "ik.json",
        "summary.json",
        "table.txt",
        "figure7_reference_trajectories.svg",
        "figure_kinetics.svg",
        "index.html",
    ] {
        assert!(dir.join(f).exists(), "{f} written");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "input",
        "body_mass_kg",
        "frames",
        "side",
        "walking_direction",
        "strides",
        "strides_toe_off_to_toe_off",
        "ik_rms_residual_m",
        "ik_rms_per_marker_m",
        "ik_marker_order",
        "ik_solver",
        "decimation_factor",
        "gap_samples_filled",
        "dimensions",
        "knee_angle_range_deg",
        "knee_peak_extensor_moment_n_m_per_kg",
        "knee_angle_rms_difference_ik_vs_leg2d_deg",
        "knee_net_work_per_stride_j_per_kg",
        "cc_stride_processed",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks `{key}`");
    }
    // The bundled trial has 11 gap samples (RSHO 1, RGTRO 2, RLEK 3, RLM 5).
    assert_eq!(summary["gap_samples_filled"].as_u64(), Some(11));

    let csv = std::fs::read_to_string(dir.join("kinetics.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let ip = header.iter().position(|h| *h == "knee_power_W_per_kg").unwrap();
    let rows: Vec<Vec<f64>> =
        lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    let events: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("events.json")).unwrap()).unwrap();
    let strides = events["strides_heel_strike"].as_array().unwrap();
    let work = summary["knee_net_work_per_stride_j_per_kg"].as_array().unwrap();
    assert_eq!(strides.len(), work.len());
    for (s, w) in strides.iter().zip(work) {
        let (a, b) = (
            s["start"]["index"].as_u64().unwrap() as usize,
            s["end"]["index"].as_u64().unwrap() as usize,
        );
        let by_hand: f64 = (a + 1..=b)
            .map(|k| 0.5 * (rows[k][ip] + rows[k - 1][ip]) * (rows[k][0] - rows[k - 1][0]))
            .sum();
        let w = w.as_f64().unwrap();
        // kinetics.csv holds the values to the 17 digits of a round trip.
        assert!((by_hand - w).abs() < 1e-12, "stride {a}..={b}: {by_hand} vs {w} J/kg");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
