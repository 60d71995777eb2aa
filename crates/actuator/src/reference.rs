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
/// data samples on every `substeps`-th step, plus the knee moment at every
/// quarter step (so that [`Self::at`] is exact for piecewise cubics with
/// knots on step boundaries, such as the splines of §2.1).
#[derive(Debug, Clone, PartialEq)]
pub struct StrideReference {
    t_start_s: f64,
    step_s: f64,
    steps: usize,
    substeps: usize,
    /// Samples at t_start + j step/2, j = 0 ..= 2 steps.
    samples: Vec<KneeSample>,
    /// Knee moment at t_start + (n + 1/4) step, n = 0 .. steps (N m).
    quarter_moments_nm: Vec<f64>,
    /// `(sin, cos)` of the knee angle of every sample: design-independent,
    /// computed once (the crank angle's follow by angle addition).
    sin_cos_knee_angle: Vec<(f64, f64)>,
}

impl StrideReference {
    /// Sample `f(t)` on `[t_start, t_end]` split into `data_intervals *
    /// substeps` RK4 steps (and their midpoints; the moment also at the
    /// first quarter of every step). `data_intervals` is the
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
        let mut quarter_moments_nm = Vec::with_capacity(steps);
        for n in 0..steps {
            let t = t_start_s + (n as f64 + 0.25) * step_s;
            let m = f(t).knee_moment_nm;
            if !m.is_finite() {
                return Err(ActuatorError::InvalidReference {
                    reason: format!("knee moment at t = {t} s is not finite: {m}"),
                });
            }
            quarter_moments_nm.push(m);
        }
        let sin_cos_knee_angle = samples.iter().map(|s| s.knee_angle_rad.sin_cos()).collect();
        Ok(Self {
            t_start_s,
            step_s,
            steps,
            substeps,
            samples,
            quarter_moments_nm,
            sin_cos_knee_angle,
        })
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
    /// `(sin, cos)` of the knee angle of every half-step sample.
    pub fn sin_cos_knee_angle(&self) -> &[(f64, f64)] {
        &self.sin_cos_knee_angle
    }
    /// Step indices of the original data samples (every `substeps` steps).
    pub fn data_sample_indices(&self) -> impl Iterator<Item = usize> + '_ {
        (0..=self.steps).step_by(self.substeps)
    }
    /// Time of step node `n` (s).
    pub fn time_of_step(&self, n: usize) -> f64 {
        self.t_start_s + n as f64 * self.step_s
    }

    /// Index into [`Self::samples`] of the half-step grid point at time `t`
    /// (within 1e-9 of a half step; times before the start map to sample 0,
    /// times past the end to the last), or `None` between grid points: the
    /// times at which [`Self::at`] returns a stored sample.
    #[inline]
    pub fn grid_index(&self, t: f64) -> Option<usize> {
        self.grid_index_of((t - self.t_start_s) / (0.5 * self.step_s))
    }

    #[inline]
    fn grid_index_of(&self, x: f64) -> Option<usize> {
        if x <= 0.0 {
            return Some(0);
        }
        // Nearest integer without a libm call (x > 0 here; NaN gives 0 and
        // fails the test below). Equal to x.round() wherever the test passes.
        let j = (x + 0.5) as usize;
        ((x - j as f64).abs() < 1e-9).then(|| j.min(self.samples.len() - 1))
    }

    /// The reference at time `t`: exact on the half-step grid (RK4 stages
    /// land there); between grid points, on the step `[t_n, t_n + h]`
    /// holding `t`, a local interpolant that is exact for piecewise cubics
    /// with knots on step boundaries (the not-a-knot splines of §2.1): the
    /// angle by the cubic Hermite of the end values and velocities, velocity
    /// and acceleration by the quadratic through `t_n, t_n + h/2, t_n + h`,
    /// the moment by the cubic through `t_n, t_n + h/4, t_n + h/2, t_n + h`.
    /// Clamped to the interval. Split RK4 steps (switch instants of the
    /// friction models, [`crate::simulate`]) evaluate it off the grid.
    #[inline]
    pub fn at(&self, t: f64) -> KneeSample {
        let x = (t - self.t_start_s) / (0.5 * self.step_s);
        if let Some(j) = self.grid_index_of(x) {
            return self.samples[j];
        }
        let n = ((0.5 * x).floor() as usize).min(self.steps - 1);
        let s = (0.5 * x - n as f64).clamp(0.0, 1.0);
        let (a, mid, b) =
            (&self.samples[2 * n], &self.samples[2 * n + 1], &self.samples[2 * n + 2]);
        let h = self.step_s;
        // Cubic Hermite basis.
        let (s2, s3) = (s * s, s * s * s);
        let (h00, h10, h01, h11) =
            (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, 3.0 * s2 - 2.0 * s3, s3 - s2);
        // Quadratic Lagrange basis on 0, 1/2, 1.
        let (q0, qm, q1) = (2.0 * (s - 0.5) * (s - 1.0), -4.0 * s * (s - 1.0), 2.0 * s * (s - 0.5));
        // Cubic Lagrange basis on 0, 1/4, 1/2, 1.
        let c0 = (s - 0.25) * (s - 0.5) * (s - 1.0) / -0.125;
        let cq = s * (s - 0.5) * (s - 1.0) / 0.046875;
        let cm = s * (s - 0.25) * (s - 1.0) / -0.0625;
        let c1 = s * (s - 0.25) * (s - 0.5) / 0.375;
        KneeSample {
            knee_angle_rad: h00 * a.knee_angle_rad
                + h10 * h * a.knee_velocity_rad_per_s
                + h01 * b.knee_angle_rad
                + h11 * h * b.knee_velocity_rad_per_s,
            knee_velocity_rad_per_s: q0 * a.knee_velocity_rad_per_s
                + qm * mid.knee_velocity_rad_per_s
                + q1 * b.knee_velocity_rad_per_s,
            knee_acceleration_rad_per_s2: q0 * a.knee_acceleration_rad_per_s2
                + qm * mid.knee_acceleration_rad_per_s2
                + q1 * b.knee_acceleration_rad_per_s2,
            knee_moment_nm: c0 * a.knee_moment_nm
                + cq * self.quarter_moments_nm[n]
                + cm * mid.knee_moment_nm
                + c1 * b.knee_moment_nm,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A piecewise cubic with a knot at t = 0.4 (a step boundary): the
    /// off-grid lookup must reproduce it, its derivatives and the cubic
    /// moment to rounding (1e-12), i.e. be exact, not merely close.
    #[test]
    fn off_grid_lookup_is_exact_for_piecewise_cubics() {
        let angle = |t: f64| {
            let k = (t - 0.4).max(0.0);
            (
                0.3 + 0.5 * t - 2.0 * t * t + 1.5 * t * t * t + 4.0 * k * k * k,
                { 0.5 - 4.0 * t + 4.5 * t * t + 12.0 * k * k },
                -4.0 + 9.0 * t + 24.0 * k,
            )
        };
        let moment = |t: f64| 10.0 - 30.0 * t + 7.0 * t * t * t - 20.0 * (t - 0.4).max(0.0).powi(3);
        let f = |t: f64| {
            let (p, v, a) = angle(t);
            KneeSample {
                knee_angle_rad: p,
                knee_velocity_rad_per_s: v,
                knee_acceleration_rad_per_s2: a,
                knee_moment_nm: moment(t),
            }
        };
        let r = StrideReference::from_fn(0.0, 1.0, 5, 2, f).unwrap();
        let h = r.step_s();
        assert!((h - 0.1).abs() < 1e-15);
        for k in 0..=997 {
            let t = k as f64 * 1e-3 + 1.3e-4;
            let (got, want) = (r.at(t), f(t));
            assert!((got.knee_angle_rad - want.knee_angle_rad).abs() < 1e-12, "t {t}");
            assert!((got.knee_velocity_rad_per_s - want.knee_velocity_rad_per_s).abs() < 1e-12);
            assert!(
                (got.knee_acceleration_rad_per_s2 - want.knee_acceleration_rad_per_s2).abs()
                    < 1e-11
            );
            assert!((got.knee_moment_nm - want.knee_moment_nm).abs() < 1e-11, "t {t}");
        }
        assert_eq!(r.data_sample_indices().collect::<Vec<_>>(), vec![0, 2, 4, 6, 8, 10]);
        assert!((r.at(2.0).knee_angle_rad - f(1.0).knee_angle_rad).abs() < 1e-15);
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
