//! The novel contact model as a leg's ground: [`TreadmillContact`]
//! implements `leg-geometry`'s [`GroundContact`] directly, so a leg
//! simulation (the hip robot of Chapter V) takes it without an adapter.

use leg_geometry::{FootForces, FootKinematics, GroundContact, PointKinematics};

use crate::ContactError;
use crate::model::{FilterState, NovelModel};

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
    /// [`ContactError::InvalidParameter`] if the offset is not finite.
    pub fn with_heel_offset(self, heel_offset_m: f64) -> Result<Self, ContactError> {
        if !heel_offset_m.is_finite() {
            return Err(ContactError::InvalidParameter {
                parameter: "heel_offset_m",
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

    /// The heel and toe as the model sees them: the heel lowered by the
    /// leveling offset.
    fn points(&self, foot: &FootKinematics) -> (PointKinematics, PointKinematics) {
        let heel = PointKinematics { z_m: foot.heel.z_m - self.heel_offset_m, ..foot.heel };
        (heel, foot.toe)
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
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::DerivativeFilter;
    use crate::model::{BeltFriction, NovelParams};

    #[test]
    fn heel_offset_is_a_constant_shift_of_the_heel_height_only() {
        // The leveled contact at heel height z must give exactly the forces
        // and filter derivatives of the plain contact at z - offset, with the
        // toe untouched; a non-finite offset is a typed error.
        let params = NovelParams { threshold_m: 0.05, ..NovelParams::table_ix_ab01_003() };
        let model = NovelModel::new(
            params,
            BeltFriction::thesis(-1.0).unwrap(),
            DerivativeFilter::thesis(),
        )
        .unwrap();
        let plain = TreadmillContact::new(model);
        let offset = 0.0324;
        let leveled = plain.with_heel_offset(offset).unwrap();
        assert!((leveled.heel_offset_m() - offset).abs() < 1e-15);
        let point = |z: f64, vz: f64, vx: f64| PointKinematics {
            x_m: 0.1,
            z_m: z,
            vx_m_per_s: vx,
            vz_m_per_s: vz,
        };
        let state = [0.03, -0.02];
        for (zh, zt) in [(0.07, 0.045), (0.081, 0.06), (0.06, 0.049)] {
            let foot = FootKinematics { heel: point(zh, -0.2, -0.9), toe: point(zt, 0.1, -0.95) };
            let shifted = FootKinematics { heel: point(zh - offset, -0.2, -0.9), ..foot };
            let (mut d1, mut d2) = ([0.0; 2], [0.0; 2]);
            let a = leveled.forces(0.0, &foot, &state, &mut d1);
            let b = plain.forces(0.0, &shifted, &state, &mut d2);
            assert_eq!(a.heel, b.heel, "heel at {zh}");
            assert_eq!(a.toe, b.toe, "toe at {zt}");
            // Same arithmetic on the same numbers: equal to rounding (1e-12 m/s²).
            assert!(d1.iter().zip(&d2).all(|(a, b)| (a - b).abs() < 1e-12), "{d1:?} vs {d2:?}");
        }
        // The offset must matter: at zh = 0.07 the plain heel is above the
        // 0.05 m threshold (no force), the leveled one (0.0376 m) 12 mm below
        // it: 6752 N/m * 0.0124 m = 84 N.
        let foot = FootKinematics { heel: point(0.07, 0.0, 0.0), toe: point(0.1, 0.0, 0.0) };
        let mut d = [0.0; 2];
        assert!(plain.forces(0.0, &foot, &[0.0; 2], &mut d).heel.vertical_n.abs() < 1e-12);
        assert!(leveled.forces(0.0, &foot, &[0.0; 2], &mut d).heel.vertical_n > 50.0);
        assert!(matches!(
            plain.with_heel_offset(f64::NAN),
            Err(ContactError::InvalidParameter { parameter: "heel_offset_m", .. })
        ));
    }
}
