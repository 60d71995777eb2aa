//! `ode`: the integrators every simulation in regen-leg shares.
//!
//! Four methods, one system trait:
//!
//! - [`Rk4`], the classical fixed-step fourth-order Runge–Kutta method.
//!   Deterministic and allocation-free per step, it is what optimization loops
//!   use (a cost evaluation must not depend on adaptive step decisions).
//!   [`integrate_rk4`] runs it over an interval with an observer.
//! - [`Dopri5`], the adaptive Dormand–Prince 5(4) pair of Hairer, Nørsett and
//!   Wanner with its fourth-order dense output, and [`solve_dopri5`], which adds
//!   event location (gait events, contact onset, state-machine switches) on
//!   the dense output.
//! - [`Ros2`] and [`Ros34pw2`], linearly implicit (Rosenbrock W-) methods
//!   for stiff systems (closed loops with high gains): ROS2 of Verwer et al.
//!   (second order) and ROS34PW2 of Rang and Angermann (third order), with
//!   fixed steps, or error-controlled in [`AdaptiveRosenbrock`] (embedded
//!   solutions, per-component absolute tolerances, Jacobian reuse).
//!
//! A system is anything implementing [`OdeSystem`]; a closure can be wrapped
//! with [`from_fn`]. Every step checks that the new state is finite and
//! returns [`OdeError::NonFiniteState`] otherwise, so a diverging simulation
//! is reported, never a silent NaN.
//!
//! # Why our own crate
//! What the workspace needs is narrow: allocation-free steps on plain `&[f64]`
//! state (optimization loops run them ~10^7 times), bit-reproducible
//! fixed-step results, and dense output with event location on the same
//! interface. The two methods are short and fully specified by Hairer,
//! Nørsett and Wanner, and are tested here against closed-form solutions, so
//! owning them costs less than adapting a general crate's types and
//! allocation model (see `docs/ARCHITECTURE.md`).
//!
//! # Example
//! ```
//! use ode::{from_fn, integrate_rk4};
//! // Exponential decay y' = -y, y(0) = 1.
//! let decay = from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
//! let run = integrate_rk4(&decay, 0.0, &[1.0], 1.0, 1e-3, |_, _| std::ops::ControlFlow::Continue(()))?;
//! assert!((run.y_final[0] - (-1.0f64).exp()).abs() < 1e-12);
//! # Ok::<(), ode::OdeError>(())
//! ```
//!
//! # References
//! - E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential
//!   Equations I*, 2nd ed., Springer 1993, §II.4–II.6 (DOPRI5, dense output,
//!   step size control) and the `dopri5.f` coefficients.
//! - J. G. Verwer, E. J. Spee, J. G. Blom, W. Hundsdorfer, "A second-order
//!   Rosenbrock method applied to photochemical dispersion problems", SIAM J.
//!   Sci. Comput. 20(4), 1999 (ROS2 and its embedded first-order estimate).
//! - J. Rang, L. Angermann, "New Rosenbrock W-methods of order 3 for partial
//!   differential algebraic equations of index 1", BIT Numer. Math. 45,
//!   2005 (ROS34PW2).
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

mod dopri5;
mod error;
mod rk4;
mod rosenbrock;

pub use dopri5::solve_dopri5;
pub use dopri5::{
    Direction, Dopri5, Dopri5Options, Dopri5Solution, Event, EventFunction, EventHit, StopReason,
};
pub use error::OdeError;

/// What a typical program using the integrators writes.
pub mod prelude {
    pub use crate::{
        AdaptiveRosenbrock, Dopri5, Dopri5Options, OdeError, OdeSystem, Rk4, RosenbrockMethod,
        RosenbrockOptions, from_fn, integrate_rk4, solve_dopri5,
    };
}

pub use rk4::{Rk4, Rk4Run, integrate_rk4};
pub use rosenbrock::{AdaptiveRosenbrock, Ros2, Ros34pw2, RosenbrockMethod, RosenbrockOptions};

/// A system of first-order ordinary differential equations `y' = f(t, y)`.
pub trait OdeSystem {
    /// Number of states (length of `y`).
    fn dim(&self) -> usize;
    /// Writes `f(t, y)` into `dydt` (both of length [`OdeSystem::dim`]).
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]);
}

impl<T: OdeSystem + ?Sized> OdeSystem for &T {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        (**self).rhs(t, y, dydt);
    }
}

/// A closure seen as an [`OdeSystem`]; made by [`from_fn`].
#[derive(Debug, Clone, Copy)]
pub struct FnSystem<F> {
    dim: usize,
    f: F,
}

/// Wraps a closure `f(t, y, dydt)` of `dim` states as an [`OdeSystem`].
pub fn from_fn<F: Fn(f64, &[f64], &mut [f64])>(dim: usize, f: F) -> FnSystem<F> {
    FnSystem { dim, f }
}

impl<F: Fn(f64, &[f64], &mut [f64])> OdeSystem for FnSystem<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        (self.f)(t, y, dydt);
    }
}

/// The smallest step (s) distinguishable from rounding at time `t_s`,
/// `16 eps max(|t|, 1)`: a step this short is an underflow, and an end time
/// this close is already reached (two event times computed differently that
/// mean the same instant). Drivers that stop at their own event times use
/// it to tell "reached" from "still ahead" as the steppers do.
///
/// ```
/// assert!(ode::roundoff_s(10.0) > 0.0);
/// assert_eq!(ode::roundoff_s(0.5), ode::roundoff_s(1.0));
/// ```
pub fn roundoff_s(t_s: f64) -> f64 {
    16.0 * f64::EPSILON * t_s.abs().max(1.0)
}

/// Returns the index of the first non-finite entry of `y`, if any.
fn first_non_finite(y: &[f64]) -> Option<usize> {
    y.iter().position(|v| !v.is_finite())
}

/// An option that must be finite and positive.
fn check_positive(parameter: &'static str, value: f64) -> Result<(), OdeError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(OdeError::InvalidOption { parameter, value, reason: "must be finite and > 0" })
    }
}

fn check_dim(expected: usize, found: usize) -> Result<(), OdeError> {
    if expected == found { Ok(()) } else { Err(OdeError::DimensionMismatch { expected, found }) }
}
