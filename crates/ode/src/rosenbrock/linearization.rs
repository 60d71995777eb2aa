//! The linearization the W-methods share: the Jacobian `J` (forward
//! differences, reused over steps), `f_t`, and the LU factorization of
//! `W = I - γ h J` restricted to the states that feed back.

use crate::{OdeError, OdeSystem, check_dim};

/// The linearization shared by the W-methods: the (possibly stale)
/// Jacobian `J`, `f_t`, and the LU factorization of the feeding-back block
/// of `W = I - γ h J`, with its reuse bookkeeping and call counters.
#[derive(Debug, Clone)]
pub(super) struct Linearization {
    pub(super) n: usize,
    pub(super) jac: Vec<f64>,
    /// `∂f/∂t`, the autonomized system's last Jacobian column.
    pub(super) f_t: Vec<f64>,
    /// LU of `W` restricted to the states that feed back (`m x m`).
    pub(super) lu: Vec<f64>,
    pub(super) piv: Vec<usize>,
    /// States whose Jacobian column is differenced, and the others.
    pub(super) dynamic: Vec<usize>,
    pub(super) passive: Vec<usize>,
    /// Gathered right-hand side of the reduced solve.
    pub(super) reduced: Vec<f64>,
    /// Perturbed state and its right-hand side (differencing).
    pub(super) probe: Vec<f64>,
    pub(super) f_probe: Vec<f64>,
    /// Columns of `J` to difference (`false`: the column is known to be
    /// zero, e.g. an accumulator nothing depends on).
    pub(super) columns: Vec<bool>,
    pub(super) refresh_every: usize,
    pub(super) since_refresh: usize,
    /// `γ h` of the current factorization (NaN: none).
    pub(super) factored_gh: f64,
    pub(super) rhs_calls: usize,
    pub(super) jacobians: usize,
}

impl Linearization {
    pub(super) fn new(dim: usize, refresh_every: usize) -> Self {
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

    /// See [`Ros2::with_jacobian_columns`](super::Ros2::with_jacobian_columns).
    pub(super) fn set_columns(&mut self, feeds_back: &[bool]) -> Result<(), OdeError> {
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

    pub(super) fn invalidate(&mut self) {
        self.since_refresh = usize::MAX;
    }

    pub(super) fn jacobian_due(&self) -> bool {
        self.since_refresh >= self.refresh_every
    }

    /// The fixed-step prologue at `(t, y)`: `f0 = f(t, y)`, the Jacobian if
    /// due, `f_t`.
    pub(super) fn prepare_step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        f0: &mut [f64],
    ) {
        sys.rhs(t, y, f0);
        self.rhs_calls += 1;
        if self.jacobian_due() {
            self.jacobian(sys, t, y, f0);
        }
        self.since_refresh += 1;
        self.time_derivative(sys, t, y, f0);
    }

    /// `f_t` at `(t, y)` by a forward difference in time (`f0 = f(t, y)`).
    pub(super) fn time_derivative<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        f0: &[f64],
    ) {
        let dt = f64::EPSILON.sqrt() * t.abs().max(1e-3);
        sys.rhs(t + dt, y, &mut self.f_probe);
        self.rhs_calls += 1;
        for i in 0..self.n {
            self.f_t[i] = (self.f_probe[i] - f0[i]) / dt;
        }
    }

    /// Forward-difference Jacobian at `(t, y)` (`f0 = f(t, y)`); marks `W`
    /// for refactoring.
    pub(super) fn jacobian<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        f0: &[f64],
    ) {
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
    pub(super) fn ensure_factored(&mut self, gh: f64, t: f64) -> Result<(), OdeError> {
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
    pub(super) fn factor(&mut self, gh: f64) -> Result<(), usize> {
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
    pub(super) fn solve(&mut self, b: &mut [f64]) {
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
