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

mod ros34pw2;

pub use ros34pw2::Ros34pw2;

use crate::{OdeError, OdeSystem, check_dim, check_positive, first_non_finite};

const GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// The linearization shared by the W-methods: the (possibly stale)
/// Jacobian `J`, `f_t`, and the LU factorization of the feeding-back block
/// of `W = I - γ h J`, with its reuse bookkeeping and call counters.
#[derive(Debug, Clone)]
struct Linearization {
    n: usize,
    jac: Vec<f64>,
    /// `∂f/∂t`, the autonomized system's last Jacobian column.
    f_t: Vec<f64>,
    /// LU of `W` restricted to the states that feed back (`m x m`).
    lu: Vec<f64>,
    piv: Vec<usize>,
    /// States whose Jacobian column is differenced, and the others.
    dynamic: Vec<usize>,
    passive: Vec<usize>,
    /// Gathered right-hand side of the reduced solve.
    reduced: Vec<f64>,
    /// Perturbed state and its right-hand side (differencing).
    probe: Vec<f64>,
    f_probe: Vec<f64>,
    /// Columns of `J` to difference (`false`: the column is known to be
    /// zero, e.g. an accumulator nothing depends on).
    columns: Vec<bool>,
    refresh_every: usize,
    since_refresh: usize,
    /// `γ h` of the current factorization (NaN: none).
    factored_gh: f64,
    rhs_calls: usize,
    jacobians: usize,
}

impl Linearization {
    fn new(dim: usize, refresh_every: usize) -> Self {
        Self {
            n: dim,
            jac: vec![0.0; dim * dim],
            f_t: vec![0.0; dim],
            lu: vec![0.0; dim * dim],
            piv: vec![0; dim],
            dynamic: (0..dim).collect(),
            passive: Vec::new(),
            reduced: vec![0.0; dim],
            probe: vec![0.0; dim],
            f_probe: vec![0.0; dim],
            columns: vec![true; dim],
            refresh_every: refresh_every.max(1),
            since_refresh: usize::MAX,
            factored_gh: f64::NAN,
            rhs_calls: 0,
            jacobians: 0,
        }
    }

    /// See [`Ros2::with_jacobian_columns`].
    fn set_columns(&mut self, feeds_back: &[bool]) -> Result<(), OdeError> {
        check_dim(self.n, feeds_back.len())?;
        self.columns = feeds_back.to_vec();
        for j in (0..self.n).filter(|&j| !feeds_back[j]) {
            for i in 0..self.n {
                self.jac[i * self.n + j] = 0.0;
            }
        }
        self.dynamic = (0..self.n).filter(|&j| feeds_back[j]).collect();
        self.passive = (0..self.n).filter(|&j| !feeds_back[j]).collect();
        self.factored_gh = f64::NAN;
        Ok(())
    }

    fn invalidate(&mut self) {
        self.since_refresh = usize::MAX;
    }

    fn jacobian_due(&self) -> bool {
        self.since_refresh >= self.refresh_every
    }

    /// The fixed-step prologue at `(t, y)`: `f0 = f(t, y)`, the Jacobian if
    /// due, `f_t`.
    fn prepare_step<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, y: &[f64], f0: &mut [f64]) {
        sys.rhs(t, y, f0);
        self.rhs_calls += 1;
        if self.jacobian_due() {
            self.jacobian(sys, t, y, f0);
        }
        self.since_refresh += 1;
        self.time_derivative(sys, t, y, f0);
    }

    /// `f_t` at `(t, y)` by a forward difference in time (`f0 = f(t, y)`).
    fn time_derivative<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, y: &[f64], f0: &[f64]) {
        let dt = f64::EPSILON.sqrt() * t.abs().max(1e-3);
        sys.rhs(t + dt, y, &mut self.f_probe);
        self.rhs_calls += 1;
        for i in 0..self.n {
            self.f_t[i] = (self.f_probe[i] - f0[i]) / dt;
        }
    }

    /// Forward-difference Jacobian at `(t, y)` (`f0 = f(t, y)`); marks `W`
    /// for refactoring.
    fn jacobian<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, y: &[f64], f0: &[f64]) {
        let n = self.n;
        let sqrt_eps = f64::EPSILON.sqrt();
        self.probe.copy_from_slice(y);
        let mut calls = 0;
        for j in 0..n {
            if !self.columns[j] {
                continue;
            }
            calls += 1;
            let yj = y[j];
            let d = sqrt_eps * yj.abs().max(1e-3);
            self.probe[j] = yj + d;
            sys.rhs(t, &self.probe, &mut self.f_probe);
            self.probe[j] = yj;
            let inv = 1.0 / d;
            for i in 0..n {
                self.jac[i * n + j] = (self.f_probe[i] - f0[i]) * inv;
            }
        }
        self.rhs_calls += calls;
        self.jacobians += 1;
        self.since_refresh = 0;
        self.factored_gh = f64::NAN;
    }

    /// Factors `W = I - gh J` unless it is already factored for this `gh`
    /// and `J`.
    ///
    /// # Errors
    /// [`OdeError::NonFiniteState`] (at `t`) on a zero or non-finite pivot.
    fn ensure_factored(&mut self, gh: f64, t: f64) -> Result<(), OdeError> {
        // W is refactored whenever h changes: reusing the factorization of
        // a nearby step (A = J h_f / h, legal for a W-method) was tried with
        // ROS2 and cost more rejected steps than it saved (docs/chapter5.md).
        if self.factored_gh.to_bits() != gh.to_bits() {
            self.factor(gh).map_err(|index| OdeError::NonFiniteState { t, index })?;
            self.factored_gh = gh;
        }
        Ok(())
    }

    /// LU factorization with partial pivoting of the feeding-back block of
    /// `W = I - gh J`; returns the failing column on a zero or non-finite
    /// pivot.
    fn factor(&mut self, gh: f64) -> Result<(), usize> {
        let (n, m) = (self.n, self.dynamic.len());
        self.factored_gh = f64::NAN;
        for (a, &i) in self.dynamic.iter().enumerate() {
            for (b, &j) in self.dynamic.iter().enumerate() {
                self.lu[a * m + b] = if a == b { 1.0 } else { 0.0 } - gh * self.jac[i * n + j];
            }
        }
        for k in 0..m {
            let mut p = k;
            let mut best = self.lu[k * m + k].abs();
            for i in (k + 1)..m {
                let v = self.lu[i * m + k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return Err(self.dynamic[k]);
            }
            self.piv[k] = p;
            if p != k {
                for j in 0..m {
                    self.lu.swap(k * m + j, p * m + j);
                }
            }
            let inv = 1.0 / self.lu[k * m + k];
            for i in (k + 1)..m {
                let l = self.lu[i * m + k] * inv;
                self.lu[i * m + k] = l;
                if l != 0.0 {
                    for j in (k + 1)..m {
                        self.lu[i * m + j] -= l * self.lu[k * m + j];
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves `W x = b` in place with the current factorization: the
    /// feeding-back block by LU, then the passive states by substitution,
    /// `x_p = b_p + γ h J_pd x_d`.
    fn solve(&mut self, b: &mut [f64]) {
        let (n, m) = (self.n, self.dynamic.len());
        for (a, &i) in self.dynamic.iter().enumerate() {
            self.reduced[a] = b[i];
        }
        lu_solve(&self.lu, &self.piv, m, &mut self.reduced[..m]);
        for (a, &i) in self.dynamic.iter().enumerate() {
            b[i] = self.reduced[a];
        }
        let gh = self.factored_gh;
        for &p in &self.passive {
            let row = &self.jac[p * n..(p + 1) * n];
            let coupling: f64 =
                self.dynamic.iter().enumerate().map(|(a, &j)| row[j] * self.reduced[a]).sum();
            b[p] += gh * coupling;
        }
    }
}

/// Solves `LU x = P b` in place.
fn lu_solve(lu: &[f64], piv: &[usize], n: usize, b: &mut [f64]) {
    for k in 0..n {
        b.swap(k, piv[k]);
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= lu[i * n + k] * b[k];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= lu[i * n + k] * b[k];
        }
        b[i] = s / lu[i * n + i];
    }
}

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

/// The ROS2 stepper with its work buffers (no allocation per step), taking
/// steps of a size the caller chooses.
#[derive(Debug, Clone)]
pub struct Ros2 {
    lin: Linearization,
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

    fn validate(&self, dim: usize) -> Result<(), OdeError> {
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
    fn error_norm(&self, error: &[f64], y: &[f64], y_new: &[f64]) -> f64 {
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
            let mut h = self.h.min(self.options.max_step_s);
            let reaches_end = 1.1 * h >= remaining;
            if reaches_end {
                h = remaining;
            }
            if h.is_nan() || h <= 16.0 * f64::EPSILON * self.t.abs().max(1.0) {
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

#[cfg(test)]
mod tests {
    //! Prothero–Robinson problem `y' = λ (y - cos t) - sin t`, exact
    //! solution `y = cos t` for `y(0) = 1`, with `λ = -1e6`: explicit methods
    //! need `h < 3e-6`; ROS2 must be stable and accurate at `h = 1e-2`, and
    //! second order on a mildly stiff linear system.
    use super::*;

    fn prothero_robinson(lambda: f64) -> impl OdeSystem {
        crate::from_fn(1, move |t, y: &[f64], dy: &mut [f64]| {
            dy[0] = lambda * (y[0] - t.cos()) - t.sin()
        })
    }

    fn integrate(lambda: f64, h: f64, t_end: f64, refresh: usize) -> f64 {
        let sys = prothero_robinson(lambda);
        let mut st = Ros2::new(1, refresh);
        let mut y = [1.0];
        let n = (t_end / h).round() as usize;
        for k in 0..n {
            st.step(&sys, k as f64 * h, &mut y, h).unwrap();
        }
        (y[0] - t_end.cos()).abs()
    }

    #[test]
    fn stable_and_accurate_on_a_very_stiff_problem() {
        // With the f_t term the error is ~1.5e-5 at h = 1e-2 (2nd order);
        // without it, 6.4e-3 (1st order).
        let err = integrate(-1e6, 1e-2, 2.0, 1);
        assert!(err < 5e-5, "error {err}");
        let ratio = integrate(-1e6, 2e-2, 2.0, 1) / err;
        assert!((3.5..4.5).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn stale_jacobian_keeps_second_order() {
        // J evaluated once every 50 (100) steps, f_t every step: still
        // second order (W-method) and as accurate as with a fresh J.
        let e1 = integrate(-1e6, 1e-2, 2.0, 50);
        let e2 = integrate(-1e6, 5e-3, 2.0, 100);
        assert!(e1 < 5e-5, "error {e1}");
        let ratio = e1 / e2;
        assert!((3.5..4.5).contains(&ratio), "ratio {ratio} ({e1}, {e2})");
    }

    #[test]
    fn second_order_convergence() {
        // Two-state rotation y' = A y, A = [[0, 1], [-1, 0]] (non-stiff, so
        // the error is the method's truncation error): halving h must divide
        // the error by about 4 (we accept 3.5-4.5).
        let run = |h: f64, refresh: usize| {
            let sys = crate::from_fn(2, |_t, y: &[f64], dy: &mut [f64]| {
                dy[0] = y[1];
                dy[1] = -y[0];
            });
            let mut st = Ros2::new(2, refresh);
            let mut y = [1.0, 0.0];
            let n = (1.0 / h).round() as usize;
            for k in 0..n {
                st.step(&sys, k as f64 * h, &mut y, h).unwrap();
            }
            ((y[0] - 1f64.cos()).powi(2) + (y[1] + 1f64.sin()).powi(2)).sqrt()
        };
        for refresh in [1, 1000] {
            let (e1, e2) = (run(0.02, refresh), run(0.01, refresh));
            let ratio = e1 / e2;
            assert!((3.5..4.5).contains(&ratio), "refresh {refresh}: ratio {ratio} ({e1}, {e2})");
        }
    }

    #[test]
    fn rejects_a_bad_step() {
        let sys = crate::from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
        let mut st = Ros2::new(1, 1);
        let mut y = [1.0];
        assert!(matches!(st.step(&sys, 0.0, &mut y, -1.0), Err(OdeError::InvalidStepSize { .. })));
    }

    /// Adaptive run to `t_end`; returns (error vs exact, accepted steps).
    fn adaptive(
        sys: &impl OdeSystem,
        y0: &[f64],
        t_end: f64,
        opts: RosenbrockOptions,
        exact: impl Fn(f64) -> Vec<f64>,
    ) -> (f64, usize, usize) {
        let mut ros = AdaptiveRosenbrock::new(sys, 0.0, y0, RosenbrockMethod::Ros2, opts).unwrap();
        while ros.t() < t_end {
            ros.step(sys, t_end).unwrap();
        }
        assert_eq!(ros.t().to_bits(), t_end.to_bits(), "lands exactly on t_end");
        let e = exact(t_end);
        let err = ros.y().iter().zip(&e).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        (err, ros.accepted_steps(), ros.rejected_steps())
    }

    #[test]
    fn adaptive_error_follows_the_tolerance() {
        // Non-stiff rotation: the global error must shrink with the
        // tolerance, and the step count grow like tol^(-1/2) (first-order
        // estimate of a second-order method: 10x tighter -> ~3.2x steps).
        let sys = crate::from_fn(2, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        });
        let exact = |t: f64| vec![t.cos(), -t.sin()];
        let mut last = (f64::INFINITY, 0usize);
        for tol in [1e-4, 1e-5, 1e-6, 1e-7] {
            let (err, steps, _) = adaptive(
                &sys,
                &[1.0, 0.0],
                5.0,
                RosenbrockOptions::with_tolerances(tol, tol),
                exact,
            );
            assert!(err < 200.0 * tol, "tol {tol}: error {err}");
            assert!(err < last.0, "tol {tol}: error {err} not below {}", last.0);
            if last.1 > 0 {
                let ratio = steps as f64 / last.1 as f64;
                assert!((2.2..4.5).contains(&ratio), "tol {tol}: step ratio {ratio}");
            }
            last = (err, steps);
        }
    }

    #[test]
    fn adaptive_takes_large_steps_on_a_stiff_problem() {
        // λ = -1e6: an explicit method needs ~1e6 steps over 2 s; ROS2 with
        // error control needs about a thousand (1174 when written; the
        // smooth solution's own accuracy sets them) and is accurate.
        let sys = prothero_robinson(-1e6);
        let exact = |t: f64| vec![t.cos()];
        let (err, steps, rejected) =
            adaptive(&sys, &[1.0], 2.0, RosenbrockOptions::with_tolerances(1e-6, 1e-8), exact);
        assert!(err < 1e-5, "error {err}");
        assert!(steps < 3_000, "{steps} steps, {rejected} rejected");
    }

    #[test]
    fn per_component_tolerance_controls_an_accumulator() {
        // y0' = -y0 (decay), y1' = y0² (an "energy" accumulator, exact
        // (1 - e^{-2t}) / 2). A loose atol on y0 with a tight one on y1 must
        // give y1 to its own tolerance.
        let sys = crate::from_fn(2, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = -y[0];
            dy[1] = y[0] * y[0];
        });
        let exact = |t: f64| vec![(-t).exp(), 0.5 * (1.0 - (-2.0 * t).exp())];
        let loose = RosenbrockOptions {
            atol: vec![1e-3, 1e-3],
            ..RosenbrockOptions::with_tolerances(1e-12, 1.0)
        };
        let tight = RosenbrockOptions { atol: vec![1e-3, 1e-8], ..loose.clone() };
        let run = |o: RosenbrockOptions| {
            let mut ros =
                AdaptiveRosenbrock::new(&sys, 0.0, &[1.0, 0.0], RosenbrockMethod::Ros2, o).unwrap();
            while ros.t() < 3.0 {
                ros.step(&sys, 3.0).unwrap();
            }
            (ros.y()[1] - exact(3.0)[1]).abs()
        };
        let (e_loose, e_tight) = (run(loose), run(tight));
        assert!(e_tight < 1e-6, "tight accumulator error {e_tight}");
        assert!(e_loose > 10.0 * e_tight, "loose {e_loose} vs tight {e_tight}");
    }

    #[test]
    fn jacobian_reuse_does_not_change_accuracy_much() {
        let sys = prothero_robinson(-1e4);
        let exact = |t: f64| vec![t.cos()];
        let every = |k| RosenbrockOptions {
            jacobian_every: k,
            ..RosenbrockOptions::with_tolerances(1e-7, 1e-9)
        };
        let (e1, s1, _) = adaptive(&sys, &[1.0], 2.0, every(1), exact);
        let (e20, s20, _) = adaptive(&sys, &[1.0], 2.0, every(20), exact);
        assert!(e1 < 1e-5 && e20 < 1e-5, "errors {e1}, {e20}");
        assert!(s20 < 2 * s1, "steps {s1} vs {s20}");
    }

    #[test]
    fn skipped_zero_columns_give_the_same_result_with_fewer_calls() {
        // y2 accumulates y0² and feeds nothing back: skipping its column
        // (and solving its row by substitution) must give the same result to
        // rounding, and save one call per Jacobian.
        let sys = crate::from_fn(3, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -1e4 * y[0] - 50.0 * y[1];
            dy[2] = y[0] * y[0];
        });
        let run = |mask: Option<&[bool]>| {
            let mut st = Ros2::new(3, 1);
            if let Some(m) = mask {
                st = st.with_jacobian_columns(m).unwrap();
            }
            let mut y = [1.0, 0.0, 0.0];
            for k in 0..100 {
                st.step(&sys, k as f64 * 1e-3, &mut y, 1e-3).unwrap();
            }
            (y, st.rhs_calls())
        };
        let (full, full_calls) = run(None);
        let (skip, skip_calls) = run(Some(&[true, true, false]));
        for (a, b) in full.iter().zip(&skip) {
            assert!((a - b).abs() <= 1e-13 * a.abs().max(1e-3), "{full:?} vs {skip:?}");
        }
        assert_eq!(full_calls - skip_calls, 100);
        assert!(matches!(
            Ros2::new(3, 1).with_jacobian_columns(&[true]),
            Err(OdeError::DimensionMismatch { .. })
        ));
    }

    #[test]
    fn step_budget_and_bad_options_are_typed_errors() {
        let sys = prothero_robinson(-1.0);
        let o =
            RosenbrockOptions { max_steps: 3, ..RosenbrockOptions::with_tolerances(1e-10, 1e-12) };
        let mut ros =
            AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], RosenbrockMethod::Ros2, o).unwrap();
        let mut result = Ok(0.0);
        for _ in 0..10 {
            result = ros.step(&sys, 10.0);
            if result.is_err() {
                break;
            }
        }
        assert!(matches!(result, Err(OdeError::TooManySteps { max_steps: 3, .. })), "{result:?}");
        let bad = RosenbrockOptions {
            atol: vec![1e-6, 1e-6],
            ..RosenbrockOptions::with_tolerances(1e-6, 1e-6)
        };
        assert!(matches!(
            AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], RosenbrockMethod::Ros2, bad),
            Err(OdeError::InvalidOption { parameter: "atol", .. })
        ));
        let bad =
            RosenbrockOptions { rtol: f64::NAN, ..RosenbrockOptions::with_tolerances(1e-6, 1e-6) };
        assert!(matches!(
            AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], RosenbrockMethod::Ros2, bad),
            Err(OdeError::InvalidOption { parameter: "rtol", .. })
        ));
    }

    #[test]
    fn an_undone_step_is_redone_with_a_smaller_max_step() {
        // y' = -y: undo restores (t, y) exactly, once; redoing the interval
        // with max step 1e-3 lands on the same end with the exact solution.
        let sys = crate::from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
        for method in [RosenbrockMethod::Ros2, RosenbrockMethod::Ros34pw2] {
            let o = RosenbrockOptions::with_tolerances(1e-5, 1e-7);
            let mut ros = AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], method, o).unwrap();
            assert!(!ros.undo_last_step(), "nothing to undo before the first step");
            for _ in 0..12 {
                ros.step(&sys, 1.0).unwrap();
            }
            let (t1, y1) = (ros.t(), ros.y()[0]);
            ros.step(&sys, 1.0).unwrap();
            let t2 = ros.t();
            assert!(t2 - t1 > 1e-3, "{method:?}: step {} too short for the test", t2 - t1);
            assert!(ros.undo_last_step());
            assert!(!ros.undo_last_step(), "only one step can be undone");
            assert_eq!((ros.t().to_bits(), ros.y()[0].to_bits()), (t1.to_bits(), y1.to_bits()));
            ros.set_max_step_s(1e-3).unwrap();
            let before = ros.accepted_steps();
            while ros.t() < t2 {
                ros.step(&sys, t2).unwrap();
                assert!(ros.last_step_s() <= 1e-3 * (1.0 + 1e-12));
            }
            assert!(ros.accepted_steps() - before >= ((t2 - t1) / 1e-3) as usize);
            assert!((ros.y()[0] - (-t2).exp()).abs() < 1e-4, "{method:?}");
            assert!(matches!(
                ros.set_max_step_s(0.0),
                Err(OdeError::InvalidOption { parameter: "max_step_s", .. })
            ));
            assert_eq!(ros.max_step_s().to_bits(), 1e-3f64.to_bits());
        }
    }

    #[test]
    fn a_right_hand_side_that_turns_nan_is_reported_not_hidden() {
        // y' = -sqrt(y), y(0) = 1: y = (1 - t/2)² reaches 0 at t = 2, after
        // which every step lands on y < 0 and sqrt gives NaN. The run must
        // end in a typed error near t = 2 with a finite state, never reach
        // t = 3, with either method.
        let sys = crate::from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0].sqrt());
        for method in [RosenbrockMethod::Ros2, RosenbrockMethod::Ros34pw2] {
            let mut ros = AdaptiveRosenbrock::new(
                &sys,
                0.0,
                &[1.0],
                method,
                RosenbrockOptions::with_tolerances(1e-6, 1e-8),
            )
            .unwrap();
            let mut result = Ok(0.0);
            while result.is_ok() && ros.t() < 3.0 {
                result = ros.step(&sys, 3.0);
            }
            assert!(
                matches!(
                    result,
                    Err(OdeError::NonFiniteState { .. } | OdeError::StepSizeTooSmall { .. })
                ),
                "{method:?}: {result:?} at t = {}",
                ros.t()
            );
            assert!((1.9..2.01).contains(&ros.t()), "{method:?} stopped at t = {}", ros.t());
            assert!(ros.y().iter().all(|v| v.is_finite()));
        }
    }
}
