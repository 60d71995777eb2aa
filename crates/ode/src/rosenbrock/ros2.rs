//! ROS2 (Verwer, Spee, Blom and Hundsdorfer 1999): a second-order
//! Rosenbrock W-method with the linearly implicit Euler step as its
//! embedded first-order solution.

use super::{EmbeddedPair, Linearization, check_step};
use crate::{OdeError, OdeSystem, first_non_finite};

/// `γ = 1 + 1/√2`, the diagonal of ROS2's `Γ`.
const GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// The ROS2 stepper with its work buffers (no allocation per step), taking
/// steps of a size the caller chooses.
#[derive(Debug, Clone)]
pub struct Ros2 {
    pub(super) lin: Linearization,
    f0: Vec<f64>,
    f1: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    stage: Vec<f64>,
}

impl Ros2 {
    /// A stepper for `dim` states that refreshes the Jacobian every
    /// `refresh_every` steps (1 = every step; 0 is taken as 1).
    pub fn new(dim: usize, refresh_every: usize) -> Self {
        Self {
            lin: Linearization::new(dim, refresh_every),
            f0: vec![0.0; dim],
            f1: vec![0.0; dim],
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            stage: vec![0.0; dim],
        }
    }

    /// Declares which states the right-hand side depends on
    /// (`feeds_back[j] == false`: column `j` of the Jacobian is identically
    /// zero, so it is not differenced). Saves one right-hand side per such
    /// state and Jacobian, and the linear algebra shrinks to the states that
    /// feed back: with `J`'s passive columns zero, `W` is block triangular,
    /// so only its `m x m` block of feeding-back states is factored and the
    /// passive states follow by substitution, `x_p = b_p + γ h J_pd x_d`.
    ///
    /// # Errors
    /// [`OdeError::DimensionMismatch`] if the mask's length is not the
    /// dimension.
    pub fn with_jacobian_columns(mut self, feeds_back: &[bool]) -> Result<Self, OdeError> {
        self.lin.set_columns(feeds_back)?;
        Ok(self)
    }

    /// Jacobian refresh period (steps).
    pub fn refresh_every(&self) -> usize {
        self.lin.refresh_every
    }

    /// Forces a Jacobian refresh at the next step (call after a discrete
    /// change of the system, such as a gain switch).
    pub fn invalidate(&mut self) {
        self.lin.invalidate();
    }

    /// Right-hand-side evaluations so far (including Jacobian columns).
    pub fn rhs_calls(&self) -> usize {
        self.lin.rhs_calls
    }

    /// Jacobian evaluations so far.
    pub fn jacobian_evaluations(&self) -> usize {
        self.lin.jacobians
    }

    /// Advances `y` from `t` to `t + h` in place.
    ///
    /// # Errors
    /// [`OdeError::DimensionMismatch`], [`OdeError::InvalidStepSize`], or
    /// [`OdeError::NonFiniteState`] if the new state (or `W`) is not finite.
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<(), OdeError> {
        check_step(self.lin.n, sys, y.len(), h)?;
        self.lin.prepare_step(sys, t, y, &mut self.f0);
        self.stages(sys, t, y, h)?;
        for (yi, (k1, k2)) in y.iter_mut().zip(self.k1.iter().zip(&self.k2)) {
            *yi += h * (1.5 * k1 + 0.5 * k2);
        }
        match first_non_finite(y) {
            Some(index) => Err(OdeError::NonFiniteState { t: t + h, index }),
            None => Ok(()),
        }
    }

    /// Both stages at `(t, y)` (with `f0 = f(t, y)` already evaluated):
    /// factors `W` if `h` or `J` changed, leaves `k1`, `k2`.
    fn stages<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        h: f64,
    ) -> Result<(), OdeError> {
        let n = self.lin.n;
        let gh = GAMMA * h;
        self.lin.ensure_factored(gh, t)?;
        for i in 0..n {
            self.k1[i] = self.f0[i] + gh * self.lin.f_t[i];
        }
        self.lin.solve(&mut self.k1);
        for i in 0..n {
            self.stage[i] = y[i] + h * self.k1[i];
        }
        sys.rhs(t + h, &self.stage, &mut self.f1);
        self.lin.rhs_calls += 1;
        for i in 0..n {
            self.k2[i] = self.f1[i] - 2.0 * self.k1[i] - gh * self.lin.f_t[i];
        }
        self.lin.solve(&mut self.k2);
        Ok(())
    }
}

impl EmbeddedPair for Ros2 {
    const ESTIMATE_ORDER: u32 = 2;

    fn parts(&mut self) -> (&mut Linearization, &mut [f64]) {
        (&mut self.lin, &mut self.f0)
    }

    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        h: f64,
        y_new: &mut [f64],
        error: &mut [f64],
    ) -> Result<(), OdeError> {
        self.stages(sys, t, y, h)?;
        for i in 0..self.lin.n {
            let (k1, k2) = (self.k1[i], self.k2[i]);
            y_new[i] = y[i] + h * (1.5 * k1 + 0.5 * k2);
            error[i] = 0.5 * h * (k1 + k2);
        }
        Ok(())
    }
}
