//! The triangular foot model and the leg's forward kinematics in the hip-robot
//! frame (thesis §2.2.5, eqs. (2.19)-(2.22); Jacobians of Appendix H). The
//! foot, point-kinematics and force types are `leg-geometry`'s, re-exported.
//!
//! # Conventions (shared with `hiprobot-dynamics` and `contact`)
//! - Frame: the hip robot's world (zeroth) frame, **x forward** (direction
//!   of walking), **z up**, origin at the hip's horizontal position (the
//!   hip's horizontal motion is discarded, §2.2.3) and at the vertical datum
//!   of `q1` (see `crate::alignment`).
//! - Coordinates `q = [q1, q2, q3, q4]`: `q1` hip height (m), `q2` hip
//!   (thigh) angle, `q3` knee angle, `q4` ankle angle (rad). Absolute link
//!   angles are `q2`, `q2 + q3`, `q2 + q3 + q4`, counter-clockwise from +x
//!   in the (x, z) plane. Standing straight: `q2 = -π/2`, `q3 = 0`, and a
//!   level foot has `q2 + q3 + q4 = 0`, i.e. `q4 = +π/2`. Knee flexion makes
//!   `q3` negative; ankle dorsiflexion increases `q4`.
//! - Foot: `aH`, `aT` and the **signed** sole height `ah` (negative: the
//!   heel and toe lie below the ankle when the foot is level). With signed
//!   `ah`, the printed (2.19)-(2.22) equal `ankle + R(q2+q3+q4) p` with the
//!   foot-frame points `p_heel = [-sqrt(aH² - ah²), ah]`,
//!   `p_toe = [sqrt(aT² - ah²), ah]`, the same points as the IK model
//!   (2.16)-(2.17) of a subject walking toward +x.
//!
//! The thesis' own Figure 6 frame is the mirror image of this one (its
//! alignment negates every coordinate of its +x walker); this workspace keeps
//! z up (docs/thesis-reading.md), so the thesis' q4 of about -90° is +90° here and its
//! ankle threshold of -100° (Table XI) is +100°.
//!
//! # References
//! - Thesis §2.2.5 eqs. (2.19)-(2.22), Figure 8; Appendix H (heel and toe
//!   Jacobians).

use serde::Serialize;

use crate::error::GaitDataError;
use crate::subject::{Point2, SubjectDimensions};

/// The hip-robot coordinates `[q1 (m), q2, q3, q4 (rad)]`.
pub type RobotCoordinates = [f64; 4];

pub use leg_geometry::{
    FootForces, FootGeometry, FootKinematics, GroundContact, PointForce, PointKinematics,
};

/// Link lengths and foot of the leg in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotLeg {
    /// Thigh length `l2` (m).
    pub thigh_length_m: f64,
    /// Shank length `l3` (m).
    pub shank_length_m: f64,
    /// The foot.
    pub foot: FootGeometry,
}

impl RobotLeg {
    /// The robot-frame leg of a subject: `l2`, `l3`, `aH`, `aT` and the sole
    /// height `-ah` (the robot walks toward +x with z up).
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] for invalid dimensions.
    pub fn from_dimensions(d: &SubjectDimensions) -> Result<Self, GaitDataError> {
        d.validate()?;
        Ok(Self {
            thigh_length_m: d.thigh_length_m,
            shank_length_m: d.shank_length_m,
            foot: FootGeometry {
                heel_distance_m: d.ankle_to_heel_m,
                toe_distance_m: d.ankle_to_toe_m,
                sole_height_m: -d.ankle_height_m,
            },
        })
    }

    /// Knee position `[x, z]` (m).
    pub fn knee(&self, q: &RobotCoordinates) -> Point2 {
        [self.thigh_length_m * q[1].cos(), q[0] + self.thigh_length_m * q[1].sin()]
    }

    /// Ankle position `[x, z]` (m).
    pub fn ankle(&self, q: &RobotCoordinates) -> Point2 {
        let k = self.knee(q);
        let a3 = q[1] + q[2];
        [k[0] + self.shank_length_m * a3.cos(), k[1] + self.shank_length_m * a3.sin()]
    }

    /// Angle of the heel from the ankle: `q2+q3+q4 + π/2 + acos(ah/aH)`.
    fn heel_angle(&self, q: &RobotCoordinates) -> f64 {
        let f = &self.foot;
        q[1] + q[2]
            + q[3]
            + std::f64::consts::FRAC_PI_2
            + (f.sole_height_m / f.heel_distance_m).acos()
    }

    /// Angle of the toe from the ankle: `q2+q3+q4 + π/2 - acos(ah/aT)`.
    fn toe_angle(&self, q: &RobotCoordinates) -> f64 {
        let f = &self.foot;
        q[1] + q[2] + q[3] + std::f64::consts::FRAC_PI_2
            - (f.sole_height_m / f.toe_distance_m).acos()
    }

    /// Heel position `[x_h, z_h]` (m), thesis (2.19)-(2.20) as printed:
    /// `x_h = l2 cos q2 + l3 cos(q2+q3) + aH cos(q2+q3+q4 + π/2 + acos(ah/aH))`,
    /// `z_h = q1 + l2 sin q2 + l3 sin(q2+q3) + aH sin(…)`.
    pub fn heel(&self, q: &RobotCoordinates) -> Point2 {
        let a = self.ankle(q);
        let th = self.heel_angle(q);
        [a[0] + self.foot.heel_distance_m * th.cos(), a[1] + self.foot.heel_distance_m * th.sin()]
    }

    /// Toe position `[x_t, z_t]` (m), thesis (2.21)-(2.22) as printed (with
    /// `aT` and `π/2 - acos(ah/aT)`).
    pub fn toe(&self, q: &RobotCoordinates) -> Point2 {
        let a = self.ankle(q);
        let th = self.toe_angle(q);
        [a[0] + self.foot.toe_distance_m * th.cos(), a[1] + self.foot.toe_distance_m * th.sin()]
    }

    /// Heel linear-velocity Jacobian `J_v,h` (Appendix H): rows `(x, z)`,
    /// columns `q1..q4`.
    pub fn heel_jacobian(&self, q: &RobotCoordinates) -> [[f64; 4]; 2] {
        self.point_jacobian(q, self.foot.heel_distance_m, self.heel_angle(q))
    }

    /// Toe linear-velocity Jacobian `J_v,t` (Appendix H).
    pub fn toe_jacobian(&self, q: &RobotCoordinates) -> [[f64; 4]; 2] {
        self.point_jacobian(q, self.foot.toe_distance_m, self.toe_angle(q))
    }

    fn point_jacobian(&self, q: &RobotCoordinates, r: f64, th: f64) -> [[f64; 4]; 2] {
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let (s4, c4) = th.sin_cos();
        let (l2, l3) = (self.thigh_length_m, self.shank_length_m);
        [
            [0.0, -l2 * s2 - l3 * s23 - r * s4, -l3 * s23 - r * s4, -r * s4],
            [1.0, l2 * c2 + l3 * c23 + r * c4, l3 * c23 + r * c4, r * c4],
        ]
    }
}
