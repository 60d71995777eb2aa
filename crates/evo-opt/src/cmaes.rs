//! CMA-ES, the covariance matrix adaptation evolution strategy
//! `(mu/mu_w, lambda)` with rank-one and rank-mu updates and cumulative
//! step-size adaptation, following Hansen's tutorial, with box bounds.
//!
//! This is the strong modern baseline of gait-controller optimization (SCONE
//! uses CMA-ES); the thesis itself does not use it. The implementation is our
//! own (about 200 lines, checkpointable, deterministic); `nalgebra` provides
//! the symmetric eigendecomposition.
//!
//! # Coordinates and bounds
//! The strategy runs unbounded in normalized coordinates `z`, one unit per
//! variable range; a candidate's gene is `lower + (upper - lower) * t(z)` with
//! `t` the periodic reflection ("triangle wave") of the real line onto
//! `[0, 1]`. The cost is therefore defined everywhere, stays inside the
//! bounds, and optima on a bound are reachable; this is the reflection form of
//! the boundary transformation in Hansen's `pycma`. Discrete variables move in
//! `[-0.5, m - 0.5]` and decode to the nearest value.
//!
//! # Run
//! Generation 0 evaluates `population_size` candidates (the user's initial
//! candidates, then uniform random points) and centres the search on the best
//! of them with step size `initial_step` (a fraction of every range) and
//! `C = I`. Each later generation samples `lambda = population_size` points
//! `x_k = m + sigma B D N(0, I)`, evaluates them in parallel, and updates
//! (Hansen 2016, eq. (39)-(47), positive weights only):
//! - `m <- m + sigma y_w`, `y_w = sum_i w_i y_{i:lambda}`;
//! - `p_sigma <- (1 - c_sigma) p_sigma + sqrt(c_sigma (2 - c_sigma) mu_eff) C^{-1/2} y_w`;
//! - `p_c <- (1 - c_c) p_c + h_sigma sqrt(c_c (2 - c_c) mu_eff) y_w`;
//! - `C <- (1 + c_1 delta(h_sigma) - c_1 - c_mu) C + c_1 p_c p_c^T + c_mu sum_i w_i y_i y_i^T`;
//! - `sigma <- sigma exp(min(1, (c_sigma / d_sigma) (|p_sigma| / E|N(0, I)| - 1)))`.
//!
//! Discrete variables get a floor on their standard deviation (0.3 index
//! steps, applied as `C <- S C S` with a diagonal `S`), so that the step size
//! cannot collapse on the plateaus a rounded variable creates and the search
//! keeps trying neighbouring values; this is a simplified form of the
//! "margin" of Hamano et al. (2022) and of `pycma`'s integer handling.
//!
//! Infeasible candidates (`+inf`) rank last. If the distribution becomes
//! numerically degenerate (non-finite `C` or `sigma`), it is reset to the
//! initial step size around the best point found, and the run continues.
//!
//! # References
//! - N. Hansen, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772, 2016.
//! - R. Hamano, S. Saito, M. Nomura, S. Shirakawa, "CMA-ES with margin:
//!   lower-bounding marginal probability for mixed-integer black-box
//!   optimization", GECCO 2022.
//! - N. Hansen, A. Ostermeier, "Completely derandomized self-adaptation in
//!   evolution strategies", Evol. Comput. 9(2), 2001, pp. 159-195.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::run::{self, Engine, EvalStats, Evaluator, Summary};
use crate::{EvoOptError, OptimizationResult, Problem, Rng, RunOptions, SearchSpace};

/// CMA-ES settings as written by the user; checked by [`Cmaes::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CmaesSettings {
    /// Offspring per generation `lambda`, at least 4 (Hansen's default is
    /// `4 + floor(3 ln n)`, see [`CmaesSettings::hansen_default`]).
    pub population_size: usize,
    /// Generations after the initial sample, at least 1.
    pub generations: usize,
    /// Initial step size `sigma_0` as a fraction of every variable's range, in
    /// `(0, 1]` (0.3 is customary: a third of the box).
    pub initial_step: f64,
}

impl CmaesSettings {
    /// Hansen's default population `4 + floor(3 ln n)` for an `n`-dimensional
    /// problem, initial step 0.3, and `generations`.
    #[must_use]
    pub fn hansen_default(dim: usize, generations: usize) -> Self {
        let n = dim.max(1) as f64;
        Self {
            population_size: 4 + (3.0 * n.ln()).floor() as usize,
            generations,
            initial_step: 0.3,
        }
    }
}

/// A CMA-ES optimizer with checked settings.
///
/// # Example
/// ```
/// use evo_opt::{Cmaes, CmaesSettings, FnProblem, RunOptions, SearchSpace};
/// let rosenbrock = |x: &[f64]| (0..x.len() - 1)
///     .map(|i| 100.0 * (x[i + 1] - x[i] * x[i]).powi(2) + (1.0 - x[i]).powi(2))
///     .sum();
/// let problem = FnProblem::new(SearchSpace::uniform(4, -2.0, 2.0)?, rosenbrock);
/// let cmaes = Cmaes::new(CmaesSettings::hansen_default(4, 400))?;
/// let result = cmaes.minimize(&problem, RunOptions::seeded(1))?;
/// assert!(result.best_cost < 1e-8);
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Cmaes {
    settings: CmaesSettings,
}

impl Cmaes {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidSetting`] naming the first bad setting.
    pub fn new(settings: CmaesSettings) -> Result<Self, EvoOptError> {
        let bad = |setting, value: String, reason| {
            Err(EvoOptError::InvalidSetting { setting, value, reason })
        };
        if settings.population_size < 4 {
            return bad(
                "population_size",
                settings.population_size.to_string(),
                "must be at least 4",
            );
        }
        if settings.generations == 0 {
            return bad("generations", "0".into(), "must be at least 1");
        }
        let s = settings.initial_step;
        if !(s > 0.0 && s <= 1.0) {
            return bad("initial_step", s.to_string(), "must be in (0, 1]");
        }
        Ok(Self { settings })
    }

    /// The checked settings.
    #[must_use]
    pub fn settings(&self) -> &CmaesSettings {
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

/// Minimum standard deviation of a discrete gene, in index steps (one step
/// is `1 / m` of the normalized range): a candidate centred on one value still
/// tries a neighbour with a probability of about 5 % per sample.
const DISCRETE_MIN_STD: f64 = 0.3;

/// Strategy constants of Hansen (2016), Table 1, for dimension `n` and `lambda`.
#[derive(Debug, Clone)]
struct Constants {
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
}

impl Constants {
    fn new(n: usize, lambda: usize) -> Self {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> =
            (1..=mu).map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln()).collect();
        let total: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / total).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Self { weights, mu_eff, c_sigma, d_sigma, c_c, c_1, c_mu, chi_n }
    }
}

/// The distribution and the best point found; matrices stored row-major.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct CmaesState {
    mean: Vec<f64>,
    sigma: f64,
    covariance: Vec<f64>,
    /// Eigenvectors of the covariance (columns), row-major.
    basis: Vec<f64>,
    /// Square roots of the eigenvalues.
    scales: Vec<f64>,
    p_sigma: Vec<f64>,
    p_c: Vec<f64>,
    /// Number of mean updates so far (for `h_sigma`).
    updates: usize,
    best_genome: Vec<f64>,
    #[serde(with = "crate::checkpoint::f64_json")]
    best_cost: f64,
    #[serde(with = "crate::checkpoint::f64_json::vec")]
    last_costs: Vec<f64>,
}

/// Periodic reflection of the real line onto `[0, 1]`.
fn reflect(z: f64) -> f64 {
    let t = z.rem_euclid(2.0);
    if t > 1.0 { 2.0 - t } else { t }
}

fn to_genome(space: &SearchSpace, z: &[f64]) -> Vec<f64> {
    z.iter()
        .enumerate()
        .map(|(j, &zj)| {
            let (lo, hi) = space.gene_bounds(j);
            lo + (hi - lo) * reflect(zj)
        })
        .collect()
}

fn to_normalized(space: &SearchSpace, genome: &[f64]) -> Vec<f64> {
    genome
        .iter()
        .enumerate()
        .map(|(j, &g)| {
            let (lo, hi) = space.gene_bounds(j);
            if hi > lo { (g - lo) / (hi - lo) } else { 0.5 }
        })
        .collect()
}

impl CmaesState {
    /// `sigma = sigma0`, `C = B = I`, `D = 1`, zero paths (the mean is kept).
    fn reset_distribution(&mut self, n: usize, sigma0: f64) {
        self.sigma = sigma0;
        self.covariance = identity(n);
        self.basis = identity(n);
        self.scales = vec![1.0; n];
        self.p_sigma = vec![0.0; n];
        self.p_c = vec![0.0; n];
    }
}

fn identity(n: usize) -> Vec<f64> {
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = 1.0;
    }
    m
}

impl Engine for Cmaes {
    type State = CmaesState;
    const NAME: &'static str = "CMA-ES";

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
    ) -> Result<(CmaesState, EvalStats), EvoOptError> {
        let space = ev.space();
        let n = space.dim();
        let mut genomes = seeds;
        while genomes.len() < self.settings.population_size {
            genomes.push(space.random_genome(rng, false));
        }
        let (costs, stats) = ev.evaluate(&genomes, 0)?;
        let best = run::sort_order(&costs)[0];
        let mut state = CmaesState {
            mean: to_normalized(space, &genomes[best]),
            sigma: self.settings.initial_step,
            covariance: Vec::new(),
            basis: Vec::new(),
            scales: Vec::new(),
            p_sigma: Vec::new(),
            p_c: Vec::new(),
            updates: 0,
            best_genome: genomes[best].clone(),
            best_cost: costs[best],
            last_costs: costs,
        };
        state.reset_distribution(n, self.settings.initial_step);
        Ok((state, stats))
    }

    fn step<P: Problem>(
        &self,
        st: &mut CmaesState,
        ev: &Evaluator<'_, P>,
        rng: &mut Rng,
        generation: usize,
    ) -> Result<EvalStats, EvoOptError> {
        let space = ev.space();
        let n = space.dim();
        let lambda = self.settings.population_size;
        let k = Constants::new(n, lambda);
        let basis = DMatrix::from_row_slice(n, n, &st.basis);
        let mean = DVector::from_column_slice(&st.mean);

        // Sample y_k = B D N(0, I), x_k = m + sigma y_k (normals drawn in order).
        let mut ys: Vec<DVector<f64>> = Vec::with_capacity(lambda);
        let mut genomes = Vec::with_capacity(lambda);
        for _ in 0..lambda {
            let z = DVector::from_iterator(n, (0..n).map(|j| st.scales[j] * rng.normal()));
            let y = &basis * z;
            let x = &mean + st.sigma * &y;
            genomes.push(to_genome(space, x.as_slice()));
            ys.push(y);
        }
        let (costs, stats) = ev.evaluate(&genomes, generation)?;
        let order = run::sort_order(&costs);
        if costs[order[0]] < st.best_cost {
            st.best_cost = costs[order[0]];
            st.best_genome = genomes[order[0]].clone();
        }

        // Recombination: y_w = sum w_i y_{i:lambda}, m <- m + sigma y_w.
        let mut y_w = DVector::zeros(n);
        for (w, &i) in k.weights.iter().zip(&order) {
            y_w += *w * &ys[i];
        }
        let new_mean = &mean + st.sigma * &y_w;

        // Step-size path with C^{-1/2} y_w = B D^{-1} B^T y_w.
        let bt_yw = basis.transpose() * &y_w;
        let d_inv_bt_yw = DVector::from_iterator(n, (0..n).map(|j| bt_yw[j] / st.scales[j]));
        let c_inv_sqrt_yw = &basis * d_inv_bt_yw;
        let mut p_sigma = DVector::from_column_slice(&st.p_sigma);
        p_sigma = (1.0 - k.c_sigma) * p_sigma
            + (k.c_sigma * (2.0 - k.c_sigma) * k.mu_eff).sqrt() * c_inv_sqrt_yw;
        st.updates += 1;
        let norm_ps = p_sigma.norm();
        let h_sigma_ok = norm_ps / (1.0 - (1.0 - k.c_sigma).powi(2 * st.updates as i32)).sqrt()
            < (1.4 + 2.0 / (n as f64 + 1.0)) * k.chi_n;
        let h_sigma = if h_sigma_ok { 1.0 } else { 0.0 };

        // Covariance path and update.
        let mut p_c = DVector::from_column_slice(&st.p_c);
        p_c = (1.0 - k.c_c) * p_c + h_sigma * (k.c_c * (2.0 - k.c_c) * k.mu_eff).sqrt() * &y_w;
        let delta_h = (1.0 - h_sigma) * k.c_c * (2.0 - k.c_c);
        let mut c = DMatrix::from_row_slice(n, n, &st.covariance);
        c *= 1.0 + k.c_1 * delta_h - k.c_1 - k.c_mu;
        c += k.c_1 * &p_c * p_c.transpose();
        for (w, &i) in k.weights.iter().zip(&order) {
            c += (k.c_mu * w) * &ys[i] * ys[i].transpose();
        }
        // Exact symmetry before the eigendecomposition.
        let mut c = 0.5 * (&c + c.transpose());

        let sigma = st.sigma * ((k.c_sigma / k.d_sigma) * (norm_ps / k.chi_n - 1.0)).min(1.0).exp();

        // Discrete margin: keep the standard deviation of a discrete gene at
        // least DISCRETE_MIN_STD index steps, by C <- S C S with S diagonal
        // (S_jj >= 1), which keeps C symmetric positive definite.
        for j in 0..n {
            if let Some(m) = space.discrete_len(j) {
                let target = DISCRETE_MIN_STD / m as f64;
                let std = sigma * c[(j, j)].sqrt();
                if std > 0.0 && std < target {
                    let f = target / std;
                    c.row_mut(j).scale_mut(f);
                    c.column_mut(j).scale_mut(f);
                }
            }
        }

        st.mean = new_mean.as_slice().to_vec();
        st.p_sigma = p_sigma.as_slice().to_vec();
        st.p_c = p_c.as_slice().to_vec();
        st.sigma = sigma;
        st.last_costs = costs;

        let healthy = sigma.is_finite() && sigma > 0.0 && c.iter().all(|v| v.is_finite());
        if healthy {
            let eig = SymmetricEigen::new(c.clone());
            if eig.eigenvalues.iter().all(|v| v.is_finite()) {
                // Round-off can make tiny eigenvalues negative: floor them.
                let floor = 1e-20 * eig.eigenvalues.amax().max(1e-300);
                st.scales = eig.eigenvalues.iter().map(|&v| v.max(floor).sqrt()).collect();
                st.basis = transpose_to_row_major(&eig.eigenvectors);
                st.covariance = transpose_to_row_major(&c);
                return Ok(stats);
            }
        }
        // Degenerate distribution: restart it around the best point found.
        st.mean = to_normalized(space, &st.best_genome);
        st.reset_distribution(n, self.settings.initial_step);
        Ok(stats)
    }

    fn summary<'s>(&self, st: &'s CmaesState) -> Summary<'s> {
        Summary {
            best_genome: &st.best_genome,
            best_cost: st.best_cost,
            mean_cost: run::finite_mean(&st.last_costs),
        }
    }
}

/// nalgebra stores column-major; checkpoints store row-major.
fn transpose_to_row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FnProblem;

    fn rosenbrock(x: &[f64]) -> f64 {
        (0..x.len() - 1)
            .map(|i| 100.0 * (x[i + 1] - x[i] * x[i]).powi(2) + (1.0 - x[i]).powi(2))
            .sum()
    }

    /// Hansen (2016) Table 1 for n = 10: lambda = 4 + floor(3 ln 10) = 10,
    /// mu = 5, mu_eff = 3.1672, c_sigma = (mu_eff + 2) / (n + mu_eff + 5) and
    /// weights summing to one and decreasing.
    #[test]
    fn strategy_constants() {
        let s = CmaesSettings::hansen_default(10, 1);
        assert_eq!(s.population_size, 10);
        let k = Constants::new(10, 10);
        assert_eq!(k.weights.len(), 5);
        approx::assert_abs_diff_eq!(k.weights.iter().sum::<f64>(), 1.0, epsilon = 1e-15);
        assert!(k.weights.windows(2).all(|w| w[0] > w[1]));
        approx::assert_abs_diff_eq!(k.mu_eff, 3.1672, epsilon = 1e-4);
        approx::assert_abs_diff_eq!(
            k.c_sigma,
            (k.mu_eff + 2.0) / (10.0 + k.mu_eff + 5.0),
            epsilon = 1e-15
        );
        // E|N(0, I_10)| = sqrt(2) Gamma(5.5) / Gamma(5) = 3.0843.
        approx::assert_abs_diff_eq!(k.chi_n, 3.0843, epsilon = 1e-3);
    }

    #[test]
    fn reflection_maps_into_unit_interval() {
        for (z, t) in
            [(0.25, 0.25), (1.25, 0.75), (2.25, 0.25), (-0.25, 0.25), (-1.5, 0.5), (3.0, 1.0)]
        {
            approx::assert_abs_diff_eq!(reflect(z), t, epsilon = 1e-15);
        }
    }

    /// Rosenbrock in 8-D (a curved valley needing covariance learning): the
    /// optimum 0 at (1, ..., 1) to 1e-10 within 1500 generations.
    #[test]
    fn rosenbrock_8d_reaches_optimum() {
        let problem = FnProblem::new(SearchSpace::uniform(8, -3.0, 3.0).unwrap(), rosenbrock);
        let r = Cmaes::new(CmaesSettings::hansen_default(8, 1500))
            .unwrap()
            .minimize(&problem, RunOptions::seeded(4))
            .unwrap();
        assert!(r.best_cost < 1e-10, "{}", r.best_cost);
        for x in &r.best_values {
            approx::assert_abs_diff_eq!(*x, 1.0, epsilon = 1e-4);
        }
    }

    /// Ill-conditioned ellipsoid (condition 1e6) in 6-D: CMA-ES learns the
    /// scaling and reaches 1e-10.
    #[test]
    fn ellipsoid_reaches_optimum() {
        let f = |x: &[f64]| {
            x.iter().enumerate().map(|(i, v)| 1e6f64.powf(i as f64 / 5.0) * v * v).sum()
        };
        let problem = FnProblem::new(SearchSpace::uniform(6, -5.0, 5.0).unwrap(), f);
        let r = Cmaes::new(CmaesSettings::hansen_default(6, 600))
            .unwrap()
            .minimize(&problem, RunOptions::seeded(2))
            .unwrap();
        assert!(r.best_cost < 1e-10, "{}", r.best_cost);
    }

    /// Optimum on the boundary (x = 1 for every variable of [1, 2]^4).
    #[test]
    fn bounded_optimum_on_the_edge() {
        let problem = FnProblem::new(SearchSpace::uniform(4, 1.0, 2.0).unwrap(), |x: &[f64]| {
            assert!(x.iter().all(|v| (1.0..=2.0).contains(v)));
            x.iter().map(|v| v * v).sum()
        });
        let r = Cmaes::new(CmaesSettings::hansen_default(4, 300))
            .unwrap()
            .minimize(&problem, RunOptions::seeded(3))
            .unwrap();
        approx::assert_abs_diff_eq!(r.best_cost, 4.0, epsilon = 1e-8);
    }

    #[test]
    fn results_do_not_depend_on_thread_count() {
        let problem = FnProblem::new(SearchSpace::uniform(5, -3.0, 3.0).unwrap(), rosenbrock);
        let cmaes = Cmaes::new(CmaesSettings::hansen_default(5, 40)).unwrap();
        let run_in = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| cmaes.minimize(&problem, RunOptions::seeded(5)).unwrap())
        };
        let serial = cmaes
            .minimize(&problem, RunOptions { parallel: false, ..RunOptions::seeded(5) })
            .unwrap();
        assert_eq!(serial, run_in(1));
        assert_eq!(serial, run_in(4));
    }

    /// Infeasible region (+inf for x0 + x1 < 0.5): ranked last, run goes on.
    #[test]
    fn infeasible_candidates_rank_last() {
        let problem = FnProblem::new(SearchSpace::uniform(2, -2.0, 2.0).unwrap(), |x: &[f64]| {
            if x[0] + x[1] < 0.5 { f64::INFINITY } else { x[0] * x[0] + x[1] * x[1] }
        });
        let r = Cmaes::new(CmaesSettings::hansen_default(2, 200))
            .unwrap()
            .minimize(&problem, RunOptions::seeded(1))
            .unwrap();
        // Constrained optimum at x0 = x1 = 0.25, cost 0.125.
        approx::assert_abs_diff_eq!(r.best_cost, 0.125, epsilon = 1e-4);
        assert!(r.infeasible_evaluations() > 0);
    }

    /// Mixed problem with four ballscrew leads whose optimum 5.08 sits
    /// between 5 and 6: without the discrete margin the step size collapses on
    /// the rounding plateaus and leads stay at a neighbour value.
    #[test]
    fn discrete_leads_are_found() {
        let leads = vec![1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35];
        let space = SearchSpace::new(
            (0..8)
                .map(|i| {
                    if i % 2 == 0 {
                        crate::Variable::continuous(format!("x{i}"), -5.0, 5.0)
                    } else {
                        crate::Variable::discrete(format!("lead{i}"), leads.clone())
                    }
                })
                .collect(),
        )
        .unwrap();
        let f = |v: &[f64]| -> f64 {
            v.iter()
                .enumerate()
                .map(|(i, x)| if i % 2 == 0 { (x - 1.0).powi(2) } else { (x - 5.08).abs() })
                .sum()
        };
        let problem = FnProblem::new(space, f);
        let r = Cmaes::new(CmaesSettings::hansen_default(8, 600))
            .unwrap()
            .minimize(&problem, RunOptions::seeded(6))
            .unwrap();
        for i in (1..8).step_by(2) {
            assert_eq!(r.best_values[i].to_bits(), 5.08f64.to_bits(), "{:?}", r.best_values);
        }
        assert!(r.best_cost < 1e-6, "{}", r.best_cost);
    }

    #[test]
    fn settings_are_validated() {
        let t = || CmaesSettings::hansen_default(3, 10);
        assert!(matches!(
            Cmaes::new(CmaesSettings { population_size: 3, ..t() }),
            Err(EvoOptError::InvalidSetting { setting: "population_size", .. })
        ));
        assert!(matches!(
            Cmaes::new(CmaesSettings { initial_step: 0.0, ..t() }),
            Err(EvoOptError::InvalidSetting { setting: "initial_step", .. })
        ));
        assert!(matches!(
            Cmaes::new(CmaesSettings { generations: 0, ..t() }),
            Err(EvoOptError::InvalidSetting { setting: "generations", .. })
        ));
    }
}
