//! A corpus of bad (and odd but valid) inputs, built by this test from the
//! bundled CSU trial in a temporary folder, each run through the `reproduce`
//! binary. For every case: no panic, the expected exit code (0 success or
//! warning, 1 a failed run, 2 a usage error) and the expected error text or
//! warning code on stderr.
#![allow(clippy::disallowed_methods, reason = "the tests write their own input files")]

use std::process::Command;

#[path = "bad_inputs/cases.rs"]
mod cases;

use cases::{Expect, corpus};

#[test]
fn bad_inputs_corpus() {
    let dir = std::env::temp_dir().join(format!("regen-leg-bad-inputs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let cases = corpus(&dir);
    let (mut errors, mut warnings, mut successes) = (0, 0, 0);
    let mut failures = Vec::new();
    for (k, case) in cases.iter().enumerate() {
        let out_dir = dir.join(format!("out-{k}"));
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_reproduce"));
        cmd.args(&case.args)
            .env("REGEN_LEG_REPRODUCE_DIR", &out_dir)
            .env_remove("REGEN_LEG_DATA_DIR")
            .env("RUST_BACKTRACE", "0");
        for (key, value) in &case.env {
            cmd.env(key, value);
        }
        let output = cmd.output().expect("run reproduce");
        let code = output.status.code().unwrap_or(-1);
        let stderr = String::from_utf8_lossy(&output.stderr);
        let stdout = String::from_utf8_lossy(&output.stdout);
        let last_error = stderr.lines().rev().find(|l| l.starts_with("error: ")).unwrap_or("");
        let verdict = if stderr.contains("panicked") || code == 101 {
            Err("panicked".to_owned())
        } else {
            match case.expect {
                Expect::Error(want, text) => {
                    errors += 1;
                    if code != want {
                        Err(format!("exit code {code}, expected {want}"))
                    } else if !last_error.contains(text) {
                        Err(format!("error text lacks `{text}`"))
                    } else {
                        Ok(())
                    }
                }
                Expect::Warning(tag) => {
                    warnings += 1;
                    if code != 0 {
                        Err(format!("exit code {code}, expected 0 with a warning"))
                    } else if !stderr.contains(tag) {
                        Err(format!("no `{tag}` on stderr"))
                    } else {
                        Ok(())
                    }
                }
                Expect::Success => {
                    successes += 1;
                    if code != 0 {
                        Err(format!("exit code {code}, expected 0"))
                    } else if case
                        .args
                        .iter()
                        .any(|a| a.starts_with("-h") || a == "--help" || a == "help")
                        && !stdout.contains("usage: reproduce")
                    {
                        Err("no usage on stdout".into())
                    } else {
                        Ok(())
                    }
                }
            }
        };
        eprintln!(
            "{:<32} exit {code}  {}",
            case.name,
            last_error.chars().take(150).collect::<String>()
        );
        if let Err(why) = verdict {
            failures.push(format!(
                "{}: {why}\n    args {:?}\n    stderr tail: {}",
                case.name,
                case.args,
                stderr.lines().rev().take(3).collect::<Vec<_>>().join(" | ")
            ));
        }
        let _ = std::fs::remove_dir_all(&out_dir);
    }
    eprintln!(
        "bad-input corpus: {} cases: {errors} typed errors, {warnings} warnings, {successes} successes",
        cases.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(cases.len() >= 100, "only {} cases", cases.len());
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// The reproduce binary run with `args`, its outputs under `dir`, without
/// the shared data.
fn reproduce_into(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_reproduce"))
        .args(args)
        .env("REGEN_LEG_REPRODUCE_DIR", dir)
        .env_remove("REGEN_LEG_DATA_DIR")
        .output()
        .expect("run reproduce")
}

/// Runs `chapter` on a trial without data rows into `dir`, whose
/// `<chapter>` folder holds a good run, and asserts what a failed run
/// leaves: exit code 1, no `summary.json`, the good run's summary as
/// `previous-summary.json`, `status.json` saying `failed`. Returns the
/// status.
fn fail_on_a_bad_trial(dir: &std::path::Path, chapter: &str) -> serde_json::Value {
    let out = dir.join(chapter);
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "TimeStamp\tRLEK.PosX\n").expect("write");
    let failed = reproduce_into(dir, &[chapter, "--input", bad.to_str().unwrap(), "--mass", "70"]);
    assert_eq!(failed.status.code(), Some(1));
    assert!(!out.join("summary.json").exists(), "a failed run left summary.json");
    assert!(out.join("previous-summary.json").exists());
    let status: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("status.json")).expect("status"))
            .expect("json");
    assert_eq!(status["status"], "failed");
    status
}

/// A failed run into a folder that holds a good run leaves no
/// `summary.json`: the good run's becomes `previous-summary.json` and
/// `status.json` says `failed` with the error; a good run's folder has a
/// summary that names its input, the input's hash and the program version.
#[test]
fn failed_run_leaves_no_current_looking_summary() {
    let dir = std::env::temp_dir().join(format!("regen-leg-stale-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let run = |args: &[&str]| reproduce_into(&dir, args);
    let out = dir.join("chapter2");
    assert!(run(&["chapter2"]).status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let input = &summary["run"]["inputs"][0];
    assert!(input["path"].as_str().is_some_and(|p| p.ends_with("rawdata.txt")), "{summary}");
    assert_eq!(input["fnv1a64"].as_str().map(str::len), Some(16), "{summary}");
    assert_eq!(summary["run"]["version"], env!("CARGO_PKG_VERSION"));
    let status: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("status.json")).expect("status"))
            .expect("json");
    assert_eq!(status["status"], "ok");

    let status = fail_on_a_bad_trial(&dir, "chapter2");
    assert!(status["error"].as_str().is_some_and(|e| e.contains("bad.txt")), "{status}");
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .expect("list")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".staging-") || n.contains(".old-"))
        .collect();
    assert!(leftovers.is_empty(), "staging folders left: {leftovers:?}");

    assert!(run(&["chapter2"]).status.success());
    assert!(out.join("summary.json").exists() && !out.join("previous-summary.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Chapter V's outputs are staged like the other chapters': a failed run
/// into a folder that holds a good one leaves no `summary.json`; its BBO
/// checkpoints live beside the output folder, so a later run that replaces
/// the outputs keeps them.
#[test]
fn a_failed_chapter5_run_leaves_no_current_looking_summary_and_keeps_checkpoints() {
    let dir = std::env::temp_dir().join(format!("regen-leg-stale5-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let run = |args: &[&str]| reproduce_into(&dir, args);
    let tiny = ["chapter5", "--trials", "1", "--generations", "1", "--population", "3"];
    let good = run(&tiny);
    assert!(good.status.success(), "{}", String::from_utf8_lossy(&good.stderr));
    let out = dir.join("chapter5");
    let checkpoints = dir.join("chapter5-checkpoints");
    let count = |d: &std::path::Path| std::fs::read_dir(d).map_or(0, |r| r.count());
    assert!(out.join("summary.json").exists());
    assert_eq!(count(&checkpoints), 1, "one trial, one checkpoint");

    fail_on_a_bad_trial(&dir, "chapter5");

    let again = run(&tiny);
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    assert!(out.join("summary.json").exists() && !out.join("previous-summary.json").exists());
    assert_eq!(count(&checkpoints), 1, "the checkpoint was kept and resumed");
    let _ = std::fs::remove_dir_all(&dir);
}
