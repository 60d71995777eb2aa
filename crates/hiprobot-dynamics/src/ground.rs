//! External (ground contact) forces at heel and toe, their generalized forces
//! through the Jacobian transposes (thesis eqs. (5.1)-(5.2)), and the
//! plug-in point for contact laws.
//!
//! # Sign convention
//! A [`PointForce`] is the force the **ground exerts on the foot**, in the
//! world frame (x forward, z up): a supporting ground gives
//! `vertical_n > 0`. Its generalized force is
//! `Q_ext = J_h^T F_h + J_t^T F_t` (5.1)-(5.2), which enters the equations of
//! motion on the right-hand side, `M q'' + C q' + G + R = u + Q_ext`. The
//! thesis writes (5.3) with `T_e` on the left-hand side, so
//! **`T_e = -Q_ext`** ([`external_torque_te`]); a controller that compensates
//! `T_IC` (thesis (5.6)) must use this `T_e`, the quantity the plant sees.
//! The test `contact_force_pushes_the_foot_up` pins the sign: a vertical
//! ground force on the toe accelerates the slide upwards.
//!
//! # Contact laws
//! A law is anything implementing [`GroundContact`]: it sees the heel and toe
//! positions and velocities and returns the two forces. A law may carry its
//! own continuous states (e.g. the filtered derivative `s / (0.025 s + 1)` of
//! thesis (4.7)), which the simulation integrates alongside the robot. A
//! plain closure `Fn(f64, &FootKinematics) -> FootForces` is a stateless law
//! via [`ContactFn`]. This crate does not depend on the `contact` crate (which
//! implements the thesis' Chapter IV models); [`PenaltyGround`] here is only a
//! simple spring–damper floor for tests and examples.

use nalgebra::{Vector2, Vector4};

use crate::DynamicsError;
use crate::kinematics::{FootJacobians, FootKinematics};

pub use leg_geometry::{FootForces, GroundContact, PointForce};

/// A [`PointForce`] as a column `(F_horiz, F_vert)` of thesis (5.1)-(5.2).
#[inline]
pub fn force_vector(force: PointForce) -> Vector2<f64> {
    Vector2::new(force.horizontal_n, force.vertical_n)
}

/// Generalized contact force `Q_ext = J_h^T F_h + J_t^T F_t`, thesis
/// (5.1)-(5.2) summed: the left-hand vectors `(F1, tau2, tau3, tau4)` of heel
/// and toe (N, N m, N m, N m).
#[inline]
pub fn generalized_contact_force(jac: &FootJacobians, forces: &FootForces) -> Vector4<f64> {
    jac.heel.transpose() * force_vector(forces.heel)
        + jac.toe.transpose() * force_vector(forces.toe)
}

/// The thesis' `T_e` of (5.3), on the left-hand side: `T_e = -Q_ext`.
pub fn external_torque_te(jac: &FootJacobians, forces: &FootForces) -> Vector4<f64> {
    -generalized_contact_force(jac, forces)
}

/// Power delivered by the ground to the robot, `F_h . v_h + F_t . v_t` (W),
/// equal to `Q_ext . q'`.
#[inline]
pub fn contact_power_w(foot: &FootKinematics, forces: &FootForces) -> f64 {
    forces.heel.horizontal_n * foot.heel.vx_m_per_s
        + forces.heel.vertical_n * foot.heel.vz_m_per_s
        + forces.toe.horizontal_n * foot.toe.vx_m_per_s
        + forces.toe.vertical_n * foot.toe.vz_m_per_s
}

/// No ground at all (the robot in the air).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoContact;

impl GroundContact for NoContact {
    fn forces(&self, _: f64, _: &FootKinematics, _: &[f64], _: &mut [f64]) -> FootForces {
        FootForces::default()
    }
}

/// A stateless contact law from a closure `f(t, foot) -> forces`.
#[derive(Debug, Clone, Copy)]
pub struct ContactFn<F>(pub F);

impl<F: Fn(f64, &FootKinematics) -> FootForces> GroundContact for ContactFn<F> {
    fn forces(&self, t: f64, foot: &FootKinematics, _: &[f64], _: &mut [f64]) -> FootForces {
        (self.0)(t, foot)
    }
}

/// A spring–damper floor at a fixed height (for tests and examples; the
/// thesis' treadmill models are in the `contact` crate).
///
/// For each point with penetration `d = ground_height_m - z > 0`:
/// `F_vert = max(0, d (k - c z'))` (Hunt–Crossley-style damping proportional
/// to penetration, so the force is continuous at touchdown and never pulls),
/// and
/// `F_horiz = -clamp(c_t (x' - v_belt), -mu F_vert, mu F_vert)` (viscous
/// grip limited by Coulomb friction). Zero force out of contact.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PenaltyGround {
    /// Height of the floor surface (m), same datum as `q1`.
    pub ground_height_m: f64,
    /// Normal stiffness `k` (N/m), > 0.
    pub stiffness_n_per_m: f64,
    /// Normal damping `c` per metre of penetration (N s/m²), >= 0.
    pub damping_n_s_per_m2: f64,
    /// Tangential viscous grip `c_t` (N s/m), >= 0.
    pub tangential_damping_n_s_per_m: f64,
    /// Coulomb limit `mu` of the tangential force, >= 0.
    pub friction_coefficient: f64,
    /// Belt velocity (m/s), + forward; a treadmill walking forward has it < 0.
    pub belt_velocity_m_per_s: f64,
}

impl PenaltyGround {
    /// A stiff, well-damped floor at `ground_height_m`: k = 50 kN/m (Table
    /// VI's toe belt stiffness), c = 3e5 N s/m² (3 kN s/m at 1 cm
    /// penetration, about critical for the ~52 kg robot on two points:
    /// `2 sqrt(2 k m) = 4.6 kN s/m`), grip 2000 N s/m, mu = 0.8, belt at
    /// rest.
    pub fn stiff_floor(ground_height_m: f64) -> Self {
        Self {
            ground_height_m,
            stiffness_n_per_m: 50_000.0,
            damping_n_s_per_m2: 3.0e5,
            tangential_damping_n_s_per_m: 2_000.0,
            friction_coefficient: 0.8,
            belt_velocity_m_per_s: 0.0,
        }
    }

    /// Checks the coefficients.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let checks = [
            ("ground_height_m", self.ground_height_m, true),
            ("stiffness_n_per_m", self.stiffness_n_per_m, false),
            ("damping_n_s_per_m2", self.damping_n_s_per_m2, true),
            ("tangential_damping_n_s_per_m", self.tangential_damping_n_s_per_m, true),
            ("friction_coefficient", self.friction_coefficient, true),
            ("belt_velocity_m_per_s", self.belt_velocity_m_per_s, true),
        ];
        for (parameter, value, zero_ok) in checks {
            let ok = value.is_finite()
                && (parameter == "ground_height_m"
                    || parameter == "belt_velocity_m_per_s"
                    || value > 0.0
                    || (zero_ok && value >= 0.0));
            if !ok {
                return Err(DynamicsError::InvalidParameter {
                    parameter,
                    value,
                    reason: "must be finite and positive (or >= 0 for damping and friction)",
                });
            }
        }
        Ok(())
    }

    fn point(&self, z: f64, vx: f64, vz: f64) -> PointForce {
        let d = self.ground_height_m - z;
        if d <= 0.0 {
            return PointForce::default();
        }
        let vertical = (d * (self.stiffness_n_per_m - self.damping_n_s_per_m2 * vz)).max(0.0);
        let limit = self.friction_coefficient * vertical;
        let horizontal = -(self.tangential_damping_n_s_per_m * (vx - self.belt_velocity_m_per_s))
            .clamp(-limit, limit);
        PointForce { horizontal_n: horizontal, vertical_n: vertical }
    }
}

impl GroundContact for PenaltyGround {
    fn forces(&self, _: f64, foot: &FootKinematics, _: &[f64], _: &mut [f64]) -> FootForces {
        FootForces {
            heel: self.point(foot.heel.z_m, foot.heel.vx_m_per_s, foot.heel.vz_m_per_s),
            toe: self.point(foot.toe.z_m, foot.toe.vx_m_per_s, foot.toe.vz_m_per_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{foot_jacobians, foot_kinematics};
    use crate::{HipRobotParams, RobotModel, SlideFriction};

    #[test]
    fn contact_force_pushes_the_foot_up() {
        // Standing posture, gravity off, at rest: an upward force on the toe
        // must accelerate the slide upwards (q1'' > 0) and the toe upwards.
        let p = HipRobotParams::table_x_example().conservative(false);
        let m = match RobotModel::new(p, SlideFriction::smoothed_default()) {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        };
        let half_pi = std::f64::consts::FRAC_PI_2;
        let q = Vector4::new(1.0, -half_pi + 0.1, -0.2, half_pi + 0.1);
        let jac = foot_jacobians(&p, &q);
        let forces = FootForces {
            toe: PointForce { horizontal_n: 0.0, vertical_n: 100.0 },
            ..FootForces::default()
        };
        let q_ext = generalized_contact_force(&jac, &forces);
        // Column 1 of J is (0, 1): the vertical force acts fully on the slide.
        approx::assert_relative_eq!(q_ext[0], 100.0, max_relative = 1e-15);
        approx::assert_relative_eq!(external_torque_te(&jac, &forces), -q_ext);
        let acc = m.forward_dynamics(&q, &Vector4::zeros(), &q_ext);
        let qdd = acc.map(|a| a.qdd).unwrap_or_else(|_| Vector4::repeat(f64::NAN));
        assert!(qdd[0] > 0.0, "slide must accelerate up: {qdd:?}");
        let toe_acc = jac.toe * qdd; // J q'' (J' q' = 0 at rest)
        assert!(toe_acc.y > 0.0, "toe must accelerate up: {toe_acc:?}");
    }

    #[test]
    fn contact_power_equals_generalized_force_times_rates() {
        let p = HipRobotParams::table_x_example();
        let q = Vector4::new(0.9, -1.2, -0.5, 1.8);
        let qd = Vector4::new(0.2, 1.1, -3.0, 2.0);
        let foot = foot_kinematics(&p, &q, &qd);
        let forces = FootForces {
            heel: PointForce { horizontal_n: 12.0, vertical_n: 300.0 },
            toe: PointForce { horizontal_n: -40.0, vertical_n: 150.0 },
        };
        let q_ext = generalized_contact_force(&foot_jacobians(&p, &q), &forces);
        approx::assert_relative_eq!(
            contact_power_w(&foot, &forces),
            q_ext.dot(&qd),
            max_relative = 1e-12
        );
    }

    #[test]
    fn penalty_ground_pushes_only_when_penetrating() {
        let g = PenaltyGround::stiff_floor(0.0);
        assert!(g.validate().is_ok());
        let above = g.point(0.01, 0.0, -1.0);
        approx::assert_relative_eq!(above.vertical_n, 0.0);
        let below = g.point(-0.01, 0.5, 0.0);
        approx::assert_relative_eq!(below.vertical_n, 500.0, max_relative = 1e-12);
        // Grip limited to mu F = 400 N, opposing forward slip.
        approx::assert_relative_eq!(below.horizontal_n, -400.0, max_relative = 1e-12);
        // Leaving the ground fast: the damper does not pull.
        let leaving = g.point(-0.001, 0.0, 0.2);
        approx::assert_relative_eq!(leaving.vertical_n, 0.0);
        let bad = PenaltyGround { stiffness_n_per_m: 0.0, ..g };
        assert!(matches!(
            bad.validate(),
            Err(DynamicsError::InvalidParameter { parameter: "stiffness_n_per_m", .. })
        ));
    }
}
