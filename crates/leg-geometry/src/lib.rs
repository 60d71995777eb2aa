//! `leg-geometry`: the vocabulary the leg's crates share, defined once.
//!
//! The triangular foot of thesis §2.2.5 ([`FootGeometry`]), the kinematics
//! of a contact point ([`PointKinematics`], [`FootKinematics`]), the ground's
//! forces on heel and toe ([`PointForce`], [`FootForces`]) and the
//! ground-contact interface ([`GroundContact`]). The `contact` crate
//! implements the interface with the Chapter IV models; `hiprobot-dynamics`
//! integrates the leg with any implementation; neither depends on the other.
//!
//! # Conventions
//! The hip robot's world frame: **x forward** (the direction of walking and
//! of the treadmill belt's axis), **z up**; heights share the datum of the
//! hip height `q1`. A force is the ground's force **on the foot**, so a
//! supporting ground gives `vertical_n > 0`.
//!
//! # Example
//! ```
//! use leg_geometry::{FootForces, FootKinematics, GroundContact, PointForce};
//!
//! /// A floor that pushes up on a point 1 kN per cm below z = 0.
//! struct Floor;
//! impl GroundContact for Floor {
//!     fn forces(&self, _t: f64, foot: &FootKinematics, _: &[f64], _: &mut [f64]) -> FootForces {
//!         let push = |z: f64| PointForce { horizontal_n: 0.0, vertical_n: (-z).max(0.0) * 1e5 };
//!         FootForces { heel: push(foot.heel.z_m), toe: push(foot.toe.z_m) }
//!     }
//! }
//! let mut foot = FootKinematics::default();
//! foot.heel.z_m = -0.002;
//! let f = Floor.forces(0.0, &foot, &[], &mut []);
//! assert!((f.total_vertical_n() - 200.0).abs() < 1e-9);
//! ```
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

use serde::{Deserialize, Serialize};

/// The triangular foot of thesis §2.2.5 (Figure 8): the ankle joint and two
/// contact points, heel and toe.
///
/// In the foot frame (origin at the ankle, x along the foot link, absolute
/// angle `q2 + q3 + q4`) the heel is at `(-sqrt(aH^2 - ah^2), ah)` and the toe
/// at `(sqrt(aT^2 - ah^2), ah)`, which is (2.19)-(2.22) rewritten without the
/// `acos` (`aH cos(pi/2 + acos(ah/aH)) = -sqrt(aH^2 - ah^2)`,
/// `aH sin(pi/2 + acos(ah/aH)) = ah`, and likewise for the toe).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FootGeometry {
    /// Ankle-to-heel distance `aH` (m), > 0.
    pub heel_distance_m: f64,
    /// Ankle-to-toe distance `aT` (m), > 0.
    pub toe_distance_m: f64,
    /// Signed height `ah` of the sole line in the foot frame (m). With the
    /// thesis' Subject AB01 convention it is negative: for a level foot
    /// (`q2 + q3 + q4 = 0`) heel and toe lie `|ah|` below the ankle. The
    /// positive case flips the foot (thesis §2.2.2: "the positive case
    /// reverses the vertical orientation of the foot"), and a level sole then
    /// needs `q2 + q3 + q4 = pi`. `|ah|` must not exceed `aH` or `aT`.
    pub sole_height_m: f64,
}

impl FootGeometry {
    /// Heel coordinates in the foot frame `(x, z)` (m).
    pub fn heel_in_foot_frame(&self) -> [f64; 2] {
        let ah = self.sole_height_m;
        [-(self.heel_distance_m * self.heel_distance_m - ah * ah).max(0.0).sqrt(), ah]
    }

    /// Toe coordinates in the foot frame `(x, z)` (m).
    pub fn toe_in_foot_frame(&self) -> [f64; 2] {
        let ah = self.sole_height_m;
        [(self.toe_distance_m * self.toe_distance_m - ah * ah).max(0.0).sqrt(), ah]
    }
}

/// Position and velocity of one point in the world frame (x forward, z up).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PointKinematics {
    /// Horizontal position (m), relative to the hip's x.
    pub x_m: f64,
    /// Vertical position (m), same datum as `q1`.
    pub z_m: f64,
    /// Horizontal velocity (m/s), + forward (the belt's axis).
    pub vx_m_per_s: f64,
    /// Vertical velocity (m/s), + up.
    pub vz_m_per_s: f64,
}

/// Heel and toe positions and velocities: what a ground contact law needs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FootKinematics {
    /// The heel point.
    pub heel: PointKinematics,
    /// The toe (ball of foot) point.
    pub toe: PointKinematics,
}

/// Force of the ground on one contact point (N), world frame: a supporting
/// ground gives `vertical_n > 0`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PointForce {
    /// Horizontal component (N), + forward.
    pub horizontal_n: f64,
    /// Vertical component (N), + up (the ground pushing the foot up).
    pub vertical_n: f64,
}

/// Ground forces on heel and toe (N).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FootForces {
    /// Force on the heel.
    pub heel: PointForce,
    /// Force on the toe / ball of foot.
    pub toe: PointForce,
}

impl FootForces {
    /// Total vertical ground reaction force, heel plus toe (N): the measured
    /// force plate's output, fitted in Chapter IV.
    pub fn total_vertical_n(&self) -> f64 {
        self.heel.vertical_n + self.toe.vertical_n
    }

    /// Total horizontal force, heel plus toe (N).
    pub fn total_horizontal_n(&self) -> f64 {
        self.heel.horizontal_n + self.toe.horizontal_n
    }
}

/// A ground contact law: heel and toe kinematics in, ground forces out, with
/// optional internal continuous states (e.g. the filtered penetration rates
/// of thesis (4.7)) that a simulation integrates alongside the leg.
///
/// The `contact` crate's Chapter IV models implement it; the hip robot's
/// simulation (`hiprobot-dynamics`) takes any implementation, so neither
/// crate depends on the other.
pub trait GroundContact {
    /// Number of internal continuous states (0 for a memoryless law).
    fn state_dim(&self) -> usize {
        0
    }

    /// Initial internal states for the initial foot kinematics (default:
    /// zeros).
    fn initial_state(&self, foot: &FootKinematics, state: &mut [f64]) {
        let _ = foot;
        state.fill(0.0);
    }

    /// Ground forces at time `t` (s); writes the internal state derivatives
    /// into `state_dot` (both slices of length [`GroundContact::state_dim`]).
    fn forces(
        &self,
        t: f64,
        foot: &FootKinematics,
        state: &[f64],
        state_dot: &mut [f64],
    ) -> FootForces;
}

impl<T: GroundContact + ?Sized> GroundContact for &T {
    fn state_dim(&self) -> usize {
        (**self).state_dim()
    }
    fn initial_state(&self, foot: &FootKinematics, state: &mut [f64]) {
        (**self).initial_state(foot, state);
    }
    fn forces(
        &self,
        t: f64,
        foot: &FootKinematics,
        state: &[f64],
        state_dot: &mut [f64],
    ) -> FootForces {
        (**self).forces(t, foot, state, state_dot)
    }
}
