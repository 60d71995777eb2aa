//! The error-controlled driver of the W-methods (see the parent module's
//! "Error control").

use super::{EmbeddedPair, Linearization, Ros2, Ros34pw2, RosenbrockMethod, RosenbrockOptions};
use crate::{OdeError, OdeSystem, check_dim, first_non_finite, roundoff_s};

/// `err^(1/q)` for the step size controller (exact roots for q = 2, 3).
fn error_root(err: f64, q: u32) -> f64 {
    match q {
        2 => err.sqrt(),
        3 => err.cbrt(),
        _ => err.powf(1.0 / f64::from(q)),
    }
}

/// The method-specific stepper of an [`AdaptiveRosenbrock`].
#[derive(Debug, Clone)]
enum Core {
    Ros2(Ros2),
    Ros34pw2(Ros34pw2),
}

impl Core {
    fn parts(&mut self) -> (&mut Linearization, &mut [f64]) {
        match self {
            Core::Ros2(c) => c.parts(),
            Core::Ros34pw2(c) => c.parts(),
        }
    }

    fn lin(&self) -> &Linearization {
        match self {
            Core::Ros2(c) => &c.lin,
            Core::Ros34pw2(c) => &c.lin,
        }
    }

    fn estimate_order(&self) -> u32 {
        match self {
            Core::Ros2(_) => Ros2::ESTIMATE_ORDER,
            Core::Ros34pw2(_) => Ros34pw2::ESTIMATE_ORDER,
        }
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
        match self {
            Core::Ros2(c) => c.attempt(sys, t, y, h, y_new, error),
            Core::Ros34pw2(c) => c.attempt(sys, t, y, h, y_new, error),
        }
    }
}

/// One error-controlled W-method integration in progress (ROS2 or
/// ROS34PW2, see [`RosenbrockMethod`]): call [`AdaptiveRosenbrock::step`]
/// until it reaches the end time. The system may be replaced between steps
/// (a switched controller); call [`AdaptiveRosenbrock::invalidate_jacobian`]
/// when it changes.
///
/// # Example
/// ```
/// use ode::{AdaptiveRosenbrock, RosenbrockMethod, RosenbrockOptions, from_fn};
/// // A stiff linear decay towards cos t (Prothero–Robinson, λ = -1e5).
/// let sys = from_fn(1, |t, y: &[f64], dy: &mut [f64]| dy[0] = -1e5 * (y[0] - t.cos()) - t.sin());
/// for method in [RosenbrockMethod::Ros2, RosenbrockMethod::Ros34pw2] {
///     let options = RosenbrockOptions::with_tolerances(1e-6, 1e-8);
///     let mut ros = AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], method, options)?;
///     while ros.t() < 2.0 {
///         ros.step(&sys, 2.0)?;
///     }
///     assert!((ros.y()[0] - 2f64.cos()).abs() < 1e-5);
///     assert!(ros.accepted_steps() < 2_000);
/// }
/// # Ok::<(), ode::OdeError>(())
/// ```
#[derive(Debug, Clone)]
pub struct AdaptiveRosenbrock {
    core: Core,
    options: RosenbrockOptions,
    t: f64,
    y: Vec<f64>,
    y_new: Vec<f64>,
    error: Vec<f64>,
    h: f64,
    last_h: f64,
    /// Time before the last accepted step while it can be undone (its state
    /// is then in `y_new`).
    undo_t: Option<f64>,
    /// `f0` and (if fresh) the Jacobian are those of the current point.
    f0_current: bool,
    jacobian_current: bool,
    last_rejected: bool,
    accepted_steps: usize,
    rejected_steps: usize,
}

impl AdaptiveRosenbrock {
    /// Starts at `(t0, y0)` with `method`.
    ///
    /// # Errors
    /// Invalid options, a `y0` of the wrong length, or a non-finite `y0`.
    pub fn new<S: OdeSystem + ?Sized>(
        system: &S,
        t0: f64,
        y0: &[f64],
        method: RosenbrockMethod,
        options: RosenbrockOptions,
    ) -> Result<Self, OdeError> {
        check_dim(system.dim(), y0.len())?;
        options.validate(y0.len())?;
        if let Some(index) = first_non_finite(y0) {
            return Err(OdeError::NonFiniteState { t: t0, index });
        }
        let n = y0.len();
        let core = match method {
            RosenbrockMethod::Ros2 => Core::Ros2(Ros2::new(n, options.jacobian_every)),
            RosenbrockMethod::Ros34pw2 => Core::Ros34pw2(Ros34pw2::new(n, options.jacobian_every)),
        };
        Ok(Self {
            core,
            h: options.initial_step_s.min(options.max_step_s),
            last_h: 0.0,
            undo_t: None,
            options,
            t: t0,
            y: y0.to_vec(),
            y_new: vec![0.0; n],
            error: vec![0.0; n],
            f0_current: false,
            jacobian_current: false,
            last_rejected: false,
            accepted_steps: 0,
            rejected_steps: 0,
        })
    }

    /// The method.
    pub fn method(&self) -> RosenbrockMethod {
        match self.core {
            Core::Ros2(_) => RosenbrockMethod::Ros2,
            Core::Ros34pw2(_) => RosenbrockMethod::Ros34pw2,
        }
    }

    /// Current time (s).
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Accepted steps so far.
    pub fn accepted_steps(&self) -> usize {
        self.accepted_steps
    }

    /// Rejected steps so far.
    pub fn rejected_steps(&self) -> usize {
        self.rejected_steps
    }

    /// Right-hand-side evaluations so far (including Jacobian columns).
    pub fn rhs_calls(&self) -> usize {
        self.core.lin().rhs_calls
    }

    /// Jacobian evaluations so far.
    pub fn jacobian_evaluations(&self) -> usize {
        self.core.lin().jacobians
    }

    /// Size of the last accepted step (s; 0 before the first).
    pub fn last_step_s(&self) -> f64 {
        self.last_h
    }

    /// The step size the controller proposes next (s).
    pub fn proposed_step_s(&self) -> f64 {
        self.h
    }

    /// The largest step allowed (s).
    pub fn max_step_s(&self) -> f64 {
        self.options.max_step_s
    }

    /// Changes the largest step allowed (s), e.g. to locate an event the last
    /// step jumped over.
    ///
    /// # Errors
    /// [`OdeError::InvalidOption`] unless `max_step_s > 0`.
    pub fn set_max_step_s(&mut self, max_step_s: f64) -> Result<(), OdeError> {
        if max_step_s.is_nan() || max_step_s <= 0.0 {
            return Err(OdeError::InvalidOption {
                parameter: "max_step_s",
                value: max_step_s,
                reason: "must be > 0",
            });
        }
        self.options.max_step_s = max_step_s;
        Ok(())
    }

    /// Takes back the last accepted step (its work stays counted): the
    /// integration is again at the time and state before it, to be redone,
    /// e.g. with a smaller [`AdaptiveRosenbrock::set_max_step_s`] when the
    /// step jumped over a discrete event. Only the last step can be undone,
    /// and only before the next [`AdaptiveRosenbrock::step`]; returns whether
    /// it was.
    pub fn undo_last_step(&mut self) -> bool {
        let Some(t) = self.undo_t.take() else { return false };
        std::mem::swap(&mut self.y, &mut self.y_new);
        self.t = t;
        self.h = self.h.min(self.last_h);
        // f0 and f_t are those of the undone end point; the Jacobian, stale
        // at worst, is still a valid W (a W-method).
        self.f0_current = false;
        self.jacobian_current = false;
        true
    }

    /// See [`Ros2::with_jacobian_columns`].
    ///
    /// # Errors
    /// [`OdeError::DimensionMismatch`] if the mask's length is not the
    /// dimension.
    pub fn with_jacobian_columns(mut self, feeds_back: &[bool]) -> Result<Self, OdeError> {
        self.core.parts().0.set_columns(feeds_back)?;
        Ok(self)
    }

    /// Forces a Jacobian (and right-hand side) evaluation at the next step:
    /// call after a discrete change of the system.
    pub fn invalidate_jacobian(&mut self) {
        self.core.parts().0.invalidate();
        self.f0_current = false;
        self.jacobian_current = false;
    }

    /// Takes one accepted step toward `t_end` (never past it), retrying with
    /// smaller steps as the error estimate requires. Returns the new time.
    ///
    /// # Errors
    /// [`OdeError::StepSizeTooSmall`], [`OdeError::TooManySteps`] or
    /// [`OdeError::NonFiniteState`] (a step that stays non-finite however
    /// small it gets, or a singular `W`).
    pub fn step<S: OdeSystem + ?Sized>(&mut self, system: &S, t_end: f64) -> Result<f64, OdeError> {
        check_dim(self.y.len(), system.dim())?;
        self.undo_t = None;
        let q = self.core.estimate_order();
        loop {
            if self.accepted_steps + self.rejected_steps >= self.options.max_steps {
                return Err(OdeError::TooManySteps {
                    t: self.t,
                    max_steps: self.options.max_steps,
                });
            }
            let remaining = t_end - self.t;
            if remaining <= roundoff_s(self.t) {
                // `t_end` is this time to rounding (two event times computed
                // differently that mean the same instant): arrive without a
                // step, whose size no arithmetic could represent.
                self.t = self.t.max(t_end);
                return Ok(self.t);
            }
            let mut h = self.h.min(self.options.max_step_s);
            let reaches_end = 1.1 * h >= remaining;
            if reaches_end {
                h = remaining;
            }
            if h.is_nan() || h <= roundoff_s(self.t) {
                return Err(OdeError::StepSizeTooSmall { t: self.t, step_s: h });
            }
            {
                let (lin, f0) = self.core.parts();
                if !self.f0_current {
                    system.rhs(self.t, &self.y, f0);
                    lin.rhs_calls += 1;
                    self.f0_current = true;
                    if let Some(index) = first_non_finite(f0) {
                        return Err(OdeError::NonFiniteState { t: self.t, index });
                    }
                    lin.time_derivative(system, self.t, &self.y, f0);
                }
                if lin.jacobian_due() {
                    lin.jacobian(system, self.t, &self.y, f0);
                    self.jacobian_current = true;
                }
            }
            // Err: a singular W; retry smaller, with a fresh Jacobian.
            let finite = self
                .core
                .attempt(system, self.t, &self.y, h, &mut self.y_new, &mut self.error)
                .is_ok();
            let mut err = f64::INFINITY;
            if finite && first_non_finite(&self.y_new).is_none() {
                err = self.options.error_norm(&self.error, &self.y, &self.y_new);
            }
            if err <= 1.0 {
                self.undo_t = Some(self.t);
                self.t = if reaches_end { t_end } else { self.t + h };
                std::mem::swap(&mut self.y, &mut self.y_new);
                self.accepted_steps += 1;
                self.core.parts().0.since_refresh += 1;
                self.f0_current = false;
                self.jacobian_current = false;
                self.last_h = h;
                let mut factor = (0.9 / error_root(err.max(1e-10), q)).clamp(0.2, 5.0);
                if self.last_rejected {
                    factor = factor.min(1.0);
                }
                // Keep h (and the factorization of W) unless it can grow by
                // more than 20 %: as in Hairer & Wanner's RADAU5.
                if (1.0..=1.2).contains(&factor) {
                    factor = 1.0;
                }
                self.last_rejected = false;
                // A step shortened to land on t_end does not shrink the next.
                self.h = if reaches_end { self.h.max(h * factor) } else { h * factor };
                return Ok(self.t);
            }
            self.rejected_steps += 1;
            self.last_rejected = true;
            self.h =
                h * if err.is_finite() { (0.9 / error_root(err, q)).clamp(0.2, 1.0) } else { 0.2 };
            if !self.jacobian_current {
                // The rejection may be the reused Jacobian's fault.
                self.core.parts().0.invalidate();
            }
        }
    }
}
