//! The hip robot as a [`Plant`] of the generic robust law.

use hiprobot_dynamics::RobotModel;
use hiprobot_dynamics::kinematics::LegTrig;
use nalgebra::{DMatrix, Vector4};

use crate::plant::Plant;

impl Plant for RobotModel {
    fn dof(&self) -> usize {
        4
    }

    fn param_count(&self) -> usize {
        12
    }

    fn parameters(&self) -> &[f64] {
        &self.theta().0
    }

    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>) {
        let t = self.terms(&Vector4::from_column_slice(q), &Vector4::zeros());
        m.copy_from(&t.mass);
    }

    fn coriolis_matrix(&self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        let t = self.terms(&Vector4::from_column_slice(q), &Vector4::from_column_slice(qd));
        c.copy_from(&t.coriolis);
    }

    fn gravity(&self, q: &[f64], g: &mut [f64]) {
        let t = self.terms(&Vector4::from_column_slice(q), &Vector4::zeros());
        g.copy_from_slice(t.gravity.as_slice());
    }

    fn losses(&self, qd: &[f64], r: &mut [f64]) {
        r.copy_from_slice(self.loss(&Vector4::from_column_slice(qd)).as_slice());
    }

    fn regressor(&self, q: &[f64], qd: &[f64], v: &[f64], a: &[f64], y: &mut DMatrix<f64>) {
        let reg = RobotModel::regressor(
            self,
            &Vector4::from_column_slice(q),
            &Vector4::from_column_slice(qd),
            &Vector4::from_column_slice(v),
            &Vector4::from_column_slice(a),
        );
        y.copy_from(&reg);
    }
}

/// The hip robot at one sensed posture: [`Plant`] of `model` whose
/// regressor reuses the sines and cosines the plant already computed for
/// that `q` ([`hiprobot_dynamics::simulate::ControlInput::trig`]), the same
/// bits as [`RobotModel`]'s own regressor at that `q` without its
/// trigonometric calls. Only for the `q` the trig terms were computed from.
#[derive(Debug, Clone, Copy)]
pub(super) struct AtPosture<'a> {
    pub(super) model: &'a RobotModel,
    pub(super) trig: &'a LegTrig,
}

impl Plant for AtPosture<'_> {
    fn dof(&self) -> usize {
        4
    }

    fn param_count(&self) -> usize {
        12
    }

    fn parameters(&self) -> &[f64] {
        self.model.parameters()
    }

    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>) {
        self.model.mass_matrix(q, m);
    }

    fn coriolis_matrix(&self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        self.model.coriolis_matrix(q, qd, c);
    }

    fn gravity(&self, q: &[f64], g: &mut [f64]) {
        self.model.gravity(q, g);
    }

    fn losses(&self, qd: &[f64], r: &mut [f64]) {
        self.model.losses(qd, r);
    }

    fn regressor(&self, _q: &[f64], qd: &[f64], v: &[f64], a: &[f64], y: &mut DMatrix<f64>) {
        let reg = self.model.regressor_from_trig(
            self.trig,
            &Vector4::from_column_slice(qd),
            &Vector4::from_column_slice(v),
            &Vector4::from_column_slice(a),
        );
        y.copy_from(&reg);
    }
}
