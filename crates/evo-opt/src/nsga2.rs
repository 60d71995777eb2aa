//! NSGA-II, the elitist non-dominated sorting genetic algorithm of Deb,
//! Pratap, Agarwal and Meyarivan (2002), for problems with several
//! objectives, constraints and mixed continuous/discrete variables.
//!
//! # One generation
//! From the parent population `P` (size `N`, each member with its rank and
//! crowding distance):
//! 1. *selection*: two random permutations of `P`; along each, consecutive
//!    pairs play a binary tournament on the crowded comparison (lower rank
//!    wins, then larger crowding distance, then a fair coin), four members
//!    giving two parents; this yields `N` parents (`N` a multiple of 4), as in
//!    the authors' reference code;
//! 2. *simulated binary crossover* (SBX, Deb and Agrawal 1995, bounded form
//!    of the reference code): with probability `crossover_probability` a pair
//!    is crossed; then each variable, with probability 1/2 and if the parents
//!    differ, gets the two SBX children of distribution index
//!    `crossover_distribution_index`, swapped with probability 1/2;
//! 3. *polynomial mutation* (bounded form of the reference code): each
//!    variable of each child with probability `mutation_probability`
//!    (default `1 / number of variables`), distribution index
//!    `mutation_distribution_index`;
//! 4. the `N` children are evaluated (in parallel), merged with `P`, sorted
//!    into fronts by constrained domination ([`crate::pareto`]'s fast
//!    non-dominated sort), and the next `P` is filled front by front, the last
//!    front that does not fit entirely being cut by decreasing crowding
//!    distance (ties keep their order).
//!
//! A run costs `N * (generations + 1)` evaluations.
//!
//! # Constraints and failed evaluations
//! A [`MultiObjectiveProblem`] returns its objectives and a total constraint
//! violation (0 when feasible). *Constrained domination* (Deb et al. 2002,
//! section VI): a feasible candidate beats an infeasible one; of two
//! infeasible candidates the one with the smaller violation wins; two
//! feasible candidates compare by Pareto dominance. A `+inf` or NaN objective
//! (a diverged simulation) makes the candidate infeasible with violation
//! `+inf`, the worst there is; NaN objectives and violations are stored as
//! `+inf` and counted in the history. A `-inf` objective, a negative
//! violation, a wrong number of objectives or the problem's own `Err` abort
//! the run with [`EvoOptError::Objectives`].
//!
//! # Discrete variables
//! A discrete gene is an integer index into its value list, as in
//! [`crate::space`]. Crossover and mutation treat it as a continuous variable
//! on `[-0.5, m - 0.5]` (each of the `m` values owns an interval of width 1)
//! and round the result to the nearest index, clamped to `0..m`; so the
//! operators move along the index, and a child of two parents with the same
//! index keeps it unless mutated.
//!
//! # Determinism, checkpoints, history
//! All random numbers are drawn from the crate's seeded [`Rng`] in a fixed
//! order outside the parallel evaluation; a run is bit-identical whatever the
//! thread count. A [`Checkpoint`] saves the whole state (population, ranks,
//! crowding distances, generator, history) and a resumed run is bit-identical
//! to an uninterrupted one. Each [`FrontRecord`] gives the size of the
//! feasible first front, the feasible count, infeasible and NaN evaluations
//! and, if [`Nsga2Settings::reference_point`] is set, the front's exact
//! [`hypervolume()`](crate::hypervolume()).
//!
//! # Departures from the reference code
//! - The tournament compares rank, then crowding distance (the paper's
//!   crowded-comparison operator, section III-C); the reference code's
//!   `tourselect.c` compares Pareto dominance of the two members first.
//!   With constrained domination the rank already encodes feasibility.
//! - Genes that are discrete, and variables with equal bounds (never
//!   mutated), are handled as described above; the reference code has only
//!   real and binary-coded variables.
//!
//! The result's front is the feasible first front of the *final* population;
//! NSGA-II keeps no archive, so a non-dominated point found earlier and later
//! crowded out is not in it.
//!
//! # Example
//! Schaffer's problem: `f1 = x^2`, `f2 = (x - 2)^2` on `[-5, 5]`. The Pareto
//! set is `x in [0, 2]` and the front `f2 = (sqrt(f1) - 2)^2`, whose
//! hypervolume with reference `(4, 4)` is
//! `int_0^4 (4 - (sqrt(f) - 2)^2) df = int_0^4 (4 sqrt(f) - f) df = 64/3 - 8 = 40/3`.
//! ```
//! use evo_opt::{FnMultiObjectiveProblem, MultiObjectiveOptions, Nsga2, Nsga2Settings, SearchSpace};
//! let schaffer = FnMultiObjectiveProblem::new(SearchSpace::uniform(1, -5.0, 5.0)?, 2, |x: &[f64]| {
//!     vec![x[0] * x[0], (x[0] - 2.0).powi(2)]
//! });
//! let nsga2 = Nsga2::new(Nsga2Settings {
//!     reference_point: Some(vec![4.0, 4.0]),
//!     ..Nsga2Settings::deb2002(40, 60)
//! })?;
//! let result = nsga2.minimize(&schaffer, MultiObjectiveOptions::seeded(1))?;
//! assert!(result.front.iter().all(|s| (-1e-3..=2.0 + 1e-3).contains(&s.values[0])));
//! let hv = result.history.last().and_then(|r| r.hypervolume).unwrap_or(0.0);
//! assert!(hv > 0.98 * 40.0 / 3.0, "{hv}");
//! # Ok::<(), evo_opt::EvoOptError>(())
//! ```
//!
//! # References
//! - K. Deb, A. Pratap, S. Agarwal, T. Meyarivan, "A fast and elitist
//!   multiobjective genetic algorithm: NSGA-II", IEEE Trans. Evol. Comput.
//!   6(2), 2002, pp. 182-197; reference code NSGA-II v1.1.6 (Kanpur Genetic
//!   Algorithms Laboratory), `crossover.c`, `mutation.c`, `tourselect.c`.
//! - K. Deb, R. B. Agrawal, "Simulated binary crossover for continuous search
//!   space", Complex Systems 9(2), 1995, pp. 115-148.

use std::ops::ControlFlow;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::checkpoint::Checkpoint;
use crate::hypervolume::hypervolume;
use crate::pareto::{crowding_distance, dominates, sort_by_dominance};
use crate::{EvoOptError, Rng, SearchSpace};

/// The result of evaluating one candidate of a [`MultiObjectiveProblem`].
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Objective values, all minimised, one per
    /// [`MultiObjectiveProblem::objective_count`]. `+inf` or NaN marks a
    /// failed (diverged) candidate, treated as infeasible.
    pub objectives: Vec<f64>,
    /// Total constraint violation, `>= 0`; 0 means feasible. NaN is treated
    /// as `+inf` and counted.
    pub constraint_violation: f64,
}

impl Evaluation {
    /// An unconstrained (feasible) evaluation.
    #[must_use]
    pub fn feasible(objectives: Vec<f64>) -> Self {
        Self { objectives, constraint_violation: 0.0 }
    }

    /// An evaluation with inequality constraints `g_j(x) <= 0`: the violation
    /// is `sum_j max(0, g_j)` (Deb et al. 2002, section VI); a NaN `g_j` makes
    /// it NaN (infeasible, counted).
    ///
    /// Scale the constraints comparably (for example divide each by its
    /// right-hand side), since their violations are added.
    #[must_use]
    pub fn with_constraints(objectives: Vec<f64>, constraints: &[f64]) -> Self {
        let constraint_violation = constraints
            .iter()
            .fold(0.0, |v, &g| if g.is_nan() { f64::NAN } else { v + g.max(0.0) });
        Self { objectives, constraint_violation }
    }
}

/// A multi-objective minimisation problem.
///
/// `evaluate` receives decoded values in problem units (discrete values
/// resolved, as [`SearchSpace::decode`] returns). It returns `Ok` with the
/// objectives and constraint violation; a diverged simulation should return
/// `+inf` objectives (the candidate is then infeasible and the run goes on),
/// not `Err`, which aborts the run with [`EvoOptError::Objectives`].
///
/// Candidates are evaluated in parallel, so `evaluate` takes `&self` and the
/// problem is `Sync`; for runs reproducible whatever the thread count it must
/// be a pure function of its argument.
pub trait MultiObjectiveProblem: Sync {
    /// The error of a broken evaluation (for example a missing data file).
    type Error: std::error::Error + Send + Sync + 'static;

    /// The search space (bounds and discrete sets).
    fn space(&self) -> &SearchSpace;

    /// Number of objectives (at least 1; NSGA-II is meant for 2 or more).
    fn objective_count(&self) -> usize;

    /// Objectives and constraint violation of one candidate.
    ///
    /// # Errors
    /// Whatever makes the evaluation impossible; see the trait documentation.
    fn evaluate(&self, values: &[f64]) -> Result<Evaluation, Self::Error>;

    /// A tag of everything that changes the objectives, stored in checkpoints:
    /// a run refuses to resume a checkpoint whose tag differs. The default is
    /// the type name; a problem built from data should include the data.
    fn tag(&self) -> String {
        std::any::type_name::<Self>().to_owned()
    }
}

/// A [`MultiObjectiveProblem`] without constraints from a closure returning
/// the objectives.
///
/// # Example
/// ```
/// use evo_opt::{FnMultiObjectiveProblem, MultiObjectiveProblem, SearchSpace};
/// let p = FnMultiObjectiveProblem::new(SearchSpace::uniform(1, 0.0, 1.0)?, 2, |x: &[f64]| {
///     vec![x[0], 1.0 - x[0]]
/// });
/// assert_eq!(p.evaluate(&[0.25]).map(|e| e.objectives), Ok(vec![0.25, 0.75]));
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
#[derive(Debug, Clone)]
pub struct FnMultiObjectiveProblem<F> {
    space: SearchSpace,
    objective_count: usize,
    f: F,
}

impl<F: Fn(&[f64]) -> Vec<f64> + Sync> FnMultiObjectiveProblem<F> {
    /// Wraps `f`, which receives the decoded values and returns
    /// `objective_count` objectives.
    pub fn new(space: SearchSpace, objective_count: usize, f: F) -> Self {
        Self { space, objective_count, f }
    }
}

impl<F: Fn(&[f64]) -> Vec<f64> + Sync> MultiObjectiveProblem for FnMultiObjectiveProblem<F> {
    type Error = std::convert::Infallible;

    fn space(&self) -> &SearchSpace {
        &self.space
    }

    fn objective_count(&self) -> usize {
        self.objective_count
    }

    fn evaluate(&self, values: &[f64]) -> Result<Evaluation, Self::Error> {
        Ok(Evaluation::feasible((self.f)(values)))
    }
}

/// Why an [`Evaluation`] was refused; the source of [`EvoOptError::Objectives`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InvalidEvaluation {
    /// The evaluation has another number of objectives than the problem declares.
    #[error("returned {found} objectives, the problem declares {expected}")]
    ObjectiveCount {
        /// [`MultiObjectiveProblem::objective_count`].
        expected: usize,
        /// Length of [`Evaluation::objectives`].
        found: usize,
    },
    /// An objective is `-inf`: it would dominate everything.
    #[error("objective {objective} is -inf; an unbounded objective cannot be minimised")]
    UnboundedObjective {
        /// Index of the objective.
        objective: usize,
    },
    /// The constraint violation is negative (`-inf` included).
    #[error("constraint violation {value} is negative")]
    NegativeViolation {
        /// The violation returned.
        value: f64,
    },
}

/// NSGA-II settings as written by the user; checked by [`Nsga2::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Nsga2Settings {
    /// Population size `N`, a multiple of 4 (the tournament takes members four
    /// at a time), at least 4.
    pub population_size: usize,
    /// Generations after the initial population, at least 1.
    pub generations: usize,
    /// Probability that a pair of parents is crossed, in `[0, 1]`.
    pub crossover_probability: f64,
    /// SBX distribution index `eta_c`, finite and `>= 0` (larger: children
    /// closer to their parents).
    pub crossover_distribution_index: f64,
    /// Per-variable mutation probability in `[0, 1]`; `None` is
    /// `1 / number of variables`.
    pub mutation_probability: Option<f64>,
    /// Polynomial mutation distribution index `eta_m`, finite and `>= 0`.
    pub mutation_distribution_index: f64,
    /// Reference point for the hypervolume in the history (one finite value
    /// per objective); `None`: no hypervolume. Like every setting, it must
    /// match for a checkpoint to be resumed.
    pub reference_point: Option<Vec<f64>>,
}

impl Nsga2Settings {
    /// The settings of Deb et al. (2002), section VII: crossover probability
    /// 0.9, mutation probability `1 / n`, distribution indices
    /// `eta_c = eta_m = 20`; no reference point.
    #[must_use]
    pub fn deb2002(population_size: usize, generations: usize) -> Self {
        Self {
            population_size,
            generations,
            crossover_probability: 0.9,
            crossover_distribution_index: 20.0,
            mutation_probability: None,
            mutation_distribution_index: 20.0,
            reference_point: None,
        }
    }
}

/// Watches an NSGA-II run; see [`MultiObjectiveOptions::observer`].
pub trait FrontObserver {
    /// Receives the record of a finished generation; `Break` stops the run.
    fn observe(&mut self, record: &FrontRecord) -> ControlFlow<()>;
}

impl<F: FnMut(&FrontRecord) -> ControlFlow<()>> FrontObserver for F {
    fn observe(&mut self, record: &FrontRecord) -> ControlFlow<()> {
        self(record)
    }
}

/// How one multi-objective run is started and watched (the counterpart of
/// [`crate::RunOptions`]).
pub struct MultiObjectiveOptions<'a> {
    /// Seed of the run's random number generator.
    pub seed: u64,
    /// Candidates placed in the initial population before the random ones, in
    /// problem units.
    pub initial_candidates: Vec<Vec<f64>>,
    /// Evaluate with rayon (the results do not depend on it).
    pub parallel: bool,
    /// Called after every generation (0 is the initial population);
    /// `ControlFlow::Break(())` stops the run.
    pub observer: Option<&'a mut dyn FrontObserver>,
    /// Save the run state periodically, and resume from the file if it exists
    /// (same rules as for the single-objective optimizers).
    pub checkpoint: Option<Checkpoint>,
}

impl MultiObjectiveOptions<'_> {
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

/// What happened in one generation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrontRecord {
    /// Generation index; 0 is the initial population.
    pub generation: usize,
    /// Evaluations so far (cumulative).
    pub evaluations: usize,
    /// Members of the population in the feasible first front.
    pub front_size: usize,
    /// Feasible members of the population.
    pub feasible: usize,
    /// Hypervolume of the feasible first front w.r.t.
    /// [`Nsga2Settings::reference_point`] (`None` without a reference point).
    pub hypervolume: Option<f64>,
    /// Evaluations of this generation that were infeasible (violation > 0,
    /// infinite or NaN objectives).
    pub infeasible: usize,
    /// Evaluations of this generation with a NaN objective or violation
    /// (counted as infeasible too).
    pub nan: usize,
}

/// One member of a population.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParetoSolution {
    /// The candidate in problem units.
    pub values: Vec<f64>,
    /// Its objectives (NaN stored as `+inf`).
    #[serde(with = "crate::checkpoint::f64_json::vec")]
    pub objectives: Vec<f64>,
    /// Its total constraint violation (0: feasible; `+inf` for a failed evaluation).
    #[serde(with = "crate::checkpoint::f64_json")]
    pub constraint_violation: f64,
    /// Its front under constrained domination (0: first front).
    pub rank: usize,
    /// Its crowding distance within that front.
    #[serde(with = "crate::checkpoint::f64_json")]
    pub crowding_distance: f64,
}

/// The outcome of an NSGA-II run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Nsga2Result {
    /// The feasible first front of the final population, sorted by the
    /// objectives (lexicographically); empty if no member is feasible.
    pub front: Vec<ParetoSolution>,
    /// The final population, front by front.
    pub population: Vec<ParetoSolution>,
    /// Completed generations (not counting the initial population).
    pub generations: usize,
    /// Total evaluations.
    pub evaluations: usize,
    /// `true` if the observer stopped the run before the last generation.
    pub stopped_early: bool,
    /// One record per generation, starting with generation 0.
    pub history: Vec<FrontRecord>,
}

impl Nsga2Result {
    /// The objectives of the front, one vector per member.
    #[must_use]
    pub fn front_objectives(&self) -> Vec<Vec<f64>> {
        self.front.iter().map(|s| s.objectives.clone()).collect()
    }

    /// Total infeasible evaluations (NaN included) over the run.
    #[must_use]
    pub fn infeasible_evaluations(&self) -> usize {
        self.history.iter().map(|r| r.infeasible).sum()
    }
}

/// An NSGA-II optimizer with checked settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Nsga2 {
    settings: Nsga2Settings,
}

impl Nsga2 {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidSetting`] naming the first bad setting.
    pub fn new(settings: Nsga2Settings) -> Result<Self, EvoOptError> {
        let bad = |setting, value: String, reason| {
            Err(EvoOptError::InvalidSetting { setting, value, reason })
        };
        let n = settings.population_size;
        if n < 4 || !n.is_multiple_of(4) {
            return bad("population_size", n.to_string(), "must be a multiple of 4, at least 4");
        }
        if settings.generations == 0 {
            return bad("generations", "0".into(), "must be at least 1");
        }
        let pc = settings.crossover_probability;
        if !(0.0..=1.0).contains(&pc) {
            return bad("crossover_probability", pc.to_string(), "must be in [0, 1]");
        }
        for (name, eta) in [
            ("crossover_distribution_index", settings.crossover_distribution_index),
            ("mutation_distribution_index", settings.mutation_distribution_index),
        ] {
            if !(eta.is_finite() && eta >= 0.0) {
                return bad(name, eta.to_string(), "must be finite and >= 0");
            }
        }
        if let Some(pm) = settings.mutation_probability
            && !(0.0..=1.0).contains(&pm)
        {
            return bad("mutation_probability", pm.to_string(), "must be in [0, 1]");
        }
        if let Some(r) = &settings.reference_point
            && (r.is_empty() || r.iter().any(|x| !x.is_finite()))
        {
            return bad("reference_point", format!("{r:?}"), "must be non-empty and finite");
        }
        Ok(Self { settings })
    }

    /// The checked settings.
    #[must_use]
    pub fn settings(&self) -> &Nsga2Settings {
        &self.settings
    }

    /// Approximates the Pareto front of `problem`.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidSetting`] if the reference point's length differs
    /// from the problem's objective count or the problem declares no
    /// objective; [`EvoOptError::InvalidStart`] for a bad initial candidate;
    /// [`EvoOptError::Objectives`] if an evaluation fails;
    /// [`EvoOptError::Checkpoint`] for checkpoint I/O or a checkpoint of
    /// another run.
    pub fn minimize<P: MultiObjectiveProblem>(
        &self,
        problem: &P,
        mut options: MultiObjectiveOptions<'_>,
    ) -> Result<Nsga2Result, EvoOptError> {
        let m = problem.objective_count();
        if m == 0 {
            return Err(EvoOptError::InvalidSetting {
                setting: "objective_count",
                value: "0".into(),
                reason: "the problem must declare at least one objective",
            });
        }
        if let Some(r) = &self.settings.reference_point
            && r.len() != m
        {
            return Err(EvoOptError::InvalidSetting {
                setting: "reference_point",
                value: format!("{r:?}"),
                reason: "must have one value per objective of the problem",
            });
        }
        let n = self.settings.population_size;
        let space = problem.space();
        let settings_json = serde_json::to_value(&self.settings).unwrap_or_default();
        let tag = problem.tag();
        let resumed = match &options.checkpoint {
            Some(cp) => {
                let expected = Header {
                    algorithm: NAME.to_owned(),
                    settings: settings_json.clone(),
                    space: space.clone(),
                    objective_count: m,
                    problem_tag: tag.clone(),
                    seed: options.seed,
                };
                load(cp, &expected)?
            }
            None => None,
        };
        let mut run = match resumed {
            Some(run) => run,
            None => {
                if options.initial_candidates.len() > n {
                    return Err(EvoOptError::InvalidStart {
                        what: "initial_candidates".into(),
                        reason: format!(
                            "{} candidates for a population of {n}",
                            options.initial_candidates.len()
                        ),
                    });
                }
                let mut genomes = options
                    .initial_candidates
                    .iter()
                    .enumerate()
                    .map(|(i, c)| space.encode(c, &format!("initial candidate {i}")))
                    .collect::<Result<Vec<_>, _>>()?;
                let mut rng = Rng::seed_from_u64(options.seed);
                while genomes.len() < n {
                    genomes.push(space.random_genome(&mut rng, true));
                }
                let (members, counts) = evaluate(problem, genomes, 0, options.parallel)?;
                let population = select(members, n);
                let rec = self.record(&population, 0, counts.evaluations, counts)?;
                let run = RunState {
                    algorithm: NAME.to_owned(),
                    settings: settings_json,
                    space: space.clone(),
                    objective_count: m,
                    problem_tag: tag,
                    seed: options.seed,
                    generation: 0,
                    evaluations: counts.evaluations,
                    rng,
                    history: vec![rec],
                    population,
                };
                let stop = notify(&mut options, &run);
                if let Some(cp) = &options.checkpoint
                    && (stop || cp.every_generations > 0)
                {
                    save(cp, &run)?;
                }
                if stop {
                    return Ok(finish(space, run, true));
                }
                run
            }
        };
        let generations = self.settings.generations;
        while run.generation < generations {
            let generation = run.generation + 1;
            let children = self.offspring(&run.population, space, &mut run.rng);
            let (kids, counts) = evaluate(problem, children, generation, options.parallel)?;
            let mut pool = std::mem::take(&mut run.population.members);
            pool.extend(kids);
            run.population = select(pool, n);
            run.generation = generation;
            run.evaluations += counts.evaluations;
            let rec = self.record(&run.population, generation, run.evaluations, counts)?;
            run.history.push(rec);
            let stop = notify(&mut options, &run);
            if let Some(cp) = &options.checkpoint {
                let due = cp.every_generations > 0 && generation % cp.every_generations == 0;
                if due || stop || generation == generations {
                    save(cp, &run)?;
                }
            }
            if stop && generation < generations {
                return Ok(finish(space, run, true));
            }
        }
        Ok(finish(space, run, false))
    }

    fn record(
        &self,
        population: &Population,
        generation: usize,
        evaluations: usize,
        counts: Counts,
    ) -> Result<FrontRecord, EvoOptError> {
        let front: Vec<Vec<f64>> = population
            .members
            .iter()
            .zip(&population.rank)
            .filter(|(x, r)| **r == 0 && x.is_feasible())
            .map(|(x, _)| x.objectives.clone())
            .collect();
        let hypervolume = match &self.settings.reference_point {
            Some(r) => Some(hypervolume(&front, r)?),
            None => None,
        };
        Ok(FrontRecord {
            generation,
            evaluations,
            front_size: front.len(),
            feasible: population.members.iter().filter(|x| x.is_feasible()).count(),
            hypervolume,
            infeasible: counts.infeasible,
            nan: counts.nan,
        })
    }

    /// Selection, crossover and mutation: `N` child genomes. The random
    /// numbers are drawn in this order: the two permutations, then per pair of
    /// tournaments the tie coins and the crossover draws, then the mutation
    /// draws child by child, gene by gene.
    fn offspring(&self, pop: &Population, space: &SearchSpace, rng: &mut Rng) -> Vec<Vec<f64>> {
        let n = pop.members.len();
        let first = permutation(n, rng);
        let second = permutation(n, rng);
        let mut children = Vec::with_capacity(n);
        for perm in [&first, &second] {
            for i in (0..n).step_by(4) {
                let a = tournament(pop, perm[i], perm[i + 1], rng);
                let b = tournament(pop, perm[i + 2], perm[i + 3], rng);
                let (c1, c2) =
                    self.crossover(&pop.members[a].genome, &pop.members[b].genome, space, rng);
                children.push(c1);
                children.push(c2);
            }
        }
        let pm = self.settings.mutation_probability.unwrap_or(1.0 / space.dim() as f64);
        for child in &mut children {
            self.mutate(child, pm, space, rng);
        }
        children
    }

    /// SBX of two parent genomes (bounded form of the reference code).
    fn crossover(
        &self,
        p1: &[f64],
        p2: &[f64],
        space: &SearchSpace,
        rng: &mut Rng,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut c1 = p1.to_vec();
        let mut c2 = p2.to_vec();
        if rng.next_f64() > self.settings.crossover_probability {
            return (c1, c2);
        }
        let eta = self.settings.crossover_distribution_index;
        for k in 0..space.dim() {
            if rng.next_f64() > 0.5 || (p1[k] - p2[k]).abs() <= 1e-14 {
                continue;
            }
            let (lo, hi) = space.gene_bounds(k);
            let (y1, y2) = if p1[k] < p2[k] { (p1[k], p2[k]) } else { (p2[k], p1[k]) };
            let u = rng.next_f64();
            let spread = |beta: f64| {
                let alpha = 2.0 - beta.powf(-(eta + 1.0));
                if u <= 1.0 / alpha {
                    (u * alpha).powf(1.0 / (eta + 1.0))
                } else {
                    (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
                }
            };
            let beta_q = spread(1.0 + 2.0 * (y1 - lo) / (y2 - y1));
            let low = (0.5 * ((y1 + y2) - beta_q * (y2 - y1))).clamp(lo, hi);
            let beta_q = spread(1.0 + 2.0 * (hi - y2) / (y2 - y1));
            let high = (0.5 * ((y1 + y2) + beta_q * (y2 - y1))).clamp(lo, hi);
            if rng.next_f64() <= 0.5 {
                c1[k] = high;
                c2[k] = low;
            } else {
                c1[k] = low;
                c2[k] = high;
            }
            snap(space, k, &mut c1[k]);
            snap(space, k, &mut c2[k]);
        }
        (c1, c2)
    }

    /// Polynomial mutation (bounded form of the reference code).
    fn mutate(&self, genome: &mut [f64], pm: f64, space: &SearchSpace, rng: &mut Rng) {
        let eta = self.settings.mutation_distribution_index;
        for (k, gene) in genome.iter_mut().enumerate() {
            if rng.next_f64() > pm {
                continue;
            }
            let (lo, hi) = space.gene_bounds(k);
            if hi <= lo {
                continue;
            }
            let y = *gene;
            let delta1 = (y - lo) / (hi - lo);
            let delta2 = (hi - y) / (hi - lo);
            let u = rng.next_f64();
            let power = 1.0 / (eta + 1.0);
            let delta_q = if u <= 0.5 {
                let v = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - delta1).powf(eta + 1.0);
                v.powf(power) - 1.0
            } else {
                let v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - delta2).powf(eta + 1.0);
                1.0 - v.powf(power)
            };
            *gene = (y + delta_q * (hi - lo)).clamp(lo, hi);
            snap(space, k, gene);
        }
    }
}

/// Rounds a discrete gene to the nearest index in `0..m`.
fn snap(space: &SearchSpace, k: usize, gene: &mut f64) {
    if let Some(m) = space.discrete_len(k) {
        *gene = gene.round().clamp(0.0, m as f64 - 1.0);
    }
}

/// A uniformly random permutation of `0..n` (Fisher-Yates).
fn permutation(n: usize, rng: &mut Rng) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.below(i + 1);
        p.swap(i, j);
    }
    p
}

/// Binary tournament on the crowded comparison: lower rank, then larger
/// crowding distance, then a fair coin.
fn tournament(pop: &Population, a: usize, b: usize, rng: &mut Rng) -> usize {
    match pop.rank[a].cmp(&pop.rank[b]) {
        std::cmp::Ordering::Less => a,
        std::cmp::Ordering::Greater => b,
        std::cmp::Ordering::Equal => {
            if pop.crowding[a] > pop.crowding[b] {
                a
            } else if pop.crowding[a] < pop.crowding[b] {
                b
            } else if rng.next_f64() <= 0.5 {
                a
            } else {
                b
            }
        }
    }
}

/// One evaluated candidate.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Individual {
    genome: Vec<f64>,
    #[serde(with = "crate::checkpoint::f64_json::vec")]
    objectives: Vec<f64>,
    #[serde(with = "crate::checkpoint::f64_json")]
    violation: f64,
}

impl Individual {
    fn is_feasible(&self) -> bool {
        self.violation == 0.0
    }
}

/// Constrained domination (Deb et al. 2002, section VI).
fn constrained_dominates(a: &Individual, b: &Individual) -> bool {
    match (a.is_feasible(), b.is_feasible()) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.violation < b.violation,
        (true, true) => dominates(&a.objectives, &b.objectives),
    }
}

/// A ranked population: members front by front, with rank and crowding.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Population {
    members: Vec<Individual>,
    rank: Vec<usize>,
    #[serde(with = "crate::checkpoint::f64_json::vec")]
    crowding: Vec<f64>,
}

/// Environmental selection: the best `n` of `pool` by front, the last front
/// cut by decreasing crowding distance (stable).
fn select(pool: Vec<Individual>, n: usize) -> Population {
    let fronts = sort_by_dominance(pool.len(), |i, j| constrained_dominates(&pool[i], &pool[j]));
    let objectives: Vec<Vec<f64>> = pool.iter().map(|x| x.objectives.clone()).collect();
    let mut chosen: Vec<(usize, usize, f64)> = Vec::with_capacity(n);
    for (rank, front) in fronts.iter().enumerate() {
        if chosen.len() == n {
            break;
        }
        let distance = crowding_distance(&objectives, front);
        let mut order: Vec<usize> = (0..front.len()).collect();
        if chosen.len() + front.len() > n {
            order.sort_by(|&a, &b| distance[b].total_cmp(&distance[a]));
            order.truncate(n - chosen.len());
        }
        chosen.extend(order.into_iter().map(|w| (front[w], rank, distance[w])));
    }
    let mut slots: Vec<Option<Individual>> = pool.into_iter().map(Some).collect();
    let mut population = Population {
        members: Vec::with_capacity(n),
        rank: Vec::with_capacity(n),
        crowding: Vec::with_capacity(n),
    };
    for (i, rank, distance) in chosen {
        if let Some(x) = slots[i].take() {
            population.members.push(x);
            population.rank.push(rank);
            population.crowding.push(distance);
        }
    }
    population
}

/// Counts of one batch of evaluations.
#[derive(Debug, Clone, Copy, Default)]
struct Counts {
    evaluations: usize,
    infeasible: usize,
    nan: usize,
}

/// Evaluates genomes in order (with rayon if `parallel`); an error names the
/// first failing candidate, whatever the thread count.
fn evaluate<P: MultiObjectiveProblem>(
    problem: &P,
    genomes: Vec<Vec<f64>>,
    generation: usize,
    parallel: bool,
) -> Result<(Vec<Individual>, Counts), EvoOptError> {
    let one = |g: &Vec<f64>| problem.evaluate(&problem.space().decode(g));
    let raw: Vec<Result<Evaluation, P::Error>> = if parallel {
        genomes.par_iter().map(one).collect()
    } else {
        genomes.iter().map(one).collect()
    };
    let m = problem.objective_count();
    let mut counts = Counts { evaluations: genomes.len(), ..Counts::default() };
    let mut members = Vec::with_capacity(genomes.len());
    for (candidate, (genome, r)) in genomes.into_iter().zip(raw).enumerate() {
        let fail = |source: Box<dyn std::error::Error + Send + Sync>| EvoOptError::Objectives {
            generation,
            candidate,
            source,
        };
        let e = r.map_err(|e| fail(Box::new(e)))?;
        if e.objectives.len() != m {
            return Err(fail(Box::new(InvalidEvaluation::ObjectiveCount {
                expected: m,
                found: e.objectives.len(),
            })));
        }
        if let Some(objective) = e.objectives.iter().position(|f| *f == f64::NEG_INFINITY) {
            return Err(fail(Box::new(InvalidEvaluation::UnboundedObjective { objective })));
        }
        if e.constraint_violation < 0.0 {
            return Err(fail(Box::new(InvalidEvaluation::NegativeViolation {
                value: e.constraint_violation,
            })));
        }
        let nan = e.constraint_violation.is_nan() || e.objectives.iter().any(|f| f.is_nan());
        let objectives: Vec<f64> =
            e.objectives.iter().map(|&f| if f.is_nan() { f64::INFINITY } else { f }).collect();
        let violation =
            if e.constraint_violation.is_nan() || objectives.iter().any(|f| f.is_infinite()) {
                f64::INFINITY
            } else {
                e.constraint_violation
            };
        counts.nan += usize::from(nan);
        counts.infeasible += usize::from(violation > 0.0);
        members.push(Individual { genome, objectives, violation });
    }
    Ok((members, counts))
}

const NAME: &str = "NSGA-II";

/// Everything a checkpoint holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct RunState {
    algorithm: String,
    settings: serde_json::Value,
    space: SearchSpace,
    objective_count: usize,
    problem_tag: String,
    seed: u64,
    generation: usize,
    evaluations: usize,
    rng: Rng,
    history: Vec<FrontRecord>,
    population: Population,
}

/// The identity of a checkpointed run, read before the state.
#[derive(Debug, Deserialize)]
struct Header {
    algorithm: String,
    settings: serde_json::Value,
    space: SearchSpace,
    objective_count: usize,
    problem_tag: String,
    seed: u64,
}

fn notify(options: &mut MultiObjectiveOptions<'_>, run: &RunState) -> bool {
    match (&mut options.observer, run.history.last()) {
        (Some(obs), Some(rec)) => obs.observe(rec).is_break(),
        _ => false,
    }
}

fn finish(space: &SearchSpace, run: RunState, stopped_early: bool) -> Nsga2Result {
    let pop = &run.population;
    let population: Vec<ParetoSolution> = pop
        .members
        .iter()
        .enumerate()
        .map(|(i, x)| ParetoSolution {
            values: space.decode(&x.genome),
            objectives: x.objectives.clone(),
            constraint_violation: x.violation,
            rank: pop.rank[i],
            crowding_distance: pop.crowding[i],
        })
        .collect();
    let mut front: Vec<ParetoSolution> = population
        .iter()
        .filter(|s| s.rank == 0 && s.constraint_violation == 0.0)
        .cloned()
        .collect();
    front.sort_by(|a, b| {
        a.objectives
            .iter()
            .zip(&b.objectives)
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Nsga2Result {
        front,
        population,
        generations: run.generation,
        evaluations: run.evaluations,
        stopped_early,
        history: run.history,
    }
}

fn checkpoint_error(cp: &Checkpoint, reason: impl Into<String>) -> EvoOptError {
    EvoOptError::Checkpoint { path: cp.path.display().to_string(), reason: reason.into() }
}

/// Writes the run state through a temporary file and a rename, so that the
/// file on disk is always a complete checkpoint.
fn save(cp: &Checkpoint, run: &RunState) -> Result<(), EvoOptError> {
    let bytes =
        serde_json::to_vec(run).map_err(|e| checkpoint_error(cp, format!("serialize: {e}")))?;
    let mut tmp_name = cp.path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    tmp_name.push(format!(".tmp{}", std::process::id()));
    let tmp = cp.path.with_file_name(tmp_name);
    std::fs::write(&tmp, &bytes)
        .map_err(|e| checkpoint_error(cp, format!("write {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, &cp.path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        checkpoint_error(cp, format!("rename {} to it: {e}", tmp.display()))
    })
}

/// Reads the run state if the file exists, refusing a checkpoint of another
/// algorithm, settings, search space, objective count, problem tag or seed.
fn load(cp: &Checkpoint, expected: &Header) -> Result<Option<RunState>, EvoOptError> {
    let bytes = match std::fs::read(&cp.path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(checkpoint_error(cp, format!("read: {e}"))),
    };
    let parse_err = |e: serde_json::Error| {
        checkpoint_error(cp, format!("parse (line {}, column {}): {e}", e.line(), e.column()))
    };
    let header: Header = serde_json::from_slice(&bytes).map_err(parse_err)?;
    let mismatch = if header.algorithm != expected.algorithm {
        Some(format!("written by {}, resumed with {}", header.algorithm, expected.algorithm))
    } else if header.settings != expected.settings {
        Some(format!("settings differ: checkpoint {}, run {}", header.settings, expected.settings))
    } else if header.space != expected.space {
        Some("search space differs from the problem's".to_owned())
    } else if header.objective_count != expected.objective_count {
        Some(format!(
            "objective count differs: checkpoint {}, problem {}",
            header.objective_count, expected.objective_count
        ))
    } else if header.problem_tag != expected.problem_tag {
        Some(format!(
            "problem tag differs: checkpoint `{}`, problem `{}`",
            header.problem_tag, expected.problem_tag
        ))
    } else if header.seed != expected.seed {
        Some(format!("seed differs: checkpoint {}, run {}", header.seed, expected.seed))
    } else {
        None
    };
    if let Some(reason) = mismatch {
        return Err(checkpoint_error(cp, reason));
    }
    serde_json::from_slice(&bytes).map(Some).map_err(parse_err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Variable;

    fn individual(objectives: Vec<f64>, violation: f64) -> Individual {
        Individual { genome: vec![0.0], objectives, violation }
    }

    /// Violation of g = (-1, 0.5, 2) is 0 + 0.5 + 2; a NaN constraint makes it NaN.
    #[test]
    fn violation_sums_the_positive_parts() {
        let e = Evaluation::with_constraints(vec![1.0], &[-1.0, 0.5, 2.0]);
        assert_eq!(e.constraint_violation.to_bits(), 2.5f64.to_bits());
        for none_violated in [&[-1.0, -3.0][..], &[]] {
            let e = Evaluation::with_constraints(vec![1.0], none_violated);
            assert_eq!(e.constraint_violation.to_bits(), 0.0f64.to_bits());
        }
        assert!(
            Evaluation::with_constraints(vec![1.0], &[f64::NAN, 1.0]).constraint_violation.is_nan()
        );
    }

    /// Deb's rule on four candidates: feasible beats infeasible whatever the
    /// objectives; infeasible ones by violation; feasible ones by dominance.
    #[test]
    fn constrained_domination_by_hand() {
        let feasible_bad = individual(vec![9.0, 9.0], 0.0);
        let feasible_good = individual(vec![1.0, 1.0], 0.0);
        let slightly = individual(vec![0.0, 0.0], 0.1);
        let badly = individual(vec![0.0, 0.0], 2.0);
        assert!(constrained_dominates(&feasible_bad, &slightly));
        assert!(!constrained_dominates(&slightly, &feasible_bad));
        assert!(constrained_dominates(&slightly, &badly));
        assert!(!constrained_dominates(&badly, &slightly));
        assert!(constrained_dominates(&feasible_good, &feasible_bad));
        assert!(!constrained_dominates(&badly, &badly));
        let pop = select(vec![badly, feasible_bad, slightly, feasible_good], 3);
        assert_eq!(pop.rank, vec![0, 1, 2]);
        assert_eq!(pop.members[0].objectives, vec![1.0, 1.0]);
        assert_eq!(pop.members[2].violation.to_bits(), 0.1f64.to_bits());
    }

    /// The last front is cut by crowding distance: of five points on a line,
    /// keeping 3 keeps both ends and the most isolated interior point.
    #[test]
    fn selection_keeps_the_least_crowded() {
        let line = [0.0, 0.1, 0.2, 0.6, 1.0];
        let pool: Vec<Individual> =
            line.iter().map(|&f| individual(vec![f, 1.0 - f], 0.0)).collect();
        let pop = select(pool, 3);
        let kept: Vec<f64> = pop.members.iter().map(|x| x.objectives[0]).collect();
        assert_eq!(kept, vec![0.0, 1.0, 0.6]);
    }

    /// SBX children stay in bounds, are symmetric about the parents' mean
    /// (c1 + c2 = p1 + p2 when not clamped) and, with eta = 20, stay close to
    /// the parents; discrete genes stay integer indices in their set.
    #[test]
    fn operators_respect_bounds_and_sets() {
        let space = SearchSpace::new(vec![
            Variable::continuous("x", 0.0, 10.0),
            Variable::discrete("lead", vec![1.0, 2.0, 5.0, 5.08, 6.35]),
        ])
        .unwrap();
        let nsga2 = Nsga2::new(Nsga2Settings {
            crossover_probability: 1.0,
            ..Nsga2Settings::deb2002(4, 1)
        })
        .unwrap();
        let mut rng = Rng::seed_from_u64(5);
        let mut crossed = 0;
        let mut near = 0;
        for _ in 0..2000 {
            let (c1, c2) = nsga2.crossover(&[4.0, 0.0], &[6.0, 4.0], &space, &mut rng);
            for c in [&c1, &c2] {
                assert!((0.0..=10.0).contains(&c[0]));
                assert!(c[1].fract() == 0.0 && (0.0..=4.0).contains(&c[1]), "{c:?}");
            }
            if c1[0].to_bits() != 4.0f64.to_bits() {
                crossed += 1;
                assert!((c1[0] + c2[0] - 10.0).abs() < 1e-12);
                let gap = (c1[0] - 4.0).abs().min((c1[0] - 6.0).abs());
                near += usize::from(gap < 0.5);
            }
            let mut g = c1.clone();
            nsga2.mutate(&mut g, 1.0, &space, &mut rng);
            assert!((0.0..=10.0).contains(&g[0]));
            assert!(g[1].fract() == 0.0 && (0.0..=4.0).contains(&g[1]), "{g:?}");
        }
        // Each variable is crossed with probability 1/2.
        assert!((800..1200).contains(&crossed), "{crossed}");
        // eta_c = 20: a child of parents 2 apart lands 0.5 or more from both
        // parents only if beta_q <= 0.5 (u below about 0.5^21 / 2) or
        // beta_q >= 1.5 (u within about 1.5^-21 of 1 / alpha's mirror), far
        // rarer than the 5 % allowed.
        assert!(near * 100 >= 95 * crossed, "{near} of {crossed}");
    }

    #[test]
    fn settings_are_validated() {
        let d = || Nsga2Settings::deb2002(100, 10);
        assert!(Nsga2::new(d()).is_ok());
        for (s, name) in [
            (Nsga2Settings { population_size: 10, ..d() }, "population_size"),
            (Nsga2Settings { generations: 0, ..d() }, "generations"),
            (Nsga2Settings { crossover_probability: 1.5, ..d() }, "crossover_probability"),
            (
                Nsga2Settings { crossover_distribution_index: -1.0, ..d() },
                "crossover_distribution_index",
            ),
            (
                Nsga2Settings { mutation_distribution_index: f64::NAN, ..d() },
                "mutation_distribution_index",
            ),
            (Nsga2Settings { mutation_probability: Some(-0.1), ..d() }, "mutation_probability"),
            (
                Nsga2Settings { reference_point: Some(vec![1.0, f64::INFINITY]), ..d() },
                "reference_point",
            ),
        ] {
            assert!(
                matches!(Nsga2::new(s), Err(EvoOptError::InvalidSetting { setting, .. }) if setting == name),
                "{name}"
            );
        }
    }
}
