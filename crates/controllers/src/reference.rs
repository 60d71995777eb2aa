//! Sampled reference trajectories made continuous for the integrator.
//!
//! The reference (e.g. the hip robot's q1..q4 from gait data) comes as
//! samples of `q, q', q''` at increasing times. Between two samples each
//! coordinate is the **quintic Hermite** polynomial matching position,
//! velocity and acceleration at both ends, so `q_d`, `q_d'`, `q_d''` are
//! continuous, mutually consistent (the velocity is the exact derivative of
//! the position) and reproduce the samples exactly.

use crate::error::ControlError;
use crate::sim::Reference;

/// A reference given at samples, interpolated by quintic Hermite polynomials.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledReference {
    time_s: Vec<f64>,
    /// `[joint][sample]`.
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
}

impl SampledReference {
    /// From sample times (strictly increasing, at least 2) and per-joint
    /// position, velocity and acceleration series of the same length.
    ///
    /// # Errors
    /// [`ControlError::InvalidReference`] for non-increasing or non-finite
    /// times, ragged series or non-finite values.
    pub fn new(
        time_s: Vec<f64>,
        q: Vec<Vec<f64>>,
        qd: Vec<Vec<f64>>,
        qdd: Vec<Vec<f64>>,
    ) -> Result<Self, ControlError> {
        let n = time_s.len();
        if n < 2 {
            return Err(ControlError::InvalidReference {
                reason: format!("{n} samples; at least 2 needed"),
            });
        }
        if let Some(k) =
            time_s.windows(2).position(|w| w[1] <= w[0] || !w[0].is_finite() || !w[1].is_finite())
        {
            return Err(ControlError::InvalidReference {
                reason: format!("time is not finite and strictly increasing at sample {}", k + 1),
            });
        }
        if q.len() != qd.len() || q.len() != qdd.len() || q.is_empty() {
            return Err(ControlError::InvalidReference {
                reason: "q, q', q'' have different joint counts".into(),
            });
        }
        for (name, series) in [("q", &q), ("q'", &qd), ("q''", &qdd)] {
            for (j, s) in series.iter().enumerate() {
                if s.len() != n {
                    return Err(ControlError::InvalidReference {
                        reason: format!("{name}[{j}] has {} samples, time has {n}", s.len()),
                    });
                }
                if let Some(k) = s.iter().position(|v| !v.is_finite()) {
                    return Err(ControlError::InvalidReference {
                        reason: format!("{name}[{j}][{k}] is not finite"),
                    });
                }
            }
        }
        Ok(Self { time_s, q, qd, qdd })
    }

    /// Samples a 4-joint reference given in closed form, `f(t) = [q, q', q'']`,
    /// at `time_s`.
    ///
    /// # Errors
    /// As [`SampledReference::new`].
    pub fn from_fn(
        time_s: Vec<f64>,
        f: impl Fn(f64) -> [[f64; 4]; 3],
    ) -> Result<Self, ControlError> {
        let mut series = [
            vec![vec![0.0; time_s.len()]; 4],
            vec![vec![0.0; time_s.len()]; 4],
            vec![vec![0.0; time_s.len()]; 4],
        ];
        for (k, &t) in time_s.iter().enumerate() {
            let sample = f(t);
            for (derivative, joints) in series.iter_mut().enumerate() {
                for (j, joint) in joints.iter_mut().enumerate() {
                    joint[k] = sample[derivative][j];
                }
            }
        }
        let [q, qd, qdd] = series;
        Self::new(time_s, q, qd, qdd)
    }

    /// Sample times (s).
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// The same samples at `time_s` instead (e.g. the stride on its own
    /// clock).
    ///
    /// # Errors
    /// As [`SampledReference::new`] (`time_s` of another length, or not
    /// finite and strictly increasing).
    pub fn retimed(&self, time_s: Vec<f64>) -> Result<Self, ControlError> {
        Self::new(time_s, self.q.clone(), self.qd.clone(), self.qdd.clone())
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.q.len()
    }

    /// Position samples of `joint`.
    pub fn positions(&self, joint: usize) -> &[f64] {
        &self.q[joint]
    }

    /// Velocity samples of `joint`.
    pub fn velocities(&self, joint: usize) -> &[f64] {
        &self.qd[joint]
    }

    /// Acceleration samples of `joint`.
    pub fn accelerations(&self, joint: usize) -> &[f64] {
        &self.qdd[joint]
    }

    fn segment(&self, t: f64) -> usize {
        let n = self.time_s.len();
        match self.time_s.binary_search_by(|x| x.total_cmp(&t)) {
            Ok(k) => k.min(n - 2),
            Err(0) => 0,
            Err(k) => (k - 1).min(n - 2),
        }
    }
}

impl Reference for SampledReference {
    /// Outside the sampled span the end polynomials are extrapolated.
    fn sample(&self, t_s: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let k = self.segment(t_s);
        let (t0, t1) = (self.time_s[k], self.time_s[k + 1]);
        let h = t1 - t0;
        let s = (t_s - t0) / h;
        let (s2, s3) = (s * s, s * s * s);
        let (s4, s5) = (s3 * s, s3 * s2);
        // Quintic Hermite basis on [0, 1] and its first two derivatives.
        let h0 = [
            1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5,
            -30.0 * s2 + 60.0 * s3 - 30.0 * s4,
            -60.0 * s + 180.0 * s2 - 120.0 * s3,
        ];
        let h1 = [
            s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
            1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
            -36.0 * s + 96.0 * s2 - 60.0 * s3,
        ];
        let h2 = [
            0.5 * (s2 - 3.0 * s3 + 3.0 * s4 - s5),
            0.5 * (2.0 * s - 9.0 * s2 + 12.0 * s3 - 5.0 * s4),
            0.5 * (2.0 - 18.0 * s + 36.0 * s2 - 20.0 * s3),
        ];
        let h3 = [
            0.5 * (s3 - 2.0 * s4 + s5),
            0.5 * (3.0 * s2 - 8.0 * s3 + 5.0 * s4),
            0.5 * (6.0 * s - 24.0 * s2 + 20.0 * s3),
        ];
        let h4 = [
            -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
            -12.0 * s2 + 28.0 * s3 - 15.0 * s4,
            -24.0 * s + 84.0 * s2 - 60.0 * s3,
        ];
        let h5 = [
            10.0 * s3 - 15.0 * s4 + 6.0 * s5,
            30.0 * s2 - 60.0 * s3 + 30.0 * s4,
            60.0 * s - 180.0 * s2 + 120.0 * s3,
        ];
        for j in 0..self.q.len() {
            let (p0, p1) = (self.q[j][k], self.q[j][k + 1]);
            let (v0, v1) = (self.qd[j][k] * h, self.qd[j][k + 1] * h);
            let (a0, a1) = (self.qdd[j][k] * h * h, self.qdd[j][k + 1] * h * h);
            let f = |d: usize| {
                p0 * h0[d] + v0 * h1[d] + a0 * h2[d] + a1 * h3[d] + v1 * h4[d] + p1 * h5[d]
            };
            q[j] = f(0);
            qd[j] = f(1) / h;
            qdd[j] = f(2) / (h * h);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_is_exact_for_a_quintic_and_hits_the_samples() {
        // p(t) = 1 + 2t - t^2 + 0.5 t^3 - 0.3 t^4 + 0.1 t^5 is reproduced
        // exactly (to rounding) between samples, with its derivatives.
        let p =
            |t: f64| 1.0 + 2.0 * t - t * t + 0.5 * t.powi(3) - 0.3 * t.powi(4) + 0.1 * t.powi(5);
        let dp = |t: f64| 2.0 - 2.0 * t + 1.5 * t * t - 1.2 * t.powi(3) + 0.5 * t.powi(4);
        let ddp = |t: f64| -2.0 + 3.0 * t - 3.6 * t * t + 2.0 * t.powi(3);
        let times = vec![0.0, 0.4, 1.1, 1.5, 2.3];
        let r = SampledReference::new(
            times.clone(),
            vec![times.iter().map(|&t| p(t)).collect()],
            vec![times.iter().map(|&t| dp(t)).collect()],
            vec![times.iter().map(|&t| ddp(t)).collect()],
        )
        .unwrap();
        let (mut q, mut qd, mut qdd) = ([0.0], [0.0], [0.0]);
        for i in 0..=230 {
            let t = i as f64 * 0.01;
            r.sample(t, &mut q, &mut qd, &mut qdd);
            approx::assert_abs_diff_eq!(q[0], p(t), epsilon = 1e-11);
            approx::assert_abs_diff_eq!(qd[0], dp(t), epsilon = 1e-10);
            approx::assert_abs_diff_eq!(qdd[0], ddp(t), epsilon = 1e-9);
        }
    }

    #[test]
    fn rejects_bad_samples() {
        let bad = SampledReference::new(
            vec![0.0, 0.0],
            vec![vec![0.0; 2]],
            vec![vec![0.0; 2]],
            vec![vec![0.0; 2]],
        );
        assert!(matches!(bad, Err(ControlError::InvalidReference { .. })));
        let ragged = SampledReference::new(
            vec![0.0, 1.0],
            vec![vec![0.0; 3]],
            vec![vec![0.0; 2]],
            vec![vec![0.0; 2]],
        );
        assert!(matches!(ragged, Err(ControlError::InvalidReference { .. })));
    }
}
