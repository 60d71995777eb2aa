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

use serde::{Deserialize, Serialize};

use crate::SearchSpace;
use crate::checkpoint::Checkpoint;
#[cfg(doc)]
use crate::{EvoOptError, Rng};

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

mod algorithm;
mod checkpoint;
mod population;

pub use algorithm::Nsga2;

#[cfg(test)]
mod tests;
