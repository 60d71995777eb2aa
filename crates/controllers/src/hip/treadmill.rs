//! The novel treadmill contact model as the robot's ground contact.

use contact::model::{FilterState, NovelModel, PointKinematics as ContactPointKinematics};
use hiprobot_dynamics::ground::{ContactForce, FootForces, GroundContact};
use hiprobot_dynamics::kinematics::FootKinematics;

/// The novel contact model (4.4)-(4.7) as the robot's ground: two internal
/// states, the filtered penetration rates of heel and toe (4.7).
///
/// An optional **heel leveling offset** (Thesis §4.4, the remedy for a
/// non-level marker set) lowers the heel contact point by a constant height:
/// the model sees the heel at `z_heel - offset`. On a marker set whose heel
/// marker sits above the toe marker in foot-flat stance (bundled CSU trial:
/// ~3 cm) one threshold for both points cannot load the heel; the Chapter IV
/// fit with the leveled heel can, and the plant must then use the same
/// leveled heel height, or the fitted parameters would describe another
/// foot. The shift is constant in world height, exactly the transformation
/// applied to the fitted data, so heel velocities are unchanged.
#[derive(Debug, Clone, Copy)]
pub struct TreadmillContact {
    model: NovelModel,
    heel_offset_m: f64,
}

impl TreadmillContact {
    /// Wraps a validated model. Heights are the robot's world `z` (same datum
    /// as `q1`), the frame the Chapter IV fit uses. No heel leveling.
    pub fn new(model: NovelModel) -> Self {
        Self { model, heel_offset_m: 0.0 }
    }

    /// The same contact with the heel contact point lowered by
    /// `heel_offset_m` (Thesis §4.4 leveling; see the type's docs). A negative
    /// offset raises it.
    ///
    /// # Errors
    /// [`crate::ControlError::InvalidParameter`] if the offset is not finite.
    pub fn with_heel_offset(self, heel_offset_m: f64) -> Result<Self, crate::ControlError> {
        if !heel_offset_m.is_finite() {
            return Err(crate::ControlError::InvalidParameter {
                parameter: "heel_offset_m".into(),
                value: heel_offset_m,
                reason: "must be finite",
            });
        }
        Ok(Self { heel_offset_m, ..self })
    }

    /// The wrapped model.
    pub fn model(&self) -> &NovelModel {
        &self.model
    }

    /// The heel leveling offset (m): the model sees the heel this much lower.
    pub fn heel_offset_m(&self) -> f64 {
        self.heel_offset_m
    }

    fn points(&self, foot: &FootKinematics) -> (ContactPointKinematics, ContactPointKinematics) {
        let conv =
            |p: &hiprobot_dynamics::kinematics::PointKinematics, dz: f64| ContactPointKinematics {
                height_m: p.z_m - dz,
                vertical_velocity_m_per_s: p.vz_m_s,
                horizontal_velocity_m_per_s: p.vx_m_s,
            };
        (conv(&foot.heel, self.heel_offset_m), conv(&foot.toe, 0.0))
    }
}

impl GroundContact for TreadmillContact {
    fn state_dim(&self) -> usize {
        2
    }

    /// Steady state of the filters for the initial velocities.
    fn initial_state(&self, foot: &FootKinematics, state: &mut [f64]) {
        let (h, t) = self.points(foot);
        let s = NovelModel::steady_state(&h, &t);
        state[0] = s.heel_m_per_s;
        state[1] = s.toe_m_per_s;
    }

    fn forces(
        &self,
        _t: f64,
        foot: &FootKinematics,
        state: &[f64],
        state_dot: &mut [f64],
    ) -> FootForces {
        let (h, t) = self.points(foot);
        let s = FilterState { heel_m_per_s: state[0], toe_m_per_s: state[1] };
        let f = self.model.forces(&s, &h, &t);
        let d = self.model.state_derivative(&s, &h, &t);
        state_dot[0] = d.heel_m_per_s;
        state_dot[1] = d.toe_m_per_s;
        FootForces {
            heel: ContactForce { horizontal_n: f.heel.horizontal_n, vertical_n: f.heel.vertical_n },
            toe: ContactForce { horizontal_n: f.toe.horizontal_n, vertical_n: f.toe.vertical_n },
        }
    }
}
