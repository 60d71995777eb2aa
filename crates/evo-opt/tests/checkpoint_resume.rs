//! Checkpoint and resume: a run stopped part-way and resumed from its
//! checkpoint file is bit-identical (best, history, evaluation counts) to an
//! uninterrupted run with the same seed, for BBO, PSO and CMA-ES. A resumed
//! run that drew even one random number differently, or lost one bit of a
//! cost or position in the JSON round trip, would differ in its history.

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
