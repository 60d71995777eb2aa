//! A planar two-link arm in a vertical plane: the toy plant of this crate's
//! tests and examples, small enough to check by hand.
//!
//! Joint 1 rotates the upper link about a fixed pivot, joint 2 the lower link
//! about the elbow; angles are measured counter-clockwise, `q1` from the
//! horizontal, `q2` relative to link 1; gravity `g = 9.81 m/s^2` points down.
//!
//! Parameters (Spong, Hutchinson and Vidyasagar, *Robot Modeling and
//! Control*, 2006, §6.4 and §8.4): with link masses `m1, m2`, length `l1`,
//! centre-of-mass distances `lc1, lc2` and centroidal inertias `I1, I2`,
//!
//! ```text
//! Θ1 = m1 lc1² + m2 (l1² + lc2²) + I1 + I2    Θ2 = m2 l1 lc2
//! Θ3 = m2 lc2² + I2                          Θ4 = m1 lc1 + m2 l1
//! Θ5 = m2 lc2                                Θ6 = b1, Θ7 = b2 (viscous)
//! M = [[Θ1 + 2Θ2 cos q2, Θ3 + Θ2 cos q2], [Θ3 + Θ2 cos q2, Θ3]]
//! G = g [Θ4 cos q1 + Θ5 cos(q1+q2), Θ5 cos(q1+q2)],   R = [b1 q1', b2 q2']
//! ```

use nalgebra::DMatrix;

use crate::error::{ControlError, check_positive};
use crate::plant::Plant;

/// Gravitational acceleration used by the toy plant (m/s², pointing down).
pub const TOY_GRAVITY_M_S2: f64 = 9.81;

/// Physical parameters of a [`TwoLinkArm`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TwoLinkParams {
    /// Mass of link 1 (kg).
    pub m1_kg: f64,
    /// Mass of link 2 (kg).
    pub m2_kg: f64,
    /// Length of link 1 (m).
    pub l1_m: f64,
    /// Pivot to centre of mass of link 1 (m).
    pub lc1_m: f64,
    /// Elbow to centre of mass of link 2 (m).
    pub lc2_m: f64,
    /// Centroidal inertia of link 1 (kg m²).
    pub i1_kg_m2: f64,
    /// Centroidal inertia of link 2 (kg m²).
    pub i2_kg_m2: f64,
    /// Viscous damping at joint 1 (N m s/rad).
    pub b1_n_m_s: f64,
    /// Viscous damping at joint 2 (N m s/rad).
    pub b2_n_m_s: f64,
}

impl TwoLinkParams {
    /// A leg-sized arm: thigh-like upper link (8 kg, 0.45 m) and shank-like
    /// lower link (3.5 kg), light damping.
    pub fn leg_like() -> Self {
        Self {
            m1_kg: 8.0,
            m2_kg: 3.5,
            l1_m: 0.45,
            lc1_m: 0.2,
            lc2_m: 0.25,
            i1_kg_m2: 0.15,
            i2_kg_m2: 0.06,
            b1_n_m_s: 0.5,
            b2_n_m_s: 0.2,
        }
    }

    /// The same arm with every mass and inertia scaled by `factor` (the
    /// robustness tests use 0.9 and 1.1).
    pub fn with_mass_scale(self, factor: f64) -> Self {
        Self {
            m1_kg: self.m1_kg * factor,
            m2_kg: self.m2_kg * factor,
            i1_kg_m2: self.i1_kg_m2 * factor,
            i2_kg_m2: self.i2_kg_m2 * factor,
            ..self
        }
    }

    /// The parameter vector Θ of the module docs.
    pub fn theta(&self) -> [f64; 7] {
        let Self {
            m1_kg: m1,
            m2_kg: m2,
            l1_m: l1,
            lc1_m: lc1,
            lc2_m: lc2,
            i1_kg_m2: i1,
            i2_kg_m2: i2,
            ..
        } = *self;
        [
            m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2) + i1 + i2,
            m2 * l1 * lc2,
            m2 * lc2 * lc2 + i2,
            m1 * lc1 + m2 * l1,
            m2 * lc2,
            self.b1_n_m_s,
            self.b2_n_m_s,
        ]
    }
}

/// The two-link arm as a [`Plant`] (dof 2, 7 parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct TwoLinkArm {
    params: TwoLinkParams,
    theta: [f64; 7],
}

impl TwoLinkArm {
    /// Builds the arm, checking that masses, lengths and inertias are
    /// positive and damping is non-negative.
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] naming the bad field.
    ///
    /// # Example
    /// ```
    /// use controllers::toy::{TwoLinkArm, TwoLinkParams};
    /// use controllers::plant::Plant;
    /// let arm = TwoLinkArm::new(TwoLinkParams::leg_like())?;
    /// assert_eq!(arm.dof(), 2);
    /// # Ok::<(), controllers::ControlError>(())
    /// ```
    pub fn new(params: TwoLinkParams) -> Result<Self, ControlError> {
        check_positive("m1_kg", params.m1_kg)?;
        check_positive("m2_kg", params.m2_kg)?;
        check_positive("l1_m", params.l1_m)?;
        check_positive("lc1_m", params.lc1_m)?;
        check_positive("lc2_m", params.lc2_m)?;
        check_positive("i1_kg_m2", params.i1_kg_m2)?;
        check_positive("i2_kg_m2", params.i2_kg_m2)?;
        for (name, b) in [("b1_n_m_s", params.b1_n_m_s), ("b2_n_m_s", params.b2_n_m_s)] {
            if !(b.is_finite() && b >= 0.0) {
                return Err(ControlError::InvalidParameter {
                    parameter: name.into(),
                    value: b,
                    reason: "must be finite and >= 0",
                });
            }
        }
        Ok(Self { params, theta: params.theta() })
    }

    /// The physical parameters.
    pub fn physical(&self) -> &TwoLinkParams {
        &self.params
    }

    /// Potential energy (J), zero with both links horizontal at the pivot
    /// height; `G = dV/dq`.
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        let t = &self.theta;
        TOY_GRAVITY_M_S2 * (t[3] * q[0].sin() + t[4] * (q[0] + q[1]).sin())
    }
}

impl Plant for TwoLinkArm {
    fn dof(&self) -> usize {
        2
    }

    fn param_count(&self) -> usize {
        7
    }

    fn parameters(&self) -> &[f64] {
        &self.theta
    }

    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>) {
        let t = &self.theta;
        let c2 = q[1].cos();
        m[(0, 0)] = t[0] + 2.0 * t[1] * c2;
        m[(0, 1)] = t[2] + t[1] * c2;
        m[(1, 0)] = m[(0, 1)];
        m[(1, 1)] = t[2];
    }

    fn coriolis_matrix(&self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        // Christoffel symbols of M: h = -Θ2 sin q2.
        let h = -self.theta[1] * q[1].sin();
        c[(0, 0)] = h * qd[1];
        c[(0, 1)] = h * (qd[0] + qd[1]);
        c[(1, 0)] = -h * qd[0];
        c[(1, 1)] = 0.0;
    }

    fn gravity(&self, q: &[f64], g: &mut [f64]) {
        let t = &self.theta;
        let c12 = (q[0] + q[1]).cos();
        g[0] = TOY_GRAVITY_M_S2 * (t[3] * q[0].cos() + t[4] * c12);
        g[1] = TOY_GRAVITY_M_S2 * t[4] * c12;
    }

    fn losses(&self, qd: &[f64], r: &mut [f64]) {
        r[0] = self.theta[5] * qd[0];
        r[1] = self.theta[6] * qd[1];
    }

    fn regressor(&self, q: &[f64], qd: &[f64], v: &[f64], a: &[f64], y: &mut DMatrix<f64>) {
        let (s2, c2) = q[1].sin_cos();
        let c1 = q[0].cos();
        let c12 = (q[0] + q[1]).cos();
        let g = TOY_GRAVITY_M_S2;
        y.fill(0.0);
        y[(0, 0)] = a[0];
        y[(0, 1)] = c2 * (2.0 * a[0] + a[1]) - s2 * (qd[1] * v[0] + (qd[0] + qd[1]) * v[1]);
        y[(0, 2)] = a[1];
        y[(0, 3)] = g * c1;
        y[(0, 4)] = g * c12;
        y[(0, 5)] = qd[0];
        y[(1, 1)] = c2 * a[0] + s2 * qd[0] * v[0];
        y[(1, 2)] = a[0] + a[1];
        y[(1, 4)] = g * c12;
        y[(1, 6)] = qd[1];
    }
}

#[cfg(test)]
mod tests {
    //! Checks of the toy plant against independent derivations: the mass
    //! matrix from the links' kinetic energy written in Cartesian velocities,
    //! `M' - 2C` skew-symmetry by central differences, the regressor identity,
    //! and energy conservation of the undamped, unforced arm.
    use std::ops::ControlFlow;

    use super::*;
    use crate::plant::{DynamicsWork, forward_dynamics, kinetic_energy};

    fn arm() -> TwoLinkArm {
        TwoLinkArm::new(TwoLinkParams::leg_like()).unwrap()
    }

    /// Kinetic energy from centre-of-mass velocities, independent of Θ.
    fn cartesian_kinetic_energy(p: &TwoLinkParams, q: &[f64], qd: &[f64]) -> f64 {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let w1 = qd[0];
        let w2 = qd[0] + qd[1];
        let v1 = (-p.lc1_m * s1 * w1, p.lc1_m * c1 * w1);
        let v2 = (-p.l1_m * s1 * w1 - p.lc2_m * s12 * w2, p.l1_m * c1 * w1 + p.lc2_m * c12 * w2);
        0.5 * p.m1_kg * (v1.0 * v1.0 + v1.1 * v1.1)
            + 0.5 * p.m2_kg * (v2.0 * v2.0 + v2.1 * v2.1)
            + 0.5 * p.i1_kg_m2 * w1 * w1
            + 0.5 * p.i2_kg_m2 * w2 * w2
    }

    fn grid() -> Vec<[f64; 4]> {
        let mut out = Vec::new();
        for i in 0..5 {
            for j in 0..5 {
                let q1 = -1.5 + 0.7 * i as f64;
                let q2 = -2.0 + 0.9 * j as f64;
                out.push([q1, q2, 0.3 * (i as f64 - 2.0), -0.5 + 0.25 * j as f64]);
            }
        }
        out
    }

    #[test]
    fn mass_matrix_matches_cartesian_kinetic_energy() {
        let arm = arm();
        let mut m = DMatrix::zeros(2, 2);
        for s in grid() {
            let ke = kinetic_energy(&arm, &s[..2], &s[2..], &mut m);
            let ke_ref = cartesian_kinetic_energy(arm.physical(), &s[..2], &s[2..]);
            approx::assert_relative_eq!(ke, ke_ref, max_relative = 1e-12, epsilon = 1e-14);
        }
    }

    #[test]
    fn mdot_minus_2c_is_skew_symmetric() {
        let arm = arm();
        let (mut mp, mut mm, mut c) =
            (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2), DMatrix::zeros(2, 2));
        let h = 1e-6;
        for s in grid() {
            let q = [s[0], s[1]];
            let qd = [s[2], s[3]];
            arm.mass_matrix(&[q[0] + h * qd[0], q[1] + h * qd[1]], &mut mp);
            arm.mass_matrix(&[q[0] - h * qd[0], q[1] - h * qd[1]], &mut mm);
            arm.coriolis_matrix(&q, &qd, &mut c);
            let n = (&mp - &mm) / (2.0 * h) - 2.0 * &c;
            let skew = &n + n.transpose();
            assert!(skew.abs().max() < 1e-8, "M' - 2C not skew at {s:?}: {n}");
        }
    }

    #[test]
    fn regressor_times_theta_equals_the_dynamics() {
        let arm = arm();
        let (mut m, mut y) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 7));
        let mut cm = DMatrix::zeros(2, 2);
        let (mut g, mut r) = ([0.0; 2], [0.0; 2]);
        for s in grid() {
            let (q, qd) = ([s[0], s[1]], [s[2], s[3]]);
            let v = [0.7 - s[3], s[2] * 1.3];
            let a = [s[1] - 0.2, -s[0]];
            arm.mass_matrix(&q, &mut m);
            arm.coriolis_matrix(&q, &qd, &mut cm);
            arm.gravity(&q, &mut g);
            arm.losses(&qd, &mut r);
            arm.regressor(&q, &qd, &v, &a, &mut y);
            for i in 0..2 {
                let direct = m[(i, 0)] * a[0]
                    + m[(i, 1)] * a[1]
                    + cm[(i, 0)] * v[0]
                    + cm[(i, 1)] * v[1]
                    + g[i]
                    + r[i];
                let via_y: f64 = (0..7).map(|k| y[(i, k)] * arm.parameters()[k]).sum();
                approx::assert_relative_eq!(via_y, direct, max_relative = 1e-12, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_potential_energy() {
        let arm = arm();
        let mut g = [0.0; 2];
        let h = 1e-6;
        for s in grid() {
            arm.gravity(&s[..2], &mut g);
            for k in 0..2 {
                let mut qp = [s[0], s[1]];
                let mut qm = qp;
                qp[k] += h;
                qm[k] -= h;
                let fd = (arm.potential_energy(&qp) - arm.potential_energy(&qm)) / (2.0 * h);
                approx::assert_abs_diff_eq!(g[k], fd, epsilon = 1e-7);
            }
        }
    }

    #[test]
    fn undamped_unforced_arm_conserves_energy() {
        // Without damping and torque, KE + PE is constant; a sign error in C or
        // G changes it by order 1 J within the first second.
        let p = TwoLinkParams { b1_n_m_s: 0.0, b2_n_m_s: 0.0, ..TwoLinkParams::leg_like() };
        let arm = TwoLinkArm::new(p).unwrap();
        let work = std::cell::RefCell::new(DynamicsWork::new(2));
        let sys = ode::from_fn(4, |_t, y: &[f64], dy: &mut [f64]| {
            let mut qdd = [0.0; 2];
            forward_dynamics(&arm, &y[..2], &y[2..], &[0.0, 0.0], &mut qdd, &mut work.borrow_mut())
                .unwrap();
            dy[..2].copy_from_slice(&y[2..]);
            dy[2..].copy_from_slice(&qdd);
        });
        let mut m = DMatrix::zeros(2, 2);
        let energy = |y: &[f64], m: &mut DMatrix<f64>| {
            kinetic_energy(&arm, &y[..2], &y[2..], m) + arm.potential_energy(&y[..2])
        };
        let y0 = [0.3, 0.5, 0.0, 0.0];
        let e0 = energy(&y0, &mut m);
        let run = ode::integrate_rk4(&sys, 0.0, &y0, 2.0, 1e-4, |_, _| ControlFlow::Continue(()))
            .unwrap();
        let e1 = energy(&run.y_final, &mut m);
        assert!((e1 - e0).abs() < 1e-8 * e0.abs().max(1.0), "energy drift {} J", e1 - e0);
        // It did move: the arm swung through a large angle.
        assert!((run.y_final[0] - y0[0]).abs() > 0.1);
    }

    #[test]
    fn rejects_non_positive_mass() {
        let p = TwoLinkParams { m2_kg: -1.0, ..TwoLinkParams::leg_like() };
        assert!(
            matches!(TwoLinkArm::new(p), Err(ControlError::InvalidParameter { parameter, .. }) if parameter == "m2_kg")
        );
    }
}
