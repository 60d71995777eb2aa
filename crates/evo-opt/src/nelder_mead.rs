//! Nelder-Mead downhill simplex, step for step as MATLAB's `fminsearch`.
//!
//! The thesis solves its inverse-kinematics least-squares problem with
//! `fminsearch` (Thesis §2.3, "the MATLAB function fminsearch was selected").
//! This module reproduces that algorithm: the Lagarias et al. (1998) variant
//! with reflection, expansion, outside and inside contraction and shrink, the
//! standard coefficients (rho, chi, psi, sigma) = (1, 2, 0.5, 0.5), the
//! `fminsearch` initial simplex (each nonzero coordinate of `x0` moved by 5 %,
//! zero coordinates set to 0.00025), the `TolX`/`TolFun` stopping test (both
//! must hold), and the `MaxIter`/`MaxFunEvals` limits (default `200 * n`).
//!
//! Departure from `fminsearch`: a NaN cost is treated as `+inf` (worse than
//! any finite cost) so that the simplex moves away from it; `fminsearch`
//! leaves NaN ordering to MATLAB's `sort`, which puts NaN last too.
//!
//! # References
//! - J. C. Lagarias, J. A. Reeds, M. H. Wright, P. E. Wright, "Convergence
//!   properties of the Nelder-Mead simplex method in low dimensions",
//!   SIAM J. Optim. 9(1), 1998, pp. 112-147.
//! - MATLAB `fminsearch.m` (The MathWorks), algorithm description in its
//!   documentation, "fminsearch Algorithm".

use crate::EvoOptError;

/// Options of [`minimize`], named as in `fminsearch`'s `optimset`.
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMeadOptions {
    /// Termination tolerance on `x` (`TolX`): the largest coordinate distance
    /// between the best vertex and any other (units of `x`).
    pub tol_x: f64,
    /// Termination tolerance on the cost (`TolFun`): the largest difference
    /// between the best vertex's cost and any other's (units of the cost).
    pub tol_fun: f64,
    /// Maximum number of iterations (`MaxIter`); `None` means `200 * n`.
    pub max_iterations: Option<usize>,
    /// Maximum number of cost evaluations (`MaxFunEvals`); `None` means `200 * n`.
    pub max_evaluations: Option<usize>,
}

impl NelderMeadOptions {
    /// The `fminsearch` defaults: `TolX = TolFun = 1e-4`, `MaxIter =
    /// MaxFunEvals = 200 * n`.
    ///
    /// # Example
    /// ```
    /// let options = evo_opt::nelder_mead::NelderMeadOptions::fminsearch_defaults();
    /// assert!(options.max_iterations.is_none());
    /// ```
    #[must_use]
    pub fn fminsearch_defaults() -> Self {
        Self { tol_x: 1e-4, tol_fun: 1e-4, max_iterations: None, max_evaluations: None }
    }
}

impl Default for NelderMeadOptions {
    fn default() -> Self {
        Self::fminsearch_defaults()
    }
}

/// Result of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMeadResult {
    /// Best vertex found.
    pub x: Vec<f64>,
    /// Cost at `x` (`+inf` if every evaluated point was NaN or infinite).
    pub cost: f64,
    /// Iterations counted as `fminsearch` does (the initial simplex counts as one).
    pub iterations: usize,
    /// Number of cost evaluations.
    pub evaluations: usize,
    /// `true` if `TolX` and `TolFun` were both met; `false` if a limit stopped the run.
    pub converged: bool,
}

/// Standard Nelder-Mead coefficients used by `fminsearch`.
const RHO: f64 = 1.0; // reflection
const CHI: f64 = 2.0; // expansion
const PSI: f64 = 0.5; // contraction
const SIGMA: f64 = 0.5; // shrink
/// `fminsearch`'s relative step for nonzero coordinates of the initial simplex.
const USUAL_DELTA: f64 = 0.05;
/// `fminsearch`'s absolute step for zero coordinates of the initial simplex.
const ZERO_TERM_DELTA: f64 = 0.00025;

/// Minimises `f` from `x0` by the `fminsearch` Nelder-Mead method.
///
/// # Errors
/// [`EvoOptError::InvalidStart`] if `x0` is empty or not finite;
/// [`EvoOptError::InvalidSetting`] if a tolerance is negative or NaN or a
/// limit is zero.
///
/// # Example
/// ```
/// use evo_opt::nelder_mead::{minimize, NelderMeadOptions};
/// let rosenbrock = |x: &[f64]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
/// let result = minimize(rosenbrock, &[-1.2, 1.0], &NelderMeadOptions::default())?;
/// assert!(result.converged);
/// assert!((result.x[0] - 1.0).abs() < 1e-3 && (result.x[1] - 1.0).abs() < 1e-3);
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
pub fn minimize<F: FnMut(&[f64]) -> f64>(
    mut f: F,
    x0: &[f64],
    options: &NelderMeadOptions,
) -> Result<NelderMeadResult, EvoOptError> {
    let n = x0.len();
    if n == 0 {
        return Err(EvoOptError::InvalidStart {
            what: "x0".into(),
            reason: "empty starting point".into(),
        });
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(EvoOptError::InvalidStart {
            what: format!("x0[{i}]"),
            reason: format!("not finite ({})", x0[i]),
        });
    }
    check_tolerance("tol_x", options.tol_x)?;
    check_tolerance("tol_fun", options.tol_fun)?;
    let max_iterations = check_limit("max_iterations", options.max_iterations, n)?;
    let max_evaluations = check_limit("max_evaluations", options.max_evaluations, n)?;

    let mut eval = |x: &[f64], count: &mut usize| {
        *count += 1;
        let c = f(x);
        if c.is_nan() { f64::INFINITY } else { c }
    };
    let mut evaluations = 0usize;

    // Initial simplex (fminsearch): vertex 0 is x0, vertex j+1 perturbs coordinate j.
    let mut vertices: Vec<Vec<f64>> = Vec::with_capacity(n + 1);
    let mut costs: Vec<f64> = Vec::with_capacity(n + 1);
    vertices.push(x0.to_vec());
    costs.push(eval(x0, &mut evaluations));
    for j in 0..n {
        let mut y = x0.to_vec();
        // Exact zero test as in fminsearch (`if y(j) ~= 0`).
        y[j] = if y[j] == 0.0 { ZERO_TERM_DELTA } else { (1.0 + USUAL_DELTA) * y[j] };
        costs.push(eval(&y, &mut evaluations));
        vertices.push(y);
    }
    sort_simplex(&mut vertices, &mut costs);
    let mut iterations = 1usize;
    let mut converged = false;

    let mut xbar = vec![0.0; n];
    let mut xr = vec![0.0; n];
    let mut xe = vec![0.0; n];
    let mut xc = vec![0.0; n];

    while evaluations < max_evaluations && iterations < max_iterations {
        if simplex_converged(&vertices, &costs, options.tol_x, options.tol_fun) {
            converged = true;
            break;
        }
        // Centroid of the n best vertices.
        xbar.iter_mut().for_each(|v| *v = 0.0);
        for vertex in &vertices[..n] {
            for (b, v) in xbar.iter_mut().zip(vertex) {
                *b += v;
            }
        }
        xbar.iter_mut().for_each(|b| *b /= n as f64);
        let worst = vertices[n].clone();

        // Reflection: xr = (1 + rho) xbar - rho v_worst.
        combine(&mut xr, &xbar, &worst, 1.0 + RHO, -RHO);
        let fxr = eval(&xr, &mut evaluations);
        let mut shrink = false;
        if fxr < costs[0] {
            // Expansion: xe = (1 + rho chi) xbar - rho chi v_worst.
            combine(&mut xe, &xbar, &worst, 1.0 + RHO * CHI, -RHO * CHI);
            let fxe = eval(&xe, &mut evaluations);
            if fxe < fxr {
                vertices[n].copy_from_slice(&xe);
                costs[n] = fxe;
            } else {
                vertices[n].copy_from_slice(&xr);
                costs[n] = fxr;
            }
        } else if fxr < costs[n - 1] {
            vertices[n].copy_from_slice(&xr);
            costs[n] = fxr;
        } else if fxr < costs[n] {
            // Outside contraction: xc = (1 + psi rho) xbar - psi rho v_worst.
            combine(&mut xc, &xbar, &worst, 1.0 + PSI * RHO, -PSI * RHO);
            let fxc = eval(&xc, &mut evaluations);
            if fxc <= fxr {
                vertices[n].copy_from_slice(&xc);
                costs[n] = fxc;
            } else {
                shrink = true;
            }
        } else {
            // Inside contraction: xcc = (1 - psi) xbar + psi v_worst.
            combine(&mut xc, &xbar, &worst, 1.0 - PSI, PSI);
            let fxcc = eval(&xc, &mut evaluations);
            if fxcc < costs[n] {
                vertices[n].copy_from_slice(&xc);
                costs[n] = fxcc;
            } else {
                shrink = true;
            }
        }
        if shrink {
            // v_j = v_best + sigma (v_j - v_best), j = 1..n.
            let best = vertices[0].clone();
            for j in 1..=n {
                for (v, b) in vertices[j].iter_mut().zip(&best) {
                    *v = b + SIGMA * (*v - b);
                }
                costs[j] = eval(&vertices[j], &mut evaluations);
            }
        }
        sort_simplex(&mut vertices, &mut costs);
        iterations += 1;
    }
    // fminsearch tests convergence only at the top of the loop; a run that hit a
    // limit exactly when the simplex had converged is still reported as converged.
    if !converged {
        converged = simplex_converged(&vertices, &costs, options.tol_x, options.tol_fun);
    }
    Ok(NelderMeadResult {
        x: vertices.swap_remove(0),
        cost: costs[0],
        iterations,
        evaluations,
        converged,
    })
}

/// `out = a * x + b * y`, element-wise.
fn combine(out: &mut [f64], x: &[f64], y: &[f64], a: f64, b: f64) {
    for ((o, xi), yi) in out.iter_mut().zip(x).zip(y) {
        *o = a * xi + b * yi;
    }
}

/// Stable sort of the vertices by cost, as MATLAB's `sort` (NaN already mapped to +inf).
fn sort_simplex(vertices: &mut Vec<Vec<f64>>, costs: &mut Vec<f64>) {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
    let sorted_v: Vec<Vec<f64>> = order.iter().map(|&i| std::mem::take(&mut vertices[i])).collect();
    let sorted_c: Vec<f64> = order.iter().map(|&i| costs[i]).collect();
    *vertices = sorted_v;
    *costs = sorted_c;
}

/// `fminsearch`'s stopping test:
/// `max|fv(1) - fv(2:n+1)| <= max(TolFun, 10 eps(fv(1)))` and
/// `max|v(:,2:n+1) - v(:,1)| <= max(TolX, 10 eps(max(v(:,1))))`.
fn simplex_converged(vertices: &[Vec<f64>], costs: &[f64], tol_x: f64, tol_fun: f64) -> bool {
    let f_best = costs[0];
    let f_spread = costs[1..].iter().map(|c| (c - f_best).abs()).fold(0.0, f64::max);
    // An infinite spread (inf - inf is NaN) never counts as converged.
    if f_spread.is_nan() || f_spread > tol_fun.max(10.0 * eps(f_best)) {
        return false;
    }
    let best = &vertices[0];
    let x_spread = vertices[1..]
        .iter()
        .flat_map(|v| v.iter().zip(best).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max);
    let max_best = best.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    x_spread <= tol_x.max(10.0 * eps(max_best))
}

/// MATLAB `eps(x)`: the distance from `|x|` to the next larger double.
fn eps(x: f64) -> f64 {
    let a = x.abs();
    if !a.is_finite() {
        return f64::NAN;
    }
    if a < f64::MIN_POSITIVE {
        return f64::from_bits(1); // smallest subnormal
    }
    f64::from_bits(a.to_bits() + 1) - a
}

fn check_tolerance(setting: &'static str, value: f64) -> Result<(), EvoOptError> {
    if value.is_nan() || value < 0.0 {
        return Err(EvoOptError::InvalidSetting {
            setting,
            value: format!("{value}"),
            reason: "must be a non-negative number",
        });
    }
    Ok(())
}

fn check_limit(
    setting: &'static str,
    value: Option<usize>,
    n: usize,
) -> Result<usize, EvoOptError> {
    match value {
        Some(0) => Err(EvoOptError::InvalidSetting {
            setting,
            value: "0".into(),
            reason: "must be at least 1",
        }),
        Some(v) => Ok(v),
        None => Ok(200 * n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn rosenbrock(x: &[f64]) -> f64 {
        100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2)
    }

    /// Rosenbrock from the classic start (-1.2, 1) with the default options.
    /// MATLAB's `fminsearch` documentation example prints x = [1.0000 1.0000],
    /// fval = 8.1777e-10, 85 iterations and 159 function evaluations: the same
    /// sequence of simplex moves must give the same counts exactly, and the
    /// cost to the 5 printed digits. Any change in coefficients, initial simplex,
    /// tie rules or stopping test changes the counts.
    #[test]
    fn rosenbrock_from_classic_start() {
        let r = minimize(rosenbrock, &[-1.2, 1.0], &NelderMeadOptions::default()).unwrap();
        assert!(r.converged, "{r:?}");
        assert_abs_diff_eq!(r.x[0], 1.0, epsilon = 1e-3);
        assert_abs_diff_eq!(r.x[1], 1.0, epsilon = 1e-3);
        assert_abs_diff_eq!(r.cost, 8.1777e-10, epsilon = 0.00005e-10);
        assert_eq!(r.iterations, 85);
        assert_eq!(r.evaluations, 159);
    }

    /// Tighter tolerances give the optimum to 1e-8 on Rosenbrock.
    #[test]
    fn rosenbrock_tight_tolerances() {
        let options = NelderMeadOptions {
            tol_x: 1e-10,
            tol_fun: 1e-14,
            max_iterations: Some(5000),
            max_evaluations: Some(10_000),
        };
        let r = minimize(rosenbrock, &[-1.2, 1.0], &options).unwrap();
        assert!(r.converged, "{r:?}");
        assert_abs_diff_eq!(r.x[0], 1.0, epsilon = 1e-8);
        assert_abs_diff_eq!(r.x[1], 1.0, epsilon = 1e-8);
    }

    /// Shifted, scaled quadratic in 4-D with a zero coordinate in x0 (exercises
    /// the 0.00025 initial step): optimum at c, cost 3.
    #[test]
    fn quadratic_4d() {
        let c = [1.5, -2.0, 0.25, 3.0];
        let w = [1.0, 10.0, 0.5, 2.0];
        let f = |x: &[f64]| {
            3.0 + x.iter().zip(&c).zip(&w).map(|((xi, ci), wi)| wi * (xi - ci).powi(2)).sum::<f64>()
        };
        let options = NelderMeadOptions {
            tol_x: 1e-9,
            tol_fun: 1e-12,
            max_iterations: Some(4000),
            max_evaluations: Some(8000),
        };
        let r = minimize(f, &[0.0, 0.0, 1.0, 1.0], &options).unwrap();
        assert!(r.converged, "{r:?}");
        for (xi, ci) in r.x.iter().zip(&c) {
            assert_abs_diff_eq!(*xi, *ci, epsilon = 1e-6);
        }
        assert_abs_diff_eq!(r.cost, 3.0, epsilon = 1e-10);
    }

    /// The initial simplex is fminsearch's: evaluations of the first n + 1
    /// points are x0, then x0 with coordinate j scaled by 1.05 or set to 0.00025.
    #[test]
    fn initial_simplex_matches_fminsearch() {
        let mut seen: Vec<Vec<f64>> = Vec::new();
        let options =
            NelderMeadOptions { max_evaluations: Some(3), ..NelderMeadOptions::default() };
        let _ = minimize(
            |x| {
                seen.push(x.to_vec());
                x.iter().map(|v| v * v).sum()
            },
            &[2.0, 0.0],
            &options,
        )
        .unwrap();
        assert_eq!(seen.len(), 3);
        assert_eq!(seen[0], vec![2.0, 0.0]);
        assert_abs_diff_eq!(seen[1][0], 2.1, epsilon = 1e-15);
        assert_abs_diff_eq!(seen[1][1], 0.0, epsilon = 0.0);
        assert_abs_diff_eq!(seen[2][0], 2.0, epsilon = 0.0);
        assert_abs_diff_eq!(seen[2][1], 0.00025, epsilon = 0.0);
    }

    /// The evaluation limit stops the run and is reported as not converged.
    #[test]
    fn evaluation_limit_stops_unconverged() {
        let options =
            NelderMeadOptions { max_evaluations: Some(20), ..NelderMeadOptions::default() };
        let r = minimize(rosenbrock, &[-1.2, 1.0], &options).unwrap();
        assert!(!r.converged);
        // fminsearch may overshoot MaxFunEvals by at most one iteration (n + 2 evaluations).
        assert!(r.evaluations >= 20 && r.evaluations <= 20 + 4, "{}", r.evaluations);
    }

    /// NaN costs are treated as +inf: a cost that is NaN for x0 < 0 still lets
    /// the search reach the optimum at 1 on the feasible side.
    #[test]
    fn nan_cost_treated_as_infinite() {
        let f = |x: &[f64]| if x[0] < 0.5 { f64::NAN } else { (x[0] - 1.0).powi(2) };
        let r = minimize(f, &[0.6], &NelderMeadOptions::default()).unwrap();
        assert!(r.cost.is_finite());
        assert_abs_diff_eq!(r.x[0], 1.0, epsilon = 1e-3);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let f = |x: &[f64]| x[0];
        let d = NelderMeadOptions::default();
        assert!(matches!(minimize(f, &[], &d), Err(EvoOptError::InvalidStart { .. })));
        assert!(matches!(minimize(f, &[f64::NAN], &d), Err(EvoOptError::InvalidStart { .. })));
        let bad = NelderMeadOptions { tol_x: -1.0, ..d.clone() };
        assert!(matches!(
            minimize(f, &[1.0], &bad),
            Err(EvoOptError::InvalidSetting { setting: "tol_x", .. })
        ));
        let bad = NelderMeadOptions { max_iterations: Some(0), ..d };
        assert!(matches!(
            minimize(f, &[1.0], &bad),
            Err(EvoOptError::InvalidSetting { setting: "max_iterations", .. })
        ));
    }

    #[test]
    fn eps_matches_matlab() {
        assert_abs_diff_eq!(eps(1.0), f64::EPSILON, epsilon = 0.0);
        assert_abs_diff_eq!(eps(-2.0), 2.0 * f64::EPSILON, epsilon = 0.0);
    }
}
