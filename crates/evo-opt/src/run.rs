//! The run model shared by the population optimizers: options, parallel
//! evaluation, per-generation history, observers and the generation loop.

use std::ops::ControlFlow;

use rayon::prelude::*;
use serde::{Deserialize, Serialize, de::DeserializeOwned};

use crate::checkpoint::{self, Checkpoint};
use crate::error::UnboundedCost;
use crate::{EvoOptError, Problem, Rng, SearchSpace};

/// How one run is started and watched.
///
/// # Example
/// ```
/// use std::ops::ControlFlow;
/// use evo_opt::{GenerationRecord, RunOptions};
/// let mut log = |r: &GenerationRecord| {
///     eprintln!("generation {}: best {}", r.generation, r.best_cost);
///     ControlFlow::Continue(())
/// };
/// let options = RunOptions { observer: Some(&mut log), ..RunOptions::seeded(42) };
/// assert_eq!(options.seed, 42);
/// ```
pub struct RunOptions<'a> {
    /// Seed of the run's random number generator; the same seed, settings and
    /// (pure) cost give the same run, bit for bit, whatever the thread count.
    pub seed: u64,
    /// Candidates placed in the initial population before the random ones, in
    /// problem units (as [`crate::SearchSpace::decode`] returns), for example
    /// the two seeds of Thesis Table XIV.
    pub initial_candidates: Vec<Vec<f64>>,
    /// Evaluate the population with rayon (in the current thread pool). The
    /// results do not depend on this switch or on the number of threads.
    pub parallel: bool,
    /// Called after every generation (generation 0 is the initial population);
    /// returning `ControlFlow::Break(())` stops the run early.
    pub observer: Option<&'a mut dyn Observer>,
    /// Save the run state periodically, and resume from the file if it exists.
    pub checkpoint: Option<Checkpoint>,
}

impl RunOptions<'_> {
    /// Parallel run from `seed`, no initial candidates, observer or checkpoint.
    #[must_use]
    pub fn seeded(seed: u64) -> Self {
        Self {
            seed,
            initial_candidates: Vec::new(),
            parallel: true,
            observer: None,
            checkpoint: None,
        }
    }
}

/// Watches a run; see [`RunOptions::observer`].
pub trait Observer {
    /// Receives the record of a finished generation; `Break` stops the run.
    fn observe(&mut self, record: &GenerationRecord) -> ControlFlow<()>;
}

impl<F: FnMut(&GenerationRecord) -> ControlFlow<()>> Observer for F {
    fn observe(&mut self, record: &GenerationRecord) -> ControlFlow<()> {
        self(record)
    }
}

/// An observer that prints progress to standard error every `every` generations.
#[derive(Debug, Clone)]
pub struct ProgressLog {
    /// Prefix of each line (for example the problem's name).
    pub label: String,
    /// Print every this many generations (0 or 1: every generation).
    pub every: usize,
}

impl Observer for ProgressLog {
    fn observe(&mut self, r: &GenerationRecord) -> ControlFlow<()> {
        if r.generation.is_multiple_of(self.every.max(1)) {
            eprintln!(
                "{}: generation {} evaluations {} best {:.6e} mean {:.6e} infeasible {}",
                self.label, r.generation, r.evaluations, r.best_cost, r.mean_cost, r.infeasible
            );
        }
        ControlFlow::Continue(())
    }
}

/// What happened in one generation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationRecord {
    /// Generation index; 0 is the initial population.
    pub generation: usize,
    /// Cost evaluations so far (cumulative).
    pub evaluations: usize,
    /// Best cost found so far.
    #[serde(with = "crate::checkpoint::f64_json")]
    pub best_cost: f64,
    /// Mean of the finite costs of the current population (`+inf` if none is finite).
    #[serde(with = "crate::checkpoint::f64_json")]
    pub mean_cost: f64,
    /// Best candidate so far, in problem units.
    pub best_values: Vec<f64>,
    /// Evaluations of this generation that were infeasible (`+inf`, NaN included).
    pub infeasible: usize,
    /// Evaluations of this generation that returned NaN (counted as infeasible too).
    pub nan: usize,
}

/// The outcome of a run.
///
/// Equality (`==`) compares the search (best, counts, history) and ignores
/// [`OptimizationResult::elapsed_s`], so that two runs of one seed compare
/// equal whatever the machine's load.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct OptimizationResult {
    /// Best candidate found, in problem units (pass it to [`Problem::param`]).
    pub best_values: Vec<f64>,
    /// Its cost.
    #[serde(with = "crate::checkpoint::f64_json")]
    pub best_cost: f64,
    /// Completed generations (not counting the initial population).
    pub generations: usize,
    /// Total cost evaluations.
    pub evaluations: usize,
    /// `true` if the observer stopped the run before the last generation.
    pub stopped_early: bool,
    /// One record per generation, starting with generation 0.
    pub history: Vec<GenerationRecord>,
    /// Wall time of the whole run (s); for a run resumed from a
    /// [`crate::Checkpoint`], including the time spent before it.
    #[serde(default)]
    pub elapsed_s: f64,
}

impl PartialEq for OptimizationResult {
    fn eq(&self, other: &Self) -> bool {
        self.best_values == other.best_values
            && self.best_cost.to_bits() == other.best_cost.to_bits()
            && self.generations == other.generations
            && self.evaluations == other.evaluations
            && self.stopped_early == other.stopped_early
            && self.history == other.history
    }
}

impl OptimizationResult {
    /// Total infeasible evaluations (NaN included) over the run.
    #[must_use]
    pub fn infeasible_evaluations(&self) -> usize {
        self.history.iter().map(|r| r.infeasible).sum()
    }
}

/// Counts of one batch of evaluations.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct EvalStats {
    pub(crate) evaluations: usize,
    pub(crate) infeasible: usize,
    pub(crate) nan: usize,
}

impl std::ops::AddAssign for EvalStats {
    fn add_assign(&mut self, o: Self) {
        self.evaluations += o.evaluations;
        self.infeasible += o.infeasible;
        self.nan += o.nan;
    }
}

/// Evaluates genomes through a problem, serially or with rayon.
pub(crate) struct Evaluator<'p, P> {
    problem: &'p P,
    parallel: bool,
}

impl<P: Problem> Evaluator<'_, P> {
    pub(crate) fn space(&self) -> &SearchSpace {
        self.problem.space()
    }

    /// Costs of `genomes`, in order. NaN becomes `+inf` (counted); `-inf` and
    /// cost errors abort with the index of the first failing candidate, so the
    /// error does not depend on the thread count.
    pub(crate) fn evaluate(
        &self,
        genomes: &[Vec<f64>],
        generation: usize,
    ) -> Result<(Vec<f64>, EvalStats), EvoOptError> {
        let one = |g: &Vec<f64>| -> Result<f64, P::Error> {
            let values = self.problem.space().decode(g);
            let param = self.problem.param(&values);
            self.problem.cost(&param)
        };
        let raw: Vec<Result<f64, P::Error>> = if self.parallel {
            genomes.par_iter().map(one).collect()
        } else {
            genomes.iter().map(one).collect()
        };
        let mut stats = EvalStats { evaluations: genomes.len(), ..EvalStats::default() };
        let mut costs = Vec::with_capacity(raw.len());
        for (candidate, r) in raw.into_iter().enumerate() {
            let c =
                r.map_err(|e| EvoOptError::Cost { generation, candidate, source: Box::new(e) })?;
            let c = if c.is_nan() {
                stats.nan += 1;
                f64::INFINITY
            } else if c == f64::NEG_INFINITY {
                return Err(EvoOptError::Cost {
                    generation,
                    candidate,
                    source: Box::new(UnboundedCost),
                });
            } else {
                c
            };
            if c == f64::INFINITY {
                stats.infeasible += 1;
            }
            costs.push(c);
        }
        Ok((costs, stats))
    }
}

/// Summary of an algorithm state used for the history.
pub(crate) struct Summary<'s> {
    pub(crate) best_genome: &'s [f64],
    pub(crate) best_cost: f64,
    pub(crate) mean_cost: f64,
}

/// A population optimizer, driven by [`drive`].
pub(crate) trait Engine {
    /// The algorithm's own state (population, velocities, covariance, ...).
    type State: Clone + Serialize + DeserializeOwned;
    /// Algorithm name stored in checkpoints.
    const NAME: &'static str;
    /// Settings stored in checkpoints, compared on resume.
    fn settings_json(&self) -> serde_json::Value;
    /// Number of generations after the initial population.
    fn generations(&self) -> usize;
    /// Population size (bound on the number of initial candidates).
    fn population_size(&self) -> usize;
    /// Builds and evaluates the initial population; `seeds` are genomes.
    fn initialize<P: Problem>(
        &self,
        ev: &Evaluator<'_, P>,
        rng: &mut Rng,
        seeds: Vec<Vec<f64>>,
    ) -> Result<(Self::State, EvalStats), EvoOptError>;
    /// Runs generation `generation` (1-based).
    fn step<P: Problem>(
        &self,
        state: &mut Self::State,
        ev: &Evaluator<'_, P>,
        rng: &mut Rng,
        generation: usize,
    ) -> Result<EvalStats, EvoOptError>;
    /// Best-so-far and population mean.
    fn summary<'s>(&self, state: &'s Self::State) -> Summary<'s>;
}

/// Everything a checkpoint holds.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound(serialize = "S: Serialize", deserialize = "S: DeserializeOwned"))]
pub(crate) struct RunState<S> {
    pub(crate) algorithm: String,
    pub(crate) settings: serde_json::Value,
    pub(crate) space: SearchSpace,
    pub(crate) seed: u64,
    pub(crate) generation: usize,
    pub(crate) evaluations: usize,
    pub(crate) rng: Rng,
    pub(crate) history: Vec<GenerationRecord>,
    /// The problem's [`Problem::tag`].
    #[serde(default)]
    pub(crate) tag: String,
    /// Wall time of the run up to the last save (s), across resumes.
    #[serde(default)]
    pub(crate) elapsed_s: f64,
    pub(crate) inner: S,
}

fn record<E: Engine, P: Problem>(
    engine: &E,
    problem: &P,
    state: &E::State,
    generation: usize,
    evaluations: usize,
    stats: EvalStats,
) -> GenerationRecord {
    let s = engine.summary(state);
    GenerationRecord {
        generation,
        evaluations,
        best_cost: s.best_cost,
        mean_cost: s.mean_cost,
        best_values: problem.space().decode(s.best_genome),
        infeasible: stats.infeasible,
        nan: stats.nan,
    }
}

/// The generation loop shared by every population optimizer.
pub(crate) fn drive<E: Engine, P: Problem>(
    engine: &E,
    problem: &P,
    mut options: RunOptions<'_>,
) -> Result<OptimizationResult, EvoOptError> {
    let started = std::time::Instant::now();
    let ev = Evaluator { problem, parallel: options.parallel };
    let space = problem.space();
    let settings = engine.settings_json();
    let tag = problem.tag();
    let resumed = match &options.checkpoint {
        Some(cp) => {
            let expected = checkpoint::Expected {
                algorithm: E::NAME,
                settings: &settings,
                space,
                seed: options.seed,
                tag: &tag,
            };
            checkpoint::load::<E::State>(cp, &expected)?
        }
        None => None,
    };
    // Wall time spent before the checkpoint (0 for a fresh run).
    let mut before_s = 0.0;
    let mut run = match resumed {
        Some(run) => {
            before_s = run.elapsed_s;
            run
        }
        None => {
            let seeds = space
                .encode_initial_candidates(&options.initial_candidates, engine.population_size())?;
            let mut rng = Rng::seed_from_u64(options.seed);
            let (inner, stats) = engine.initialize(&ev, &mut rng, seeds)?;
            let rec = record(engine, problem, &inner, 0, stats.evaluations, stats);
            let mut run = RunState {
                algorithm: E::NAME.to_owned(),
                settings,
                space: space.clone(),
                seed: options.seed,
                generation: 0,
                evaluations: stats.evaluations,
                rng,
                history: vec![rec],
                tag,
                elapsed_s: 0.0,
                inner,
            };
            let stop = notify(&mut options, &run);
            if stop {
                run.elapsed_s = before_s + started.elapsed().as_secs_f64();
                save_if(&options, &run)?;
                return Ok(finish(engine, problem, run, true));
            }
            if let Some(cp) = &options.checkpoint
                && cp.every_generations > 0
            {
                run.elapsed_s = before_s + started.elapsed().as_secs_f64();
                checkpoint::save(cp, &run)?;
            }
            run
        }
    };
    while run.generation < engine.generations() {
        let generation = run.generation + 1;
        let stats = engine.step(&mut run.inner, &ev, &mut run.rng, generation)?;
        run.generation = generation;
        run.evaluations += stats.evaluations;
        let rec = record(engine, problem, &run.inner, generation, run.evaluations, stats);
        run.history.push(rec);
        let stop = notify(&mut options, &run);
        if let Some(cp) = &options.checkpoint {
            let due = cp.every_generations > 0 && generation % cp.every_generations == 0;
            if due || stop || generation == engine.generations() {
                run.elapsed_s = before_s + started.elapsed().as_secs_f64();
                checkpoint::save(cp, &run)?;
            }
        }
        if stop && generation < engine.generations() {
            run.elapsed_s = before_s + started.elapsed().as_secs_f64();
            return Ok(finish(engine, problem, run, true));
        }
    }
    run.elapsed_s = before_s + started.elapsed().as_secs_f64();
    Ok(finish(engine, problem, run, false))
}

fn notify<S>(options: &mut RunOptions<'_>, run: &RunState<S>) -> bool {
    match (&mut options.observer, run.history.last()) {
        (Some(obs), Some(rec)) => obs.observe(rec).is_break(),
        _ => false,
    }
}

fn save_if<S: Serialize>(options: &RunOptions<'_>, run: &RunState<S>) -> Result<(), EvoOptError> {
    match &options.checkpoint {
        Some(cp) => checkpoint::save(cp, run),
        None => Ok(()),
    }
}

fn finish<E: Engine, P: Problem>(
    engine: &E,
    problem: &P,
    run: RunState<E::State>,
    stopped_early: bool,
) -> OptimizationResult {
    let s = engine.summary(&run.inner);
    OptimizationResult {
        best_values: problem.space().decode(s.best_genome),
        best_cost: s.best_cost,
        generations: run.generation,
        evaluations: run.evaluations,
        stopped_early,
        history: run.history,
        elapsed_s: run.elapsed_s,
    }
}

/// Mean of the finite values (`+inf` if there is none).
pub(crate) fn finite_mean(costs: &[f64]) -> f64 {
    let (sum, n) =
        costs.iter().filter(|c| c.is_finite()).fold((0.0, 0usize), |(s, n), c| (s + c, n + 1));
    if n == 0 { f64::INFINITY } else { sum / n as f64 }
}

/// Indices that sort `costs` from best to worst; stable, so ties keep their order.
pub(crate) fn sort_order(costs: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
    order
}
