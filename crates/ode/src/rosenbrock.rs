//! Linearly implicit (Rosenbrock W-) methods for stiff systems: ROS2
//! (second order) and ROS34PW2 (third order), with fixed steps ([`Ros2`],
//! [`Ros34pw2`]) or error-controlled adaptive steps
//! ([`AdaptiveRosenbrock`]).
//!
//! # Methods
//! Both are W-methods: with `W = I - γ h J` their order holds for **any**
//! matrix `J`, so a forward-difference Jacobian of `f` is reused over
//! several steps (and only refreshed when a step is rejected, when it is
//! `jacobian_every` steps old, or after a discrete change of the system).
//! With the exact Jacobian both are L-stable, so fast modes are damped
//! instead of amplified.
//!
//! ROS2 of Verwer, Spee, Blom and Hundsdorfer (1999), `γ = 1 + 1/√2`:
//!
//! ```text
//! W k1 = f(t, y) + γ h f_t
//! W k2 = f(t + h, y + h k1) - 2 k1 - γ h f_t
//! y_{n+1} = y_n + 3/2 h k1 + 1/2 h k2
//! ```
//!
//! ROS34PW2 of Rang and Angermann (2005): four stages, `γ = 0.43586652…`,
//! third order, stiffly accurate, with an embedded second-order solution;
//! see [`Ros34pw2`].
//!
//! `f_t` (the explicit time dependence) is a forward difference in time,
//! evaluated at every step (one right-hand side): it is the last column of
//! the Jacobian of the autonomized system `(y, t)' = (f, 1)`, so a stale one
//! would keep the classical order, but on a stiff problem driven by a moving
//! target (`f_t ~ λ`) its error enters the stages undamped (ROS2 with `f_t`
//! refreshed with `J` every 50 steps on Prothero–Robinson, λ = -1e6,
//! h = 1e-2: error 6.1e-4 instead of 1.5e-5). Without any `f_t` the methods
//! drop to first order on non-autonomous stiff problems (the
//! Prothero–Robinson test).
//!
//! # Linear algebra
//! Columns of `J` declared zero ([`Ros2::with_jacobian_columns`]: states
//! nothing depends on, such as energy accumulators) are not differenced, and
//! `W` is then block triangular: only its block of feeding-back states is
//! factored (LU with partial pivoting), the passive states follow by
//! substitution. `W` is refactored whenever `γ h` changes.
//!
//! # Error control
//! The difference between the method's solution and its embedded one of
//! one order less is the local error estimate `e`, measured in the weighted
//! RMS norm `sqrt(mean((e_i / (atol_i + rtol max(|y_i|, |y_new_i|)))²))`. A
//! step is accepted when the norm is at most 1; the next step is
//! `h · clamp(0.9 err^(-1/q), 0.2, 5)` with `q` the order of the estimate
//! (`e = O(h^q)`: 2 for ROS2, 3 for ROS34PW2), no increase right after a
//! rejection, and `h` kept when the factor is within 1-1.2, so that `W` is
//! not refactored for a marginal gain (as in Hairer and Wanner's RADAU5). A
//! rejected step re-evaluates a Jacobian that was not computed at the
//! current point before retrying, so reuse never costs accuracy, only the
//! rejected attempt. The tolerances are per component, so quantities of
//! different units (angles, velocities, accumulated energies) each get their
//! own absolute tolerance: putting an energy accumulator in the error norm
//! is what makes an integrated energy trustworthy to its stated tolerance.
//!
//! ROS2's embedded solution is the linearly implicit Euler step
//! `ŷ = y_n + h k1` (Verwer et al. 1999, §2), so `e = h (k1 + k2) / 2`.
//!
//! # References
//! - J. G. Verwer, E. J. Spee, J. G. Blom, W. Hundsdorfer, "A second-order
//!   Rosenbrock method applied to photochemical dispersion problems", SIAM J.
//!   Sci. Comput. 20(4), 1999.
//! - J. Rang, L. Angermann, "New Rosenbrock W-methods of order 3 for partial
//!   differential algebraic equations of index 1", BIT Numer. Math. 45,
//!   2005 (ROS34PW2; the coefficients as in PETSc's `TSROSWRA34PW2`).
//! - E. Hairer, G. Wanner, *Solving Ordinary Differential Equations II*, 2nd
//!   ed., Springer 1996, §IV.7 (Rosenbrock and W-methods, their order
//!   conditions, the transformation avoiding products with `J`,
//!   autonomization) and §IV.8 (step size control, RADAU5).

#![allow(clippy::needless_range_loop, reason = "index loops mirror the matrix and stage equations")]

mod adaptive;
mod linearization;
mod options;
mod ros2;
mod ros34pw2;

pub use adaptive::AdaptiveRosenbrock;
pub use options::{RosenbrockMethod, RosenbrockOptions};
pub use ros2::Ros2;
pub use ros34pw2::Ros34pw2;

use crate::{OdeError, OdeSystem, check_dim};
use linearization::Linearization;

/// Checks a fixed step's arguments.
fn check_step<S: OdeSystem + ?Sized>(
    n: usize,
    sys: &S,
    len: usize,
    h: f64,
) -> Result<(), OdeError> {
    check_dim(n, len)?;
    check_dim(n, sys.dim())?;
    if h.is_finite() && h > 0.0 { Ok(()) } else { Err(OdeError::InvalidStepSize { step_s: h }) }
}

/// A W-method with an embedded solution, as the adaptive driver sees it.
trait EmbeddedPair {
    /// `q` of the local error estimate `e = O(h^q)` (embedded order + 1).
    const ESTIMATE_ORDER: u32;
    /// The linearization and the buffer of `f(t, y)`.
    fn parts(&mut self) -> (&mut Linearization, &mut [f64]);
    /// One step of size `h` from `(t, y)`, with `f(t, y)`, `f_t` and a
    /// Jacobian already in place: writes the new state and the local error
    /// estimate.
    ///
    /// # Errors
    /// [`OdeError::NonFiniteState`] if `W` is singular or not finite.
    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        h: f64,
        y_new: &mut [f64],
        error: &mut [f64],
    ) -> Result<(), OdeError>;
}

#[cfg(test)]
mod tests;
