//! The Chapter III knee actuator as the drive of the Chapter V loop's knee,
//! and the one mapping between the two chapters' knee conventions.
//!
//! Chapter III drives the crank-slider with the knee flexion angle `φ_k`
//! (rad, flexion positive) and the internal knee moment `M_k` (N m,
//! extensor positive), with `M_k φ_k'` the power the leg gives the actuator.
//! The hip robot's knee coordinate is `q3 = -φ_k` (checked on the bundled
//! stride, where the IK's `q3` and the inverse dynamics' `φ_k` agree to
//! 0.03 rad), so the torque on `q3` that takes the same power is
//! `u3 = M_k` (`-u3 q3' = M_k φ_k'`).
//!
//! The drive: a ballscrew of rated axial force `F_max`, the stride's peak
//! `|G (M_k - K φ_k)|` of (3.25) (the screw carries what the parallel spring
//! does not) times a catalogue load factor ([`SCREW_LOAD_FACTOR`]), driven by the Table I motor through the lead `l`. At a
//! knee angle it can add `|F| / G(φ_k) <= F_max / G(φ_k)` to the spring's
//! torque, and the knee can turn at most `G(φ_k) l ω_max` (`φ' = G l θ_m'`,
//! (3.20)); both vary by about 15 % over a stride. In robot coordinates the
//! spring's torque is `-K q3`, so the drive's share of a command `u3` is
//! `u3 + K q3` ([`controllers::physics::AngleEnvelope`]).

use actuator::geometry::CrankSlider;
use actuator::params::DesignParams;
use controllers::physics::{ActuatorLimits, AngleEnvelope, JointLimit};
use serde::{Deserialize, Serialize};

use crate::StudyError;

/// The knee conventions' one mapping lives with the loop's knee drive.
pub use controllers::knee_drive::convention::{
    knee_flexion_of_robot_rad, robot_knee_angle_rad, robot_knee_torque_nm,
};

/// Maxon RE 65 (thesis Table I, the Chapter III knee motor): the speed limit
/// taken as 5000 rpm (rad/s). A catalogue value as stated here, not checked
/// against a current datasheet.
pub const RE65_MAX_SPEED_RAD_PER_S: f64 = 5000.0 * 2.0 * std::f64::consts::PI / 60.0;

/// Peak power of the knee drive: twice the RE 65's 250 W rating, for short
/// bursts (W). An assumption, like [`RE65_MAX_SPEED_RAD_PER_S`].
pub const RE65_PEAK_POWER_W: f64 = 500.0;

/// Load factor on the ballscrew's peak axial force: the stride's peak
/// `|G (M_k - K φ_k)|` times this is the force the drive can deliver. Ball
/// screw catalogues (THK's general catalogue, "load factor f_w": 1.2-1.5
/// without significant impact at 0.25-1 m/s; 1.5-3 with impact) size a
/// screw above its computed load; walking has heel-strike impacts and the
/// screw runs up to 0.42 m/s here, so the top of the medium range. Sized
/// with no margin (factor 1) the drive can carry the human stride exactly
/// but not the hip robot's (whose inertia differs), and every gain set of
/// Tables XIV and XVII saturates the knee in early swing on the bundled
/// stride, where the screw carries the parallel spring's 50 N m.
pub const SCREW_LOAD_FACTOR: f64 = 1.5;

/// How far beyond the stride's knee angles the drive's envelope is
/// tabulated (rad, 20°); a loop whose knee leaves that range is not walking
/// the stride and is infeasible.
pub const ENVELOPE_MARGIN_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0;

/// The knee drive of a Chapter III design on one stride.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KneeDrive {
    /// The stride's peak axial force, (3.25) (N).
    pub peak_axial_force_n: f64,
    /// The force the drive can deliver: the peak times
    /// [`SCREW_LOAD_FACTOR`] (N).
    pub rated_axial_force_n: f64,
    /// Smallest and largest `G` over the stride's knee angles (rad/m).
    pub modulus_range_rad_per_m: (f64, f64),
    /// Largest share of the speed cap the human knee needs on the stride.
    pub human_speed_share: f64,
    /// The drive's limit in the hip robot's `q3` coordinate (envelope and
    /// power; the constant torque and speed caps unlimited).
    pub limit: JointLimit,
}

/// The knee drive of `design` (Table IV: [`DesignParams::table_iv`]) sized to
/// a stride's human knee: flexion angles `knee_flexion_rad` (rad) and
/// internal moments `knee_moment_nm` (N m, extensor positive) sampled every
/// `sample_dt_s`.
///
/// # Errors
/// [`crate::chapter5::SetupError::KneeLinkage`] if the crank-slider cannot
/// reach an angle of the stride or of the envelope's margin;
/// [`StudyError::Control`] for a degenerate envelope.
pub fn knee_drive(
    design: &DesignParams,
    knee_flexion_rad: &[f64],
    knee_moment_nm: &[f64],
    sample_dt_s: f64,
) -> Result<KneeDrive, StudyError> {
    let linkage = CrankSlider {
        a_m: design.link_a_m,
        c_m: 0.0,
        d_m: design.link_d_m,
        gamma_rad: design.gamma_rad,
        phi_l_rad: design.phi_l_rad,
    };
    let g_at = |phi: f64| {
        linkage.modulus(phi).map(|m| m.g_rad_per_m).map_err(|reason| {
            StudyError::from(crate::chapter5::SetupError::KneeLinkage {
                knee_flexion_rad: phi,
                reason,
            })
        })
    };
    let spring = design.spring_stiffness_nm_per_rad;
    let (mut peak_axial, mut g_min, mut g_max) = (0.0f64, f64::INFINITY, 0.0f64);
    let modulus: Vec<f64> =
        knee_flexion_rad.iter().map(|&phi| g_at(phi)).collect::<Result<_, _>>()?;
    for ((&phi, &m), &g) in knee_flexion_rad.iter().zip(knee_moment_nm).zip(&modulus) {
        peak_axial = peak_axial.max((g * (m - spring * phi)).abs());
        g_min = g_min.min(g);
        g_max = g_max.max(g);
    }
    let screw_speed_m_per_s = design.lead_m_per_rad() * RE65_MAX_SPEED_RAD_PER_S;
    let mut human_speed_share = 0.0f64;
    for k in 1..knee_flexion_rad.len().saturating_sub(1) {
        let speed = (knee_flexion_rad[k + 1] - knee_flexion_rad[k - 1]).abs() / (2.0 * sample_dt_s);
        human_speed_share = human_speed_share.max(speed / (modulus[k] * screw_speed_m_per_s));
    }
    let (phi_lo, phi_hi) = knee_flexion_rad
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &p| (a.min(p), b.max(p)));
    let (q_min, q_max) = (
        robot_knee_angle_rad(phi_hi + ENVELOPE_MARGIN_RAD),
        robot_knee_angle_rad(phi_lo - ENVELOPE_MARGIN_RAD),
    );
    let rated = SCREW_LOAD_FACTOR * peak_axial;
    let envelope = AngleEnvelope::try_tabulate(q_min, q_max, spring, 0.0, |q| {
        g_at(knee_flexion_of_robot_rad(q)).map(|g| (rated / g, g * screw_speed_m_per_s))
    })?;
    Ok(KneeDrive {
        peak_axial_force_n: peak_axial,
        rated_axial_force_n: rated,
        modulus_range_rad_per_m: (g_min, g_max),
        human_speed_share,
        limit: JointLimit {
            envelope: Some(envelope),
            ..JointLimit::constant(f64::INFINITY, f64::INFINITY, RE65_PEAK_POWER_W)
        },
    })
}

/// The hip-robot rig's slide and hip, the Chapter III knee drive of
/// [`knee_drive()`] and the ankle drive: every drive of the loop, saturating.
pub fn drive_limits(knee: &KneeDrive) -> ActuatorLimits {
    ActuatorLimits::rig_with_knee(knee.limit)
}
