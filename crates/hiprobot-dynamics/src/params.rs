//! Physical parameters of the hip robot and prosthesis (thesis Table X), the
//! foot geometry (thesis §2.2.5, Figure 8), and the parameter vector Theta of
//! thesis Appendix I.
//!
//! # Conventions
//! - Link 1 is the vertical slide of the hip robot (coordinate `q1`, m, z up);
//!   link 2 the thigh (`q2`, rad, absolute angle from the +x axis, so a thigh
//!   hanging straight down has `q2 = -pi/2`); link 3 the shank (knee angle
//!   `q3`, relative); link 4 the foot (ankle angle `q4`, relative). The
//!   absolute link angles are `q2`, `q2 + q3`, `q2 + q3 + q4` (thesis Figure 6,
//!   docs/thesis-reading.md).
//! - Link 4's centre of gravity lies on the foot's own x axis (absolute angle
//!   `q2 + q3 + q4`) at `c4 = l4 / 2` from the ankle (Table X).
//! - Gravity is stored as the *signed* z component of the gravitational
//!   acceleration, [`HipRobotParams::gravity_z_m_per_s2`] = -9.81 m/s², so that the
//!   gravity vector reads exactly as printed in Appendix I (`G(1) = -g Theta1`).
//!
//! # From a subject's dimensions
//! `gait-data` measures the subject (thesis (2.1)-(2.6)) and maps the foot to
//! the robot frame with the same conventions as here (x forward, z up, signed
//! `ah`), as the shared [`leg_geometry::FootGeometry`]; this crate does not
//! depend on `gait-data`, so the caller passes the lengths across:
//!
//! ```
//! use gait_data::foot::RobotLeg;
//! use gait_data::subject::SubjectDimensions;
//! use hiprobot_dynamics::{HipRobotParams, LinkLengths};
//! let dims = SubjectDimensions {
//!     thigh_length_m: 0.41, shank_length_m: 0.44, foot_length_m: 0.18,
//!     ankle_to_toe_m: 0.14, ankle_to_heel_m: 0.054, ankle_height_m: 0.036,
//! };
//! let leg = RobotLeg::from_dimensions(&dims)?;
//! let params = HipRobotParams::table_x(
//!     LinkLengths { thigh_m: leg.thigh_length_m, shank_m: leg.shank_length_m, foot_m: dims.foot_length_m },
//!     leg.foot, // sole_height_m = -0.036 m: sole below the ankle
//! )?;
//! assert!(params.foot.sole_height_m < 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use leg_geometry::FootGeometry;

use crate::DynamicsError;

/// Standard gravity, magnitude (m/s²), as used by the thesis (9.81).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.81;

/// Link lengths of the leg, taken from the subject (thesis §5.1: "the link
/// lengths were set to the subject physical parameters").
///
/// These are the thigh, shank and foot lengths that `gait-data`'s subject
/// dimensions (thesis (2.1)-(2.6)) provide.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinkLengths {
    /// Hip-to-knee length `l2` (m).
    pub thigh_m: f64,
    /// Knee-to-ankle length `l3` (m).
    pub shank_m: f64,
    /// Foot length `l4` (m); only `c4 = l4 / 2` enters the dynamics.
    pub foot_m: f64,
}

/// Checks a [`FootGeometry`]: `aH > 0`, `aT > 0`, `|ah| <= min(aH, aT)`, all finite.
///
/// # Errors
/// [`DynamicsError::InvalidParameter`] naming the offending field.
pub fn validate_foot(foot: &FootGeometry) -> Result<(), DynamicsError> {
    positive("heel_distance_m", foot.heel_distance_m)?;
    positive("toe_distance_m", foot.toe_distance_m)?;
    finite("sole_height_m", foot.sole_height_m)?;
    if foot.sole_height_m.abs() > foot.heel_distance_m.min(foot.toe_distance_m) {
        return Err(DynamicsError::InvalidParameter {
            parameter: "sole_height_m",
            value: foot.sole_height_m,
            reason: "|ah| exceeds the heel or toe distance (acos in (2.19)-(2.22) undefined)",
        });
    }
    Ok(())
}

/// All physical parameters of the combined hip robot and prosthesis model
/// (thesis §5.1, Table X), plus the foot and gravity.
///
/// Fields are public; [`HipRobotParams::validate`] checks them, and every
/// constructor and simulation entry point calls it. Build the thesis values
/// with [`HipRobotParams::table_x`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HipRobotParams {
    /// Mass of link 1, the hip robot's vertical slide carriage `m1` (kg).
    pub slide_mass_kg: f64,
    /// Mass of link 2, the thigh `m2` (kg).
    pub thigh_mass_kg: f64,
    /// Mass of link 3, the shank `m3` (kg).
    pub shank_mass_kg: f64,
    /// Mass of link 4, the foot `m4` (kg).
    pub foot_mass_kg: f64,
    /// Link lengths `l2`, `l3`, `l4` (m).
    pub lengths: LinkLengths,
    /// Hip joint to thigh centre of gravity `c2` (m).
    pub thigh_cg_m: f64,
    /// Knee joint to shank centre of gravity `c3` (m).
    pub shank_cg_m: f64,
    /// Ankle joint to foot centre of gravity `c4` (m), along the foot link.
    pub foot_cg_m: f64,
    /// Thigh rotary inertia about its centre of gravity `I2z` (kg m²).
    pub thigh_inertia_kg_m2: f64,
    /// Shank rotary inertia about its centre of gravity `I3z` (kg m²).
    pub shank_inertia_kg_m2: f64,
    /// Foot rotary inertia about its centre of gravity `I4z` (kg m²).
    pub foot_inertia_kg_m2: f64,
    /// Coulomb sliding friction of the slide `f` (N), `Theta12`.
    pub slide_friction_n: f64,
    /// Viscous damping of the hip joint `b` (N m s/rad), `Theta11`.
    pub hip_damping_n_m_s: f64,
    /// Foot contact-point geometry (`aH`, `aT`, `ah`).
    pub foot: FootGeometry,
    /// Signed z component of gravity (m/s²), z up: -9.81 on Earth, 0 to
    /// switch gravity off.
    pub gravity_z_m_per_s2: f64,
}

impl HipRobotParams {
    /// The parameters of thesis Table X with the subject's link lengths and
    /// foot geometry; `c4 = l4 / 2` (Table X), gravity -9.81 m/s².
    ///
    /// Table X: m1 = 40.5969 kg, m2 = 8.5731 kg, m3 = 2.29 kg, m4 = 1.0875 kg,
    /// c2 = 0.09 m, c3 = 0.32 m, I2z = 0.435, I3z = 0.0618, I4z = 0.0184 kg m²,
    /// slide friction f = 83.33 N, hip damping b = 9.75 N m s.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] if a length or the foot geometry
    /// is invalid.
    ///
    /// # Example
    /// ```
    /// use hiprobot_dynamics::{FootGeometry, HipRobotParams, LinkLengths};
    /// let lengths = LinkLengths { thigh_m: 0.42, shank_m: 0.43, foot_m: 0.25 };
    /// let foot = FootGeometry { heel_distance_m: 0.08, toe_distance_m: 0.18, sole_height_m: -0.06 };
    /// let p = HipRobotParams::table_x(lengths, foot)?;
    /// assert!((p.foot_cg_m - 0.125).abs() < 1e-15);
    /// # Ok::<(), hiprobot_dynamics::DynamicsError>(())
    /// ```
    pub fn table_x(lengths: LinkLengths, foot: FootGeometry) -> Result<Self, DynamicsError> {
        let p = Self {
            slide_mass_kg: 40.5969,
            thigh_mass_kg: 8.5731,
            shank_mass_kg: 2.29,
            foot_mass_kg: 1.0875,
            lengths,
            thigh_cg_m: 0.09,
            shank_cg_m: 0.32,
            foot_cg_m: lengths.foot_m / 2.0,
            thigh_inertia_kg_m2: 0.435,
            shank_inertia_kg_m2: 0.0618,
            foot_inertia_kg_m2: 0.0184,
            slide_friction_n: 83.33,
            hip_damping_n_m_s: 9.75,
            foot,
            gravity_z_m_per_s2: -STANDARD_GRAVITY_M_S2,
        };
        p.validate()?;
        Ok(p)
    }

    /// Table X with a representative adult leg, for examples, tests and
    /// benchmarks when no subject is at hand: thigh 0.42 m, shank 0.43 m,
    /// foot 0.25 m, heel distance 0.08 m, toe distance 0.18 m, sole height
    /// -0.07 m. These lengths are *illustrative* (typical adult proportions,
    /// not a measured subject); use [`HipRobotParams::table_x`] with the
    /// subject's dimensions for any comparison with data.
    pub fn table_x_example() -> Self {
        let lengths = LinkLengths { thigh_m: 0.42, shank_m: 0.43, foot_m: 0.25 };
        let foot =
            FootGeometry { heel_distance_m: 0.08, toe_distance_m: 0.18, sole_height_m: -0.07 };
        match Self::table_x(lengths, foot) {
            Ok(p) => p,
            // The constants above are valid; this branch cannot be reached.
            Err(_) => unreachable!("table_x_example constants are valid"),
        }
    }

    /// The same robot with slide friction, hip damping and gravity switched
    /// off (for conservation tests).
    pub fn conservative(mut self, keep_gravity: bool) -> Self {
        self.slide_friction_n = 0.0;
        self.hip_damping_n_m_s = 0.0;
        if !keep_gravity {
            self.gravity_z_m_per_s2 = 0.0;
        }
        self
    }

    /// Checks every field: masses and inertias > 0, lengths > 0, CG
    /// distances >= 0, friction and damping >= 0, all finite, and the foot.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] naming the first offending field.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        positive("slide_mass_kg", self.slide_mass_kg)?;
        positive("thigh_mass_kg", self.thigh_mass_kg)?;
        positive("shank_mass_kg", self.shank_mass_kg)?;
        positive("foot_mass_kg", self.foot_mass_kg)?;
        positive("lengths.thigh_m", self.lengths.thigh_m)?;
        positive("lengths.shank_m", self.lengths.shank_m)?;
        positive("lengths.foot_m", self.lengths.foot_m)?;
        non_negative("thigh_cg_m", self.thigh_cg_m)?;
        non_negative("shank_cg_m", self.shank_cg_m)?;
        non_negative("foot_cg_m", self.foot_cg_m)?;
        positive("thigh_inertia_kg_m2", self.thigh_inertia_kg_m2)?;
        positive("shank_inertia_kg_m2", self.shank_inertia_kg_m2)?;
        positive("foot_inertia_kg_m2", self.foot_inertia_kg_m2)?;
        non_negative("slide_friction_n", self.slide_friction_n)?;
        non_negative("hip_damping_n_m_s", self.hip_damping_n_m_s)?;
        finite("gravity_z_m_per_s2", self.gravity_z_m_per_s2)?;
        validate_foot(&self.foot)
    }

    /// The parameter vector Theta of thesis Appendix I.
    pub fn theta(&self) -> Theta {
        let (m1, m2, m3, m4) =
            (self.slide_mass_kg, self.thigh_mass_kg, self.shank_mass_kg, self.foot_mass_kg);
        let (l2, l3) = (self.lengths.thigh_m, self.lengths.shank_m);
        let (c2, c3, c4) = (self.thigh_cg_m, self.shank_cg_m, self.foot_cg_m);
        let (i2, i3, i4) =
            (self.thigh_inertia_kg_m2, self.shank_inertia_kg_m2, self.foot_inertia_kg_m2);
        // Thesis Appendix I, Theta1 ... Theta12, transcribed term by term.
        Theta([
            m1 + m2 + m3 + m4,
            c2 * m2 + l2 * m3 + l2 * m4,
            c4 * m4,
            c3 * m3 + l3 * m4,
            i2 + i3
                + i4
                + c2 * c2 * m2
                + c3 * c3 * m3
                + c4 * c4 * m4
                + l2 * l2 * m3
                + l2 * l2 * m4
                + l3 * l3 * m4,
            c4 * l2 * m4,
            c3 * l2 * m3 + l2 * l3 * m4,
            c4 * l3 * m4,
            m3 * c3 * c3 + m4 * c4 * c4 + m4 * l3 * l3 + i3 + i4,
            i4 + c4 * c4 * m4,
            self.hip_damping_n_m_s,
            self.slide_friction_n,
        ])
    }

    /// Total mass carried by the slide, `Theta1` (kg).
    pub fn total_mass_kg(&self) -> f64 {
        self.slide_mass_kg + self.thigh_mass_kg + self.shank_mass_kg + self.foot_mass_kg
    }

    /// Scales every mass and inertia by `factor` (for robustness studies:
    /// a plant perturbed away from the controller's nominal Theta).
    pub fn with_mass_scale(mut self, factor: f64) -> Self {
        self.slide_mass_kg *= factor;
        self.thigh_mass_kg *= factor;
        self.shank_mass_kg *= factor;
        self.foot_mass_kg *= factor;
        self.thigh_inertia_kg_m2 *= factor;
        self.shank_inertia_kg_m2 *= factor;
        self.foot_inertia_kg_m2 *= factor;
        self
    }
}

/// The base parameters `Theta1 ... Theta12` of thesis Appendix I, stored
/// zero-based: `theta.0[k - 1]` is `Theta_k`.
///
/// | k | meaning | unit |
/// |---|---|---|
/// | 1 | `m1 + m2 + m3 + m4` | kg |
/// | 2 | `c2 m2 + l2 m3 + l2 m4` | kg m |
/// | 3 | `c4 m4` | kg m |
/// | 4 | `c3 m3 + l3 m4` | kg m |
/// | 5 | `I2z + I3z + I4z + c2² m2 + c3² m3 + c4² m4 + l2² m3 + l2² m4 + l3² m4` | kg m² |
/// | 6 | `c4 l2 m4` | kg m² |
/// | 7 | `c3 l2 m3 + l2 l3 m4` | kg m² |
/// | 8 | `c4 l3 m4` | kg m² |
/// | 9 | `m3 c3² + m4 c4² + m4 l3² + I3z + I4z` | kg m² |
/// | 10 | `I4z + c4² m4` | kg m² |
/// | 11 | hip damping `b` | N m s |
/// | 12 | slide Coulomb friction `f` | N |
///
/// Any values are accepted (a controller's estimate may be anything); the
/// dynamics are physical only for the Theta of a valid [`HipRobotParams`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Theta(pub [f64; 12]);

impl Theta {
    /// `Theta_k` with the thesis' one-based index `k` in `1..=12`.
    ///
    /// # Panics
    /// If `k` is not in `1..=12` (a programming error, like slice indexing).
    pub fn get(&self, k: usize) -> f64 {
        self.0[k - 1]
    }

    /// The vector as an nalgebra column.
    pub fn to_vector(&self) -> nalgebra::SVector<f64, 12> {
        nalgebra::SVector::<f64, 12>::from_column_slice(&self.0)
    }
}

fn finite(parameter: &'static str, value: f64) -> Result<(), DynamicsError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(DynamicsError::InvalidParameter { parameter, value, reason: "not finite" })
    }
}

fn positive(parameter: &'static str, value: f64) -> Result<(), DynamicsError> {
    finite(parameter, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(DynamicsError::InvalidParameter { parameter, value, reason: "must be > 0" })
    }
}

fn non_negative(parameter: &'static str, value: f64) -> Result<(), DynamicsError> {
    finite(parameter, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(DynamicsError::InvalidParameter { parameter, value, reason: "must be >= 0" })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_x_values_and_theta_by_hand() {
        let p = HipRobotParams::table_x_example();
        let th = p.theta();
        // Theta1 = 40.5969 + 8.5731 + 2.29 + 1.0875 = 52.5475 kg (by hand).
        approx::assert_relative_eq!(th.get(1), 52.5475, max_relative = 1e-12);
        // Theta3 = c4 m4 = 0.125 * 1.0875 = 0.1359375 kg m.
        approx::assert_relative_eq!(th.get(3), 0.1359375, max_relative = 1e-12);
        // Theta10 = I4z + c4^2 m4 = 0.0184 + 0.015625 * 1.0875 = 0.0353921875.
        approx::assert_relative_eq!(th.get(10), 0.0353921875, max_relative = 1e-12);
        approx::assert_relative_eq!(th.get(11), 9.75, max_relative = 1e-15);
        approx::assert_relative_eq!(th.get(12), 83.33, max_relative = 1e-15);
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut p = HipRobotParams::table_x_example();
        p.shank_mass_kg = -1.0;
        assert!(matches!(
            p.validate(),
            Err(DynamicsError::InvalidParameter { parameter: "shank_mass_kg", .. })
        ));
        let lengths = LinkLengths { thigh_m: 0.4, shank_m: 0.4, foot_m: f64::NAN };
        let foot =
            FootGeometry { heel_distance_m: 0.08, toe_distance_m: 0.18, sole_height_m: -0.07 };
        assert!(matches!(
            HipRobotParams::table_x(lengths, foot),
            Err(DynamicsError::InvalidParameter { parameter: "lengths.foot_m", .. })
        ));
        let foot = FootGeometry { sole_height_m: -0.1, ..foot };
        assert!(matches!(
            validate_foot(&foot),
            Err(DynamicsError::InvalidParameter { parameter: "sole_height_m", .. })
        ));
    }
}
