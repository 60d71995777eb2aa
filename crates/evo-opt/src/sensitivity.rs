//! Global sensitivity analysis of a [`Problem`]'s cost over its
//! [`SearchSpace`]: Morris elementary effects and Sobol indices.
//!
//! # Factors
//! Every variable of the space is a factor, mapped from the unit interval:
//! - a continuous variable `[lower, upper]` takes `lower + u (upper - lower)`;
//! - a discrete variable with `m` values is sampled **uniformly over its
//!   index**: Sobol takes index `floor(u m)` (clamped to `m - 1`), Morris
//!   takes index `round(u (m - 1))` of its grid level `u`.
//!
//! To hold a variable fixed, give the analysis a problem whose space leaves it
//! out (a wrapper that inserts the fixed value in [`Problem::param`]).
//!
//! # Determinism
//! All random numbers (sample matrices, trajectories, bootstrap resamples)
//! are drawn from one [`Rng`] seeded by the caller, in a fixed order and
//! outside the parallel section; the costs are evaluated on rayon (if
//! `parallel`) and collected in sample order. The result is bit-identical for
//! any thread count.
//!
//! # Infeasible samples
//! A cost of `+inf` (or NaN, counted with them) marks an infeasible sample.
//! - Morris: an elementary effect with an infeasible end point is dropped;
//!   the indices of a variable are over its remaining effects
//!   ([`MorrisIndex::effects`]), and the dropped ones are counted.
//! - Sobol: a base row `j` is dropped with its whole Saltelli block (`A_j`,
//!   `B_j` and every `AB_j^(i)`) if any of its `k + 2` costs is infeasible,
//!   so that every estimator is over the same rows; the count is reported.
//!
//! The indices then describe the cost *restricted to feasible samples*; when
//! many samples are infeasible, analyse the feasibility indicator
//! separately (a problem whose cost is `1` for an infeasible design, `0`
//! otherwise).
//!
//! A cost error or `-inf` aborts with [`EvoOptError::SampleCost`].
//!
//! # Example
//! ```
//! use evo_opt::sensitivity::{SobolSettings, sobol};
//! use evo_opt::{FnProblem, SearchSpace};
//! // f = x0 + 0 * x1: all the variance is x0's.
//! let problem = FnProblem::new(SearchSpace::uniform(2, 0.0, 1.0)?, |x: &[f64]| x[0]);
//! let r = sobol(&problem, &SobolSettings { base_samples: 4096, ..SobolSettings::default() }, 3)?;
//! assert!((r.indices[0].total - 1.0).abs() < 0.1);
//! assert!(r.indices[0].total_ci[0] < 1.0 && 1.0 < r.indices[0].total_ci[1]);
//! assert!(r.indices[1].total.abs() < 1e-12);
//! # Ok::<(), evo_opt::EvoOptError>(())
//! ```

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{EvoOptError, Problem, Rng, SearchSpace, UnboundedCost, Variable};

/// Maps a point of the unit cube to values in problem units (module docs).
fn unit_to_values(space: &SearchSpace, unit: &[f64], morris_grid: bool) -> Vec<f64> {
    space
        .variables()
        .iter()
        .zip(unit)
        .map(|(v, &u)| match v {
            Variable::Continuous { lower, upper, .. } => {
                (lower + u * (upper - lower)).clamp(*lower, *upper)
            }
            Variable::Discrete { values, .. } => {
                let m = values.len();
                let k = if morris_grid {
                    (u * (m - 1) as f64).round() as usize
                } else {
                    (u * m as f64).floor() as usize
                };
                values[k.min(m - 1)]
            }
        })
        .collect()
}

/// A point of a [`MorrisTrajectory`] (unit cube) in `space`'s units, as
/// [`morris`] maps it before it evaluates the cost: a continuous variable
/// linearly over its bounds, a discrete one to the nearest of its values on
/// the Morris grid.
pub fn morris_point_values(space: &SearchSpace, unit: &[f64]) -> Vec<f64> {
    unit_to_values(space, unit, true)
}

/// Costs of `points` (unit cube), in order; NaN becomes `+inf`. Returns the
/// costs and the number of NaN costs.
fn evaluate<P: Problem>(
    problem: &P,
    points: &[Vec<f64>],
    morris_grid: bool,
    parallel: bool,
) -> Result<(Vec<f64>, usize), EvoOptError> {
    let one = |u: &Vec<f64>| -> Result<f64, P::Error> {
        let values = unit_to_values(problem.space(), u, morris_grid);
        problem.cost(&problem.param(&values))
    };
    let raw: Vec<Result<f64, P::Error>> = if parallel {
        points.par_iter().map(one).collect()
    } else {
        points.iter().map(one).collect()
    };
    let mut nan = 0;
    let mut costs = Vec::with_capacity(raw.len());
    for (sample, r) in raw.into_iter().enumerate() {
        let c = r.map_err(|e| EvoOptError::SampleCost { sample, source: Box::new(e) })?;
        if c == f64::NEG_INFINITY {
            return Err(EvoOptError::SampleCost { sample, source: Box::new(UnboundedCost) });
        }
        if c.is_nan() {
            nan += 1;
            costs.push(f64::INFINITY);
        } else {
            costs.push(c);
        }
    }
    Ok((costs, nan))
}

fn variable_names(space: &SearchSpace) -> Vec<String> {
    space.variables().iter().map(|v| v.name().to_owned()).collect()
}

// ---------------------------------------------------------------------------
// Morris
// ---------------------------------------------------------------------------

/// Settings of [`morris`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MorrisSettings {
    /// Number of trajectories `r` (each costs `k + 1` evaluations), `>= 2`.
    pub trajectories: usize,
    /// Number of grid levels `p` per factor, even and `>= 2`; the step is
    /// `Delta = p / (2 (p - 1))` of the range (Morris 1991).
    pub levels: usize,
    /// Evaluate the samples on rayon.
    pub parallel: bool,
}

impl Default for MorrisSettings {
    /// `r = 20`, `p = 4` (Campolongo et al. 2007, Saltelli et al. 2008 §3.3),
    /// parallel.
    fn default() -> Self {
        Self { trajectories: 20, levels: 4, parallel: true }
    }
}

/// Morris indices of one variable, in units of the cost per unit of the
/// variable's *normalised* range (a step of the whole range is `1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MorrisIndex {
    /// The variable's name.
    pub name: String,
    /// Mean elementary effect `mu` (Morris 1991).
    pub mu: f64,
    /// Mean absolute elementary effect `mu*` (Campolongo et al. 2007).
    pub mu_star: f64,
    /// Standard deviation of the elementary effects (`n - 1` denominator;
    /// `0` with fewer than two effects): interaction or non-linearity.
    pub sigma: f64,
    /// Elementary effects kept (feasible at both ends).
    pub effects: usize,
}

/// Result of [`morris`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MorrisResult {
    /// One entry per variable, in search-space order.
    pub indices: Vec<MorrisIndex>,
    /// The settings used.
    pub settings: MorrisSettings,
    /// Cost evaluations, `r (k + 1)`.
    pub evaluations: usize,
    /// Infeasible evaluations (`+inf` or NaN).
    pub infeasible_evaluations: usize,
    /// NaN costs (counted in `infeasible_evaluations` too).
    pub nan_evaluations: usize,
    /// Elementary effects dropped for an infeasible end point.
    pub dropped_effects: usize,
}

impl MorrisResult {
    /// Variable indices sorted by decreasing `mu*` (ties by index).
    #[must_use]
    pub fn ranking(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.indices.len()).collect();
        order.sort_by(|&a, &b| {
            self.indices[b].mu_star.total_cmp(&self.indices[a].mu_star).then(a.cmp(&b))
        });
        order
    }
}

/// One trajectory of a Morris design, in normalised units (`[0, 1]` per
/// factor): its `k + 1` points and, for each move from one point to the
/// next, the factor moved and its signed step.
#[derive(Debug, Clone, PartialEq)]
pub struct MorrisTrajectory {
    /// The points, the start first.
    pub points: Vec<Vec<f64>>,
    /// Per move `(factor, signed step)`; the elementary effect of the move
    /// is `(f(points[s + 1]) - f(points[s])) / step`.
    pub moves: Vec<(usize, f64)>,
}

/// The trajectories [`morris`] evaluates for `k` factors with `settings`
/// and `seed` (the same random draws, in the same order), for a caller
/// that evaluates them itself (per-trajectory effects, bootstrap intervals,
/// several cost terms from one simulation). `settings` is taken as valid
/// ([`morris`] checks it): an even `levels >= 2`.
pub fn morris_trajectories(
    k: usize,
    settings: &MorrisSettings,
    seed: u64,
) -> Vec<MorrisTrajectory> {
    let p = settings.levels.max(2);
    let grid = (p - 1) as f64;
    let delta_levels = p / 2; // Delta = p / (2 (p - 1)) is p/2 grid steps.
    let delta = delta_levels as f64 / grid;
    let mut rng = Rng::seed_from_u64(seed);
    (0..settings.trajectories)
        .map(|_| {
            let base: Vec<usize> = (0..k).map(|_| rng.below(p - delta_levels)).collect();
            let up: Vec<bool> = (0..k).map(|_| rng.next_u64() & 1 == 1).collect();
            let mut order: Vec<usize> = (0..k).collect();
            for i in (1..k).rev() {
                let j = rng.below(i + 1);
                order.swap(i, j);
            }
            let mut x: Vec<f64> = (0..k)
                .map(|i| (base[i] + if up[i] { 0 } else { delta_levels }) as f64 / grid)
                .collect();
            let mut points = Vec::with_capacity(k + 1);
            points.push(x.clone());
            let mut moves = Vec::with_capacity(k);
            for &i in &order {
                x[i] = (base[i] + if up[i] { delta_levels } else { 0 }) as f64 / grid;
                points.push(x.clone());
                moves.push((i, if up[i] { delta } else { -delta }));
            }
            MorrisTrajectory { points, moves }
        })
        .collect()
}

/// Morris elementary-effects screening (Morris 1991, with the `mu*` of
/// Campolongo et al. 2007) of `problem`'s cost over its whole search space.
///
/// Each trajectory starts at a random grid point `x*` (levels `0, 1/(p-1),
/// ..., 1 - Delta`), draws a random direction per factor and a random factor
/// order, and moves one factor at a time by `Delta`: for direction `+` from
/// `x*_i` to `x*_i + Delta`, for `-` from `x*_i + Delta` to `x*_i`. The
/// elementary effect is `(f(after) - f(before)) / step`, with the signed step
/// in normalised units.
///
/// # Errors
/// [`EvoOptError::InvalidSetting`] for `trajectories < 2` or `levels` odd or
/// `< 2`; [`EvoOptError::SampleCost`] for a cost error or `-inf`.
pub fn morris<P: Problem>(
    problem: &P,
    settings: &MorrisSettings,
    seed: u64,
) -> Result<MorrisResult, EvoOptError> {
    if settings.trajectories < 2 {
        return Err(EvoOptError::InvalidSetting {
            setting: "trajectories",
            value: settings.trajectories.to_string(),
            reason: "needs at least 2 trajectories",
        });
    }
    if settings.levels < 2 || !settings.levels.is_multiple_of(2) {
        return Err(EvoOptError::InvalidSetting {
            setting: "levels",
            value: settings.levels.to_string(),
            reason: "needs an even number of levels >= 2",
        });
    }
    let space = problem.space();
    let k = space.dim();
    let plan = morris_trajectories(k, settings, seed);
    let points: Vec<Vec<f64>> = plan.iter().flat_map(|t| t.points.iter().cloned()).collect();
    let moves: Vec<(usize, f64)> = plan.iter().flat_map(|t| t.moves.iter().copied()).collect();
    let (costs, nan) = evaluate(problem, &points, true, settings.parallel)?;

    let mut effects: Vec<Vec<f64>> = vec![Vec::new(); k];
    let mut dropped = 0;
    for t in 0..settings.trajectories {
        for s in 0..k {
            let (i, step) = moves[t * k + s];
            let (before, after) = (costs[t * (k + 1) + s], costs[t * (k + 1) + s + 1]);
            if before.is_finite() && after.is_finite() {
                effects[i].push((after - before) / step);
            } else {
                dropped += 1;
            }
        }
    }
    let names = variable_names(space);
    let indices = effects
        .iter()
        .zip(names)
        .map(|(e, name)| {
            let n = e.len();
            if n == 0 {
                return MorrisIndex {
                    name,
                    mu: f64::NAN,
                    mu_star: f64::NAN,
                    sigma: f64::NAN,
                    effects: 0,
                };
            }
            let mu = e.iter().sum::<f64>() / n as f64;
            let mu_star = e.iter().map(|x| x.abs()).sum::<f64>() / n as f64;
            let sigma = if n > 1 {
                (e.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
            } else {
                0.0
            };
            MorrisIndex { name, mu, mu_star, sigma, effects: n }
        })
        .collect();
    Ok(MorrisResult {
        indices,
        settings: *settings,
        evaluations: costs.len(),
        infeasible_evaluations: costs.iter().filter(|c| **c == f64::INFINITY).count(),
        nan_evaluations: nan,
        dropped_effects: dropped,
    })
}

// ---------------------------------------------------------------------------
// Sobol
// ---------------------------------------------------------------------------

/// Settings of [`sobol`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SobolSettings {
    /// Base sample size `N` (rows of `A` and `B`), `>= 2`; the analysis costs
    /// `N (k + 2)` evaluations.
    pub base_samples: usize,
    /// Bootstrap resamples of the rows for the confidence intervals (`0`: no
    /// intervals, they are reported as NaN).
    pub bootstrap_resamples: usize,
    /// Confidence level of the percentile bootstrap intervals, in `(0, 1)`.
    pub confidence_level: f64,
    /// Evaluate the samples on rayon.
    pub parallel: bool,
}

impl Default for SobolSettings {
    /// `N = 1024`, 500 bootstrap resamples, 95 % intervals, parallel.
    fn default() -> Self {
        Self {
            base_samples: 1024,
            bootstrap_resamples: 500,
            confidence_level: 0.95,
            parallel: true,
        }
    }
}

/// Sobol indices of one variable with their bootstrap intervals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SobolIndex {
    /// The variable's name.
    pub name: String,
    /// First-order index `S_i` (Saltelli et al. 2010, Table 2 (b)).
    pub first_order: f64,
    /// Percentile bootstrap interval of `S_i`, `[low, high]`.
    pub first_order_ci: [f64; 2],
    /// Total-effect index `S_Ti` (Jansen 1999, Saltelli et al. 2010 Table 2 (f)).
    pub total: f64,
    /// Percentile bootstrap interval of `S_Ti`, `[low, high]`.
    pub total_ci: [f64; 2],
}

/// Result of [`sobol`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SobolResult {
    /// One entry per variable, in search-space order.
    pub indices: Vec<SobolIndex>,
    /// The settings used.
    pub settings: SobolSettings,
    /// Cost evaluations, `N (k + 2)`.
    pub evaluations: usize,
    /// Infeasible evaluations (`+inf` or NaN).
    pub infeasible_evaluations: usize,
    /// NaN costs (counted in `infeasible_evaluations` too).
    pub nan_evaluations: usize,
    /// Base rows dropped with their whole block for an infeasible cost.
    pub dropped_rows: usize,
    /// Rows the indices are computed from, `N - dropped_rows`.
    pub used_rows: usize,
    /// Mean of the cost over the `A` and `B` samples of the used rows.
    pub mean: f64,
    /// Variance of the cost over the `A` and `B` samples of the used rows
    /// (the denominator of every index).
    pub variance: f64,
}

/// The two estimators over a list of rows.
fn sobol_estimates(
    rows: &[usize],
    f_a: &[f64],
    f_b: &[f64],
    f_ab: &[Vec<f64>],
) -> (Vec<f64>, Vec<f64>, f64, f64) {
    let n = rows.len() as f64;
    let mean = rows.iter().map(|&j| f_a[j] + f_b[j]).sum::<f64>() / (2.0 * n);
    let variance =
        rows.iter().map(|&j| (f_a[j] - mean).powi(2) + (f_b[j] - mean).powi(2)).sum::<f64>()
            / (2.0 * n - 1.0);
    let mut first = Vec::with_capacity(f_ab.len());
    let mut total = Vec::with_capacity(f_ab.len());
    for ab in f_ab {
        let v1 = rows.iter().map(|&j| f_b[j] * (ab[j] - f_a[j])).sum::<f64>() / n;
        let vt = rows.iter().map(|&j| (f_a[j] - ab[j]).powi(2)).sum::<f64>() / (2.0 * n);
        first.push(v1 / variance);
        total.push(vt / variance);
    }
    (first, total, mean, variance)
}

/// Percentile of sorted data (linear interpolation between order statistics).
fn percentile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (pos - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Sobol first-order and total indices of `problem`'s cost over its whole
/// search space: the Saltelli et al. (2010) design (`A`, `B` and `k`
/// matrices `AB^(i)`, `A` with column `i` from `B`) on pseudo-random uniform
/// samples of the crate's [`Rng`], first order
/// `S_i = mean(f(B) (f(AB^(i)) - f(A))) / V` and total (Jansen)
/// `S_Ti = mean((f(A) - f(AB^(i)))^2) / (2 V)`, `V` the variance of `f(A)`
/// and `f(B)` together. Confidence intervals: percentile bootstrap over the
/// used rows (`bootstrap_resamples` resamples at `confidence_level`).
///
/// Draw order: `A` row by row, then `B` row by row, then the bootstrap row
/// indices resample by resample.
///
/// # Errors
/// [`EvoOptError::InvalidSetting`] for `base_samples < 2` or a level outside
/// `(0, 1)`; [`EvoOptError::SampleCost`] for a cost error or `-inf`.
/// If fewer than two rows survive, or the cost is constant over them, the
/// indices are NaN (reported, not an error).
pub fn sobol<P: Problem>(
    problem: &P,
    settings: &SobolSettings,
    seed: u64,
) -> Result<SobolResult, EvoOptError> {
    if settings.base_samples < 2 {
        return Err(EvoOptError::InvalidSetting {
            setting: "base_samples",
            value: settings.base_samples.to_string(),
            reason: "needs at least 2 base samples",
        });
    }
    if !(settings.confidence_level > 0.0 && settings.confidence_level < 1.0) {
        return Err(EvoOptError::InvalidSetting {
            setting: "confidence_level",
            value: settings.confidence_level.to_string(),
            reason: "must be in (0, 1)",
        });
    }
    let space = problem.space();
    let k = space.dim();
    let n = settings.base_samples;
    let mut rng = Rng::seed_from_u64(seed);
    let a: Vec<Vec<f64>> = (0..n).map(|_| (0..k).map(|_| rng.next_f64()).collect()).collect();
    let b: Vec<Vec<f64>> = (0..n).map(|_| (0..k).map(|_| rng.next_f64()).collect()).collect();
    // Sample order: A, B, AB^(0), ..., AB^(k-1), each row by row.
    let mut points = Vec::with_capacity(n * (k + 2));
    points.extend(a.iter().cloned());
    points.extend(b.iter().cloned());
    for i in 0..k {
        for j in 0..n {
            let mut x = a[j].clone();
            x[i] = b[j][i];
            points.push(x);
        }
    }
    let (costs, nan) = evaluate(problem, &points, false, settings.parallel)?;
    let f_a = &costs[..n];
    let f_b = &costs[n..2 * n];
    let f_ab: Vec<Vec<f64>> = (0..k).map(|i| costs[(2 + i) * n..(3 + i) * n].to_vec()).collect();
    let rows: Vec<usize> = (0..n)
        .filter(|&j| {
            f_a[j].is_finite() && f_b[j].is_finite() && f_ab.iter().all(|ab| ab[j].is_finite())
        })
        .collect();
    let names = variable_names(space);
    let nan_ci = [f64::NAN, f64::NAN];
    let (first, total, mean, variance) = if rows.len() >= 2 {
        sobol_estimates(&rows, f_a, f_b, &f_ab)
    } else {
        (vec![f64::NAN; k], vec![f64::NAN; k], f64::NAN, f64::NAN)
    };
    let mut cis = vec![(nan_ci, nan_ci); k];
    if settings.bootstrap_resamples > 0 && rows.len() >= 2 {
        let m = rows.len();
        let mut boot_first = vec![Vec::with_capacity(settings.bootstrap_resamples); k];
        let mut boot_total = vec![Vec::with_capacity(settings.bootstrap_resamples); k];
        let mut resample = vec![0; m];
        for _ in 0..settings.bootstrap_resamples {
            for r in &mut resample {
                *r = rows[rng.below(m)];
            }
            let (s1, st, _, _) = sobol_estimates(&resample, f_a, f_b, &f_ab);
            for i in 0..k {
                boot_first[i].push(s1[i]);
                boot_total[i].push(st[i]);
            }
        }
        let alpha = 1.0 - settings.confidence_level;
        for i in 0..k {
            boot_first[i].sort_by(f64::total_cmp);
            boot_total[i].sort_by(f64::total_cmp);
            let ci = |s: &[f64]| [percentile(s, alpha / 2.0), percentile(s, 1.0 - alpha / 2.0)];
            cis[i] = (ci(&boot_first[i]), ci(&boot_total[i]));
        }
    }
    let indices = names
        .into_iter()
        .enumerate()
        .map(|(i, name)| SobolIndex {
            name,
            first_order: first[i],
            first_order_ci: cis[i].0,
            total: total[i],
            total_ci: cis[i].1,
        })
        .collect();
    Ok(SobolResult {
        indices,
        settings: *settings,
        evaluations: costs.len(),
        infeasible_evaluations: costs.iter().filter(|c| **c == f64::INFINITY).count(),
        nan_evaluations: nan,
        dropped_rows: n - rows.len(),
        used_rows: rows.len(),
        mean,
        variance,
    })
}

#[cfg(test)]
mod tests;
