//! Biogeography-based optimization (BBO), as Simon (2008) and his reference
//! MATLAB code, with the options the thesis uses (Thesis §3.3.1, §5.5).
//!
//! Each candidate ("habitat") is a genome of "suitability index variables".
//! One generation, with the population sorted from best to worst:
//! 1. the `elites` best candidates are saved;
//! 2. *linear migration on cost rank*: candidate `i` (0 = best) has species
//!    count `k_i = n - 1 - i`, or 0 if its cost is infinite, immigration rate
//!    `lambda_i = 1 - k_i / n` and emigration rate `mu_i = k_i / n`;
//! 3. *migration*: for every candidate `i` and every variable `j`, with
//!    probability `lambda_i` the variable is replaced by variable `j` of an
//!    emigrating candidate chosen by roulette wheel on `mu` (from the old
//!    population, so migration within a generation is synchronous);
//! 4. *mutation*: each variable of each candidate is, with probability
//!    `mutation_probability`, redrawn uniformly in its range (Thesis Table II
//!    and XII: 0.02);
//! 5. optionally, *duplicate clearing*: a new candidate identical to a saved
//!    elite or to an earlier new candidate gets one random variable redrawn;
//! 6. the new population is evaluated (in parallel), sorted, and its worst
//!    `elites` candidates are replaced by the saved elites (elitism: the best
//!    cost never gets worse).
//!
//! A generation therefore costs exactly `population_size` evaluations, and a
//! run `population_size * (generations + 1)` (Table II: 200 x 101 = 20 200).
//!
//! The random numbers are drawn in the same order as the reference code:
//! for each candidate, for each variable, one draw against `lambda_i` and, on
//! immigration, one for the roulette wheel; then the mutation draws.
//!
//! # Departures from the reference code
//! - The reference `ClearDups` runs after elitism, compares sorted
//!   chromosomes, and leaves the cost of a mutated duplicate stale until the
//!   next generation. Here duplicates are cleared before the evaluation
//!   (against the elites that will re-enter and the earlier new candidates),
//!   genomes are compared variable by variable (bit-exact), and so every
//!   stored cost belongs to its candidate without extra evaluations.
//! - The reference Simon (2008) listing normalises `lambda` to `[0, 1]` and
//!   mutates through species-count probabilities; the thesis (and Simon's
//!   later code and book) uses the plain linear rates and a fixed per-variable
//!   mutation probability, which is what is implemented.
//!
//! # References
//! - D. Simon, "Biogeography-based optimization", IEEE Trans. Evol. Comput.
//!   12(6), 2008, pp. 702-713, section III.
//! - D. Simon, *Evolutionary Optimization Algorithms*, Wiley, 2013, chapter 14.

use serde::{Deserialize, Serialize};

use crate::run::{self, Engine, EvalStats, Evaluator, Summary};
use crate::{EvoOptError, OptimizationResult, Problem, Rng, RunOptions};

/// BBO settings as written by the user; checked by [`Bbo::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BboSettings {
    /// Number of candidates (habitats), at least 2.
    pub population_size: usize,
    /// Generations after the initial population, at least 1.
    pub generations: usize,
    /// Best candidates carried unchanged into the next generation, `< population_size`.
    pub elites: usize,
    /// Probability that a variable is redrawn uniformly, in `[0, 1]`.
    pub mutation_probability: f64,
    /// Clear duplicates after elitism (as Simon's reference code does).
    pub clear_duplicates: bool,
}

impl BboSettings {
    /// Thesis Table II (actuator design, Ch. III): 200 candidates, 100
    /// generations, 2 elites, mutation probability 0.02; duplicate clearing on
    /// as in Simon's reference code.
    #[must_use]
    pub fn thesis_actuator() -> Self {
        Self {
            population_size: 200,
            generations: 100,
            elites: 2,
            mutation_probability: 0.02,
            clear_duplicates: true,
        }
    }

    /// Thesis Table XII (controller gains, Ch. V): 50 candidates, 200
    /// generations, 2 elites, mutation probability 0.02; duplicate clearing on.
    #[must_use]
    pub fn thesis_controller() -> Self {
        Self {
            population_size: 50,
            generations: 200,
            elites: 2,
            mutation_probability: 0.02,
            clear_duplicates: true,
        }
    }
}

/// A BBO optimizer with checked settings.
///
/// # Example
/// ```
/// use evo_opt::{Bbo, BboSettings, FnProblem, RunOptions, SearchSpace, Variable};
/// // A mixed problem: a continuous variable and a ballscrew lead (mm/rev).
/// let space = SearchSpace::new(vec![
///     Variable::continuous("x", -5.0, 5.0),
///     Variable::discrete("lead_mm_per_rev", vec![1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35]),
/// ])?;
/// let problem = FnProblem::new(space, |v: &[f64]| (v[0] - 1.0).powi(2) + (v[1] - 5.08).abs());
/// let bbo = Bbo::new(BboSettings { population_size: 30, generations: 60, ..BboSettings::thesis_actuator() })?;
/// let result = bbo.minimize(&problem, RunOptions::seeded(1))?;
/// assert_eq!(result.best_values[1].to_bits(), 5.08f64.to_bits());
/// assert!((result.best_values[0] - 1.0).abs() < 0.1);
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Bbo {
    settings: BboSettings,
}

impl Bbo {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidSetting`] naming the first bad setting.
    pub fn new(settings: BboSettings) -> Result<Self, EvoOptError> {
        let bad = |setting, value: String, reason| {
            Err(EvoOptError::InvalidSetting { setting, value, reason })
        };
        if settings.population_size < 2 {
            return bad(
                "population_size",
                settings.population_size.to_string(),
                "must be at least 2",
            );
        }
        if settings.generations == 0 {
            return bad("generations", "0".into(), "must be at least 1");
        }
        if settings.elites >= settings.population_size {
            return bad(
                "elites",
                settings.elites.to_string(),
                "must be smaller than population_size",
            );
        }
        let p = settings.mutation_probability;
        if !(0.0..=1.0).contains(&p) {
            return bad("mutation_probability", p.to_string(), "must be in [0, 1]");
        }
        Ok(Self { settings })
    }

    /// The checked settings.
    #[must_use]
    pub fn settings(&self) -> &BboSettings {
        &self.settings
    }

    /// Minimises `problem`.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidStart`] for a bad initial candidate,
    /// [`EvoOptError::Cost`] if the cost fails, [`EvoOptError::Checkpoint`] for
    /// checkpoint I/O or a checkpoint of another run.
    pub fn minimize<P: Problem>(
        &self,
        problem: &P,
        options: RunOptions<'_>,
    ) -> Result<OptimizationResult, EvoOptError> {
        run::drive(self, problem, options)
    }
}

/// BBO's population, sorted from best to worst.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct BboState {
    population: Vec<Vec<f64>>,
    #[serde(with = "crate::checkpoint::f64_json::vec")]
    costs: Vec<f64>,
}

impl BboState {
    fn sort(&mut self) {
        let order = run::sort_order(&self.costs);
        self.population = order.iter().map(|&i| std::mem::take(&mut self.population[i])).collect();
        self.costs = order.iter().map(|&i| self.costs[i]).collect();
    }
}

/// Linear migration rates on cost rank for a population sorted best first
/// (Simon 2008, eq. (1)-(2) with `I = E = 1`, species count `k = n - 1 - i`,
/// or 0 for an infinite cost): returns `(lambda, mu)`.
fn migration_rates(sorted_costs: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = sorted_costs.len();
    let counts = sorted_costs
        .iter()
        .enumerate()
        .map(|(i, c)| if c.is_finite() { (n - 1 - i) as f64 } else { 0.0 });
    let mu: Vec<f64> = counts.map(|k| k / n as f64).collect();
    let lambda = mu.iter().map(|m| 1.0 - m).collect();
    (lambda, mu)
}

/// Roulette wheel on `mu` for a draw `r` in `[0, sum(mu))`, as the reference
/// code: the first index whose cumulative `mu` reaches `r`, else the last.
fn roulette(mu: &[f64], r: f64) -> usize {
    let mut index = 0;
    let mut cumulative = mu[0];
    while r > cumulative && index + 1 < mu.len() {
        index += 1;
        cumulative += mu[index];
    }
    index
}

/// Migration (synchronous: emigrants come from the old population, sorted
/// best first): for each island `k` and variable `j`, with probability
/// `lambda_k` the variable is copied from an emigrant drawn by roulette on `mu`.
fn migrate(population: &[Vec<f64>], sorted_costs: &[f64], rng: &mut Rng) -> Vec<Vec<f64>> {
    let (lambda, mu) = migration_rates(sorted_costs);
    let mu_sum: f64 = mu.iter().sum();
    let mut islands = population.to_vec();
    for (k, island) in islands.iter_mut().enumerate() {
        for (j, gene) in island.iter_mut().enumerate() {
            if rng.next_f64() < lambda[k] {
                let emigrant = roulette(&mu, rng.next_f64() * mu_sum);
                *gene = population[emigrant][j];
            }
        }
    }
    islands
}

fn same_genome(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Duplicate clearing before evaluation: an island identical to a saved
/// elite (which will re-enter the population) or to an earlier island gets
/// one random variable redrawn uniformly. Checked in island order, against
/// the already-cleared islands, as the reference `ClearDups`.
fn clear_duplicates(
    islands: &mut [Vec<f64>],
    elites: &[(Vec<f64>, f64)],
    space: &crate::SearchSpace,
    rng: &mut Rng,
) {
    let dim = space.dim();
    for j in 0..islands.len() {
        let (earlier, rest) = islands.split_at_mut(j);
        let island = &mut rest[0];
        let duplicate = elites.iter().any(|(e, _)| same_genome(e, island))
            || earlier.iter().any(|e| same_genome(e, island));
        if duplicate {
            let v = rng.below(dim);
            island[v] = space.random_gene(v, rng, true);
        }
    }
}

impl Engine for Bbo {
    type State = BboState;
    const NAME: &'static str = "BBO";

    fn settings_json(&self) -> serde_json::Value {
        serde_json::to_value(&self.settings).unwrap_or_default()
    }

    fn generations(&self) -> usize {
        self.settings.generations
    }

    fn population_size(&self) -> usize {
        self.settings.population_size
    }

    fn initialize<P: Problem>(
        &self,
        ev: &Evaluator<'_, P>,
        rng: &mut Rng,
        seeds: Vec<Vec<f64>>,
    ) -> Result<(BboState, EvalStats), EvoOptError> {
        let n = self.settings.population_size;
        let mut population = seeds;
        while population.len() < n {
            population.push(ev.space().random_genome(rng, true));
        }
        let (costs, stats) = ev.evaluate(&population, 0)?;
        let mut state = BboState { population, costs };
        state.sort();
        Ok((state, stats))
    }

    fn step<P: Problem>(
        &self,
        state: &mut BboState,
        ev: &Evaluator<'_, P>,
        rng: &mut Rng,
        generation: usize,
    ) -> Result<EvalStats, EvoOptError> {
        let n = self.settings.population_size;
        let elites: Vec<(Vec<f64>, f64)> = (0..self.settings.elites)
            .map(|i| (state.population[i].clone(), state.costs[i]))
            .collect();

        let mut islands = migrate(&state.population, &state.costs, rng);
        // Mutation: each variable redrawn uniformly with the mutation probability.
        for island in &mut islands {
            for (j, gene) in island.iter_mut().enumerate() {
                if self.settings.mutation_probability > rng.next_f64() {
                    *gene = ev.space().random_gene(j, rng, true);
                }
            }
        }
        if self.settings.clear_duplicates {
            clear_duplicates(&mut islands, &elites, ev.space(), rng);
        }
        let (costs, stats) = ev.evaluate(&islands, generation)?;
        state.population = islands;
        state.costs = costs;
        state.sort();
        // Elitism: the saved elites replace the worst candidates.
        for (t, (genome, cost)) in elites.into_iter().enumerate() {
            state.population[n - 1 - t] = genome;
            state.costs[n - 1 - t] = cost;
        }
        state.sort();
        Ok(stats)
    }

    fn summary<'s>(&self, state: &'s BboState) -> Summary<'s> {
        Summary {
            best_genome: &state.population[0],
            best_cost: state.costs[0],
            mean_cost: run::finite_mean(&state.costs),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::ops::ControlFlow;

    use super::*;
    use crate::{FnProblem, GenerationRecord, SearchSpace, Variable};

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn small(population_size: usize, generations: usize) -> Bbo {
        Bbo::new(BboSettings { population_size, generations, ..BboSettings::thesis_actuator() })
            .unwrap()
    }

    /// Rates of Simon (2008) for n = 4 sorted costs, the third infinite:
    /// k = (3, 2, 0, 0), mu = k / 4, lambda = 1 - mu.
    #[test]
    fn migration_rates_are_linear_in_rank() {
        let (lambda, mu) = migration_rates(&[1.0, 2.0, f64::INFINITY, f64::INFINITY]);
        assert_eq!(mu, vec![0.75, 0.5, 0.0, 0.0]);
        assert_eq!(lambda, vec![0.25, 0.5, 1.0, 1.0]);
    }

    /// Roulette on mu = (0.75, 0.5, 0, 0) (sum 1.25): r <= 0.75 picks 0,
    /// (0.75, 1.25] picks 1; zero-rate candidates are never picked.
    #[test]
    fn roulette_follows_cumulative_rates() {
        let mu = [0.75, 0.5, 0.0, 0.0];
        assert_eq!(roulette(&mu, 0.0), 0);
        assert_eq!(roulette(&mu, 0.75), 0);
        assert_eq!(roulette(&mu, 0.7500001), 1);
        assert_eq!(roulette(&mu, 1.2499), 1);
        // All-infeasible population: sum(mu) = 0, the draw is 0, the best is picked.
        assert_eq!(roulette(&[0.0, 0.0], 0.0), 0);
    }

    /// The migration model, measured: 5 candidates tagged by their index,
    /// 20 000 migrations of 1 variable. Island k keeps its own tag with
    /// probability (1 - lambda_k) + lambda_k mu_k / sum(mu), and receives tag
    /// i != k with probability lambda_k mu_i / sum(mu), with lambda = 1 - k/n and
    /// mu = (n - 1 - i)/n (n = 5, sum(mu) = 2). Tolerance 0.015 is about 5
    /// standard deviations of a frequency from 20 000 draws.
    #[test]
    fn migration_frequencies_match_the_linear_model() {
        let n = 5;
        let population: Vec<Vec<f64>> = (0..n).map(|i| vec![i as f64]).collect();
        let costs: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut counts = vec![vec![0usize; n]; n];
        let mut rng = Rng::seed_from_u64(17);
        let trials = 20_000;
        for _ in 0..trials {
            let islands = migrate(&population, &costs, &mut rng);
            for (k, island) in islands.iter().enumerate() {
                counts[k][island[0] as usize] += 1;
            }
        }
        let nf = n as f64;
        let mu: Vec<f64> = (0..n).map(|i| (nf - 1.0 - i as f64) / nf).collect();
        let mu_sum: f64 = mu.iter().sum();
        for k in 0..n {
            let lambda = 1.0 - mu[k];
            for i in 0..n {
                let mut expected = lambda * mu[i] / mu_sum;
                if i == k {
                    expected += 1.0 - lambda;
                }
                let measured = counts[k][i] as f64 / trials as f64;
                assert!(
                    (measured - expected).abs() < 0.015,
                    "island {k} from {i}: {measured} vs {expected}"
                );
            }
        }
    }

    /// Duplicates of an elite or of an earlier island are changed in exactly
    /// one variable; distinct islands are untouched.
    #[test]
    fn duplicates_are_cleared_before_evaluation() {
        let space = SearchSpace::uniform(3, -1.0, 1.0).unwrap();
        let a = vec![0.1, 0.2, 0.3];
        let b = vec![-0.5, 0.5, 0.0];
        let c = vec![0.9, 0.9, 0.9];
        let mut islands = vec![a.clone(), a.clone(), b.clone(), c.clone()];
        let elites = vec![(b.clone(), 1.0)];
        clear_duplicates(&mut islands, &elites, &space, &mut Rng::seed_from_u64(1));
        assert!(same_genome(&islands[0], &a));
        assert!(same_genome(&islands[3], &c));
        for (changed, original) in [(&islands[1], &a), (&islands[2], &b)] {
            let differing =
                changed.iter().zip(original).filter(|(x, y)| x.to_bits() != y.to_bits()).count();
            assert_eq!(differing, 1, "{changed:?}");
        }
    }

    /// Sphere in 5-D, 40 x 150 from a fixed seed: BBO's best is below 0.05
    /// (its random initial best is ~10); elitism makes the best cost
    /// non-increasing. Tolerance: the optimum is 0.
    #[test]
    fn sphere_converges_and_best_never_worsens() {
        let problem = FnProblem::new(SearchSpace::uniform(5, -5.0, 5.0).unwrap(), sphere);
        let r = small(40, 150).minimize(&problem, RunOptions::seeded(3)).unwrap();
        assert!(r.best_cost < 0.05, "{}", r.best_cost);
        assert_eq!(r.history.len(), 151);
        for w in r.history.windows(2) {
            assert!(w[1].best_cost <= w[0].best_cost);
        }
        assert_eq!(r.history[0].evaluations, 40);
        assert_eq!(r.evaluations, 40 * 151);
        assert_eq!(r.evaluations, r.history.last().unwrap().evaluations);
        assert!((sphere(&r.best_values) - r.best_cost).abs() <= 1e-15);
    }

    /// Bit-identical results serial, in a 1-thread pool and in a 4-thread pool.
    #[test]
    fn results_do_not_depend_on_thread_count() {
        let problem = FnProblem::new(SearchSpace::uniform(4, -3.0, 3.0).unwrap(), |x: &[f64]| {
            sphere(x) + (5.0 * x[0]).sin()
        });
        let bbo = small(24, 30);
        let run_in = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| bbo.minimize(&problem, RunOptions::seeded(99)).unwrap())
        };
        let serial = bbo
            .minimize(&problem, RunOptions { parallel: false, ..RunOptions::seeded(99) })
            .unwrap();
        let one = run_in(1);
        let four = run_in(4);
        assert_eq!(serial, one);
        assert_eq!(one, four);
        let other_seed = bbo.minimize(&problem, RunOptions::seeded(100)).unwrap();
        assert_ne!(one.history, other_seed.history);
    }

    /// Infeasible half-space (cost +inf for x0 < 0) and NaN for x1 < -2:
    /// the run goes on, counts them, and finds the feasible optimum at (0, ..).
    #[test]
    fn infeasible_and_nan_costs_are_handled() {
        let problem = FnProblem::new(SearchSpace::uniform(3, -4.0, 4.0).unwrap(), |x: &[f64]| {
            if x[0] < 0.0 {
                f64::INFINITY
            } else if x[1] < -2.0 {
                f64::NAN
            } else {
                sphere(x)
            }
        });
        let r = small(30, 80).minimize(&problem, RunOptions::seeded(5)).unwrap();
        assert!(r.best_cost.is_finite() && r.best_cost < 0.1, "{}", r.best_cost);
        assert!(r.best_values[0] >= 0.0);
        assert!(r.history[0].infeasible > 0 && r.history[0].nan > 0);
        assert!(r.history[0].nan <= r.history[0].infeasible);
        assert!(r.infeasible_evaluations() >= r.history[0].infeasible);
        assert!(r.history.iter().all(|h| h.mean_cost.is_finite()));
    }

    /// A user-seeded optimum is in generation 0 and, by elitism, stays best.
    #[test]
    fn initial_candidates_are_used() {
        let problem = FnProblem::new(SearchSpace::uniform(6, -5.0, 5.0).unwrap(), sphere);
        let options = RunOptions {
            initial_candidates: vec![vec![0.0; 6], vec![1.0; 6]],
            ..RunOptions::seeded(8)
        };
        let r = small(20, 5).minimize(&problem, options).unwrap();
        assert_eq!(r.history[0].best_cost.to_bits(), 0.0f64.to_bits());
        assert_eq!(r.best_values, vec![0.0; 6]);
        let bad = RunOptions { initial_candidates: vec![vec![9.0; 6]], ..RunOptions::seeded(8) };
        assert!(matches!(
            small(20, 5).minimize(&problem, bad),
            Err(EvoOptError::InvalidStart { .. })
        ));
        let too_many =
            RunOptions { initial_candidates: vec![vec![0.0; 6]; 21], ..RunOptions::seeded(8) };
        assert!(matches!(
            small(20, 5).minimize(&problem, too_many),
            Err(EvoOptError::InvalidStart { .. })
        ));
    }

    /// Mixed space with the ballscrew leads: every evaluated lead belongs to the
    /// set, and the optimum (lead 5.08 mm/rev, x = 0.3) is found.
    #[test]
    fn discrete_variables_stay_in_their_set() {
        let leads = vec![1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35];
        let space = SearchSpace::new(vec![
            Variable::continuous("x", 0.0, 1.0),
            Variable::discrete("lead_mm_per_rev", leads.clone()),
        ])
        .unwrap();
        let problem = FnProblem::new(space, |v: &[f64]| {
            assert!(leads.iter().any(|l| l.total_cmp(&v[1]).is_eq()), "lead {}", v[1]);
            (v[0] - 0.3).powi(2) + (v[1] - 5.08).powi(2)
        });
        let r = small(20, 40).minimize(&problem, RunOptions::seeded(2)).unwrap();
        assert_eq!(r.best_values[1].to_bits(), 5.08f64.to_bits());
        assert!((r.best_values[0] - 0.3).abs() < 0.05, "{:?}", r.best_values);
    }

    /// The observer sees generations 0, 1, 2 and its Break stops the run.
    #[test]
    fn observer_can_stop_the_run() {
        let problem = FnProblem::new(SearchSpace::uniform(2, -1.0, 1.0).unwrap(), sphere);
        let mut seen = Vec::new();
        let mut obs = |r: &GenerationRecord| {
            seen.push(r.generation);
            if r.generation == 2 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
        };
        let r = small(10, 50)
            .minimize(&problem, RunOptions { observer: Some(&mut obs), ..RunOptions::seeded(1) })
            .unwrap();
        assert!(r.stopped_early);
        assert_eq!(r.generations, 2);
        assert_eq!(seen, vec![0, 1, 2]);
    }

    /// A cost error aborts with the failing generation and candidate.
    #[test]
    fn cost_errors_abort_the_run() {
        #[derive(Debug, thiserror::Error)]
        #[error("missing data file")]
        struct MissingData;
        struct Failing(SearchSpace);
        impl Problem for Failing {
            type Param = Vec<f64>;
            type Error = MissingData;
            fn space(&self) -> &SearchSpace {
                &self.0
            }
            fn param(&self, v: &[f64]) -> Vec<f64> {
                v.to_vec()
            }
            fn cost(&self, p: &Vec<f64>) -> Result<f64, MissingData> {
                if p[0] > 0.9 { Err(MissingData) } else { Ok(p[0]) }
            }
        }
        let problem = Failing(SearchSpace::uniform(1, 0.0, 1.0).unwrap());
        let r = small(50, 5).minimize(&problem, RunOptions::seeded(4));
        assert!(matches!(r, Err(EvoOptError::Cost { generation: 0, .. })), "{r:?}");
        // The problem's own error is the source, not a copy of its message.
        let e = r.unwrap_err();
        let source = std::error::Error::source(&e).expect("source kept");
        assert!(source.downcast_ref::<MissingData>().is_some(), "{source}");
    }

    /// A cost of -inf would win every comparison: it is reported, not used.
    #[test]
    fn negative_infinite_cost_is_an_error() {
        let problem = FnProblem::new(SearchSpace::uniform(1, 0.0, 1.0).unwrap(), |x: &[f64]| {
            if x[0] > 0.5 { f64::NEG_INFINITY } else { x[0] }
        });
        let r = small(20, 3).minimize(&problem, RunOptions::seeded(1));
        assert!(matches!(r, Err(EvoOptError::Cost { generation: 0, .. })), "{r:?}");
        let e = r.unwrap_err();
        let source = std::error::Error::source(&e).expect("source kept");
        assert!(source.downcast_ref::<crate::UnboundedCost>().is_some(), "{source}");
    }

    #[test]
    fn settings_are_validated() {
        let t = BboSettings::thesis_actuator;
        assert!(matches!(
            Bbo::new(BboSettings { population_size: 1, ..t() }),
            Err(EvoOptError::InvalidSetting { setting: "population_size", .. })
        ));
        assert!(matches!(
            Bbo::new(BboSettings { generations: 0, ..t() }),
            Err(EvoOptError::InvalidSetting { setting: "generations", .. })
        ));
        assert!(matches!(
            Bbo::new(BboSettings { elites: 200, ..t() }),
            Err(EvoOptError::InvalidSetting { setting: "elites", .. })
        ));
        assert!(matches!(
            Bbo::new(BboSettings { mutation_probability: f64::NAN, ..t() }),
            Err(EvoOptError::InvalidSetting { setting: "mutation_probability", .. })
        ));
        assert!(Bbo::new(BboSettings::thesis_controller()).is_ok());
    }
}
