//! Multi-start: trials of BBO, PSO and CMA-ES across threads give the same
//! result, bit for bit, with 1 and 4 rayon threads, serial or parallel
//! trials, and equal to single runs of the same seeds; per-trial checkpoint
//! files resume; a failing trial is reported with its seed and source.

use std::ops::ControlFlow;
use std::path::PathBuf;

use evo_opt::nelder_mead::NelderMeadOptions;
use evo_opt::{
    Bbo, BboSettings, Cmaes, CmaesSettings, EvoOptError, FnProblem, GenerationRecord,
    MultiStartOptions, MultiStartResult, Optimizer, PolishOptions, PolishScaling, Problem, Pso,
    PsoSettings, RunOptions, SearchSpace, TrialCheckpoints, Variable, multi_start,
};

/// A multimodal mixed problem (Rastrigin-like in x, y plus a discrete term).
fn problem() -> FnProblem<impl Fn(&[f64]) -> f64 + Sync> {
    let space = SearchSpace::new(vec![
        Variable::continuous("x", -3.0, 3.0),
        Variable::discrete("lead_mm_per_rev", vec![1.0, 2.0, 4.0, 5.0]),
        Variable::continuous("y", -3.0, 3.0),
    ])
    .unwrap();
    FnProblem::new(space, |v: &[f64]| {
        let r = |t: f64| t * t - (2.0 * std::f64::consts::PI * t).cos() + 1.0;
        r(v[0] - 0.3) + r(v[2] + 0.7) + 0.1 * (v[1] - 4.0).abs()
    })
    .with_tag("rastrigin-mixed")
}

fn polish_options() -> PolishOptions {
    PolishOptions {
        nelder_mead: NelderMeadOptions { tol_x: 1e-9, tol_fun: 1e-12, ..Default::default() },
        scaling: PolishScaling::UnitBox,
        max_rounds: 3,
        min_round_improvement: 1e-12,
        max_evaluations: 2000,
    }
}

fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
}

fn bits(r: &MultiStartResult) -> Vec<u64> {
    r.trials
        .iter()
        .flat_map(|t| {
            t.best_values()
                .iter()
                .chain(&t.result.best_values)
                .map(|v| v.to_bits())
                .chain([t.best_cost().to_bits(), t.result.best_cost.to_bits()])
                .collect::<Vec<_>>()
        })
        .collect()
}

#[track_caller]
fn check_thread_independence<O: Optimizer>(name: &str, optimizer: &O) {
    let p = problem();
    let options = MultiStartOptions {
        polish: Some(polish_options()),
        parallel_population: true,
        ..MultiStartOptions::with_seeds(vec![5, 1, 9, 2, 7])
    };
    let one = with_threads(1, || multi_start(optimizer, &p, &options).unwrap());
    let four = with_threads(4, || multi_start(optimizer, &p, &options).unwrap());
    let serial = with_threads(4, || {
        let o = MultiStartOptions {
            parallel_trials: false,
            parallel_population: false,
            ..options.clone()
        };
        multi_start(optimizer, &p, &o).unwrap()
    });
    assert_eq!(one, four, "{name}: 1 vs 4 threads");
    assert_eq!(one, serial, "{name}: parallel vs serial trials");
    assert_eq!(bits(&one), bits(&four), "{name}");
    // Trials come back in seed-list order, each equal to a single run.
    let seeds: Vec<u64> = one.trials.iter().map(|t| t.seed).collect();
    assert_eq!(seeds, vec![5, 1, 9, 2, 7]);
    for t in &one.trials {
        let single = optimizer.minimize(&p, RunOptions::seeded(t.seed)).unwrap();
        assert_eq!(t.result, single, "{name} seed {}", t.seed);
        let polished = t.polished.as_ref().unwrap();
        assert!(polished.cost <= t.result.best_cost);
        assert_eq!(polished.values[1].to_bits(), t.result.best_values[1].to_bits());
    }
    // The best is the lowest final cost.
    let lowest = one.trials.iter().map(|t| t.best_cost()).fold(f64::INFINITY, f64::min);
    assert_eq!(one.best().best_cost().to_bits(), lowest.to_bits());
    let lowest_raw = one.trials.iter().map(|t| t.result.best_cost).fold(f64::INFINITY, f64::min);
    assert_eq!(
        one.trials[one.best_unpolished_index()].result.best_cost.to_bits(),
        lowest_raw.to_bits()
    );
}

#[test]
fn bbo_trials_do_not_depend_on_threads() {
    let bbo = Bbo::new(BboSettings {
        population_size: 20,
        generations: 15,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    check_thread_independence("BBO", &bbo);
}

#[test]
fn pso_trials_do_not_depend_on_threads() {
    let pso = Pso::new(PsoSettings {
        population_size: 20,
        generations: 15,
        ..PsoSettings::thesis_contact()
    })
    .unwrap();
    check_thread_independence("PSO", &pso);
}

#[test]
fn cmaes_trials_do_not_depend_on_threads() {
    let cmaes = Cmaes::new(CmaesSettings::hansen_default(3, 25)).unwrap();
    check_thread_independence("CMA-ES", &cmaes);
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("evo-opt-multistart-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Each trial writes its own file; a trial whose file holds a run stopped
/// part-way resumes it, and the multi-start result equals the uninterrupted one.
#[test]
fn per_trial_checkpoints_resume() {
    let p = problem();
    let bbo = Bbo::new(BboSettings {
        population_size: 16,
        generations: 12,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    let plain = MultiStartOptions::first_seeds(3);
    let whole = multi_start(&bbo, &p, &plain).unwrap();

    let dir = scratch("trials");
    let files = TrialCheckpoints { dir: dir.clone(), prefix: "bbo".into(), every_generations: 4 };
    // Seed 2's trial is first stopped at generation 5, then resumed.
    let mut stopper = |r: &GenerationRecord| {
        if r.generation == 5 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    };
    let partial = bbo
        .minimize(
            &p,
            RunOptions {
                checkpoint: Some(files.for_seed(2)),
                observer: Some(&mut stopper),
                ..RunOptions::seeded(2)
            },
        )
        .unwrap();
    assert!(partial.stopped_early);
    let options = MultiStartOptions { checkpoints: Some(files.clone()), ..plain };
    let resumed = multi_start(&bbo, &p, &options).unwrap();
    assert_eq!(resumed, whole);
    for seed in 1..=3 {
        assert!(dir.join(format!("bbo_seed{seed}.json")).exists(), "seed {seed}");
    }
    // Running again resumes three finished trials.
    assert_eq!(multi_start(&bbo, &p, &options).unwrap(), whole);
}

#[test]
fn bad_seed_lists_and_failing_trials_are_typed() {
    let p = problem();
    let bbo = Bbo::new(BboSettings {
        population_size: 10,
        generations: 2,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    assert!(matches!(
        multi_start(&bbo, &p, &MultiStartOptions::with_seeds(vec![])),
        Err(EvoOptError::InvalidSetting { setting: "seeds", .. })
    ));
    assert!(matches!(
        multi_start(&bbo, &p, &MultiStartOptions::with_seeds(vec![3, 1, 3])),
        Err(EvoOptError::InvalidSetting { setting: "seeds", .. })
    ));

    #[derive(Debug, thiserror::Error)]
    #[error("subject file unreadable")]
    struct Unreadable;
    struct Failing(SearchSpace);
    impl Problem for Failing {
        type Param = Vec<f64>;
        type Error = Unreadable;
        fn space(&self) -> &SearchSpace {
            &self.0
        }
        fn param(&self, v: &[f64]) -> Vec<f64> {
            v.to_vec()
        }
        fn cost(&self, p: &Vec<f64>) -> Result<f64, Unreadable> {
            if p[0] > 0.95 { Err(Unreadable) } else { Ok(p[0]) }
        }
    }
    let failing = Failing(SearchSpace::uniform(1, 0.0, 1.0).unwrap());
    let e = multi_start(&bbo, &failing, &MultiStartOptions::first_seeds(4)).unwrap_err();
    let EvoOptError::Trial { seed, source } = &e else { panic!("expected Trial, got {e:?}") };
    assert!((1..=4).contains(seed));
    assert!(matches!(**source, EvoOptError::Cost { .. }), "{source:?}");
    // The chain reaches the problem's own error.
    let cost = std::error::Error::source(&e).unwrap();
    let inner = cost.source().unwrap();
    assert!(inner.downcast_ref::<Unreadable>().is_some(), "{inner}");
}
