//! Particle swarm optimization with personal, neighbourhood and global bests
//! and a constriction coefficient, as described in Thesis §4.2.1 (after
//! Simon's book) with the parameters of Thesis Table VII.
//!
//! Initialisation: positions uniform in the bounds, velocities uniform in
//! `[-(upper - lower) / 2, (upper - lower) / 2]` per variable; the population
//! is evaluated and sorted, the best is the first global best.
//! Each generation:
//! 1. the `elites` best particles are saved and the global best is updated;
//! 2. each particle's personal best is updated if its current cost is lower;
//! 3. each particle's neighbourhood best is the lowest-cost current position
//!    among its `neighborhood_size` nearest other particles;
//! 4. velocity update, Thesis eq. (4.8) as corrected in the reading notes
//!    (positions where the print has velocities), per variable `j`:
//!    `dv_p = r1 phi1_max (x_pbest - x)`, `dv_n = r2 phi2_max (x_nbest - x)`,
//!    `dv_g = r3 phi3_max (x_gbest - x)`, `v <- kappa (v + dv_p + dv_n + dv_g)`,
//!    with `r` uniform in `[0, 1)` and the constriction coefficient of
//!    Thesis eq. (4.9), `kappa = 2 alpha / (phi1_max + phi2_max + phi3_max - 2)`
//!    (Table VII: 2 * 0.9 / (2 + 2 + 2 - 2) = 0.45);
//! 5. `x <- x + v`, bounded to the search range (clamped per variable);
//! 6. the swarm is evaluated (in parallel) and sorted, and its worst `elites`
//!    particles are replaced by the saved elites ("the global worst replaced
//!    by the global best", Table VII: one elite).
//!
//! # Choices the thesis leaves open
//! - The random numbers `r` are drawn per variable (Simon's book uses random
//!   vectors and element-wise products; the thesis' `r_{1,i}` could also be
//!   read as one number per particle).
//! - "Nearest" is the Euclidean distance in coordinates scaled by each
//!   variable's range, so that variables of very different units (the contact
//!   model's stiffness in N/m and threshold in m) count equally; the particle
//!   itself is not its own neighbour; distance ties go to the lower index.
//! - A replaced worst particle takes the elite's position and cost, becomes
//!   its own personal best, and gets a zero velocity.
//! - Discrete variables move continuously in `[-0.5, m - 0.5]` and decode to
//!   the nearest value (see [`crate::space`]).
//!
//! # References
//! - D. Simon, *Evolutionary Optimization Algorithms*, Wiley, 2013, chapter 11
//!   (particle swarm optimization, neighbourhoods, constriction).

use serde::{Deserialize, Serialize};

use crate::run::{self, Engine, EvalStats, Evaluator, Summary};
use crate::{EvoOptError, OptimizationResult, Problem, Rng, RunOptions, SearchSpace};

/// PSO settings as written by the user; checked by [`Pso::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PsoSettings {
    /// Number of particles, at least 2.
    pub population_size: usize,
    /// Generations after the initial swarm, at least 1.
    pub generations: usize,
    /// Worst particles replaced by the previous generation's best, `< population_size`.
    pub elites: usize,
    /// Nearest other particles forming a neighbourhood, in `1..population_size`.
    pub neighborhood_size: usize,
    /// Cognitive constant `phi1_max` (pull towards the personal best), `>= 0`.
    pub phi_personal_max: f64,
    /// Neighbourhood social constant `phi2_max`, `>= 0`.
    pub phi_neighborhood_max: f64,
    /// Global social constant `phi3_max`, `>= 0`.
    pub phi_global_max: f64,
    /// Constriction parameter `alpha` of Thesis eq. (4.9), `> 0`.
    pub alpha: f64,
}

impl PsoSettings {
    /// Thesis Table VII (contact model, Ch. IV): 50 particles, 75 generations,
    /// 1 elite, neighbourhood 5, `phi1 = phi2 = phi3 = 2`, `alpha = 0.9`.
    #[must_use]
    pub fn thesis_contact() -> Self {
        Self {
            population_size: 50,
            generations: 75,
            elites: 1,
            neighborhood_size: 5,
            phi_personal_max: 2.0,
            phi_neighborhood_max: 2.0,
            phi_global_max: 2.0,
            alpha: 0.9,
        }
    }

    /// Constriction coefficient, Thesis eq. (4.9):
    /// `kappa = 2 alpha / (phi1_max + phi2_max + phi3_max - 2)`.
    #[must_use]
    pub fn kappa(&self) -> f64 {
        2.0 * self.alpha
            / (self.phi_personal_max + self.phi_neighborhood_max + self.phi_global_max - 2.0)
    }
}

/// A PSO optimizer with checked settings.
///
/// # Example
/// ```
/// use evo_opt::{FnProblem, Pso, PsoSettings, RunOptions, SearchSpace};
/// let problem = FnProblem::new(SearchSpace::uniform(3, -5.0, 5.0)?, |x: &[f64]| x.iter().map(|v| v * v).sum());
/// let pso = Pso::new(PsoSettings::thesis_contact())?;
/// assert!((pso.settings().kappa() - 0.45).abs() < 1e-15);
/// let result = pso.minimize(&problem, RunOptions::seeded(1))?;
/// assert!(result.best_cost < 1e-3);
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Pso {
    settings: PsoSettings,
}

impl Pso {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidSetting`] naming the first bad setting.
    pub fn new(settings: PsoSettings) -> Result<Self, EvoOptError> {
        let bad = |setting, value: String, reason| {
            Err(EvoOptError::InvalidSetting { setting, value, reason })
        };
        let s = &settings;
        if s.population_size < 2 {
            return bad("population_size", s.population_size.to_string(), "must be at least 2");
        }
        if s.generations == 0 {
            return bad("generations", "0".into(), "must be at least 1");
        }
        if s.elites >= s.population_size {
            return bad("elites", s.elites.to_string(), "must be smaller than population_size");
        }
        if s.neighborhood_size == 0 || s.neighborhood_size >= s.population_size {
            return bad(
                "neighborhood_size",
                s.neighborhood_size.to_string(),
                "must be in 1..population_size",
            );
        }
        for (name, phi) in [
            ("phi_personal_max", s.phi_personal_max),
            ("phi_neighborhood_max", s.phi_neighborhood_max),
            ("phi_global_max", s.phi_global_max),
        ] {
            if !(phi.is_finite() && phi >= 0.0) {
                return bad(name, phi.to_string(), "must be finite and non-negative");
            }
        }
        if s.phi_personal_max + s.phi_neighborhood_max + s.phi_global_max <= 2.0 {
            return bad(
                "phi_global_max",
                s.phi_global_max.to_string(),
                "phi1_max + phi2_max + phi3_max must exceed 2 for eq. (4.9)",
            );
        }
        if !(s.alpha.is_finite() && s.alpha > 0.0) {
            return bad("alpha", s.alpha.to_string(), "must be finite and positive");
        }
        Ok(Self { settings })
    }

    /// The checked settings.
    #[must_use]
    pub fn settings(&self) -> &PsoSettings {
        &self.settings
    }

    /// Minimises `problem`.
    ///
    /// # Errors
    /// As [`crate::Bbo::minimize`].
    pub fn minimize<P: Problem>(
        &self,
        problem: &P,
        options: RunOptions<'_>,
    ) -> Result<OptimizationResult, EvoOptError> {
        run::drive(self, problem, options)
    }
}

/// The swarm, sorted by current cost from best to worst.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct PsoState {
    positions: Vec<Vec<f64>>,
    velocities: Vec<Vec<f64>>,
    #[serde(with = "crate::checkpoint::f64_json::vec")]
    costs: Vec<f64>,
    personal_best: Vec<Vec<f64>>,
    #[serde(with = "crate::checkpoint::f64_json::vec")]
    personal_best_costs: Vec<f64>,
    global_best: Vec<f64>,
    #[serde(with = "crate::checkpoint::f64_json")]
    global_best_cost: f64,
}

impl PsoState {
    fn sort(&mut self) {
        let order = run::sort_order(&self.costs);
        let permute = |v: &mut Vec<Vec<f64>>| {
            let mut old = std::mem::take(v);
            *v = order.iter().map(|&i| std::mem::take(&mut old[i])).collect();
        };
        permute(&mut self.positions);
        permute(&mut self.velocities);
        permute(&mut self.personal_best);
        self.costs = order.iter().map(|&i| self.costs[i]).collect();
        self.personal_best_costs = order.iter().map(|&i| self.personal_best_costs[i]).collect();
    }
}

/// Indices of the `k` nearest other particles of particle `i` (range-scaled
/// Euclidean distance, ties to the lower index).
fn nearest(positions: &[Vec<f64>], scale: &[f64], i: usize, k: usize) -> Vec<usize> {
    let mut d: Vec<(f64, usize)> = positions
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != i)
        .map(|(j, p)| {
            let d2 = p
                .iter()
                .zip(&positions[i])
                .zip(scale)
                .map(|((a, b), s)| ((a - b) * s).powi(2))
                .sum::<f64>();
            (d2, j)
        })
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    d.into_iter().take(k).map(|(_, j)| j).collect()
}

fn gene_range_scales(space: &SearchSpace) -> Vec<f64> {
    (0..space.dim())
        .map(|j| {
            let (lo, hi) = space.gene_bounds(j);
            if hi > lo { 1.0 / (hi - lo) } else { 0.0 }
        })
        .collect()
}

impl Engine for Pso {
    type State = PsoState;
    const NAME: &'static str = "PSO";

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
    ) -> Result<(PsoState, EvalStats), EvoOptError> {
        let n = self.settings.population_size;
        let space = ev.space();
        let mut positions = seeds;
        while positions.len() < n {
            positions.push(space.random_genome(rng, false));
        }
        let velocities: Vec<Vec<f64>> = (0..n)
            .map(|_| {
                (0..space.dim())
                    .map(|j| {
                        let (lo, hi) = space.gene_bounds(j);
                        let half = 0.5 * (hi - lo);
                        rng.uniform(-half, half)
                    })
                    .collect()
            })
            .collect();
        let (costs, stats) = ev.evaluate(&positions, 0)?;
        let mut state = PsoState {
            personal_best: positions.clone(),
            personal_best_costs: costs.clone(),
            positions,
            velocities,
            costs,
            global_best: Vec::new(),
            global_best_cost: f64::INFINITY,
        };
        state.sort();
        state.global_best = state.positions[0].clone();
        state.global_best_cost = state.costs[0];
        Ok((state, stats))
    }

    fn step<P: Problem>(
        &self,
        state: &mut PsoState,
        ev: &Evaluator<'_, P>,
        rng: &mut Rng,
        generation: usize,
    ) -> Result<EvalStats, EvoOptError> {
        let s = &self.settings;
        let n = s.population_size;
        let space = ev.space();
        let elites: Vec<(Vec<f64>, f64)> =
            (0..s.elites).map(|i| (state.positions[i].clone(), state.costs[i])).collect();
        // 1. Global best.
        if state.costs[0] < state.global_best_cost {
            state.global_best = state.positions[0].clone();
            state.global_best_cost = state.costs[0];
        }
        // 2. Personal bests.
        for i in 0..n {
            if state.costs[i] < state.personal_best_costs[i] {
                state.personal_best[i] = state.positions[i].clone();
                state.personal_best_costs[i] = state.costs[i];
            }
        }
        // 3. Neighbourhood bests (current positions of the k nearest others).
        let scale = gene_range_scales(space);
        let neighborhood_best: Vec<usize> = (0..n)
            .map(|i| {
                let near = nearest(&state.positions, &scale, i, s.neighborhood_size);
                // Nearest list is non-empty (1 <= k < n); pick the lowest cost, first on ties.
                near.iter()
                    .copied()
                    .fold(near[0], |b, j| if state.costs[j] < state.costs[b] { j } else { b })
            })
            .collect();
        // 4-5. Velocity (Thesis eq. (4.8), (4.9)) and bounded position.
        let kappa = s.kappa();
        let mut new_positions = state.positions.clone();
        for (i, new_position) in new_positions.iter_mut().enumerate() {
            let nb = neighborhood_best[i];
            for (j, new_gene) in new_position.iter_mut().enumerate() {
                let x = state.positions[i][j];
                let dv_personal =
                    rng.next_f64() * s.phi_personal_max * (state.personal_best[i][j] - x);
                let dv_neighborhood =
                    rng.next_f64() * s.phi_neighborhood_max * (state.positions[nb][j] - x);
                let dv_global = rng.next_f64() * s.phi_global_max * (state.global_best[j] - x);
                let v =
                    kappa * (state.velocities[i][j] + dv_personal + dv_neighborhood + dv_global);
                state.velocities[i][j] = v;
                let (lo, hi) = space.gene_bounds(j);
                *new_gene = (x + v).clamp(lo, hi);
            }
        }
        // 6. Evaluate, sort, elitism.
        let (costs, stats) = ev.evaluate(&new_positions, generation)?;
        state.positions = new_positions;
        state.costs = costs;
        state.sort();
        for (t, (genome, cost)) in elites.into_iter().enumerate() {
            let w = n - 1 - t;
            state.positions[w] = genome.clone();
            state.costs[w] = cost;
            state.personal_best[w] = genome;
            state.personal_best_costs[w] = cost;
            state.velocities[w].iter_mut().for_each(|v| *v = 0.0);
        }
        state.sort();
        if state.costs[0] < state.global_best_cost {
            state.global_best = state.positions[0].clone();
            state.global_best_cost = state.costs[0];
        }
        Ok(stats)
    }

    fn summary<'s>(&self, state: &'s PsoState) -> Summary<'s> {
        Summary {
            best_genome: &state.global_best,
            best_cost: state.global_best_cost,
            mean_cost: run::finite_mean(&state.costs),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FnProblem, Variable};

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn small(population_size: usize, generations: usize) -> Pso {
        Pso::new(PsoSettings { population_size, generations, ..PsoSettings::thesis_contact() })
            .unwrap()
    }

    /// Table VII: kappa = 2 * 0.9 / (2 + 2 + 2 - 2) = 0.45 (reading notes).
    #[test]
    fn table_vii_constriction_is_0_45() {
        approx::assert_abs_diff_eq!(PsoSettings::thesis_contact().kappa(), 0.45, epsilon = 1e-15);
    }

    /// Hand-checked neighbourhood on a line, scale 1: particles at
    /// 0, 1, 3, 7, 8; the 2 nearest others of particle 2 (at 3) are 1 (d 2)
    /// and 0 (d 3); of particle 4 (at 8) they are 3 (d 1) and 2 (d 5).
    #[test]
    fn nearest_neighbours_by_scaled_distance() {
        let p: Vec<Vec<f64>> = [0.0, 1.0, 3.0, 7.0, 8.0].iter().map(|&x| vec![x]).collect();
        assert_eq!(nearest(&p, &[1.0], 2, 2), vec![1, 0]);
        assert_eq!(nearest(&p, &[1.0], 4, 2), vec![3, 2]);
        // Scaling: the second coordinate has a 1000x range and counts 1000x less.
        let q = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![0.0, 500.0]];
        assert_eq!(nearest(&q, &[1.0, 1e-3], 0, 1), vec![2]);
    }

    /// The Table VII swarm on the 5-D sphere reaches 1e-12 at its own budget
    /// (50 x 75) from a fixed seed; the best never worsens.
    #[test]
    fn sphere_reaches_optimum() {
        let problem = FnProblem::new(SearchSpace::uniform(5, -5.0, 5.0).unwrap(), sphere);
        let r = Pso::new(PsoSettings::thesis_contact())
            .unwrap()
            .minimize(&problem, RunOptions::seeded(3))
            .unwrap();
        assert!(r.best_cost < 1e-12, "{}", r.best_cost);
        assert_eq!(r.evaluations, 50 * 76);
        for w in r.history.windows(2) {
            assert!(w[1].best_cost <= w[0].best_cost);
        }
    }

    /// Positions stay in the bounds when the optimum is on the boundary.
    #[test]
    fn bounded_optimum_on_the_edge() {
        let problem = FnProblem::new(SearchSpace::uniform(3, 1.0, 2.0).unwrap(), |x: &[f64]| {
            assert!(x.iter().all(|v| (1.0..=2.0).contains(v)));
            sphere(x)
        });
        let r = small(20, 40).minimize(&problem, RunOptions::seeded(2)).unwrap();
        approx::assert_abs_diff_eq!(r.best_cost, 3.0, epsilon = 1e-9);
    }

    #[test]
    fn results_do_not_depend_on_thread_count() {
        let problem = FnProblem::new(SearchSpace::uniform(4, -3.0, 3.0).unwrap(), |x: &[f64]| {
            sphere(x) + (5.0 * x[0]).sin()
        });
        let pso = small(16, 20);
        let run_in = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| pso.minimize(&problem, RunOptions::seeded(5)).unwrap())
        };
        let serial = pso
            .minimize(&problem, RunOptions { parallel: false, ..RunOptions::seeded(5) })
            .unwrap();
        assert_eq!(serial, run_in(1));
        assert_eq!(serial, run_in(3));
    }

    #[test]
    fn mixed_discrete_problem() {
        let leads = vec![1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35];
        let space = SearchSpace::new(vec![
            Variable::continuous("x", 0.0, 1.0),
            Variable::discrete("lead", leads),
        ])
        .unwrap();
        let problem = FnProblem::new(space, |v: &[f64]| (v[0] - 0.3).powi(2) + (v[1] - 2.5).abs());
        let r = small(20, 40).minimize(&problem, RunOptions::seeded(1)).unwrap();
        assert_eq!(r.best_values[1].to_bits(), 2.5f64.to_bits());
        approx::assert_abs_diff_eq!(r.best_values[0], 0.3, epsilon = 1e-3);
    }

    #[test]
    fn settings_are_validated() {
        let t = PsoSettings::thesis_contact;
        let check = |s: PsoSettings, name: &str| {
            assert!(
                matches!(Pso::new(s), Err(EvoOptError::InvalidSetting { setting, .. }) if setting == name)
            );
        };
        check(PsoSettings { population_size: 1, ..t() }, "population_size");
        check(PsoSettings { neighborhood_size: 50, ..t() }, "neighborhood_size");
        check(PsoSettings { neighborhood_size: 0, ..t() }, "neighborhood_size");
        check(PsoSettings { elites: 50, ..t() }, "elites");
        check(PsoSettings { phi_personal_max: -1.0, ..t() }, "phi_personal_max");
        check(
            PsoSettings {
                phi_personal_max: 0.5,
                phi_neighborhood_max: 0.5,
                phi_global_max: 0.5,
                ..t()
            },
            "phi_global_max",
        );
        check(PsoSettings { alpha: 0.0, ..t() }, "alpha");
    }
}
