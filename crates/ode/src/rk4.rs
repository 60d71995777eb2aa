//! The classical fourth-order Runge–Kutta method with a fixed step.

use std::ops::ControlFlow;

use crate::{OdeError, OdeSystem, check_dim, first_non_finite};

/// A fixed-step RK4 stepper owning its work buffers, so that a step does not
/// allocate.
///
/// `y_{n+1} = y_n + h/6 (k1 + 2 k2 + 2 k3 + k4)` with the usual stages
/// (Hairer–Nørsett–Wanner I, Table II.1.2, "the" Runge–Kutta method).
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    stage: Vec<f64>,
}

impl Rk4 {
    /// A stepper for systems of `dim` states.
    pub fn new(dim: usize) -> Self {
        Self {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            stage: vec![0.0; dim],
        }
    }

    /// Number of states this stepper was made for.
    pub fn dim(&self) -> usize {
        self.k1.len()
    }

    /// Advances `y` from `t` to `t + step_s` in place.
    ///
    /// # Errors
    /// [`OdeError::DimensionMismatch`] if `y` or the system do not have this
    /// stepper's dimension, [`OdeError::InvalidStepSize`] for a step that is
    /// not finite and positive, [`OdeError::NonFiniteState`] if the new state
    /// is not finite (`y` then holds the non-finite state).
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        y: &mut [f64],
        step_s: f64,
    ) -> Result<(), OdeError> {
        check_dim(self.dim(), y.len())?;
        check_dim(self.dim(), system.dim())?;
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(OdeError::InvalidStepSize { step_s });
        }
        self.step_unchecked(system, t, y, step_s);
        match first_non_finite(y) {
            Some(index) => Err(OdeError::NonFiniteState { t: t + step_s, index }),
            None => Ok(()),
        }
    }

    fn step_unchecked<S: OdeSystem + ?Sized>(&mut self, system: &S, t: f64, y: &mut [f64], h: f64) {
        let half = 0.5 * h;
        system.rhs(t, y, &mut self.k1);
        for ((s, &yi), &k) in self.stage.iter_mut().zip(y.iter()).zip(&self.k1) {
            *s = yi + half * k;
        }
        system.rhs(t + half, &self.stage, &mut self.k2);
        for ((s, &yi), &k) in self.stage.iter_mut().zip(y.iter()).zip(&self.k2) {
            *s = yi + half * k;
        }
        system.rhs(t + half, &self.stage, &mut self.k3);
        for ((s, &yi), &k) in self.stage.iter_mut().zip(y.iter()).zip(&self.k3) {
            *s = yi + h * k;
        }
        system.rhs(t + h, &self.stage, &mut self.k4);
        let sixth = h / 6.0;
        for (i, yi) in y.iter_mut().enumerate() {
            *yi += sixth * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
    }
}

/// The outcome of [`integrate_rk4`].
#[derive(Debug, Clone, PartialEq)]
pub struct Rk4Run {
    /// Number of steps taken.
    pub steps: usize,
    /// The step actually used (s): the interval divided into equal steps no
    /// longer than the requested one.
    pub step_s: f64,
    /// Time reached (s): `t_end`, or earlier if the observer stopped the run.
    pub t_final: f64,
    /// State at `t_final`.
    pub y_final: Vec<f64>,
    /// Whether the observer stopped the run early.
    pub stopped_by_observer: bool,
}

/// Integrates from `t0` to `t_end` with RK4 in equal steps no longer than
/// `max_step_s`, calling `observe(t, y)` at `t0` and after every step; the
/// observer may stop the run by returning [`ControlFlow::Break`].
///
/// The interval is split into `n = ceil((t_end - t0) / max_step_s)` equal
/// steps (a relative slack of 1e-9 keeps an interval that is a whole number
/// of steps from gaining one), so the last sample lands exactly on `t_end`.
///
/// # Errors
/// As [`Rk4::step`], plus [`OdeError::InvalidInterval`] when `t_end <= t0`.
pub fn integrate_rk4<S, O>(
    system: &S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    max_step_s: f64,
    mut observe: O,
) -> Result<Rk4Run, OdeError>
where
    S: OdeSystem + ?Sized,
    O: FnMut(f64, &[f64]) -> ControlFlow<()>,
{
    if !(t0.is_finite() && t_end.is_finite() && t_end > t0) {
        return Err(OdeError::InvalidInterval { t0, t_end });
    }
    if !(max_step_s.is_finite() && max_step_s > 0.0) {
        return Err(OdeError::InvalidStepSize { step_s: max_step_s });
    }
    check_dim(system.dim(), y0.len())?;
    let span = t_end - t0;
    let steps = ((span / max_step_s) * (1.0 - 1e-9)).ceil().max(1.0) as usize;
    let step_s = span / steps as f64;
    let mut stepper = Rk4::new(y0.len());
    let mut y = y0.to_vec();
    if observe(t0, &y).is_break() {
        return Ok(Rk4Run { steps: 0, step_s, t_final: t0, y_final: y, stopped_by_observer: true });
    }
    for n in 0..steps {
        let t = t0 + n as f64 * step_s;
        stepper.step(system, t, &mut y, step_s)?;
        let t_next = if n + 1 == steps { t_end } else { t0 + (n + 1) as f64 * step_s };
        if observe(t_next, &y).is_break() {
            return Ok(Rk4Run {
                steps: n + 1,
                step_s,
                t_final: t_next,
                y_final: y,
                stopped_by_observer: true,
            });
        }
    }
    Ok(Rk4Run { steps, step_s, t_final: t_end, y_final: y, stopped_by_observer: false })
}
