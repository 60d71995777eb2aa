//! The filtered derivative of thesis eq. (4.7), `H(s) = s / (tau s + 1)` with
//! `tau = 0.025 s`, in two exactly equivalent forms.
//!
//! # Continuous form (dynamic simulation)
//! Let `u(t)` be the signal to differentiate (the penetration `delta`) and
//! `y(t)` the filter output (its smoothed rate). `Y(s) = s/(tau s + 1) U(s)` is
//! `tau y' + y = u'`, so with the signal's rate `u'` available (a plant
//! simulation knows the point's vertical velocity) the realization with the
//! output itself as the state is
//!
//! ```text
//! y' = (u' - y) / tau                                   (4.7) as one ODE state
//! ```
//!
//! which has no direct feedthrough: the force at a time depends only on the
//! state and the current position. [`DerivativeFilter::state_derivative`] is
//! that right-hand side; a plant simulation integrates one such state per
//! contact point next to its own states.
//!
//! # Exact discretization (sampled data)
//! On sampled data the filter is advanced over each sample interval
//! `[t_k, t_k+1]` (length `h_k`, which may vary) by the exact solution of the
//! ODE for an assumed inter-sample input. We provide two:
//!
//! - [`DerivativeFilter::step_linear_signal`]: the **signal** `u` is linear
//!   between samples (first-order hold / linear interpolation of `u`). Then
//!   `u' = s_k = (u_k+1 - u_k)/h_k` is constant on the interval and
//!   `y_k+1 = a y_k + (1 - a) s_k`, `a = exp(-h_k/tau)`. This is what a
//!   continuous `s/(0.025 s + 1)` block computes when it is fed sampled data
//!   through linear interpolation (Simulink's *From Workspace* default), i.e.
//!   what the thesis' Simulink model did, and it is used by the fit.
//! - [`DerivativeFilter::step_linear_rate`]: the **rate** `u'` is linear
//!   between samples (for callers that have velocity samples, e.g. from a
//!   spline). Then `y_k+1 = a y_k + (1 - a) r_k+1 - tau (1 - a) (r_k+1 - r_k)/h_k`
//!   with `r = u'`.
//!
//! A zero-order hold of the *signal* is not used: a staircase `u` has an
//! impulsive derivative, so the ZOH-equivalent filter's output at the sample
//! after a jump is `Delta u / tau`, 2.5 times the true rate at 100 Hz. Both
//! discretizations above are exact for their hold and converge as `O(h^2)` to
//! the continuous filter driven by the smooth underlying signal; the tests check
//! exactness, the convergence and agreement with an RK4 integration of the
//! continuous form on a fine grid.

use crate::error::ContactError;

/// The thesis' derivative filter time constant, eq. (4.7) (s).
pub const THESIS_TIME_CONSTANT_S: f64 = 0.025;

/// A first-order filtered derivative `s / (tau s + 1)` (thesis eq. (4.7)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivativeFilter {
    time_constant_s: f64,
}

impl DerivativeFilter {
    /// A filter with time constant `tau` (s); `tau` must be finite and > 0.
    ///
    /// # Example
    /// ```
    /// let f = contact::filter::DerivativeFilter::new(0.025).unwrap();
    /// assert!(contact::filter::DerivativeFilter::new(0.0).is_err());
    /// # let _ = f;
    /// ```
    pub fn new(time_constant_s: f64) -> Result<Self, ContactError> {
        if !(time_constant_s.is_finite() && time_constant_s > 0.0) {
            return Err(ContactError::InvalidParameter {
                parameter: "time_constant_s",
                value: time_constant_s,
                reason: "must be finite and > 0",
            });
        }
        Ok(Self { time_constant_s })
    }

    /// The thesis filter, `tau = 0.025 s` (eq. (4.7)).
    pub fn thesis() -> Self {
        Self { time_constant_s: THESIS_TIME_CONSTANT_S }
    }

    /// Time constant `tau` (s).
    pub fn time_constant_s(&self) -> f64 {
        self.time_constant_s
    }

    /// Continuous form: `dy/dt = (u' - y)/tau` given the filter state `y`
    /// (the filtered rate) and the signal's current rate `u'`.
    /// Thesis eq. (4.7) realized as one ODE state.
    pub fn state_derivative(&self, filtered_rate: f64, signal_rate: f64) -> f64 {
        (signal_rate - filtered_rate) / self.time_constant_s
    }

    /// Exact step over an interval of length `dt_s` for a signal that is
    /// linear between `signal_start` and `signal_end` (first-order hold).
    pub fn step_linear_signal(
        &self,
        filtered_rate: f64,
        signal_start: f64,
        signal_end: f64,
        dt_s: f64,
    ) -> f64 {
        let slope = (signal_end - signal_start) / dt_s;
        // y_k+1 = a y_k + (1 - a) s_k with 1 - a = -expm1(-h/tau) (no cancellation).
        let one_minus_a = -(-dt_s / self.time_constant_s).exp_m1();
        filtered_rate + one_minus_a * (slope - filtered_rate)
    }

    /// Exact step over an interval of length `dt_s` for a rate that is linear
    /// between `rate_start` and `rate_end`.
    pub fn step_linear_rate(
        &self,
        filtered_rate: f64,
        rate_start: f64,
        rate_end: f64,
        dt_s: f64,
    ) -> f64 {
        let tau = self.time_constant_s;
        let one_minus_a = -(-dt_s / tau).exp_m1();
        // Particular solution y_p(t) = r(t) - tau r'; homogeneous part decays by a.
        let ramp = (rate_end - rate_start) / dt_s;
        rate_end - tau * ramp + (1.0 - one_minus_a) * (filtered_rate - rate_start + tau * ramp)
    }

    /// Filters a sampled signal (first-order hold, exact), writing the filtered
    /// rate at every sample into `out`.
    ///
    /// The initial state is the first interval's slope, i.e. the steady state
    /// of the filter for a signal that was a ramp before the first sample.
    /// `time_s` must be strictly increasing and as long as `signal` and `out`
    /// (checked by the callers that build validated inputs; a mismatch here
    /// only filters the common prefix).
    pub fn filter_signal(&self, time_s: &[f64], signal: &[f64], out: &mut [f64]) {
        let n = time_s.len().min(signal.len()).min(out.len());
        if n == 0 {
            return;
        }
        if n == 1 {
            out[0] = 0.0;
            return;
        }
        let mut y = (signal[1] - signal[0]) / (time_s[1] - time_s[0]);
        out[0] = y;
        for k in 0..n - 1 {
            y = self.step_linear_signal(y, signal[k], signal[k + 1], time_s[k + 1] - time_s[k]);
            out[k + 1] = y;
        }
    }

    /// Filters sampled rates (rate linear between samples, exact), writing the
    /// filtered rate at every sample into `out`; the initial state is the first
    /// rate (steady state).
    pub fn filter_rate(&self, time_s: &[f64], rate: &[f64], out: &mut [f64]) {
        let n = time_s.len().min(rate.len()).min(out.len());
        if n == 0 {
            return;
        }
        let mut y = rate[0];
        out[0] = y;
        for k in 0..n - 1 {
            y = self.step_linear_rate(y, rate[k], rate[k + 1], time_s[k + 1] - time_s[k]);
            out[k + 1] = y;
        }
    }
}

#[cfg(test)]
mod tests {
    //! The filter must reproduce closed-form responses of `s/(tau s + 1)`:
    //! a wrong sign or a naive difference fails by tens of percent.

    use super::*;
    use approx::assert_abs_diff_eq;

    /// Fixed-step RK4 of `y' = (u'(t) - y)/tau` (independent of the exact steps).
    fn rk4(
        f: &DerivativeFilter,
        rate: impl Fn(f64) -> f64,
        y0: f64,
        t0: f64,
        t1: f64,
        n: usize,
    ) -> f64 {
        let h = (t1 - t0) / n as f64;
        let mut y = y0;
        for i in 0..n {
            let t = t0 + i as f64 * h;
            let k1 = f.state_derivative(y, rate(t));
            let k2 = f.state_derivative(y + 0.5 * h * k1, rate(t + 0.5 * h));
            let k3 = f.state_derivative(y + 0.5 * h * k2, rate(t + 0.5 * h));
            let k4 = f.state_derivative(y + h * k3, rate(t + h));
            y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        y
    }

    #[test]
    fn rejects_bad_time_constant() {
        for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                DerivativeFilter::new(tau),
                Err(ContactError::InvalidParameter { parameter: "time_constant_s", .. })
            ));
        }
    }

    /// Ramp `u = c t` from rest (y(0) = 0): `y(t) = c (1 - exp(-t/tau))`.
    #[test]
    fn ramp_response_is_exact() {
        let f = DerivativeFilter::thesis();
        let c = 0.7;
        let mut y_signal = 0.0;
        let mut y_rate = 0.0;
        let mut t = 0.0;
        let mut prev_rate = c; // a ramp starting at t = 0: rate is c at once
        for k in 0..50 {
            let h = if k % 2 == 0 { 0.01 } else { 0.013 }; // uneven steps
            y_signal = f.step_linear_signal(y_signal, c * t, c * (t + h), h);
            y_rate = f.step_linear_rate(y_rate, prev_rate, c, h);
            prev_rate = c;
            t += h;
            let exact = c * (1.0 - (-t / 0.025).exp());
            assert_abs_diff_eq!(y_signal, exact, epsilon = 1e-14);
            assert_abs_diff_eq!(y_rate, exact, epsilon = 1e-14);
        }
    }

    /// Rate linear in time, `u' = r0 + m t`, y(0) = r0 - tau m (steady state):
    /// `y(t) = r0 + m t - tau m` exactly.
    #[test]
    fn linear_rate_steady_state_is_exact() {
        let f = DerivativeFilter::thesis();
        let (r0, m) = (-0.3, 4.0);
        let tau = 0.025;
        let mut y = r0 - tau * m;
        let mut t = 0.0;
        for _ in 0..40 {
            let h = 0.0167;
            y = f.step_linear_rate(y, r0 + m * t, r0 + m * (t + h), h);
            t += h;
            assert_abs_diff_eq!(y, r0 + m * t - tau * m, epsilon = 1e-13);
        }
    }

    /// Continuous (RK4, 1e-5 s steps) and discrete (100 Hz samples) agree for a
    /// piecewise-linear signal to RK4 accuracy, because the hold is exact.
    #[test]
    fn continuous_and_discrete_agree_on_piecewise_linear_signal() {
        let f = DerivativeFilter::thesis();
        let h = 0.01;
        let samples: Vec<f64> = (0..60).map(|k| (0.37 * k as f64).sin() * 0.05).collect();
        let times: Vec<f64> = (0..60).map(|k| k as f64 * h).collect();
        let mut discrete = vec![0.0; 60];
        f.filter_signal(&times, &samples, &mut discrete);
        let mut y = discrete[0];
        for k in 0..59 {
            let slope = (samples[k + 1] - samples[k]) / h;
            y = rk4(&f, |_| slope, y, times[k], times[k + 1], 1000);
            assert_abs_diff_eq!(y, discrete[k + 1], epsilon = 1e-10);
        }
    }

    /// For a smooth signal `u = A sin(w t)`, the filter driven continuously by
    /// the exact rate (RK4, 1e-5 s steps) and the sampled filters agree, and the
    /// sampled error falls ~4x per halving of the sample interval (O(h^2)).
    /// At 100 Hz the difference is below 1 % of the rate amplitude.
    #[test]
    fn continuous_and_discrete_agree_on_smooth_signal() {
        let f = DerivativeFilter::thesis();
        let (amp, w) = (0.04, 2.0 * std::f64::consts::PI * 2.0);
        let rate = |t: f64| amp * w * (w * t).cos();
        let t_end = 1.0;
        let mut errors = Vec::new();
        for n in [100_usize, 200, 400] {
            let h = t_end / n as f64;
            let times: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
            let signal: Vec<f64> = times.iter().map(|&t| amp * (w * t).sin()).collect();
            let rates: Vec<f64> = times.iter().map(|&t| rate(t)).collect();
            let mut from_signal = vec![0.0; n + 1];
            let mut from_rate = vec![0.0; n + 1];
            f.filter_signal(&times, &signal, &mut from_signal);
            f.filter_rate(&times, &rates, &mut from_rate);
            // Reference: continuous filter from the same initial state as the
            // rate form (y0 = u'(0)), integrated on a 1e-5 s grid.
            let mut y = rate(0.0);
            let (mut max_sig, mut max_rate) = (0.0_f64, 0.0_f64);
            for k in 0..n {
                y = rk4(&f, rate, y, times[k], times[k + 1], 100_000 / n);
                max_rate = max_rate.max((y - from_rate[k + 1]).abs());
                // The signal form starts from the first slope; compare after
                // its start-up transient has decayed (t > 10 tau).
                if times[k + 1] > 0.25 {
                    max_sig = max_sig.max((y - from_signal[k + 1]).abs());
                }
            }
            errors.push((max_sig, max_rate));
        }
        let peak_rate = amp * w;
        assert!(errors[0].0 < 0.01 * peak_rate, "signal form at 100 Hz: {:?}", errors[0]);
        assert!(errors[0].1 < 0.01 * peak_rate, "rate form at 100 Hz: {:?}", errors[0]);
        for pair in errors.windows(2) {
            let (r_sig, r_rate) = (pair[0].0 / pair[1].0, pair[0].1 / pair[1].1);
            assert!((3.5..4.5).contains(&r_sig), "signal-form order ratio {r_sig}");
            assert!((3.5..4.5).contains(&r_rate), "rate-form order ratio {r_rate}");
        }
    }

    /// Sinusoidal steady state: gain `w / sqrt(1 + (w tau)^2)` (|H(jw)|).
    #[test]
    fn frequency_response_gain() {
        let f = DerivativeFilter::thesis();
        let w = 2.0 * std::f64::consts::PI * 5.0;
        let n = 20_000;
        let h = 2.0 / n as f64;
        let times: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
        let signal: Vec<f64> = times.iter().map(|&t| (w * t).sin()).collect();
        let mut out = vec![0.0; n + 1];
        f.filter_signal(&times, &signal, &mut out);
        let peak = out[n / 2..].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let expected = w / (1.0 + (w * 0.025).powi(2)).sqrt();
        assert_abs_diff_eq!(peak, expected, epsilon = 1e-3 * expected);
    }
}
