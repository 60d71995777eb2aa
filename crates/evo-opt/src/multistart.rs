//! Multi-start: independent seeded trials of one optimizer, run across
//! threads, each optionally polished ([`crate::polish()`]), with the best.
//!
//! Every trial is a pure function of its seed (a run is bit-identical for any
//! thread count, [`crate::run`]), and the trials are collected in seed-list
//! order, so the whole result does not depend on the number of rayon threads
//! or on the order in which they finish. The best trial is the one with the
//! lowest final cost (the polished cost when polishing), the earliest in the
//! seed list on a tie.

use std::path::PathBuf;

use rayon::prelude::*;

use crate::polish::{PolishOptions, Polished, polish};
use crate::{
    Bbo, Checkpoint, Cmaes, EvoOptError, OptimizationResult, Problem, ProgressLog, Pso, RunOptions,
};

/// A population optimizer that [`multi_start`] can run: [`Bbo`], [`Pso`] or
/// [`Cmaes`].
pub trait Optimizer: Sync {
    /// Minimises `problem` (the optimizer's own `minimize`).
    ///
    /// # Errors
    /// As the optimizer's `minimize`.
    fn minimize<P: Problem>(
        &self,
        problem: &P,
        options: RunOptions<'_>,
    ) -> Result<OptimizationResult, EvoOptError>;
}

impl Optimizer for Bbo {
    fn minimize<P: Problem>(
        &self,
        problem: &P,
        options: RunOptions<'_>,
    ) -> Result<OptimizationResult, EvoOptError> {
        Bbo::minimize(self, problem, options)
    }
}

impl Optimizer for Pso {
    fn minimize<P: Problem>(
        &self,
        problem: &P,
        options: RunOptions<'_>,
    ) -> Result<OptimizationResult, EvoOptError> {
        Pso::minimize(self, problem, options)
    }
}

impl Optimizer for Cmaes {
    fn minimize<P: Problem>(
        &self,
        problem: &P,
        options: RunOptions<'_>,
    ) -> Result<OptimizationResult, EvoOptError> {
        Cmaes::minimize(self, problem, options)
    }
}

/// One checkpoint file per trial: `dir/{prefix}_seed{seed}.json`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrialCheckpoints {
    /// Folder of the files (must exist).
    pub dir: PathBuf,
    /// File name prefix (for example the study's name).
    pub prefix: String,
    /// As [`Checkpoint::every_generations`].
    pub every_generations: usize,
}

impl TrialCheckpoints {
    /// The checkpoint of the trial with `seed`.
    #[must_use]
    pub fn for_seed(&self, seed: u64) -> Checkpoint {
        Checkpoint {
            path: self.dir.join(format!("{}_seed{seed}.json", self.prefix)),
            every_generations: self.every_generations,
        }
    }
}

/// How [`multi_start`] runs its trials.
#[derive(Debug, Clone)]
pub struct MultiStartOptions {
    /// Seeds of the trials, in the order the results are returned.
    pub seeds: Vec<u64>,
    /// As [`RunOptions::initial_candidates`], for every trial.
    pub initial_candidates: Vec<Vec<f64>>,
    /// Run the trials on rayon (in the current thread pool).
    pub parallel_trials: bool,
    /// Also evaluate each trial's population on rayon
    /// ([`RunOptions::parallel`]); with several trials running in parallel
    /// this rarely helps. The results depend on neither switch.
    pub parallel_population: bool,
    /// A checkpoint file per trial; a trial resumes from its file if it exists.
    pub checkpoints: Option<TrialCheckpoints>,
    /// Progress printed per trial; the label gets ` seed {seed}` appended.
    pub progress: Option<ProgressLog>,
    /// Polish each trial's best candidate.
    pub polish: Option<PolishOptions>,
}

impl MultiStartOptions {
    /// Trials with seeds `1..=n`, parallel trials, serial populations, no
    /// initial candidates, checkpoints, progress or polish.
    #[must_use]
    pub fn first_seeds(n: u64) -> Self {
        Self::with_seeds((1..=n).collect())
    }

    /// Trials with the given seeds, otherwise as [`MultiStartOptions::first_seeds`].
    #[must_use]
    pub fn with_seeds(seeds: Vec<u64>) -> Self {
        Self {
            seeds,
            initial_candidates: Vec::new(),
            parallel_trials: true,
            parallel_population: false,
            checkpoints: None,
            progress: None,
            polish: None,
        }
    }
}

/// One trial of a [`multi_start`].
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// Its seed.
    pub seed: u64,
    /// The optimizer's result.
    pub result: OptimizationResult,
    /// The polish of `result.best_values`, if asked for.
    pub polished: Option<Polished>,
}

impl Trial {
    /// The trial's final candidate: the polished one if polished, otherwise
    /// the optimizer's best (problem units).
    #[must_use]
    pub fn best_values(&self) -> &[f64] {
        self.polished.as_ref().map_or(&self.result.best_values, |p| &p.values)
    }

    /// Cost of [`Trial::best_values`].
    #[must_use]
    pub fn best_cost(&self) -> f64 {
        self.polished.as_ref().map_or(self.result.best_cost, |p| p.cost)
    }
}

/// The outcome of [`multi_start`].
#[derive(Debug, Clone, PartialEq)]
pub struct MultiStartResult {
    /// Every trial, in the order of [`MultiStartOptions::seeds`].
    pub trials: Vec<Trial>,
    /// Index in `trials` of the best one (lowest [`Trial::best_cost`], the
    /// first on a tie).
    pub best_index: usize,
}

impl MultiStartResult {
    /// The best trial.
    #[must_use]
    pub fn best(&self) -> &Trial {
        &self.trials[self.best_index]
    }

    /// Index of the trial with the lowest unpolished cost
    /// (`result.best_cost`), the first on a tie.
    #[must_use]
    pub fn best_unpolished_index(&self) -> usize {
        lowest(self.trials.iter().map(|t| t.result.best_cost))
    }
}

fn lowest(costs: impl Iterator<Item = f64>) -> usize {
    let mut best: Option<(usize, f64)> = None;
    for (i, c) in costs.enumerate() {
        if best.is_none_or(|(_, b)| c.total_cmp(&b).is_lt()) {
            best = Some((i, c));
        }
    }
    best.map_or(0, |(i, _)| i)
}

/// Runs one trial of `optimizer` on `problem` per seed of `options`, each
/// with its own checkpoint file and polish, and returns every trial and the
/// best. Bit-identical for any rayon thread count.
///
/// # Errors
/// [`EvoOptError::InvalidSetting`] for an empty seed list or a seed listed
/// twice (two trials would share a checkpoint file); otherwise the first
/// failing trial in seed-list order as [`EvoOptError::Trial`], with the
/// optimizer's or the polish's error as its source.
///
/// # Example
/// ```
/// use evo_opt::{multi_start, Bbo, BboSettings, FnProblem, MultiStartOptions, SearchSpace};
/// let problem = FnProblem::new(SearchSpace::uniform(2, -2.0, 2.0)?, |x: &[f64]| x[0] * x[0] + x[1] * x[1]);
/// let bbo = Bbo::new(BboSettings { population_size: 20, generations: 30, ..BboSettings::thesis_actuator() })?;
/// let runs = multi_start(&bbo, &problem, &MultiStartOptions::first_seeds(4))?;
/// assert_eq!(runs.trials.len(), 4);
/// assert!(runs.trials.iter().all(|t| t.best_cost() >= runs.best().best_cost()));
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
pub fn multi_start<O: Optimizer, P: Problem>(
    optimizer: &O,
    problem: &P,
    options: &MultiStartOptions,
) -> Result<MultiStartResult, EvoOptError> {
    if options.seeds.is_empty() {
        return Err(EvoOptError::InvalidSetting {
            setting: "seeds",
            value: "[]".into(),
            reason: "at least one seed is needed",
        });
    }
    let mut sorted = options.seeds.clone();
    sorted.sort_unstable();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(EvoOptError::InvalidSetting {
            setting: "seeds",
            value: w[0].to_string(),
            reason: "each seed may appear once",
        });
    }
    let one = |&seed: &u64| -> Result<Trial, EvoOptError> {
        let mut log = options
            .progress
            .clone()
            .map(|p| ProgressLog { label: format!("{} seed {seed}", p.label), every: p.every });
        let run_options = RunOptions {
            initial_candidates: options.initial_candidates.clone(),
            parallel: options.parallel_population,
            observer: log.as_mut().map(|l| l as &mut dyn crate::Observer),
            checkpoint: options.checkpoints.as_ref().map(|c| c.for_seed(seed)),
            ..RunOptions::seeded(seed)
        };
        let wrap = |e: EvoOptError| EvoOptError::Trial { seed, source: Box::new(e) };
        let result = optimizer.minimize(problem, run_options).map_err(wrap)?;
        let polished = match &options.polish {
            Some(p) => Some(polish(problem, &result.best_values, p).map_err(wrap)?),
            None => None,
        };
        Ok(Trial { seed, result, polished })
    };
    let outcomes: Vec<Result<Trial, EvoOptError>> = if options.parallel_trials {
        options.seeds.par_iter().map(one).collect()
    } else {
        options.seeds.iter().map(one).collect()
    };
    let trials = outcomes.into_iter().collect::<Result<Vec<_>, _>>()?;
    let best_index = lowest(trials.iter().map(Trial::best_cost));
    Ok(MultiStartResult { trials, best_index })
}
