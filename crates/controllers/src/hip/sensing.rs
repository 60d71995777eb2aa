//! The robot's coordinates as the FSM's signals.

use hiprobot_dynamics::ground::FootForces;

use crate::fsm::GaitSignals;

/// How the robot's coordinates map to the FSM's signals
/// ([`GaitSignals`] conventions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HipSensing {
    /// Added to `ankle_sign * q4` to get the thesis-convention ankle angle (rad).
    pub ankle_offset_rad: f64,
    /// Sign of `q4` in the thesis-convention ankle angle.
    pub ankle_sign: f64,
    /// Knee flexion velocity = `knee_flexion_sign * q3'`.
    pub knee_flexion_sign: f64,
}

impl HipSensing {
    /// The `hiprobot-dynamics` frame (x forward, z up, absolute angles
    /// counter-clockwise): the foot is level with the shank vertical at
    /// `q4 = +90°`; knee flexion (shank swinging back) decreases `q3`, so knee
    /// flexion velocity = `-q3'`. The FSM's ankle angle is `q4 - 180°`
    /// (neutral -90°).
    ///
    /// Caution, measured on the bundled CSU stride: in foot-flat stance the
    /// shank rolls forward (`q2 + q3` from -88° to -112°) while `q4` *rises*
    /// from 82° to 104°, i.e. dorsiflexion **increases** `q4`, and this angle
    /// becomes less negative with dorsiflexion (stance -98° .. -80°,
    /// push-off to -120°). Table XI's -100° middle -> late stance rule
    /// therefore fires on push-off plantarflexion, shortly before toe off,
    /// not at a dorsiflexion of 10°. (In a dorsiflexion-negative convention,
    /// `-q4`, this stride's reference peaks at -99.8°, just short of the
    /// threshold.) The mapping is kept as data so another convention can be
    /// chosen.
    pub fn robot_frame() -> Self {
        Self { ankle_offset_rad: -std::f64::consts::PI, ankle_sign: 1.0, knee_flexion_sign: -1.0 }
    }

    /// The FSM signals for a robot state and the ground forces on it.
    pub fn signals(&self, q: &[f64], qd: &[f64], forces: &FootForces) -> GaitSignals {
        GaitSignals {
            heel_load_n: forces.heel.vertical_n,
            toe_load_n: forces.toe.vertical_n,
            ankle_angle_rad: self.ankle_offset_rad + self.ankle_sign * q[3],
            knee_flexion_velocity_rad_per_s: self.knee_flexion_sign * qd[2],
        }
    }
}
