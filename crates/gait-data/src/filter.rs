//! Low-pass filtering with derivatives: the CSU lab's "real-time"
//! second-order Butterworth filter, and its zero-lag two-pass use.
//!
//! [`RealTimeButterworth`] is a port of `rtfilter.m`: the filter
//! `ÿ = a (x − y) − b ẏ`, with `a = (2π f₀)²` and `b = √2 · 2π f₀`
//! (a 2nd-order Butterworth low pass), integrated from sample to sample by
//! the implicit midpoint (trapezoidal) rule with the actual time step
//! `h = t_k − t_{k−1}`:
//!
//! ```text
//! d = 4 + 2hb + h²a
//! y_k  = [(4 + 2hb − h²a) y + 4h ẏ]/d + (2h²a/d)(x_k + x_{k−1})/2
//! ẏ_k  = [−4ha y + (4 − 2hb − h²a) ẏ]/d + (4ha/d)(x_k + x_{k−1})/2
//! ÿ_k  = (ẏ_k − ẏ_{k−1}) / h
//! ```
//!
//! so the filtered signal comes with its first and second derivatives "from
//! the filter states". Note that ÿ is a backward difference of ẏ: it is the
//! acceleration half a sample *before* t_k (a lag of h/2, 5 ms at 100 Hz);
//! `leg2d.m` uses it as is, and so do we. The state resets (y = x, ẏ = ÿ = 0) on the first call
//! and whenever time does not advance.
//!
//! [`filtfilt_rt`] is a port of `myfiltfilt.m`: the filter runs backward in
//! time (on `−t` reversed), then forward over the backward pass's output,
//! each pass at `f₀ / 0.802` — Winter's correction, which makes the combined
//! fourth-order response −3 dB at `f₀` (`0.802⁴ ≈ 0.414`, so the two-pass
//! gain is `1/(1 + 0.414) ≈ 1/√2`). Derivatives are those of the forward pass.
//!
//! **Faithful quirk.** In MATLAB/Octave the filter state is `persistent` and
//! is *not* reset between the two passes when `t₀ > 0`: the backward pass ends
//! at time `−t₀`, so the forward pass begins with one trapezoidal step of
//! length `h = 2 t₀` from the backward pass's final state instead of a reset.
//! We reproduce that exactly (it only shapes the first few samples), so that
//! the results equal `leg2d.m`'s; see the test against
//! `leg2d_port_reference_6Hz.csv`.
//!
//! # References
//! * `rtfilter.m`, `myfiltfilt.m`, in GaitAnalysisToolKit 0.2.0
//!   (`gaitanalysis/octave/2d_inverse_dynamics/`), Apache-2.0, CSU Human
//!   Motion and Control lab (A. J. van den Bogert).
//! * Winter, D.A. (2009), *Biomechanics and Motor Control of Human Movement*,
//!   4th ed., §3.4.4.4 (cutoff correction 0.802 for a dual-pass 2nd-order filter).

use crate::error::{GaitDataError, Result};

/// Winter's correction for a dual-pass second-order filter: each pass runs
/// at `f₀ / 0.802`.
pub const DUAL_PASS_CORRECTION: f64 = 0.802;

#[derive(Debug, Clone, Copy, PartialEq)]
struct State {
    t: f64,
    x: f64,
    y: f64,
    yd: f64,
}

/// One output sample of the filter: value and first two derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterOutput {
    /// Filtered value.
    pub y: f64,
    /// Its time derivative (per s).
    pub yd: f64,
    /// Its second time derivative (per s²).
    pub ydd: f64,
}

/// Second-order Butterworth low pass integrated sample by sample (`rtfilter.m`).
#[derive(Debug, Clone, PartialEq)]
pub struct RealTimeButterworth {
    cutoff_hz: f64,
    state: Option<State>,
}

impl RealTimeButterworth {
    /// A filter with cutoff `cutoff_hz` (Hz) and no state yet.
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] unless the cutoff is finite and positive.
    pub fn new(cutoff_hz: f64) -> Result<Self> {
        check_cutoff(cutoff_hz)?;
        Ok(Self { cutoff_hz, state: None })
    }

    /// Cutoff frequency (Hz).
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// Process the sample `x` taken at time `t_s`.
    pub fn step(&mut self, t_s: f64, x: f64) -> FilterOutput {
        let out = match self.state {
            Some(s) if t_s > s.t => {
                let h = t_s - s.t;
                let w = 2.0 * std::f64::consts::PI * self.cutoff_hz;
                let a = w * w;
                let b = std::f64::consts::SQRT_2 * w;
                let denom = 4.0 + 2.0 * h * b + h * h * a;
                let ca = (4.0 + 2.0 * h * b - h * h * a) / denom;
                let cb = 4.0 * h / denom;
                let cc = -4.0 * h * a / denom;
                let cd = (4.0 - 2.0 * h * b - h * h * a) / denom;
                let ce = 2.0 * h * h * a / denom;
                let cf = 4.0 * h * a / denom;
                let xm = (x + s.x) / 2.0;
                let y = ca * s.y + cb * s.yd + ce * xm;
                let yd = cc * s.y + cd * s.yd + cf * xm;
                FilterOutput { y, yd, ydd: (yd - s.yd) / h }
            }
            _ => FilterOutput { y: x, yd: 0.0, ydd: 0.0 },
        };
        self.state = Some(State { t: t_s, x, y: out.y, yd: out.yd });
        out
    }
}

fn check_cutoff(cutoff_hz: f64) -> Result<()> {
    if cutoff_hz.is_finite() && cutoff_hz > 0.0 {
        Ok(())
    } else {
        Err(GaitDataError::InvalidParameter {
            parameter: "cutoff_hz",
            value: cutoff_hz,
            reason: "must be finite and positive".into(),
        })
    }
}

/// A filtered signal with derivatives, one value per input sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Filtered {
    /// Filtered values.
    pub y: Vec<f64>,
    /// First derivative (per s).
    pub yd: Vec<f64>,
    /// Second derivative (per s²).
    pub ydd: Vec<f64>,
}

/// Zero-lag two-pass filtering with derivatives (`myfiltfilt.m`), nominal
/// cutoff `cutoff_hz` (each pass at `cutoff_hz / 0.802`).
///
/// # Errors
/// [`GaitDataError::InvalidParameter`] (cutoff), [`GaitDataError::LengthMismatch`],
/// [`GaitDataError::TooFewSamples`] (empty input), and
/// [`GaitDataError::NonIncreasingTime`] / [`GaitDataError::MissingSample`]
/// for non-increasing time or non-finite samples (remove missing samples
/// first, as `leg2d` does).
///
/// # Example
/// ```
/// use gait_data::filter::filtfilt_rt;
/// let t: Vec<f64> = (0..200).map(|i| 1.0 + i as f64 * 0.01).collect();
/// let x: Vec<f64> = t.iter().map(|t| 2.0 * t).collect(); // a ramp, slope 2
/// let f = filtfilt_rt(&t, &x, 6.0)?;
/// assert!((f.yd[100] - 2.0).abs() < 1e-6); // away from the ends the slope is exact
/// # Ok::<(), gait_data::error::GaitDataError>(())
/// ```
pub fn filtfilt_rt(time_s: &[f64], x: &[f64], cutoff_hz: f64) -> Result<Filtered> {
    check_cutoff(cutoff_hz)?;
    if time_s.len() != x.len() {
        return Err(GaitDataError::LengthMismatch {
            what: "filter input".into(),
            expected: time_s.len(),
            found: x.len(),
        });
    }
    if x.is_empty() {
        return Err(GaitDataError::TooFewSamples {
            what: "filter input".into(),
            required: 1,
            found: 0,
        });
    }
    for i in 0..x.len() {
        if !x[i].is_finite() {
            return Err(GaitDataError::MissingSample {
                path: "filter input".into(),
                line: 0,
                column: "x".into(),
                time_s: time_s[i],
            });
        }
        if !time_s[i].is_finite() || (i > 0 && time_s[i] <= time_s[i - 1]) {
            return Err(GaitDataError::NonIncreasingTime {
                path: "filter input".into(),
                line: 0,
                column: "time".into(),
                previous_s: if i > 0 { time_s[i - 1] } else { f64::NEG_INFINITY },
                time_s: time_s[i],
            });
        }
    }
    let n = x.len();
    let pass_cutoff = cutoff_hz / DUAL_PASS_CORRECTION;
    // One filter object for both passes: the state carries over, as with the
    // `persistent` state of rtfilter.m (see the module doc).
    let mut filter = RealTimeButterworth::new(pass_cutoff)?;
    let mut backward = vec![0.0; n];
    for k in 0..n {
        let i = n - 1 - k;
        backward[i] = filter.step(-time_s[i], x[i]).y;
    }
    let mut out = Filtered { y: vec![0.0; n], yd: vec![0.0; n], ydd: vec![0.0; n] };
    for i in 0..n {
        let o = filter.step(time_s[i], backward[i]);
        out.y[i] = o.y;
        out.yd[i] = o.yd;
        out.ydd[i] = o.ydd;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(n: usize, t0: f64, dt: f64) -> Vec<f64> {
        (0..n).map(|i| t0 + i as f64 * dt).collect()
    }

    #[test]
    fn constant_passes_unchanged_with_zero_derivatives() {
        let t = uniform(100, 3.0, 0.01);
        let f = filtfilt_rt(&t, &vec![1.25; 100], 6.0).unwrap();
        for i in 0..100 {
            assert!((f.y[i] - 1.25).abs() < 1e-12);
            assert!(f.yd[i].abs() < 1e-9 && f.ydd[i].abs() < 1e-6, "{i}: {} {}", f.yd[i], f.ydd[i]);
        }
    }

    #[test]
    fn dual_pass_gain_is_minus_3_db_at_the_cutoff() {
        // A sine at the nominal cutoff, 1 kHz sampling (little frequency
        // warping of the trapezoidal rule: tan(pi f/fs) ≈ pi f/fs within 0.1 %),
        // measured in the middle of a long record.
        let f0 = 6.0;
        let t = uniform(20_000, 0.0, 0.001);
        let x: Vec<f64> = t.iter().map(|t| (2.0 * std::f64::consts::PI * f0 * t).sin()).collect();
        let f = filtfilt_rt(&t, &x, f0).unwrap();
        let mid = &f.y[5_000..15_000];
        let amplitude = mid.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let expected = 1.0 / (1.0 + DUAL_PASS_CORRECTION.powi(4));
        assert!((amplitude - expected).abs() < 2e-3, "gain {amplitude}, expected {expected}");
        assert!((expected - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.001);
    }

    #[test]
    fn derivatives_of_a_slow_sine_match_the_analytic_ones() {
        // 1 Hz sine filtered at 6 Hz: dual-pass gain 1/(1+(0.802/6)^4) ≈ 0.99968,
        // zero phase; derivatives from the filter states vs analytic, 100 Hz.
        let w = 2.0 * std::f64::consts::PI;
        let t = uniform(1000, 0.0, 0.01);
        let x: Vec<f64> = t.iter().map(|t| (w * t).sin()).collect();
        let f = filtfilt_rt(&t, &x, 6.0).unwrap();
        for i in 200..800 {
            assert!((f.y[i] - x[i]).abs() < 2e-3, "y {i}");
            assert!((f.yd[i] - w * (w * t[i]).cos()).abs() < 2e-2 * w, "yd {i}");
            // ÿ is a backward difference of ẏ: it estimates the acceleration
            // half a sample earlier (leg2d keeps that half-sample lag).
            let t_half = t[i] - 0.005;
            assert!((f.ydd[i] + w * w * (w * t_half).sin()).abs() < 2e-3 * w * w, "ydd {i}");
        }
    }

    #[test]
    fn states_obey_the_trapezoidal_rule_exactly() {
        // The filter integrates y' = ẏ by the trapezoidal rule, so its outputs
        // satisfy y_k − y_{k−1} = h (ẏ_k + ẏ_{k−1}) / 2 and ÿ_k = (ẏ_k − ẏ_{k−1}) / h
        // to rounding, on irregular time steps (8.7–11.2 ms like D-Flow).
        let mut t = vec![2.0];
        for i in 1..300 {
            t.push(t[i - 1] + 0.0087 + 0.0025 * ((i * 7919) % 100) as f64 / 100.0);
        }
        let x: Vec<f64> = t.iter().map(|t| (3.0 * t).sin() + 0.3 * (17.0 * t).cos()).collect();
        let f = filtfilt_rt(&t, &x, 6.0).unwrap();
        for k in 1..t.len() {
            let h = t[k] - t[k - 1];
            assert!((f.y[k] - f.y[k - 1] - 0.5 * h * (f.yd[k] + f.yd[k - 1])).abs() < 1e-13, "{k}");
            assert!((f.ydd[k] - (f.yd[k] - f.yd[k - 1]) / h).abs() < 1e-9, "{k}");
        }
    }

    #[test]
    fn restart_when_time_goes_back() {
        let mut f = RealTimeButterworth::new(5.0).unwrap();
        f.step(0.0, 0.0);
        let a = f.step(0.01, 1.0);
        assert!(a.y > 0.0 && a.y < 1.0);
        let r = f.step(0.01, 3.0);
        assert_eq!((r.y.to_bits(), r.yd.to_bits()), (3.0f64.to_bits(), 0.0f64.to_bits()));
    }

    #[test]
    fn bad_inputs() {
        assert!(matches!(
            RealTimeButterworth::new(0.0),
            Err(GaitDataError::InvalidParameter { .. })
        ));
        assert!(matches!(
            filtfilt_rt(&[0.0, 0.0], &[1.0, 1.0], 6.0),
            Err(GaitDataError::NonIncreasingTime { .. })
        ));
        assert!(matches!(
            filtfilt_rt(&[0.0, 0.1], &[1.0, f64::NAN], 6.0),
            Err(GaitDataError::MissingSample { .. })
        ));
        assert!(matches!(
            filtfilt_rt(&[0.0], &[1.0, 2.0], 6.0),
            Err(GaitDataError::LengthMismatch { .. })
        ));
    }
}
