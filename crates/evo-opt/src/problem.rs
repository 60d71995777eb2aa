//! The optimization problem trait and a closure adapter.

use std::convert::Infallible;
use std::fmt::Display;

use crate::SearchSpace;

/// A minimisation problem.
///
/// `cost` returns `Ok(c)`: lower is better; `f64::INFINITY` marks an infeasible
/// or diverged candidate (the thesis' penalty, §3.3.1 and §5.5) and the run
/// goes on; a NaN cost is treated as `+inf` and counted in the history.
/// `Err(e)` means the evaluation itself is broken (for example a missing data
/// file) and aborts the run with [`crate::EvoOptError::Cost`]. Map a simulation
/// that diverges to `Ok(f64::INFINITY)`, not to `Err`.
///
/// The optimizers evaluate candidates in parallel, so `cost` takes `&self`
/// and the problem is `Sync`. For runs that are reproducible whatever the
/// thread count, `cost` must be a pure function of its argument.
pub trait Problem: Sync {
    /// The typed parameter the cost is computed from.
    type Param;
    /// The error of a broken evaluation.
    type Error: Display;

    /// The search space (bounds and discrete sets).
    fn space(&self) -> &SearchSpace;

    /// Builds the parameter from values in problem units, one per variable of
    /// [`Problem::space`], discrete values already resolved.
    fn param(&self, values: &[f64]) -> Self::Param;

    /// Cost of a parameter (lower is better).
    ///
    /// # Errors
    /// Whatever makes the evaluation impossible; see the trait documentation.
    fn cost(&self, param: &Self::Param) -> Result<f64, Self::Error>;
}

/// A [`Problem`] from a search space and a closure over the decoded values.
///
/// # Example
/// ```
/// use evo_opt::{FnProblem, Problem, SearchSpace};
/// let sphere = FnProblem::new(SearchSpace::uniform(3, -5.0, 5.0)?, |x: &[f64]| x.iter().map(|v| v * v).sum());
/// assert_eq!(sphere.cost(&vec![1.0, 2.0, 0.0]), Ok(5.0));
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
#[derive(Debug, Clone)]
pub struct FnProblem<F> {
    space: SearchSpace,
    f: F,
}

impl<F: Fn(&[f64]) -> f64 + Sync> FnProblem<F> {
    /// Wraps `f`, which receives the decoded values.
    pub fn new(space: SearchSpace, f: F) -> Self {
        Self { space, f }
    }
}

impl<F: Fn(&[f64]) -> f64 + Sync> Problem for FnProblem<F> {
    type Param = Vec<f64>;
    type Error = Infallible;

    fn space(&self) -> &SearchSpace {
        &self.space
    }

    fn param(&self, values: &[f64]) -> Vec<f64> {
        values.to_vec()
    }

    fn cost(&self, param: &Vec<f64>) -> Result<f64, Infallible> {
        Ok((self.f)(param))
    }
}
