//! The reference stride the actuator must track: knee flexion angle and its
//! first two derivatives and the knee moment, sampled on the uniform
//! half-step grid of a fixed-step RK4 (thesis §2.1: the 55-sample CC stride is
//! splined and the splines evaluated "at the desired time step size").
//!
//! Sign conventions: `knee_angle_rad` is flexion positive; `knee_moment_nm` is
//! the internal knee moment **extensor positive** (the CC / Orthotrak column
//! times body mass), so `knee_moment_nm * knee_velocity` is the power the
//! human puts into the actuator (the SE of Figure 13): positive when the
//! knee absorbs energy.
//!
//! The actuator crate does not depend on a spline library: a caller builds a
//! [`StrideReference`] from any function of time (for example the splines of
//! `gait_data::spline`).

use crate::error::ActuatorError;

/// Reference values at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KneeSample {
    /// Knee flexion angle phi_k (rad).
    pub knee_angle_rad: f64,
    /// phi_k' (rad/s).
    pub knee_velocity_rad_per_s: f64,
    /// phi_k'' (rad/s^2).
    pub knee_acceleration_rad_per_s2: f64,
    /// Knee moment M_k (N m), extensor positive.
    pub knee_moment_nm: f64,
}

/// A reference stride on a uniform grid of spacing `step / 2`, with the
/// data samples on every `substeps`-th step.
#[derive(Debug, Clone, PartialEq)]
pub struct StrideReference {
    t_start_s: f64,
    step_s: f64,
    steps: usize,
    substeps: usize,
    /// Samples at t_start + j step/2, j = 0 ..= 2 steps.
    samples: Vec<KneeSample>,
}

impl StrideReference {
    /// Sample `f(t)` on `[t_start, t_end]` split into `data_intervals *
    /// substeps` RK4 steps (and their midpoints). `data_intervals` is the
    /// number of intervals between the original data samples, so that the
    /// spline knots fall on step boundaries and [`Self::data_sample_indices`]
    /// are the original sample times.
    ///
    /// # Errors
    /// [`ActuatorError::InvalidReference`] for an empty or non-finite
    /// interval, zero counts, or a non-finite sample (its index is named).
    ///
    /// # Example
    /// ```
    /// use actuator::reference::{KneeSample, StrideReference};
    /// let r = StrideReference::from_fn(0.0, 1.0, 10, 4, |t| KneeSample {
    ///     knee_angle_rad: 0.5 + 0.1 * t,
    ///     knee_velocity_rad_per_s: 0.1,
    ///     ..KneeSample::default()
    /// })
    /// .unwrap();
    /// assert_eq!(r.steps(), 40);
    /// assert!((r.step_s() - 0.025).abs() < 1e-15);
    /// ```
    pub fn from_fn(
        t_start_s: f64,
        t_end_s: f64,
        data_intervals: usize,
        substeps: usize,
        mut f: impl FnMut(f64) -> KneeSample,
    ) -> Result<Self, ActuatorError> {
        if !(t_start_s.is_finite() && t_end_s.is_finite() && t_end_s > t_start_s) {
            return Err(ActuatorError::InvalidReference {
                reason: format!("interval [{t_start_s}, {t_end_s}] is not finite and increasing"),
            });
        }
        if data_intervals == 0 || substeps == 0 {
            return Err(ActuatorError::InvalidReference {
                reason: "data_intervals and substeps must be >= 1".into(),
            });
        }
        let steps = data_intervals * substeps;
        let step_s = (t_end_s - t_start_s) / steps as f64;
        let mut samples = Vec::with_capacity(2 * steps + 1);
        for j in 0..=2 * steps {
            let t = t_start_s + j as f64 * 0.5 * step_s;
            let s = f(t);
            let finite = s.knee_angle_rad.is_finite()
                && s.knee_velocity_rad_per_s.is_finite()
                && s.knee_acceleration_rad_per_s2.is_finite()
                && s.knee_moment_nm.is_finite();
            if !finite {
                return Err(ActuatorError::InvalidReference {
                    reason: format!("sample {j} at t = {t} s is not finite: {s:?}"),
                });
            }
            samples.push(s);
        }
        Ok(Self { t_start_s, step_s, steps, substeps, samples })
    }

    /// Start time (s).
    pub fn t_start_s(&self) -> f64 {
        self.t_start_s
    }
    /// End time (s).
    pub fn t_end_s(&self) -> f64 {
        self.t_start_s + self.steps as f64 * self.step_s
    }
    /// RK4 step (s).
    pub fn step_s(&self) -> f64 {
        self.step_s
    }
    /// Number of RK4 steps over the stride.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// RK4 steps per data interval.
    pub fn substeps(&self) -> usize {
        self.substeps
    }
    /// The sample at step node `n` (time `t_start + n step`).
    pub fn at_step(&self, n: usize) -> &KneeSample {
        &self.samples[2 * n]
    }
    /// All half-step samples.
    pub fn samples(&self) -> &[KneeSample] {
        &self.samples
    }
    /// Step indices of the original data samples (every `substeps` steps).
    pub fn data_sample_indices(&self) -> impl Iterator<Item = usize> + '_ {
        (0..=self.steps).step_by(self.substeps)
    }
    /// Time of step node `n` (s).
    pub fn time_of_step(&self, n: usize) -> f64 {
        self.t_start_s + n as f64 * self.step_s
    }

    /// The reference at time `t`: exact on the half-step grid (RK4 stages
    /// land there), linear between grid points otherwise, clamped to the
    /// interval.
    #[inline]
    pub fn at(&self, t: f64) -> KneeSample {
        let x = (t - self.t_start_s) / (0.5 * self.step_s);
        let last = self.samples.len() - 1;
        if x <= 0.0 {
            return self.samples[0];
        }
        let j = x.round();
        if (x - j).abs() < 1e-6 {
            return self.samples[(j as usize).min(last)];
        }
        let j0 = (x.floor() as usize).min(last - 1);
        let w = x - j0 as f64;
        let (a, b) = (&self.samples[j0], &self.samples[j0 + 1]);
        let lerp = |p: f64, q: f64| p + w * (q - p);
        KneeSample {
            knee_angle_rad: lerp(a.knee_angle_rad, b.knee_angle_rad),
            knee_velocity_rad_per_s: lerp(a.knee_velocity_rad_per_s, b.knee_velocity_rad_per_s),
            knee_acceleration_rad_per_s2: lerp(
                a.knee_acceleration_rad_per_s2,
                b.knee_acceleration_rad_per_s2,
            ),
            knee_moment_nm: lerp(a.knee_moment_nm, b.knee_moment_nm),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_lookup_is_exact_on_nodes_and_linear_between() {
        let r = StrideReference::from_fn(0.0, 1.0, 5, 2, |t| KneeSample {
            knee_angle_rad: t * t,
            ..KneeSample::default()
        })
        .unwrap();
        let h = r.step_s();
        assert!((r.at(3.0 * h + 0.5 * h).knee_angle_rad - (3.5 * h).powi(2)).abs() < 1e-15);
        let mid = r.at(0.25 * h).knee_angle_rad; // between 0 and h/2
        assert!((mid - 0.5 * (0.5 * h).powi(2)).abs() < 1e-15);
        assert_eq!(r.data_sample_indices().collect::<Vec<_>>(), vec![0, 2, 4, 6, 8, 10]);
        assert!((r.at(2.0).knee_angle_rad - 1.0).abs() < 1e-15);
    }

    #[test]
    fn bad_reference_is_typed() {
        let e = StrideReference::from_fn(0.0, 1.0, 3, 1, |t| KneeSample {
            knee_moment_nm: if t > 0.5 { f64::NAN } else { 0.0 },
            ..KneeSample::default()
        });
        assert!(matches!(e, Err(ActuatorError::InvalidReference { .. })));
        let e = StrideReference::from_fn(1.0, 1.0, 3, 1, |_| KneeSample::default());
        assert!(matches!(e, Err(ActuatorError::InvalidReference { .. })));
    }
}
