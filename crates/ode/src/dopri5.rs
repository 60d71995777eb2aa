//! The adaptive Dormand–Prince 5(4) method with dense output and events.
//!
//! Coefficients, error estimator and the fourth-order continuous extension
//! are those of Hairer's `dopri5.f` (Hairer, Nørsett, Wanner, *Solving ODEs
//! I*, §II.5 Table 5.2 and §II.6 "dense output"). The step size controller is
//! the standard one, `h_new = h * clamp(0.9 err^(-1/5), 0.2, 10)`, with no
//! increase right after a rejected step.

use crate::{OdeError, OdeSystem, check_dim, check_positive, first_non_finite, roundoff_s};

// Butcher tableau (Dormand & Prince 1980).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error estimate: fifth minus fourth order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (dopri5.f, CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Options of the adaptive integrator.
#[derive(Debug, Clone, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance per component (dimensionless), > 0.
    pub rtol: f64,
    /// Absolute tolerance per component (state units), > 0.
    pub atol: f64,
    /// First step (s); `None` chooses it with Hairer's heuristic.
    pub initial_step_s: Option<f64>,
    /// Largest step allowed (s). Events whose sign change could hide inside
    /// one step need this no larger than the event's shortest duration.
    pub max_step_s: f64,
    /// Budget of accepted plus rejected steps.
    pub max_steps: usize,
}

impl Dopri5Options {
    /// Options with the given tolerances, automatic first step, no step
    /// limit and a budget of 100 000 steps.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self { rtol, atol, initial_step_s: None, max_step_s: f64::INFINITY, max_steps: 100_000 }
    }

    fn validate(&self) -> Result<(), OdeError> {
        check_positive("rtol", self.rtol)?;
        check_positive("atol", self.atol)?;
        if let Some(h) = self.initial_step_s {
            check_positive("initial_step_s", h)?;
        }
        if self.max_step_s.is_nan() || self.max_step_s <= 0.0 {
            return Err(OdeError::InvalidOption {
                parameter: "max_step_s",
                value: self.max_step_s,
                reason: "must be > 0",
            });
        }
        if self.max_steps == 0 {
            return Err(OdeError::InvalidOption {
                parameter: "max_steps",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// One adaptive Dormand–Prince integrator in progress: call
/// [`Dopri5::step`] until it reaches the end time, and
/// [`Dopri5::interpolate`] for the state anywhere inside the last step.
///
/// # Example
/// The harmonic oscillator `x'' = -x` from `x = 1` over one period, stepped
/// by hand, with the dense output at a quarter period:
/// ```
/// use ode::{Dopri5, Dopri5Options, from_fn};
/// let oscillator = from_fn(2, |_t, y: &[f64], dy: &mut [f64]| { dy[0] = y[1]; dy[1] = -y[0]; });
/// let period = 2.0 * std::f64::consts::PI;
/// let mut solver = Dopri5::new(&oscillator, 0.0, &[1.0, 0.0], Dopri5Options::with_tolerances(1e-10, 1e-12))?;
/// let mut quarter = None;
/// while solver.t() < period {
///     let t_before = solver.t();
///     solver.step(&oscillator, period)?;
///     if (t_before..=solver.t()).contains(&(period / 4.0)) {
///         quarter = Some(solver.interpolate(period / 4.0));
///     }
/// }
/// assert!((solver.y()[0] - 1.0).abs() < 1e-8, "back to x = 1 after a period");
/// let quarter = quarter.expect("a step covers t = T/4");
/// assert!(quarter[0].abs() < 1e-6 && (quarter[1] + 1.0).abs() < 1e-6, "x = 0, v = -1 at T/4");
/// # Ok::<(), ode::OdeError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Dopri5 {
    options: Dopri5Options,
    t: f64,
    y: Vec<f64>,
    /// f(t, y): first-same-as-last, reused as k1 of the next step.
    f: Vec<f64>,
    h: f64,
    k: [Vec<f64>; 7],
    y_new: Vec<f64>,
    stage: Vec<f64>,
    /// Dense output coefficients of the last accepted step.
    cont: [Vec<f64>; 5],
    t_old: f64,
    h_old: f64,
    last_rejected: bool,
    accepted_steps: usize,
    rejected_steps: usize,
    rhs_calls: usize,
}

impl Dopri5 {
    /// Starts at `(t0, y0)`.
    ///
    /// # Errors
    /// Invalid options, a `y0` of the wrong length, or a non-finite `y0` or
    /// `f(t0, y0)`.
    pub fn new<S: OdeSystem + ?Sized>(
        system: &S,
        t0: f64,
        y0: &[f64],
        options: Dopri5Options,
    ) -> Result<Self, OdeError> {
        options.validate()?;
        check_dim(system.dim(), y0.len())?;
        if let Some(index) = first_non_finite(y0) {
            return Err(OdeError::NonFiniteState { t: t0, index });
        }
        let n = y0.len();
        let mut f = vec![0.0; n];
        system.rhs(t0, y0, &mut f);
        if let Some(index) = first_non_finite(&f) {
            return Err(OdeError::NonFiniteState { t: t0, index });
        }
        let mut integrator = Self {
            h: 0.0,
            t: t0,
            y: y0.to_vec(),
            f,
            k: std::array::from_fn(|_| vec![0.0; n]),
            y_new: vec![0.0; n],
            stage: vec![0.0; n],
            cont: std::array::from_fn(|_| y0.to_vec()),
            t_old: t0,
            h_old: 0.0,
            last_rejected: false,
            accepted_steps: 0,
            rejected_steps: 0,
            rhs_calls: 1,
            options,
        };
        integrator.h = match integrator.options.initial_step_s {
            Some(h) => h,
            None => integrator.initial_step(system),
        }
        .min(integrator.options.max_step_s);
        Ok(integrator)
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

    /// Right-hand-side evaluations so far.
    pub fn rhs_calls(&self) -> usize {
        self.rhs_calls
    }

    /// Start and end of the last accepted step, the interval on which
    /// [`Dopri5::interpolate`] is valid.
    pub fn last_step(&self) -> (f64, f64) {
        (self.t_old, self.t_old + self.h_old)
    }

    fn weighted_rms(&self, v: &[f64], y_a: &[f64], y_b: &[f64]) -> f64 {
        let (rtol, atol) = (self.options.rtol, self.options.atol);
        let sum: f64 = v
            .iter()
            .zip(y_a.iter().zip(y_b))
            .map(|(&vi, (&a, &b))| {
                let scale = atol + rtol * a.abs().max(b.abs());
                (vi / scale).powi(2)
            })
            .sum();
        (sum / v.len().max(1) as f64).sqrt()
    }

    /// Hairer's starting step heuristic (`HINIT` of `dopri5.f`).
    fn initial_step<S: OdeSystem + ?Sized>(&mut self, system: &S) -> f64 {
        let n = self.y.len();
        let zeros = vec![0.0; n];
        let d0 = self.weighted_rms(&self.y, &self.y, &zeros);
        let d1 = self.weighted_rms(&self.f, &self.y, &zeros);
        let h0 = if d0 < 1e-10 || d1 < 1e-10 { 1e-6 } else { 0.01 * d0 / d1 };
        let h0 = h0.min(self.options.max_step_s);
        for i in 0..n {
            self.stage[i] = self.y[i] + h0 * self.f[i];
        }
        system.rhs(self.t + h0, &self.stage, &mut self.k[1]);
        self.rhs_calls += 1;
        let diff: Vec<f64> = self.k[1].iter().zip(&self.f).map(|(a, b)| a - b).collect();
        let d2 = self.weighted_rms(&diff, &self.y, &zeros) / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / 5.0)
        };
        let h = (100.0 * h0).min(h1);
        if h.is_finite() && h > 0.0 { h } else { 1e-6 }
    }

    /// Takes one accepted step toward `t_end` (never past it), retrying with
    /// smaller steps as the error estimate requires. Returns the new time.
    ///
    /// # Errors
    /// [`OdeError::StepSizeTooSmall`], [`OdeError::TooManySteps`] or
    /// [`OdeError::NonFiniteState`] (a stage that stays non-finite however
    /// small the step).
    pub fn step<S: OdeSystem + ?Sized>(&mut self, system: &S, t_end: f64) -> Result<f64, OdeError> {
        let n = self.y.len();
        loop {
            if self.accepted_steps + self.rejected_steps >= self.options.max_steps {
                return Err(OdeError::TooManySteps {
                    t: self.t,
                    max_steps: self.options.max_steps,
                });
            }
            let remaining = t_end - self.t;
            if remaining <= roundoff_s(self.t) {
                // `t_end` is this time to rounding: arrive without a step.
                self.t = self.t.max(t_end);
                return Ok(self.t);
            }
            let mut h = self.h.min(self.options.max_step_s);
            // Land exactly on t_end, and avoid a sliver of a last step.
            let reaches_end = 1.1 * h >= remaining;
            if reaches_end {
                h = remaining;
            }
            if h <= roundoff_s(self.t) {
                return Err(OdeError::StepSizeTooSmall { t: self.t, step_s: h });
            }
            self.stages(system, h);
            self.rhs_calls += 6;
            let finite =
                first_non_finite(&self.y_new).is_none() && first_non_finite(&self.k[6]).is_none();
            let err = if finite {
                let mut e = std::mem::take(&mut self.stage);
                for (i, ei) in e.iter_mut().enumerate() {
                    *ei = h
                        * (E1 * self.f[i]
                            + E3 * self.k[2][i]
                            + E4 * self.k[3][i]
                            + E5 * self.k[4][i]
                            + E6 * self.k[5][i]
                            + E7 * self.k[6][i]);
                }
                let err = self.weighted_rms(&e, &self.y, &self.y_new);
                self.stage = e;
                err
            } else {
                f64::INFINITY
            };
            if err <= 1.0 {
                // Dense output coefficients (CONTD5), then accept.
                for i in 0..n {
                    let ydiff = self.y_new[i] - self.y[i];
                    let bspl = h * self.f[i] - ydiff;
                    self.cont[0][i] = self.y[i];
                    self.cont[1][i] = ydiff;
                    self.cont[2][i] = bspl;
                    self.cont[3][i] = ydiff - h * self.k[6][i] - bspl;
                    self.cont[4][i] = h
                        * (D1 * self.f[i]
                            + D3 * self.k[2][i]
                            + D4 * self.k[3][i]
                            + D5 * self.k[4][i]
                            + D6 * self.k[5][i]
                            + D7 * self.k[6][i]);
                }
                self.t_old = self.t;
                self.h_old = h;
                self.t = if reaches_end { t_end } else { self.t + h };
                std::mem::swap(&mut self.y, &mut self.y_new);
                std::mem::swap(&mut self.f, &mut self.k[6]);
                self.accepted_steps += 1;
                let mut factor = (0.9 * err.max(1e-10).powf(-0.2)).clamp(0.2, 10.0);
                if self.last_rejected {
                    factor = factor.min(1.0);
                }
                self.last_rejected = false;
                self.h = h * factor;
                return Ok(self.t);
            }
            self.rejected_steps += 1;
            self.last_rejected = true;
            let factor = if err.is_finite() { (0.9 * err.powf(-0.2)).clamp(0.2, 1.0) } else { 0.2 };
            self.h = h * factor;
            if !finite && self.h <= roundoff_s(self.t) {
                let index = first_non_finite(&self.y_new).unwrap_or(0);
                return Err(OdeError::NonFiniteState { t: self.t + h, index });
            }
        }
    }

    /// The six new stages of a step of size `h`; the 5th-order solution goes
    /// to `y_new` and `f(t + h, y_new)` to `k[6]`.
    fn stages<S: OdeSystem + ?Sized>(&mut self, system: &S, h: f64) {
        let n = self.y.len();
        let (t, y, f) = (self.t, &self.y, &self.f);
        let [_, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let stage = &mut self.stage;
        for i in 0..n {
            stage[i] = y[i] + h * A21 * f[i];
        }
        system.rhs(t + C2 * h, stage, k2);
        for i in 0..n {
            stage[i] = y[i] + h * (A31 * f[i] + A32 * k2[i]);
        }
        system.rhs(t + C3 * h, stage, k3);
        for i in 0..n {
            stage[i] = y[i] + h * (A41 * f[i] + A42 * k2[i] + A43 * k3[i]);
        }
        system.rhs(t + C4 * h, stage, k4);
        for i in 0..n {
            stage[i] = y[i] + h * (A51 * f[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        system.rhs(t + C5 * h, stage, k5);
        for i in 0..n {
            stage[i] =
                y[i] + h * (A61 * f[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        system.rhs(t + h, stage, k6);
        for i in 0..n {
            self.y_new[i] =
                y[i] + h * (A71 * f[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        system.rhs(t + h, &self.y_new, k7);
    }

    /// Fourth-order dense output at `t` inside the last accepted step
    /// (see [`Dopri5::last_step`]), written into `out`.
    pub fn interpolate_into(&self, t: f64, out: &mut [f64]) {
        let s = if self.h_old > 0.0 { (t - self.t_old) / self.h_old } else { 0.0 };
        let s1 = 1.0 - s;
        for (i, o) in out.iter_mut().enumerate() {
            let c = |k: usize| self.cont[k][i];
            *o = c(0) + s * (c(1) + s1 * (c(2) + s * (c(3) + s1 * c(4))));
        }
    }

    /// Fourth-order dense output at `t` inside the last accepted step.
    pub fn interpolate(&self, t: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.y.len()];
        self.interpolate_into(t, &mut out);
        out
    }
}

/// Which sign change of an event function counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From negative to non-negative.
    Rising,
    /// From positive to non-positive.
    Falling,
    /// Either.
    Either,
}

/// A boxed event function `g(t, y)`.
pub type EventFunction<'a> = Box<dyn Fn(f64, &[f64]) -> f64 + 'a>;

/// An event: a scalar function `g(t, y)` whose zero crossing is located on
/// the dense output.
pub struct Event<'a> {
    /// The event function.
    pub function: EventFunction<'a>,
    /// Which crossings count.
    pub direction: Direction,
    /// Whether the integration stops at this event.
    pub terminal: bool,
}

impl<'a> Event<'a> {
    /// An event on `function` with the given direction and terminality.
    pub fn new(
        function: impl Fn(f64, &[f64]) -> f64 + 'a,
        direction: Direction,
        terminal: bool,
    ) -> Self {
        Self { function: Box::new(function), direction, terminal }
    }
}

impl std::fmt::Debug for Event<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Event")
            .field("direction", &self.direction)
            .field("terminal", &self.terminal)
            .finish_non_exhaustive()
    }
}

/// A located event.
#[derive(Debug, Clone, PartialEq)]
pub struct EventHit {
    /// Index of the event in the list given to [`solve_dopri5`].
    pub index: usize,
    /// Time of the zero crossing (s).
    pub t: f64,
    /// State at that time (dense output).
    pub y: Vec<f64>,
}

/// Why [`solve_dopri5`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The end time was reached.
    EndTime,
    /// A terminal event fired; its index in the event list.
    Event(usize),
}

/// The result of [`solve_dopri5`].
#[derive(Debug, Clone, PartialEq)]
pub struct Dopri5Solution {
    /// Times of the accepted steps, starting with `t0` (s).
    pub t: Vec<f64>,
    /// States at those times.
    pub y: Vec<Vec<f64>>,
    /// Dense-output coefficients per accepted step: `(t_start, h, [c0..c4])`.
    segments: Vec<(f64, f64, [Vec<f64>; 5])>,
    /// Located events, in time order.
    pub events: Vec<EventHit>,
    /// Why the integration stopped.
    pub stop: StopReason,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand-side evaluations.
    pub rhs_calls: usize,
}

impl Dopri5Solution {
    /// The state at any `t` between the first and last time, by the
    /// fourth-order dense output of the step containing it; `None` outside.
    pub fn interpolate(&self, t: f64) -> Option<Vec<f64>> {
        let (first, last) = (*self.t.first()?, *self.t.last()?);
        if !(t >= first && t <= last) {
            return None;
        }
        let idx = self.segments.partition_point(|(t0, _, _)| *t0 <= t).saturating_sub(1);
        let (t0, h, c) = self.segments.get(idx)?;
        let s = if *h > 0.0 { (t - t0) / h } else { 0.0 };
        let s1 = 1.0 - s;
        Some(
            (0..c[0].len())
                .map(|i| c[0][i] + s * (c[1][i] + s1 * (c[2][i] + s * (c[3][i] + s1 * c[4][i]))))
                .collect(),
        )
    }
}

fn crossed(direction: Direction, g_old: f64, g_new: f64) -> bool {
    let rising = g_old < 0.0 && g_new >= 0.0;
    let falling = g_old > 0.0 && g_new <= 0.0;
    match direction {
        Direction::Rising => rising,
        Direction::Falling => falling,
        Direction::Either => rising || falling,
    }
}

/// Integrates from `t0` to `t_end` adaptively, recording every accepted
/// step and locating the zero crossings of `events` on the dense output
/// (Illinois-modified regula falsi to a time tolerance of
/// `4 eps max(|t|, 1)`, bracketing kept throughout).
///
/// A terminal event ends the integration at the event time, with the state
/// there as the last sample.
///
/// # Errors
/// See [`Dopri5::new`] and [`Dopri5::step`]; [`OdeError::InvalidInterval`]
/// when `t_end <= t0`.
///
/// # Example
/// ```
/// use ode::{Direction, Dopri5Options, Event, StopReason, from_fn, solve_dopri5};
/// // A ball dropped from 1 m: y = [height, velocity]; stop at the ground.
/// let ball = from_fn(2, |_t, y: &[f64], dy: &mut [f64]| { dy[0] = y[1]; dy[1] = -9.81; });
/// let ground = Event::new(|_t, y: &[f64]| y[0], Direction::Falling, true);
/// let sol = solve_dopri5(&ball, 0.0, &[1.0, 0.0], 5.0, Dopri5Options::with_tolerances(1e-10, 1e-12), &[ground])?;
/// assert_eq!(sol.stop, StopReason::Event(0));
/// assert!((sol.events[0].t - (2.0f64 / 9.81).sqrt()).abs() < 1e-12);
/// # Ok::<(), ode::OdeError>(())
/// ```
pub fn solve_dopri5<S: OdeSystem + ?Sized>(
    system: &S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    options: Dopri5Options,
    events: &[Event<'_>],
) -> Result<Dopri5Solution, OdeError> {
    if !(t0.is_finite() && t_end.is_finite() && t_end > t0) {
        return Err(OdeError::InvalidInterval { t0, t_end });
    }
    let mut integrator = Dopri5::new(system, t0, y0, options)?;
    let mut sol = Dopri5Solution {
        t: vec![t0],
        y: vec![y0.to_vec()],
        segments: Vec::new(),
        events: Vec::new(),
        stop: StopReason::EndTime,
        accepted_steps: 0,
        rejected_steps: 0,
        rhs_calls: 0,
    };
    let mut g_old: Vec<f64> = events.iter().map(|e| (e.function)(t0, y0)).collect();
    let mut g_new = g_old.clone();
    let mut y_probe = vec![0.0; y0.len()];
    while integrator.t() < t_end {
        let t_new = integrator.step(system, t_end)?;
        let (t_a, _) = integrator.last_step();
        for (gi, e) in g_new.iter_mut().zip(events) {
            *gi = (e.function)(t_new, integrator.y());
        }
        // Locate every crossing inside the step, in time order.
        let mut hits: Vec<EventHit> = Vec::new();
        for (index, event) in events.iter().enumerate() {
            if !crossed(event.direction, g_old[index], g_new[index]) {
                continue;
            }
            let t_root = locate_root(
                |t| {
                    integrator.interpolate_into(t, &mut y_probe);
                    (event.function)(t, &y_probe)
                },
                t_a,
                g_old[index],
                t_new,
                g_new[index],
            );
            hits.push(EventHit { index, t: t_root, y: integrator.interpolate(t_root) });
        }
        hits.sort_by(|a, b| a.t.total_cmp(&b.t));
        let terminal = hits.iter().position(|h| events[h.index].terminal);
        let segment = (t_a, t_new - t_a, integrator.cont.clone());
        if let Some(k) = terminal {
            hits.truncate(k + 1);
            let hit = hits[k].clone();
            sol.events.extend(hits);
            sol.segments.push(segment);
            sol.t.push(hit.t);
            sol.y.push(hit.y);
            sol.stop = StopReason::Event(hit.index);
            break;
        }
        sol.events.extend(hits);
        sol.segments.push(segment);
        sol.t.push(t_new);
        sol.y.push(integrator.y().to_vec());
        std::mem::swap(&mut g_old, &mut g_new);
    }
    sol.accepted_steps = integrator.accepted_steps();
    sol.rejected_steps = integrator.rejected_steps();
    sol.rhs_calls = integrator.rhs_calls();
    Ok(sol)
}

/// Illinois regula falsi on a bracketing interval `[a, b]` with `g(a)`,
/// `g(b)` of opposite signs (or `g(b) == 0`). Returns the right end of the
/// final bracket, so the returned time is at or just after the crossing.
fn locate_root(
    mut g: impl FnMut(f64) -> f64,
    mut a: f64,
    mut ga: f64,
    mut b: f64,
    mut gb: f64,
) -> f64 {
    if gb == 0.0 {
        return b;
    }
    let mut side = 0i8;
    for _ in 0..200 {
        let tol = 4.0 * f64::EPSILON * a.abs().max(b.abs()).max(1.0);
        if (b - a).abs() <= tol {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let gc = g(c);
        if gc == 0.0 {
            return c;
        }
        if (gc < 0.0) == (ga < 0.0) {
            a = c;
            ga = gc;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        } else {
            b = c;
            gb = gc;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        }
    }
    b
}
