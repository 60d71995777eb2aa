//! What [`AdaptiveRosenbrock`] integrates with and how: the method, the
//! tolerances, the step limits and the Jacobian reuse.

#[cfg(doc)]
use super::{AdaptiveRosenbrock, Ros2, Ros34pw2};
use crate::{OdeError, check_positive};

/// Which W-method [`AdaptiveRosenbrock`] integrates with.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum RosenbrockMethod {
    /// [`Ros2`]: second order, 2 stages (3 right-hand sides per step plus
    /// the Jacobian's), error estimate `O(h²)`.
    #[default]
    Ros2,
    /// [`Ros34pw2`]: third order, 4 stages (5 right-hand sides per step
    /// plus the Jacobian's), error estimate `O(h³)`.
    Ros34pw2,
}

/// Options of [`AdaptiveRosenbrock`].
#[derive(Debug, Clone, PartialEq)]
pub struct RosenbrockOptions {
    /// Relative tolerance (dimensionless), > 0.
    pub rtol: f64,
    /// Absolute tolerance per component (state units), each > 0: one value
    /// for every component, or one per component.
    pub atol: Vec<f64>,
    /// First step (s).
    pub initial_step_s: f64,
    /// Largest step allowed (s).
    pub max_step_s: f64,
    /// Budget of accepted plus rejected steps; exceeding it is
    /// [`OdeError::TooManySteps`].
    pub max_steps: usize,
    /// Accepted steps a Jacobian is reused for (>= 1); it is also refreshed
    /// after a rejection and on [`AdaptiveRosenbrock::invalidate_jacobian`].
    pub jacobian_every: usize,
}

impl RosenbrockOptions {
    /// Options with the given tolerances, a first step of 1e-4 s, no step
    /// limit, a budget of 100 000 steps and a Jacobian reused for up to 10
    /// accepted steps.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol: vec![atol],
            initial_step_s: 1e-4,
            max_step_s: f64::INFINITY,
            max_steps: 100_000,
            jacobian_every: 10,
        }
    }

    pub(super) fn validate(&self, dim: usize) -> Result<(), OdeError> {
        check_positive("rtol", self.rtol)?;
        check_positive("initial_step_s", self.initial_step_s)?;
        if self.max_step_s.is_nan() || self.max_step_s <= 0.0 {
            return Err(OdeError::InvalidOption {
                parameter: "max_step_s",
                value: self.max_step_s,
                reason: "must be > 0",
            });
        }
        if self.atol.len() != 1 && self.atol.len() != dim {
            return Err(OdeError::InvalidOption {
                parameter: "atol",
                value: self.atol.len() as f64,
                reason: "needs one value or one per state",
            });
        }
        for &a in &self.atol {
            check_positive("atol", a)?;
        }
        for (parameter, value) in
            [("max_steps", self.max_steps), ("jacobian_every", self.jacobian_every)]
        {
            if value == 0 {
                return Err(OdeError::InvalidOption {
                    parameter,
                    value: 0.0,
                    reason: "must be >= 1",
                });
            }
        }
        Ok(())
    }

    /// The weighted RMS norm of the local error estimate `error` of a step
    /// from `y` to `y_new` (see the module docs).
    pub(super) fn error_norm(&self, error: &[f64], y: &[f64], y_new: &[f64]) -> f64 {
        let per_state = self.atol.len() != 1;
        let mut sum = 0.0;
        for i in 0..error.len() {
            let atol = if per_state { self.atol[i] } else { self.atol[0] };
            let scale = atol + self.rtol * y[i].abs().max(y_new[i].abs());
            sum += (error[i] / scale).powi(2);
        }
        (sum / error.len().max(1) as f64).sqrt()
    }
}
