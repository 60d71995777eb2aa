//! Local refinement of a candidate: Nelder-Mead over the continuous
//! variables of a [`Problem`]'s mixed search space, the discrete variables
//! frozen at the candidate's values.
//!
//! Not in the thesis. The population optimizers find a basin; the polish
//! tells whether the point they stopped at is a local minimum, and moves to
//! it when it is not. The simplex is MATLAB's `fminsearch`
//! ([`crate::nelder_mead`]); the search-space box is enforced by a `+inf`
//! cost outside it, so every evaluated point is a valid candidate. Rounds
//! restart the simplex from the best point (a fresh simplex escapes a
//! collapsed one), until a round improves the cost by no more than
//! [`PolishOptions::min_round_improvement`], the round limit or the
//! evaluation budget is reached.

use std::cell::RefCell;

use crate::error::UnboundedCost;
use crate::nelder_mead::{self, NelderMeadOptions};
use crate::{EvoOptError, Problem, Variable};

/// Coordinates the simplex moves in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum PolishScaling {
    /// Problem units: `fminsearch`'s initial simplex steps 5 % of each
    /// nonzero coordinate (0.00025 for a zero one).
    ProblemUnits,
    /// Each continuous variable mapped to `[0, 1]` over its bounds (a
    /// variable with `lower == upper` stays at its bound), so that the
    /// simplex steps and `tol_x` are relative to the box: suited to
    /// variables of very different magnitudes (Table VIII's stiffnesses of
    /// `1e5` N/m next to a threshold of `0.05` m).
    UnitBox,
}

/// How a [`polish()`] runs.
#[derive(Debug, Clone, PartialEq)]
pub struct PolishOptions {
    /// Options of each Nelder-Mead round (tolerances in the coordinates of
    /// [`PolishOptions::scaling`], iteration and evaluation limits per round).
    pub nelder_mead: NelderMeadOptions,
    /// Coordinates of the simplex.
    pub scaling: PolishScaling,
    /// Maximum number of rounds (0 counts as 1).
    pub max_rounds: usize,
    /// A new round starts only if the previous one lowered the cost by more
    /// than this (cost units).
    pub min_round_improvement: f64,
    /// Budget of evaluations over the whole polish, the evaluation of the
    /// start included (counted as [`Polished::evaluations`]). A round gets at most what is left (and at most its
    /// own [`NelderMeadOptions::max_evaluations`]); as in `fminsearch`, the
    /// last iteration of a round may go past its limit by at most `n + 1`
    /// evaluations (`n` continuous variables).
    pub max_evaluations: usize,
}

/// Result of [`polish()`].
#[derive(Debug, Clone, PartialEq)]
pub struct Polished {
    /// The polished candidate in problem units, discrete values as in the
    /// start.
    pub values: Vec<f64>,
    /// Its cost; never above the start's.
    pub cost: f64,
    /// Evaluations spent, the start's included: every simplex point counts,
    /// also one outside the box (which costs `+inf` without calling the
    /// problem).
    pub evaluations: usize,
    /// Nelder-Mead rounds run.
    pub rounds: usize,
}

/// Polishes `start` (problem units, as [`crate::OptimizationResult::best_values`])
/// by Nelder-Mead over the continuous variables, the discrete ones frozen,
/// inside the search-space bounds.
///
/// Returns the start itself if no evaluated point is better, and the start
/// unchanged with its cost if the space has no continuous variable.
///
/// # Errors
/// [`EvoOptError::InvalidStart`] if `start` has the wrong length, a
/// continuous value outside its bounds or a discrete value not in its list;
/// [`EvoOptError::InvalidSetting`] for a bad tolerance or limit, a zero
/// budget or a NaN `min_round_improvement`; [`EvoOptError::PolishCost`] if
/// the cost returns an error or `-inf` (the error is its source).
///
/// # Example
/// ```
/// use evo_opt::nelder_mead::NelderMeadOptions;
/// use evo_opt::{polish, FnProblem, PolishOptions, PolishScaling, SearchSpace, Variable};
/// let space = SearchSpace::new(vec![
///     Variable::continuous("x", -5.0, 5.0),
///     Variable::discrete("n", vec![1.0, 2.0, 3.0]),
/// ])?;
/// let problem = FnProblem::new(space, |v: &[f64]| (v[0] - 1.5).powi(2) + v[1]);
/// let options = PolishOptions {
///     nelder_mead: NelderMeadOptions { tol_x: 1e-10, tol_fun: 1e-12, ..NelderMeadOptions::default() },
///     scaling: PolishScaling::ProblemUnits,
///     max_rounds: 3,
///     min_round_improvement: 0.0,
///     max_evaluations: 1000,
/// };
/// let p = polish(&problem, &[4.0, 2.0], &options)?;
/// assert!((p.values[0] - 1.5).abs() < 1e-6 && p.values[1] == 2.0);
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
pub fn polish<P: Problem>(
    problem: &P,
    start: &[f64],
    options: &PolishOptions,
) -> Result<Polished, EvoOptError> {
    let space = problem.space();
    // Checks length, bounds and set membership.
    space.encode(start, "polish start")?;
    if options.max_evaluations == 0 {
        return Err(EvoOptError::InvalidSetting {
            setting: "max_evaluations",
            value: "0".into(),
            reason: "must be at least 1",
        });
    }
    if options.min_round_improvement.is_nan() {
        return Err(EvoOptError::InvalidSetting {
            setting: "min_round_improvement",
            value: "NaN".into(),
            reason: "must be a number",
        });
    }
    // Continuous variables: index in the space and bounds.
    let free: Vec<(usize, f64, f64)> = space
        .variables()
        .iter()
        .enumerate()
        .filter_map(|(i, v)| match v {
            Variable::Continuous { lower, upper, .. } => Some((i, *lower, *upper)),
            _ => None,
        })
        .collect();
    let unit = options.scaling == PolishScaling::UnitBox;
    let to_simplex = |values: &[f64]| -> Vec<f64> {
        free.iter()
            .map(|&(i, lo, hi)| {
                let v = values[i];
                match (unit, hi > lo) {
                    (false, _) => v,
                    (true, true) => (v - lo) / (hi - lo),
                    (true, false) => 0.0,
                }
            })
            .collect()
    };
    // `None` outside the box.
    let to_values = |x: &[f64]| -> Option<Vec<f64>> {
        let mut values = start.to_vec();
        for (&(i, lo, hi), &xi) in free.iter().zip(x) {
            if unit {
                if !(0.0..=1.0).contains(&xi) {
                    return None;
                }
                values[i] = lo + xi * (hi - lo);
            } else {
                if !(xi >= lo && xi <= hi) {
                    return None;
                }
                values[i] = xi;
            }
        }
        Some(values)
    };

    // The first failure (cost error or -inf) stops further evaluations.
    let failure: RefCell<Option<(usize, Box<dyn std::error::Error + Send + Sync>)>> =
        RefCell::new(None);
    let calls = RefCell::new(0usize);
    let evaluate = |values: &[f64]| -> f64 {
        if failure.borrow().is_some() {
            return f64::INFINITY;
        }
        *calls.borrow_mut() += 1;
        let n = *calls.borrow();
        match problem.cost(&problem.param(values)) {
            Ok(c) if c == f64::NEG_INFINITY => {
                *failure.borrow_mut() = Some((n, Box::new(UnboundedCost)));
                f64::INFINITY
            }
            Ok(c) => c,
            Err(e) => {
                *failure.borrow_mut() = Some((n, Box::new(e)));
                f64::INFINITY
            }
        }
    };
    let failed = || match failure.borrow_mut().take() {
        Some((evaluation, source)) => Err(EvoOptError::PolishCost { evaluation, source }),
        None => Ok(()),
    };

    let mut best = start.to_vec();
    let start_cost = evaluate(start);
    failed()?;
    let mut evaluations = 1;
    let mut best_cost = if start_cost.is_nan() { f64::INFINITY } else { start_cost };
    let mut rounds = 0;
    if !free.is_empty() {
        let per_round = options.nelder_mead.max_evaluations.unwrap_or(200 * free.len());
        while rounds < options.max_rounds.max(1) {
            let left = options.max_evaluations.saturating_sub(evaluations);
            if left == 0 {
                break;
            }
            let nm = NelderMeadOptions {
                max_evaluations: Some(per_round.min(left)),
                ..options.nelder_mead.clone()
            };
            let f = |x: &[f64]| to_values(x).map_or(f64::INFINITY, |v| evaluate(&v));
            let r = nelder_mead::minimize(f, &to_simplex(&best), &nm)?;
            failed()?;
            rounds += 1;
            evaluations += r.evaluations;
            let improved = best_cost - r.cost;
            if r.cost < best_cost
                && let Some(values) = to_values(&r.x)
            {
                best = values;
                best_cost = r.cost;
            }
            if improved.is_nan() || improved <= options.min_round_improvement {
                break;
            }
        }
    }
    Ok(Polished { values: best, cost: best_cost, evaluations, rounds })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FnProblem, SearchSpace};
    use approx::assert_abs_diff_eq;

    fn tight(scaling: PolishScaling) -> PolishOptions {
        PolishOptions {
            nelder_mead: NelderMeadOptions {
                tol_x: 1e-12,
                tol_fun: 1e-14,
                max_iterations: Some(5000),
                max_evaluations: Some(5000),
            },
            scaling,
            max_rounds: 5,
            min_round_improvement: 0.0,
            max_evaluations: 20_000,
        }
    }

    /// Shifted Rosenbrock in (x, y) plus a discrete offset `(k - 3)^2`:
    /// known minimum 0 at (x, y) = (1.2, 1.44), k = 3.
    fn mixed() -> FnProblem<impl Fn(&[f64]) -> f64 + Sync> {
        let space = SearchSpace::new(vec![
            Variable::continuous("x", -2.0, 3.0),
            Variable::discrete("k", vec![1.0, 2.0, 3.0, 4.0]),
            Variable::continuous("y", -2.0, 3.0),
        ])
        .unwrap();
        FnProblem::new(space, |v: &[f64]| {
            let (x, k, y) = (v[0] - 0.2, v[1], v[2] - 0.44);
            100.0 * (y - x * x).powi(2) + (1.0 - x).powi(2) + (k - 3.0).powi(2)
        })
    }

    #[test]
    fn reaches_the_known_minimum_with_the_discrete_variable_at_its_optimum() {
        for scaling in [PolishScaling::ProblemUnits, PolishScaling::UnitBox] {
            let p = polish(&mixed(), &[-1.0, 3.0, 2.0], &tight(scaling)).unwrap();
            assert_abs_diff_eq!(p.values[0], 1.2, epsilon = 1e-6);
            assert_abs_diff_eq!(p.values[2], 1.44, epsilon = 1e-6);
            assert_eq!(p.values[1].to_bits(), 3.0f64.to_bits());
            assert!(p.cost < 1e-12, "{scaling:?}: {p:?}");
            assert!(p.evaluations <= 20_000 + 3);
        }
    }

    /// With `k` frozen at 1 the minimum over (x, y) is the same point, at
    /// cost `(1 - 3)^2 = 4`: the discrete value never moves.
    #[test]
    fn discrete_variable_frozen_elsewhere_stays() {
        let p = polish(&mixed(), &[-1.0, 1.0, 2.0], &tight(PolishScaling::UnitBox)).unwrap();
        assert_eq!(p.values[1].to_bits(), 1.0f64.to_bits());
        assert_abs_diff_eq!(p.cost, 4.0, epsilon = 1e-12);
        assert_abs_diff_eq!(p.values[0], 1.2, epsilon = 1e-6);
    }

    /// A minimum outside the box: the polish stops on the bound, never past it.
    #[test]
    fn respects_bounds() {
        let space = SearchSpace::new(vec![
            Variable::continuous("x", 0.0, 1.0),
            Variable::continuous("y", 0.0, 1.0),
        ])
        .unwrap();
        let problem =
            FnProblem::new(space, |v: &[f64]| (v[0] - 2.0).powi(2) + (v[1] - 0.5).powi(2));
        for scaling in [PolishScaling::ProblemUnits, PolishScaling::UnitBox] {
            let p = polish(&problem, &[0.3, 0.3], &tight(scaling)).unwrap();
            assert!(p.values[0] <= 1.0 && p.values[0] > 1.0 - 1e-6, "{scaling:?}: {p:?}");
            assert_abs_diff_eq!(p.values[1], 0.5, epsilon = 1e-6);
        }
    }

    /// The budget caps the evaluations (plus at most one iteration's overshoot).
    #[test]
    fn evaluation_budget_is_kept() {
        let options = PolishOptions { max_evaluations: 40, ..tight(PolishScaling::ProblemUnits) };
        let p = polish(&mixed(), &[-1.0, 3.0, 2.0], &options).unwrap();
        assert!(p.evaluations >= 40 && p.evaluations <= 40 + 3, "{}", p.evaluations);
        assert!(p.cost > 1e-6, "40 evaluations cannot solve Rosenbrock: {p:?}");
    }

    #[test]
    fn bad_starts_and_cost_errors_are_typed() {
        let o = tight(PolishScaling::UnitBox);
        assert!(matches!(
            polish(&mixed(), &[0.0, 2.5, 0.0], &o),
            Err(EvoOptError::InvalidStart { .. })
        ));
        assert!(matches!(
            polish(&mixed(), &[9.0, 2.0, 0.0], &o),
            Err(EvoOptError::InvalidStart { .. })
        ));
        assert!(matches!(polish(&mixed(), &[0.0, 2.0], &o), Err(EvoOptError::InvalidStart { .. })));

        #[derive(Debug, thiserror::Error)]
        #[error("stride file missing")]
        struct Missing;
        struct Failing(SearchSpace);
        impl Problem for Failing {
            type Param = Vec<f64>;
            type Error = Missing;
            fn space(&self) -> &SearchSpace {
                &self.0
            }
            fn param(&self, v: &[f64]) -> Vec<f64> {
                v.to_vec()
            }
            fn cost(&self, p: &Vec<f64>) -> Result<f64, Missing> {
                if p[0] > 0.52 { Err(Missing) } else { Ok(-p[0]) }
            }
        }
        let problem = Failing(SearchSpace::uniform(1, 0.0, 1.0).unwrap());
        let e = polish(&problem, &[0.5], &o).unwrap_err();
        assert!(matches!(e, EvoOptError::PolishCost { evaluation: 2.., .. }), "{e:?}");
        let source = std::error::Error::source(&e).expect("the problem's error is kept");
        assert!(source.downcast_ref::<Missing>().is_some(), "{source}");
    }
}
