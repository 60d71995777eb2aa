//! Forward kinematics of the leg and the foot's contact points: knee, ankle,
//! heel and toe positions, velocities and linear-velocity Jacobians (thesis
//! §2.2.5 eqs. (2.19)-(2.22) and Appendix H).
//!
//! # Frame
//! The world (zeroth) frame of thesis Figure 6: origin at the hip joint's
//! horizontal position and at the slide's zero height, x forward (walking
//! direction), z up. The hip moves only vertically (`q1`); horizontal hip
//! motion is discarded as in the thesis (§2.2.3), so the treadmill belt moves
//! backwards under a hip fixed in x.
//!
//! # Equations
//! With absolute angles `th2 = q2`, `th3 = q2 + q3`, `th4 = q2 + q3 + q4`:
//!
//! ```text
//! knee  = (l2 cos th2,                  q1 + l2 sin th2)
//! ankle = knee + (l3 cos th3,           l3 sin th3)
//! heel  = ankle + aH (cos(th4 + pi/2 + acos(ah/aH)), sin(th4 + pi/2 + acos(ah/aH)))   (2.19), (2.20)
//! toe   = ankle + aT (cos(th4 + pi/2 - acos(ah/aT)), sin(th4 + pi/2 - acos(ah/aT)))   (2.21), (2.22)
//! ```
//!
//! The code evaluates the heel and toe as `ankle + R(th4) p` with the
//! foot-frame points `p` of [`FootGeometry`] (one rotation instead of two
//! `acos` and two trig pairs); a test checks it against the literal
//! (2.19)-(2.22). The Jacobian `J = d(x, z)/dq` (rows x, z; Appendix H) is
//! checked against the printed Appendix H entries and against central finite
//! differences.
//!
//! This is the same convention as `gait-data`'s alignment and foot module
//! (thesis (2.19)-(2.22), z up, `ah` signed, negative for the thesis'
//! Subject AB01 direction of walking).

use nalgebra::{Matrix2x4, Vector2, Vector4};

use crate::{FootGeometry, HipRobotParams};

/// Sines and cosines of the joint angles and their sums, computed once per
/// evaluation (three `sin_cos` calls) and shared by kinematics and dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegTrig {
    /// `sin q2`, `cos q2`.
    pub s2: f64,
    /// `cos q2`.
    pub c2: f64,
    /// `sin q3`.
    pub s3: f64,
    /// `cos q3`.
    pub c3: f64,
    /// `sin q4`.
    pub s4: f64,
    /// `cos q4`.
    pub c4: f64,
    /// `sin(q2 + q3)`.
    pub s23: f64,
    /// `cos(q2 + q3)`.
    pub c23: f64,
    /// `sin(q2 + q3 + q4)`.
    pub s234: f64,
    /// `cos(q2 + q3 + q4)`.
    pub c234: f64,
    /// `sin(q3 + q4)`.
    pub s34: f64,
    /// `cos(q3 + q4)`.
    pub c34: f64,
}

impl LegTrig {
    /// Evaluates the trigonometric terms at configuration `q`.
    ///
    /// Sums of angles come from the addition theorems; their rounding error
    /// is a few ulps, far below anything the model resolves.
    #[inline]
    pub fn new(q: &Vector4<f64>) -> Self {
        let (s2, c2) = q[1].sin_cos();
        let (s3, c3) = q[2].sin_cos();
        let (s4, c4) = q[3].sin_cos();
        let s23 = s2 * c3 + c2 * s3;
        let c23 = c2 * c3 - s2 * s3;
        let s234 = s23 * c4 + c23 * s4;
        let c234 = c23 * c4 - s23 * s4;
        let s34 = s3 * c4 + c3 * s4;
        let c34 = c3 * c4 - s3 * s4;
        Self { s2, c2, s3, c3, s4, c4, s23, c23, s234, c234, s34, c34 }
    }
}

pub use leg_geometry::{FootKinematics, PointKinematics};

/// Heel and toe linear-velocity Jacobians `J_v,h`, `J_v,t` (Appendix H),
/// rows (x, z), columns `q1 .. q4`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootJacobians {
    /// `J_v,h` (m per unit of each coordinate).
    pub heel: Matrix2x4<f64>,
    /// `J_v,t`.
    pub toe: Matrix2x4<f64>,
}

/// Knee position (m) at configuration `q`.
pub fn knee_position(params: &HipRobotParams, q: &Vector4<f64>) -> Vector2<f64> {
    let t = LegTrig::new(q);
    let l2 = params.lengths.thigh_m;
    Vector2::new(l2 * t.c2, q[0] + l2 * t.s2)
}

/// Ankle position (m) at configuration `q`.
pub fn ankle_position(params: &HipRobotParams, q: &Vector4<f64>) -> Vector2<f64> {
    ankle_from_trig(params, q[0], &LegTrig::new(q))
}

#[inline]
fn ankle_from_trig(params: &HipRobotParams, q1: f64, t: &LegTrig) -> Vector2<f64> {
    let (l2, l3) = (params.lengths.thigh_m, params.lengths.shank_m);
    Vector2::new(l2 * t.c2 + l3 * t.c23, q1 + l2 * t.s2 + l3 * t.s23)
}

/// Rotates a foot-frame point by the foot's absolute angle.
#[inline]
fn rotate(t: &LegTrig, p: [f64; 2]) -> Vector2<f64> {
    Vector2::new(t.c234 * p[0] - t.s234 * p[1], t.s234 * p[0] + t.c234 * p[1])
}

/// Heel position (m), thesis eqs. (2.19)-(2.20).
pub fn heel_position(params: &HipRobotParams, q: &Vector4<f64>) -> Vector2<f64> {
    let t = LegTrig::new(q);
    ankle_from_trig(params, q[0], &t) + rotate(&t, params.foot.heel_in_foot_frame())
}

/// Toe position (m), thesis eqs. (2.21)-(2.22).
pub fn toe_position(params: &HipRobotParams, q: &Vector4<f64>) -> Vector2<f64> {
    let t = LegTrig::new(q);
    ankle_from_trig(params, q[0], &t) + rotate(&t, params.foot.toe_in_foot_frame())
}

/// Jacobian of a point fixed in the foot frame; `d` is the rotated offset
/// from the ankle. Appendix H: column 1 is (0, 1); column 4 is `(-dz, dx)`;
/// each more proximal column adds that link's lever arm.
#[inline]
fn point_jacobian(params: &HipRobotParams, t: &LegTrig, d: &Vector2<f64>) -> Matrix2x4<f64> {
    let (l2, l3) = (params.lengths.thigh_m, params.lengths.shank_m);
    let j4 = Vector2::new(-d.y, d.x);
    let j3 = j4 + Vector2::new(-l3 * t.s23, l3 * t.c23);
    let j2 = j3 + Vector2::new(-l2 * t.s2, l2 * t.c2);
    Matrix2x4::new(0.0, j2.x, j3.x, j4.x, 1.0, j2.y, j3.y, j4.y)
}

/// Heel and toe Jacobians at `q` (thesis Appendix H).
pub fn foot_jacobians(params: &HipRobotParams, q: &Vector4<f64>) -> FootJacobians {
    let t = LegTrig::new(q);
    foot_jacobians_from_trig(params, &t)
}

/// [`foot_jacobians`] from precomputed trigonometric terms.
#[inline]
pub fn foot_jacobians_from_trig(params: &HipRobotParams, t: &LegTrig) -> FootJacobians {
    let dh = rotate(t, params.foot.heel_in_foot_frame());
    let dt = rotate(t, params.foot.toe_in_foot_frame());
    FootJacobians { heel: point_jacobian(params, t, &dh), toe: point_jacobian(params, t, &dt) }
}

/// Heel and toe positions and velocities (`v = J q'`) at `(q, q')`.
pub fn foot_kinematics(
    params: &HipRobotParams,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
) -> FootKinematics {
    let t = LegTrig::new(q);
    foot_kinematics_from_trig(params, q, qd, &t).0
}

/// [`foot_kinematics`] from precomputed trigonometric terms; also returns the
/// Jacobians it needed.
#[inline]
pub fn foot_kinematics_from_trig(
    params: &HipRobotParams,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    t: &LegTrig,
) -> (FootKinematics, FootJacobians) {
    let ankle = ankle_from_trig(params, q[0], t);
    let dh = rotate(t, params.foot.heel_in_foot_frame());
    let dt = rotate(t, params.foot.toe_in_foot_frame());
    let jac =
        FootJacobians { heel: point_jacobian(params, t, &dh), toe: point_jacobian(params, t, &dt) };
    let vh = jac.heel * qd;
    let vt = jac.toe * qd;
    let heel = ankle + dh;
    let toe = ankle + dt;
    (
        FootKinematics {
            heel: PointKinematics { x_m: heel.x, z_m: heel.y, vx_m_per_s: vh.x, vz_m_per_s: vh.y },
            toe: PointKinematics { x_m: toe.x, z_m: toe.y, vx_m_per_s: vt.x, vz_m_per_s: vt.y },
        },
        jac,
    )
}

/// Centre of mass of the moving parts (slide, thigh, shank, foot) `(x, z)`
/// (m), from the CG positions of the `dynamics` module doc; the slide's CG is
/// taken at `(0, q1)` (its fixed offset is immaterial to the dynamics).
pub fn center_of_mass(params: &HipRobotParams, q: &Vector4<f64>) -> Vector2<f64> {
    let t = LegTrig::new(q);
    let (l2, l3) = (params.lengths.thigh_m, params.lengths.shank_m);
    let (c2, c3, c4) = (params.thigh_cg_m, params.shank_cg_m, params.foot_cg_m);
    let (m1, m2, m3, m4) =
        (params.slide_mass_kg, params.thigh_mass_kg, params.shank_mass_kg, params.foot_mass_kg);
    let thigh = Vector2::new(c2 * t.c2, q[0] + c2 * t.s2);
    let knee = Vector2::new(l2 * t.c2, q[0] + l2 * t.s2);
    let shank = knee + Vector2::new(c3 * t.c23, c3 * t.s23);
    let ankle = knee + Vector2::new(l3 * t.c23, l3 * t.s23);
    let foot = ankle + Vector2::new(c4 * t.c234, c4 * t.s234);
    (Vector2::new(0.0, q[0]) * m1 + thigh * m2 + shank * m3 + foot * m4) / (m1 + m2 + m3 + m4)
}

/// The foot geometry's contact-point angles of (2.19)-(2.22):
/// `(pi/2 + acos(ah/aH), pi/2 - acos(ah/aT))` (rad), for readers who want the
/// thesis form.
pub fn contact_point_angles(foot: &FootGeometry) -> (f64, f64) {
    let half_pi = std::f64::consts::FRAC_PI_2;
    (
        half_pi + (foot.sole_height_m / foot.heel_distance_m).acos(),
        half_pi - (foot.sole_height_m / foot.toe_distance_m).acos(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> HipRobotParams {
        HipRobotParams::table_x_example()
    }

    /// A seeded grid of configurations covering stance and swing.
    fn configurations() -> Vec<Vector4<f64>> {
        let mut out = Vec::new();
        for &q1 in &[0.0, 0.95] {
            for &q2 in &[-2.2, -1.57, -1.1, 0.4] {
                for &q3 in &[-1.3, -0.2, 0.0, 0.7] {
                    for &q4 in &[0.9, 1.57, 2.3, -2.0] {
                        out.push(Vector4::new(q1, q2, q3, q4));
                    }
                }
            }
        }
        out
    }

    /// Literal thesis (2.19)-(2.22).
    fn heel_toe_literal(p: &HipRobotParams, q: &Vector4<f64>) -> (Vector2<f64>, Vector2<f64>) {
        let (l2, l3) = (p.lengths.thigh_m, p.lengths.shank_m);
        let (a_hh, a_t, ah) = (p.foot.heel_distance_m, p.foot.toe_distance_m, p.foot.sole_height_m);
        let half_pi = std::f64::consts::FRAC_PI_2;
        let th4 = q[1] + q[2] + q[3];
        let ph = th4 + (half_pi + (ah / a_hh).acos());
        let pt = th4 + (half_pi - (ah / a_t).acos());
        let base_x = l2 * q[1].cos() + l3 * (q[1] + q[2]).cos();
        let base_z = q[0] + l2 * q[1].sin() + l3 * (q[1] + q[2]).sin();
        (
            Vector2::new(base_x + a_hh * ph.cos(), base_z + a_hh * ph.sin()),
            Vector2::new(base_x + a_t * pt.cos(), base_z + a_t * pt.sin()),
        )
    }

    #[test]
    fn heel_and_toe_match_literal_thesis_equations() {
        let p = params();
        for q in configurations() {
            let (h, t) = heel_toe_literal(&p, &q);
            approx::assert_relative_eq!(heel_position(&p, &q), h, epsilon = 1e-14);
            approx::assert_relative_eq!(toe_position(&p, &q), t, epsilon = 1e-14);
        }
    }

    #[test]
    fn level_foot_has_heel_behind_and_toe_ahead_below_the_ankle() {
        // Standing: thigh and shank straight down, foot level (th4 = 0).
        let p = params();
        let half_pi = std::f64::consts::FRAC_PI_2;
        let q = Vector4::new(1.0, -half_pi, 0.0, half_pi);
        let a = ankle_position(&p, &q);
        let h = heel_position(&p, &q);
        let t = toe_position(&p, &q);
        approx::assert_relative_eq!(a.y, 1.0 - 0.42 - 0.43, epsilon = 1e-14);
        approx::assert_relative_eq!(h.y - a.y, -0.07, epsilon = 1e-14);
        approx::assert_relative_eq!(t.y - a.y, -0.07, epsilon = 1e-14);
        assert!(h.x < a.x && t.x > a.x);
    }

    #[test]
    fn jacobians_match_appendix_h_as_printed() {
        let p = params();
        let (l2, l3) = (p.lengths.thigh_m, p.lengths.shank_m);
        let (a_hh, a_t, ah) = (p.foot.heel_distance_m, p.foot.toe_distance_m, p.foot.sole_height_m);
        let half_pi = std::f64::consts::FRAC_PI_2;
        for q in configurations() {
            let (q2, q3, q4) = (q[1], q[2], q[3]);
            let j = foot_jacobians(&p, &q);
            for (jac, a, off) in [
                (j.heel, a_hh, half_pi + (ah / a_hh).acos()),
                (j.toe, a_t, half_pi - (ah / a_t).acos()),
            ] {
                let ang = q2 + q3 + q4 + off;
                let printed = Matrix2x4::new(
                    0.0,
                    -l2 * q2.sin() - l3 * (q2 + q3).sin() - a * ang.sin(),
                    -l3 * (q2 + q3).sin() - a * ang.sin(),
                    -a * ang.sin(),
                    1.0,
                    l2 * q2.cos() + l3 * (q2 + q3).cos() + a * ang.cos(),
                    l3 * (q2 + q3).cos() + a * ang.cos(),
                    a * ang.cos(),
                );
                approx::assert_relative_eq!(jac, printed, epsilon = 1e-14);
            }
        }
    }

    #[test]
    fn jacobians_match_central_differences() {
        // Central difference error ~ h^2 |x'''| / 6 ~ 1e-12 m for h = 1e-6;
        // rounding ~ 1e-16 / 1e-6 = 1e-10. Tolerance 1e-8 (relative to unit
        // lever arms): a wrong sign or missing term is an O(0.1) error.
        let p = params();
        let h = 1e-6;
        for q in configurations() {
            let j = foot_jacobians(&p, &q);
            for k in 0..4 {
                let mut qp = q;
                let mut qm = q;
                qp[k] += h;
                qm[k] -= h;
                let dh = (heel_position(&p, &qp) - heel_position(&p, &qm)) / (2.0 * h);
                let dt = (toe_position(&p, &qp) - toe_position(&p, &qm)) / (2.0 * h);
                approx::assert_relative_eq!(j.heel.column(k).into_owned(), dh, epsilon = 1e-8);
                approx::assert_relative_eq!(j.toe.column(k).into_owned(), dt, epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn center_of_mass_height_matches_the_gravity_terms() {
        // Theta1 z_cm = Th1 q1 + Th2 sin th2 + Th4 sin th3 + Th3 sin th4 (the
        // potential of the dynamics module divided by -g_z).
        let p = params();
        let th = p.theta();
        for q in configurations() {
            let z = center_of_mass(&p, &q).y * th.get(1);
            let expected = th.get(1) * q[0]
                + th.get(2) * q[1].sin()
                + th.get(4) * (q[1] + q[2]).sin()
                + th.get(3) * (q[1] + q[2] + q[3]).sin();
            approx::assert_relative_eq!(z, expected, epsilon = 1e-12);
        }
    }

    #[test]
    fn velocities_are_jacobian_times_rates() {
        let p = params();
        let q = Vector4::new(0.9, -1.2, -0.5, 1.8);
        let qd = Vector4::new(0.2, 1.1, -3.0, 2.0);
        let fk = foot_kinematics(&p, &q, &qd);
        // Differentiate the heel path q(t) = q + t qd numerically.
        let h = 1e-6;
        let d = (heel_position(&p, &(q + qd * h)) - heel_position(&p, &(q - qd * h))) / (2.0 * h);
        approx::assert_relative_eq!(fk.heel.vx_m_per_s, d.x, epsilon = 1e-8);
        approx::assert_relative_eq!(fk.heel.vz_m_per_s, d.y, epsilon = 1e-8);
        let d = (toe_position(&p, &(q + qd * h)) - toe_position(&p, &(q - qd * h))) / (2.0 * h);
        approx::assert_relative_eq!(fk.toe.vx_m_per_s, d.x, epsilon = 1e-8);
        approx::assert_relative_eq!(fk.toe.vz_m_per_s, d.y, epsilon = 1e-8);
    }
}
