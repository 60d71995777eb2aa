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
    /// Per segment `k` and joint `j` (at `k * joints + j`), the quintic's
    /// coefficients in the segment's normalized time `s = (t - t_k) / h_k`:
    /// `q = sum_i c_i s^i` (see [`hermite_coefficients`]).
    coefficients: Vec<[f64; 6]>,
}

/// The coefficients `c_0..c_5` of the quintic Hermite polynomial in
/// `s` in `[0, 1]` with `q(0) = p0`, `q'(0) = v0`, `q''(0) = a0` and the
/// same at `s = 1` (derivatives per unit `s`, i.e. already multiplied by
/// `h` and `h^2`): the basis `1 - 10s^3 + 15s^4 - 6s^5`, `s - 6s^3 + 8s^4 -
/// 3s^5`, `(s^2 - 3s^3 + 3s^4 - s^5) / 2`, `(s^3 - 2s^4 + s^5) / 2`, `-4s^3
/// + 7s^4 - 3s^5`, `10s^3 - 15s^4 + 6s^5` collected by power.
fn hermite_coefficients(p0: f64, v0: f64, a0: f64, p1: f64, v1: f64, a1: f64) -> [f64; 6] {
    [
        p0,
        v0,
        0.5 * a0,
        -10.0 * p0 - 6.0 * v0 - 1.5 * a0 + 0.5 * a1 - 4.0 * v1 + 10.0 * p1,
        15.0 * p0 + 8.0 * v0 + 1.5 * a0 - a1 + 7.0 * v1 - 15.0 * p1,
        -6.0 * p0 - 3.0 * v0 - 0.5 * a0 + 0.5 * a1 - 3.0 * v1 + 6.0 * p1,
    ]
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
        let joints = q.len();
        let mut coefficients = Vec::with_capacity((n - 1) * joints);
        for k in 0..n - 1 {
            let h = time_s[k + 1] - time_s[k];
            for j in 0..joints {
                coefficients.push(hermite_coefficients(
                    q[j][k],
                    qd[j][k] * h,
                    qdd[j][k] * h * h,
                    q[j][k + 1],
                    qd[j][k + 1] * h,
                    qdd[j][k + 1] * h * h,
                ));
            }
        }
        Ok(Self { time_s, q, qd, qdd, coefficients })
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
        let joints = self.q.len();
        for (j, c) in self.coefficients[k * joints..(k + 1) * joints].iter().enumerate() {
            q[j] = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
            let d1 = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
            let d2 = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
            qd[j] = d1 / h;
            qdd[j] = d2 / (h * h);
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
