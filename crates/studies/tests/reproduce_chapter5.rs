//! Smoke test of the `reproduce chapter5` binary (`--evaluate-only` on the bundled
//! CSU trial with an optimized gain set; the library's tests are in
//! `chapter5.rs`): the state machine of the optimized
//! closed loop must go once around the five states, in order, without
//! chattering ("FSM visits every state in order, once per stride,
//! without chattering (test on the optimized run)").
//!
//! The gains (`tests/data/chapter5_limited_seed1_gains.json`) are the best
//! of the seed-1 BBO trial of `reproduce chapter5` on its default loop
//! (`--physics limited`, 50 x 200, error-controlled integration); they are
//! the input here, not an expected result. What is
//! asserted are properties the thesis states (§5.6: "No bouncing between
//! states is observed. Each of the states are dwelt upon for a period of
//! time"; Figure 43) and that the optimum beats both of its Table XIV seed
//! candidates, which BBO kept in its initial population.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

/// Runs `reproduce chapter5 --evaluate-only --gains tests/data/<gains_file>
/// <extra>` on the bundled trial into its own folder and returns the
/// baselines of `summary.json` and the `--gains` entry among them.
fn evaluate_only(tag: &str, gains_file: &str, extra: &[&str]) -> (Vec<Value>, Value) {
    let out_root = std::env::temp_dir().join(format!("regen-leg-ch5-{tag}-{}", std::process::id()));
    let gains = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(gains_file);
    let status = Command::new(env!("CARGO_BIN_EXE_reproduce"))
        .args(["chapter5", "--evaluate-only", "--gains"])
        .arg(&gains)
        .args(extra)
        .env("REGEN_LEG_REPRODUCE_DIR", &out_root)
        .env_remove("REGEN_LEG_DATA_DIR")
        .status()
        .expect("reproduce binary runs");
    assert!(status.success(), "reproduce chapter5 {extra:?} failed: {status}");
    let text = std::fs::read_to_string(out_root.join("chapter5").join("summary.json"))
        .expect("summary.json written");
    let summary: Value = serde_json::from_str(&text).expect("summary.json is JSON");
    let baselines = summary["baselines"].as_array().expect("baselines listed").clone();
    let entry = baselines
        .iter()
        .find(|b| b["name"].as_str().is_some_and(|n| n.starts_with("gains from")))
        .expect("the --gains run is reported")
        .clone();
    std::fs::remove_dir_all(&out_root).expect("cleanup");
    (baselines, entry)
}

#[test]
fn optimized_gains_cycle_the_state_machine_once_in_order() {
    let (baselines, optimized) = evaluate_only("fsm", "chapter5_limited_seed1_gains.json", &[]);
    let fsm = &optimized["fsm"];
    assert_eq!(fsm["once_in_order"].as_bool(), Some(true), "{optimized}");
    assert_eq!(fsm["no_chattering"].as_bool(), Some(true), "{optimized}");
    let sequence: Vec<u64> =
        fsm["sequence"].as_array().expect("sequence").iter().filter_map(|s| s.as_u64()).collect();
    for state in 0..5 {
        assert!(sequence.contains(&state), "state {state} never entered: {sequence:?}");
    }
    let cost = optimized["cost"].as_f64().expect("a finite cost");
    assert!(cost.is_finite(), "{optimized}");
    for seed in baselines
        .iter()
        .filter(|b| b["name"].as_str().is_some_and(|n| n.starts_with("Table XIV candidate")))
    {
        let seed_cost = seed["cost"].as_f64().unwrap_or(f64::INFINITY);
        assert!(cost < seed_cost, "optimum {cost} not below {}: {seed_cost}", seed["name"]);
    }
}
