//! Checkpoint and resume: a run stopped part-way and resumed from its
//! checkpoint file is bit-identical (best, history, evaluation counts) to an
//! uninterrupted run with the same seed, for BBO, PSO and CMA-ES. A resumed
//! run that drew even one random number differently, or lost one bit of a
//! cost or position in the JSON round trip, would differ in its history.
#![allow(
    clippy::disallowed_methods,
    reason = "the tests plant damaged and foreign checkpoints for the reader to refuse"
)]

use std::ops::ControlFlow;
use std::path::PathBuf;

use evo_opt::{
    Bbo, BboSettings, Checkpoint, Cmaes, CmaesSettings, EvoOptError, FnProblem, GenerationRecord,
    OptimizationResult, Pso, PsoSettings, RunOptions, SearchSpace, Variable,
};

/// A mixed problem with an infeasible region (+inf costs must survive the
/// JSON round trip) and a discrete variable.
fn problem() -> FnProblem<impl Fn(&[f64]) -> f64 + Sync> {
    let space = SearchSpace::new(vec![
        Variable::continuous("x0", -3.0, 3.0),
        Variable::continuous("x1", -3.0, 3.0),
        Variable::continuous("x2", -3.0, 3.0),
        Variable::discrete(
            "lead_mm_per_rev",
            vec![1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35],
        ),
    ])
    .unwrap();
    FnProblem::new(space, |v: &[f64]| {
        if v[0] > 2.0 {
            return f64::INFINITY;
        }
        (v[0] - 0.1).powi(2)
            + 10.0 * (v[1] + 0.3).powi(2)
            + (3.0 * v[2]).sin()
            + 0.1 * (v[3] - 4.0).abs()
            + 1.0
    })
}

/// A fresh directory per test (tests run concurrently, and each checks that
/// no temporary file is left in its own directory).
fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("evo-opt-checkpoint-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs once uninterrupted, then in two pieces (stopped by the observer at
/// `stop_at`, resumed from the file), and compares.
#[track_caller]
fn check<F>(name: &str, stop_at: usize, every: usize, run: F)
where
    F: Fn(RunOptions<'_>) -> Result<OptimizationResult, EvoOptError>,
{
    let whole = run(RunOptions::seeded(2024)).unwrap();
    let path = scratch(name);
    let cp = Checkpoint { path: path.clone(), every_generations: every };
    let mut stopper = |r: &GenerationRecord| {
        if r.generation == stop_at { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    };
    let first = run(RunOptions {
        checkpoint: Some(cp.clone()),
        observer: Some(&mut stopper),
        ..RunOptions::seeded(2024)
    })
    .unwrap();
    assert!(first.stopped_early);
    assert_eq!(first.generations, stop_at);
    assert!(path.exists());
    let mut seen = Vec::new();
    let mut watcher = |r: &GenerationRecord| {
        seen.push(r.generation);
        ControlFlow::Continue(())
    };
    let resumed = run(RunOptions {
        checkpoint: Some(cp.clone()),
        observer: Some(&mut watcher),
        ..RunOptions::seeded(2024)
    })
    .unwrap();
    assert_eq!(seen.first(), Some(&(stop_at + 1)), "the resumed run continues after the stop");
    assert_eq!(resumed, whole, "{name}: resumed run differs from the uninterrupted one");
    // The history includes infeasible evaluations, so +inf went through the file.
    assert!(whole.infeasible_evaluations() > 0);
    // Resuming a finished run returns its result without evaluating.
    let again = run(RunOptions { checkpoint: Some(cp), ..RunOptions::seeded(2024) }).unwrap();
    assert_eq!(again, whole);
    // No temporary file is left next to the checkpoint.
    let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn bbo_resume_is_bit_identical() {
    let p = problem();
    let bbo = Bbo::new(BboSettings {
        population_size: 20,
        generations: 15,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    check("bbo.json", 6, 2, |o| bbo.minimize(&p, o));
}

#[test]
fn pso_resume_is_bit_identical() {
    let p = problem();
    let pso = Pso::new(PsoSettings {
        population_size: 16,
        generations: 12,
        ..PsoSettings::thesis_contact()
    })
    .unwrap();
    check("pso.json", 5, 1, |o| pso.minimize(&p, o));
}

#[test]
fn cmaes_resume_is_bit_identical() {
    let p = problem();
    let cmaes = Cmaes::new(CmaesSettings::hansen_default(4, 30)).unwrap();
    check("cmaes.json", 11, 0, |o| cmaes.minimize(&p, o));
}

/// A checkpoint of other settings, another algorithm or another seed is refused.
#[test]
fn mismatched_checkpoints_are_refused() {
    let p = problem();
    let path = scratch("mismatch.json");
    let cp = Checkpoint { path: path.clone(), every_generations: 1 };
    let bbo = Bbo::new(BboSettings {
        population_size: 10,
        generations: 3,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    bbo.minimize(&p, RunOptions { checkpoint: Some(cp.clone()), ..RunOptions::seeded(1) }).unwrap();

    let other = Bbo::new(BboSettings {
        population_size: 12,
        generations: 3,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    let e = other
        .minimize(&p, RunOptions { checkpoint: Some(cp.clone()), ..RunOptions::seeded(1) })
        .unwrap_err();
    assert!(
        matches!(&e, EvoOptError::Checkpoint { reason, .. } if reason.contains("settings")),
        "{e}"
    );

    let pso = Pso::new(PsoSettings {
        population_size: 10,
        generations: 3,
        ..PsoSettings::thesis_contact()
    })
    .unwrap();
    let e = pso
        .minimize(&p, RunOptions { checkpoint: Some(cp.clone()), ..RunOptions::seeded(1) })
        .unwrap_err();
    assert!(matches!(&e, EvoOptError::Checkpoint { reason, .. } if reason.contains("BBO")), "{e}");

    let e = bbo
        .minimize(&p, RunOptions { checkpoint: Some(cp.clone()), ..RunOptions::seeded(2) })
        .unwrap_err();
    assert!(matches!(&e, EvoOptError::Checkpoint { reason, .. } if reason.contains("seed")), "{e}");

    std::fs::write(&path, b"{\"algorithm\": \"BBO\",\n oops").unwrap();
    let e =
        bbo.minimize(&p, RunOptions { checkpoint: Some(cp), ..RunOptions::seeded(1) }).unwrap_err();
    assert!(
        matches!(&e, EvoOptError::Checkpoint { reason, .. } if reason.contains("line 2")),
        "{e}"
    );
}

/// A checkpoint written for a problem with another tag (another cost) is
/// refused with a typed error naming both tags and the file; so is one that
/// has no tag at all.
#[test]
fn checkpoint_of_another_problem_is_refused() {
    let space = SearchSpace::uniform(2, -1.0, 1.0).unwrap();
    let stride_a = FnProblem::new(space.clone(), |x: &[f64]| x[0] * x[0] + x[1] * x[1])
        .with_tag("contact-fit stride a");
    let stride_b = FnProblem::new(space, |x: &[f64]| (x[0] - 0.5).powi(2) + x[1] * x[1])
        .with_tag("contact-fit stride b");
    let path = scratch("tag.json");
    let cp = Checkpoint { path: path.clone(), every_generations: 1 };
    let bbo = Bbo::new(BboSettings {
        population_size: 10,
        generations: 3,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    let options = || RunOptions { checkpoint: Some(cp.clone()), ..RunOptions::seeded(1) };
    let a = bbo.minimize(&stride_a, options()).unwrap();
    // Same tag: resumes (the finished run comes back unchanged).
    assert_eq!(bbo.minimize(&stride_a, options()).unwrap(), a);
    let e = bbo.minimize(&stride_b, options()).unwrap_err();
    match &e {
        EvoOptError::ProblemTagMismatch { path: p, checkpoint_tag, problem_tag } => {
            assert_eq!(checkpoint_tag, "contact-fit stride a");
            assert_eq!(problem_tag, "contact-fit stride b");
            assert_eq!(p, &path.display().to_string());
        }
        other => panic!("expected ProblemTagMismatch, got {other:?}"),
    }
    let message = e.to_string();
    assert!(message.contains("stride a") && message.contains("stride b"), "{message}");
    assert!(message.contains("tag.json"), "{message}");

    // A checkpoint without a tag field.
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    json.as_object_mut().unwrap().remove("tag");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    let e = bbo.minimize(&stride_a, options()).unwrap_err();
    assert!(
        matches!(&e, EvoOptError::ProblemTagMismatch { checkpoint_tag, .. } if checkpoint_tag.is_empty()),
        "{e:?}"
    );
}

/// After a resume the result's history covers every generation and its wall
/// time includes the time spent before the checkpoint. Each evaluation
/// sleeps 2 ms (serial evaluation), so a run of `E` evaluations takes at
/// least `2 E` ms; the resumed run alone evaluates fewer than half of them.
#[test]
fn resumed_run_keeps_history_and_total_wall_time() {
    let space = SearchSpace::uniform(2, -1.0, 1.0).unwrap();
    let slow = FnProblem::new(space, |x: &[f64]| {
        std::thread::sleep(std::time::Duration::from_millis(2));
        x[0] * x[0] + x[1] * x[1]
    });
    let bbo = Bbo::new(BboSettings {
        population_size: 10,
        generations: 10,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    let path = scratch("elapsed.json");
    let cp = Checkpoint { path, every_generations: 0 };
    let mut stopper = |r: &GenerationRecord| {
        if r.generation == 6 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    };
    let first = bbo
        .minimize(
            &slow,
            RunOptions {
                parallel: false,
                checkpoint: Some(cp.clone()),
                observer: Some(&mut stopper),
                ..RunOptions::seeded(3)
            },
        )
        .unwrap();
    assert!(first.stopped_early);
    let floor = |evaluations: usize| evaluations as f64 * 0.002;
    assert!(first.elapsed_s >= floor(first.evaluations), "{}", first.elapsed_s);
    let resumed_start = std::time::Instant::now();
    let resumed = bbo
        .minimize(
            &slow,
            RunOptions { parallel: false, checkpoint: Some(cp), ..RunOptions::seeded(3) },
        )
        .unwrap();
    let resumed_s = resumed_start.elapsed().as_secs_f64();
    assert!(!resumed.stopped_early);
    let generations: Vec<usize> = resumed.history.iter().map(|r| r.generation).collect();
    assert_eq!(generations, (0..=10).collect::<Vec<_>>());
    assert!(resumed_s < floor(resumed.evaluations), "the resumed run is the shorter part");
    assert!(resumed.elapsed_s >= floor(resumed.evaluations), "{}", resumed.elapsed_s);
    assert!(resumed.elapsed_s >= first.elapsed_s + resumed_s * 0.5);
}
