//! The hip robot as a [`Plant`] of the generic robust law.

use hiprobot_dynamics::RobotModel;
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
