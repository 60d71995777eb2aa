//! `evo-opt`: deterministic, parallel population optimizers (BBO, PSO, CMA-ES)
//! and the Nelder-Mead simplex method.
//!
//! This crate knows nothing about legs, actuators or gait: it minimises a cost
//! over a search space.
//!
//! # Run model
//! - A [`Problem`] has a [`SearchSpace`] of continuous bounded variables and
//!   discrete sets ([`Variable`]), builds a typed parameter from decoded values
//!   and returns a cost. `+inf` marks an infeasible or diverged candidate (the
//!   thesis' penalty); NaN is treated as `+inf` and counted; an `Err` aborts.
//!   [`FnProblem`] wraps a closure.
//! - Settings are plain structs with the thesis' tables as named
//!   constructors ([`BboSettings::thesis_actuator`] Table II,
//!   [`BboSettings::thesis_controller`] Table XII,
//!   [`PsoSettings::thesis_contact`] Table VII, [`CmaesSettings::hansen_default`]);
//!   they are checked once when the optimizer is built ([`Bbo::new`],
//!   [`Pso::new`], [`Cmaes::new`]), with an [`EvoOptError::InvalidSetting`]
//!   naming the bad setting.
//! - [`RunOptions`] gives the seed, user-seeded initial candidates, the
//!   parallel switch, an [`Observer`] and a [`Checkpoint`].
//! - The population is evaluated with rayon; all random numbers come from one
//!   seeded [`Rng`] drawn in a fixed order outside the parallel section, so a
//!   run is bit-identical whatever the thread count (on a given platform:
//!   `ln`, `exp`, `sin`, `cos` come from the platform's math library).
//! - A [`Checkpoint`] saves the whole state as JSON (temp file + rename); a
//!   resumed run is bit-identical to an uninterrupted one. The checkpoint
//!   records the problem's [`Problem::tag`], and a run refuses a checkpoint of
//!   another problem.
//! - [`multi_start`] runs seeded trials of any optimizer ([`Optimizer`]) on
//!   rayon, each with its own checkpoint file and an optional [`polish()`]
//!   (Nelder-Mead over the continuous variables, discrete ones frozen), and
//!   returns every trial and the best; bit-identical for any thread count.
//! - [`sensitivity`] gives global sensitivity of a problem's cost over its
//!   space: Morris elementary effects ([`morris`]) and Sobol indices with
//!   bootstrap intervals ([`sobol`]), seeded and bit-identical for any
//!   thread count, infeasible samples counted and dropped by a stated rule.
//! - The [`OptimizationResult`] carries the best candidate and one
//!   [`GenerationRecord`] per generation (best and mean cost, best candidate,
//!   infeasible and NaN counts).
//!
//! # Example
//! ```
//! use evo_opt::{Bbo, BboSettings, FnProblem, RunOptions, SearchSpace};
//! let rosenbrock = |x: &[f64]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
//! let problem = FnProblem::new(SearchSpace::uniform(2, -2.0, 2.0)?, rosenbrock);
//! let bbo = Bbo::new(BboSettings { population_size: 50, generations: 100, ..BboSettings::thesis_actuator() })?;
//! let result = bbo.minimize(&problem, RunOptions::seeded(7))?;
//! assert!(result.best_cost < 0.1);
//! # Ok::<(), evo_opt::EvoOptError>(())
//! ```
//!
//! # Modules
//! - [`bbo`]: biogeography-based optimization (Thesis §3.3.1, Tables II and XII).
//! - [`pso`]: particle swarm optimization (Thesis §4.2.1, Table VII).
//! - [`cmaes`]: CMA-ES with box bounds, the modern baseline.
//! - [`nelder_mead`]: the downhill simplex of MATLAB's `fminsearch`, used by the
//!   thesis for inverse kinematics.
//! - [`multistart`]: seeded trials across threads, with the best.
//! - [`polish`](mod@polish): Nelder-Mead refinement over the continuous variables.
//! - [`nsga2`]: NSGA-II for several objectives, with constraints
//!   ([`MultiObjectiveProblem`], [`Nsga2`]).
//! - [`hypervolume`](mod@hypervolume): the exact hypervolume indicator;
//!   [`pareto`]: dominance, non-dominated sorting, crowding distance.
//! - [`sensitivity`]: Morris and Sobol global sensitivity.
//! - [`space`], [`problem`], [`run`], [`checkpoint`], [`rng`], [`error`].
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

pub mod bbo;
pub mod checkpoint;
pub mod cmaes;
pub mod error;
pub mod hypervolume;
pub mod multistart;
pub mod nelder_mead;
pub mod nsga2;
pub mod pareto;
pub mod polish;
pub mod problem;
pub mod pso;
pub mod rng;
pub mod run;
pub mod sensitivity;
pub mod space;

/// What a typical optimization program writes.
pub mod prelude {
    pub use crate::{
        Bbo, BboSettings, Checkpoint, Cmaes, CmaesSettings, EvoOptError, FnProblem,
        GenerationRecord, MultiStartOptions, OptimizationResult, PolishOptions, PolishScaling,
        Problem, ProgressLog, Pso, PsoSettings, RunOptions, SearchSpace, Variable, multi_start,
        polish,
    };
}

pub use bbo::{Bbo, BboSettings};
pub use checkpoint::Checkpoint;
pub use cmaes::{Cmaes, CmaesSettings};
pub use error::{EvoOptError, UnboundedCost};
pub use hypervolume::hypervolume;
pub use multistart::{
    MultiStartOptions, MultiStartResult, Optimizer, Trial, TrialCheckpoints, multi_start,
};
pub use nsga2::{
    Evaluation, FnMultiObjectiveProblem, FrontObserver, FrontRecord, MultiObjectiveOptions,
    MultiObjectiveProblem, Nsga2, Nsga2Result, Nsga2Settings, ParetoSolution,
};
pub use polish::{PolishOptions, PolishScaling, Polished, polish};
pub use problem::{FnProblem, Problem, TagHasher};
pub use pso::{Pso, PsoSettings};
pub use rng::Rng;
pub use run::{GenerationRecord, Observer, OptimizationResult, ProgressLog, RunOptions};
pub use sensitivity::{
    MorrisIndex, MorrisResult, MorrisSettings, MorrisTrajectory, SobolIndex, SobolResult,
    SobolSettings, morris, morris_point_values, morris_trajectories, sobol,
};
pub use space::{SearchSpace, Variable};
