//! A linearly implicit (Rosenbrock) integrator for the stiff closed loop.
//!
//! # Why
//! The closed loop of Chapter V is stiff. The passivity loop `M r' = -K r`
//! has rates `K / M` up to `4000 / 0.037 ≈ 1e5 1/s` at the ankle for Table
//! XIII gains, and the target impedance `I s² + b s + k` has a pole at
//! `-b / I`, up to `6000 / 0.01 = 6e5 1/s`. Explicit RK4 (the `ode` crate's
//! fixed-step method) is stable only for `h |λ| < 2.8`, i.e. steps of a few
//! microseconds, hundreds of thousands per stride: even the Table XIV seed
//! (K4 = 550) diverges with RK4 at `h = 3e-4 s` on the hip robot. The `ode`
//! crate has no stiff method, so this module provides one, working on any
//! [`ode::OdeSystem`].
//!
//! # Method
//! ROS2 of Verwer, Spee, Blom and Hundsdorfer (1999): with `γ = 1 + 1/√2`
//! and `W = I - γ h J`,
//!
//! ```text
//! W k1 = f(t, y) + γ h f_t
//! W k2 = f(t + h, y + h k1) - 2 k1 - γ h f_t
//! y_{n+1} = y_n + 3/2 h k1 + 1/2 h k2
//! ```
//!
//! `f_t` (the explicit time dependence, here the reference trajectory) is a
//! forward difference; without it the method drops to first order on
//! non-autonomous stiff problems (the Prothero–Robinson test shows it).
//!
//! It is second order for **any** matrix `J` (a W-method), and L-stable when
//! `J` is the exact Jacobian, so the fast modes above are damped instead of
//! amplified. `J` is a forward-difference Jacobian of `f`, refreshed every
//! [`Ros2::refresh_every`] steps or on demand (e.g. after a gain switch).
//!
//! # References
//! - J. G. Verwer, E. J. Spee, J. G. Blom, W. Hundsdorfer, "A second-order
//!   Rosenbrock method applied to photochemical dispersion problems", SIAM J.
//!   Sci. Comput. 20(4), 1999.
//! - E. Hairer, G. Wanner, *Solving ODEs II*, §IV.7 (Rosenbrock and W-methods).

use ode::{OdeError, OdeSystem};

const GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// The ROS2 stepper with its work buffers (no allocation per step).
#[derive(Debug, Clone)]
pub struct Ros2 {
    n: usize,
    jac: Vec<f64>,
    lu: Vec<f64>,
    piv: Vec<usize>,
    f0: Vec<f64>,
    f1: Vec<f64>,
    ft: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    stage: Vec<f64>,
    refresh_every: usize,
    since_refresh: usize,
    factored_h: f64,
    rhs_calls: usize,
}

impl Ros2 {
    /// A stepper for `dim` states that refreshes the Jacobian every
    /// `refresh_every` steps (1 = every step; 0 is taken as 1).
    pub fn new(dim: usize, refresh_every: usize) -> Self {
        Self {
            n: dim,
            jac: vec![0.0; dim * dim],
            lu: vec![0.0; dim * dim],
            piv: vec![0; dim],
            f0: vec![0.0; dim],
            f1: vec![0.0; dim],
            ft: vec![0.0; dim],
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            stage: vec![0.0; dim],
            refresh_every: refresh_every.max(1),
            since_refresh: usize::MAX,
            factored_h: f64::NAN,
            rhs_calls: 0,
        }
    }

    /// Jacobian refresh period (steps).
    pub fn refresh_every(&self) -> usize {
        self.refresh_every
    }

    /// Forces a Jacobian refresh at the next step (call after a discrete
    /// change of the system, such as a gain switch).
    pub fn invalidate(&mut self) {
        self.since_refresh = usize::MAX;
    }

    /// Right-hand-side evaluations so far (including Jacobian columns).
    pub fn rhs_calls(&self) -> usize {
        self.rhs_calls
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
        let n = self.n;
        if y.len() != n || sys.dim() != n {
            return Err(OdeError::DimensionMismatch { expected: n, found: y.len().min(sys.dim()) });
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(OdeError::InvalidStepSize { step_s: h });
        }
        sys.rhs(t, y, &mut self.f0);
        self.rhs_calls += 1;
        let refresh = self.since_refresh >= self.refresh_every;
        if refresh {
            self.jacobian(sys, t, y);
            self.since_refresh = 0;
        }
        if refresh || self.factored_h.to_bits() != h.to_bits() {
            self.factor(h).map_err(|index| OdeError::NonFiniteState { t, index })?;
            self.factored_h = h;
        }
        self.since_refresh += 1;
        // f_t by a forward difference in time.
        let dt = f64::EPSILON.sqrt() * t.abs().max(1e-3);
        sys.rhs(t + dt, y, &mut self.ft);
        self.rhs_calls += 1;
        let gh = GAMMA * h;
        for i in 0..n {
            self.ft[i] = gh * (self.ft[i] - self.f0[i]) / dt;
        }
        // Stage 1.
        for i in 0..n {
            self.k1[i] = self.f0[i] + self.ft[i];
        }
        lu_solve(&self.lu, &self.piv, n, &mut self.k1);
        for i in 0..n {
            self.stage[i] = y[i] + h * self.k1[i];
        }
        sys.rhs(t + h, &self.stage, &mut self.f1);
        self.rhs_calls += 1;
        for i in 0..n {
            self.k2[i] = self.f1[i] - 2.0 * self.k1[i] - self.ft[i];
        }
        lu_solve(&self.lu, &self.piv, n, &mut self.k2);
        for i in 0..n {
            y[i] += h * (1.5 * self.k1[i] + 0.5 * self.k2[i]);
        }
        match y.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(OdeError::NonFiniteState { t: t + h, index }),
            None => Ok(()),
        }
    }

    /// Forward-difference Jacobian at `(t, y)` (uses `f0 = f(t, y)`).
    fn jacobian<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, y: &mut [f64]) {
        let n = self.n;
        let sqrt_eps = f64::EPSILON.sqrt();
        for j in 0..n {
            let yj = y[j];
            let d = sqrt_eps * yj.abs().max(1e-3);
            y[j] = yj + d;
            sys.rhs(t, y, &mut self.f1);
            self.rhs_calls += 1;
            y[j] = yj;
            let inv = 1.0 / d;
            for i in 0..n {
                self.jac[i * n + j] = (self.f1[i] - self.f0[i]) * inv;
            }
        }
    }

    /// LU factorization with partial pivoting of `W = I - γ h J`; returns the
    /// failing column on a zero or non-finite pivot.
    fn factor(&mut self, h: f64) -> Result<(), usize> {
        let n = self.n;
        let gh = GAMMA * h;
        for i in 0..n {
            for j in 0..n {
                self.lu[i * n + j] = if i == j { 1.0 } else { 0.0 } - gh * self.jac[i * n + j];
            }
        }
        for k in 0..n {
            let mut p = k;
            let mut best = self.lu[k * n + k].abs();
            for i in (k + 1)..n {
                let v = self.lu[i * n + k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return Err(k);
            }
            self.piv[k] = p;
            if p != k {
                for j in 0..n {
                    self.lu.swap(k * n + j, p * n + j);
                }
            }
            let inv = 1.0 / self.lu[k * n + k];
            for i in (k + 1)..n {
                let l = self.lu[i * n + k] * inv;
                self.lu[i * n + k] = l;
                if l != 0.0 {
                    for j in (k + 1)..n {
                        self.lu[i * n + j] -= l * self.lu[k * n + j];
                    }
                }
            }
        }
        Ok(())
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

#[cfg(test)]
mod tests {
    //! Prothero–Robinson problem `y' = λ (y - cos t) - sin t`, exact
    //! solution `y = cos t` for `y(0) = 1`, with `λ = -1e6`: explicit methods
    //! need `h < 3e-6`; ROS2 must be stable and accurate at `h = 1e-2`, and
    //! second order on a mildly stiff linear system.
    use super::*;

    fn integrate(lambda: f64, h: f64, t_end: f64, refresh: usize) -> f64 {
        let sys = ode::from_fn(1, move |t, y: &[f64], dy: &mut [f64]| {
            dy[0] = lambda * (y[0] - t.cos()) - t.sin()
        });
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
    fn second_order_convergence() {
        // Two-state rotation y' = A y, A = [[0, 1], [-1, 0]] (non-stiff, so
        // the error is the method's truncation error): halving h must divide
        // the error by about 4 (we accept 3.5-4.5).
        let run = |h: f64, refresh: usize| {
            let sys = ode::from_fn(2, |_t, y: &[f64], dy: &mut [f64]| {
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
        let sys = ode::from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
        let mut st = Ros2::new(1, 1);
        let mut y = [1.0];
        assert!(matches!(st.step(&sys, 0.0, &mut y, -1.0), Err(OdeError::InvalidStepSize { .. })));
    }
}
