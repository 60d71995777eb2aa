//! End-to-end test of `reproduce chapter2` on the bundled CSU trial: the
//! binary runs, writes its files atomically into the folder it is told, and
//! `summary.json` carries the keys scripts read.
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
