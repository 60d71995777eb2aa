//! Velocity, acceleration and resampling of the VA joint trajectories
//! (thesis §2.2.4): decimate by 3, fit MATLAB's not-a-knot spline, take
//! derivatives by the coefficient-matrix product of §2.1, and evaluate
//! position, velocity and acceleration at the original sampling times.
//!
//! # What "decimate" means here
//! The thesis "reduced \[the sampling frequency\] by a factor of 3" before the
//! spline fit because "every spline between points can increase the
//! potential to fit the curve to fluctuations due to noise". We read this as
//! plain down-sampling (keep every third sample, MATLAB `x(1:3:end)`), with
//! no anti-alias filter: the spline through fewer sites *is* the smoother.
//! (MATLAB's `decimate` would also low-pass with a Chebyshev filter; the
//! thesis does not mention one.) One addition: when the record length is not
//! `1 + 3k`, the last sample is kept as an extra site, so that the spline
//! interpolates to the end of the record instead of extrapolating its last
//! cubic over up to two samples.
//!
//! # Example
//! ```
//! use gait_data::resample::resample_signal;
//! # fn main() -> Result<(), gait_data::error::GaitDataError> {
//! let t: Vec<f64> = (0..101).map(|k| k as f64 / 100.0).collect();
//! let y: Vec<f64> = t.iter().map(|t| (2.0 * std::f64::consts::PI * t).sin()).collect();
//! let r = resample_signal(&t, &y, 3)?;
//! assert_eq!(r.position.len(), t.len());
//! // d/dt sin(2 pi t) at t = 0.5 is -2 pi.
//! assert!((r.velocity[50] + 2.0 * std::f64::consts::PI).abs() < 1e-3);
//! # Ok(())
//! # }
//! ```

use crate::error::GaitDataError;
use crate::spline::SplineDerivatives;

/// The down-sampling factor of thesis §2.2.4.
pub const THESIS_DECIMATION_FACTOR: usize = 3;

/// Position, velocity and acceleration of one signal at the original
/// sampling times (units: those of the signal, per s and per s²).
#[derive(Debug, Clone, PartialEq)]
pub struct ResampledSignal {
    /// The original sampling times (s).
    pub time_s: Vec<f64>,
    /// Spline position at `time_s`.
    pub position: Vec<f64>,
    /// Spline first derivative at `time_s` (unit/s).
    pub velocity: Vec<f64>,
    /// Spline second derivative at `time_s` (unit/s²).
    pub acceleration: Vec<f64>,
    /// Indices into `time_s` of the samples kept as spline sites.
    pub site_indices: Vec<usize>,
}

/// Indices kept by down-sampling `n` samples by `factor`: `0, factor,
/// 2 factor, …`, plus `n - 1` when it is not already among them.
///
/// # Errors
/// [`GaitDataError::InvalidParameter`] for `factor == 0`.
pub fn decimation_indices(n: usize, factor: usize) -> Result<Vec<usize>, GaitDataError> {
    if factor == 0 {
        return Err(GaitDataError::InvalidParameter {
            parameter: "factor",
            value: 0.0,
            reason: "the decimation factor must be at least 1".into(),
        });
    }
    let mut idx: Vec<usize> = (0..n).step_by(factor).collect();
    if n > 0 && idx.last() != Some(&(n - 1)) {
        idx.push(n - 1);
    }
    Ok(idx)
}

/// Thesis §2.2.4 for one signal: keep every `factor`-th sample (and the
/// last), fit [`crate::spline::spline`], and evaluate position, velocity and
/// acceleration (§2.1 derivative matrix) at every original time.
///
/// `factor = 1` is the CC processing of §2.1 (spline through every sample).
///
/// # Errors
/// [`GaitDataError::InvalidParameter`] for `factor == 0`,
/// [`GaitDataError::LengthMismatch`] when `time_s` and `values` differ in
/// length, and the spline's errors (fewer than 2 samples, NaN, non-increasing
/// time).
pub fn resample_signal(
    time_s: &[f64],
    values: &[f64],
    factor: usize,
) -> Result<ResampledSignal, GaitDataError> {
    if values.len() != time_s.len() {
        return Err(GaitDataError::LengthMismatch {
            what: "values".into(),
            expected: time_s.len(),
            found: values.len(),
        });
    }
    let site_indices = decimation_indices(time_s.len(), factor)?;
    let sites_t: Vec<f64> = site_indices.iter().map(|&i| time_s[i]).collect();
    let sites_y: Vec<f64> = site_indices.iter().map(|&i| values[i]).collect();
    let s = SplineDerivatives::fit(&sites_t, &sites_y)?;
    Ok(ResampledSignal {
        time_s: time_s.to_vec(),
        position: s.position.evaluate_many(time_s),
        velocity: s.velocity.evaluate_many(time_s),
        acceleration: s.acceleration.evaluate_many(time_s),
        site_indices,
    })
}

/// [`resample_signal`] for several channels sharing one time base (e.g. the
/// four hip-robot coordinates).
///
/// # Errors
/// Those of [`resample_signal`], for the first failing channel.
pub fn resample_channels(
    time_s: &[f64],
    channels: &[&[f64]],
    factor: usize,
) -> Result<Vec<ResampledSignal>, GaitDataError> {
    channels.iter().map(|c| resample_signal(time_s, c, factor)).collect()
}
