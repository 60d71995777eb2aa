//! Thesis Appendix I **as printed** (transcribed entry by entry from the
//! text), kept only to compare with the derived model of [`crate::dynamics`].
//! Do not simulate with these: M(3,3) double-counts inertia and C(1,3) breaks
//! the skew symmetry of `M' - 2C`.
//!
//! [`differing_entries`] lists which printed entries differ from the
//! derivation at a state; the tests pin that list to exactly
//! M(3,3), C(1,3) and C(2,4) (one-based, as in the thesis).

use nalgebra::{Matrix4, Vector4};

use crate::dynamics::{coriolis_matrix, mass_matrix};
use crate::{HipRobotParams, Theta};

/// Printed M (Appendix I), including M(3,3) with its extra
/// `m4 l3^2 + I3z + I4z`.
pub fn printed_mass_matrix(params: &HipRobotParams, q: &Vector4<f64>) -> Matrix4<f64> {
    let th = params.theta();
    let t = |k: usize| th.get(k);
    let (q2, q3, q4) = (q[1], q[2], q[3]);
    let c2 = q2.cos();
    let c23 = (q2 + q3).cos();
    let c234 = (q2 + q3 + q4).cos();
    let (c3, c4, c34) = (q3.cos(), q4.cos(), (q3 + q4).cos());
    let m12 = t(2) * c2 + t(3) * c234 + t(4) * c23;
    let m13 = t(3) * c234 + t(4) * c23;
    let m14 = t(3) * c234;
    let m22 = t(5) + 2.0 * t(6) * c34 + 2.0 * t(7) * c3 + 2.0 * t(8) * c4;
    let m23 = t(9) + t(7) * c3 + 2.0 * t(8) * c4 + t(6) * c34;
    let m24 = t(10) + t(6) * c34 + t(8) * c4;
    let m33 = t(9)
        + 2.0 * t(8) * c4
        + params.foot_mass_kg * params.lengths.shank_m * params.lengths.shank_m
        + params.shank_inertia_kg_m2
        + params.foot_inertia_kg_m2;
    let m34 = t(10) + t(8) * c4;
    let m44 = t(10);
    Matrix4::new(t(1), m12, m13, m14, m12, m22, m23, m24, m13, m23, m33, m34, m14, m24, m34, m44)
}

/// Printed C (Appendix I). C(2,4) holds the two terms the text shows (its
/// line ends in a stray `M` where, by the pattern of C(1,4) and C(3,4), a
/// `q4'` term was lost).
pub fn printed_coriolis_matrix(theta: &Theta, q: &Vector4<f64>, qd: &Vector4<f64>) -> Matrix4<f64> {
    let t = |k: usize| theta.get(k);
    let (q2, q3, q4) = (q[1], q[2], q[3]);
    let (d2, d3, d4) = (qd[1], qd[2], qd[3]);
    let s2 = q2.sin();
    let s23 = (q2 + q3).sin();
    let s234 = (q2 + q3 + q4).sin();
    let (s3, s4, s34) = (q3.sin(), q4.sin(), (q3 + q4).sin());
    let mut c = Matrix4::zeros();
    c[(0, 1)] = -d3 * (t(3) * s234 + t(4) * s23)
        - d2 * (t(2) * s2 + t(3) * s234 + t(4) * s23)
        - t(3) * d4 * s234;
    c[(0, 2)] = -d2 * (t(3) * s234 + t(4) * s23)
        - d3 * (t(3) * s234 + t(4) * s23)
        - t(3) * d4 * s234
        - d4 * (t(6) * s34 + t(8) * s4);
    c[(0, 3)] = -t(3) * d2 * s234 - t(3) * d3 * s234 - t(3) * d4 * s234;
    c[(1, 1)] = -d3 * (t(6) * s34 + t(7) * s3) - d4 * (t(6) * s34 + t(8) * s4);
    c[(1, 2)] = -d2 * (t(6) * s34 + t(7) * s3)
        - d3 * (t(6) * s34 + t(7) * s3)
        - d4 * (t(6) * s34 + t(8) * s4);
    c[(1, 3)] = -d2 * (t(6) * s34 + t(8) * s4) - d3 * (t(6) * s34 + t(8) * s4);
    c[(2, 1)] = d2 * (t(6) * s34 + t(7) * s3) - t(8) * d4 * s4;
    c[(2, 2)] = -t(8) * d4 * s4;
    c[(2, 3)] = -t(8) * d2 * s4 - t(8) * d3 * s4 - t(8) * d4 * s4;
    c[(3, 1)] = d2 * (t(6) * s34 + t(8) * s4) + t(8) * d3 * s4;
    c[(3, 2)] = t(8) * d2 * s4 + t(8) * d3 * s4;
    c
}

/// Which matrix an entry belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Matrix {
    /// The inertia matrix M.
    Inertia,
    /// The Coriolis matrix C.
    Coriolis,
}

/// One-based `(matrix, row, column)` of every printed entry that differs
/// from the derived one by more than `tolerance` at `(q, q')`.
pub fn differing_entries(
    params: &HipRobotParams,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    tolerance: f64,
) -> Vec<(Matrix, usize, usize)> {
    let theta = params.theta();
    let mut out = Vec::new();
    let pm = printed_mass_matrix(params, q);
    let dm = mass_matrix(&theta, q);
    let pc = printed_coriolis_matrix(&theta, q, qd);
    let dc = coriolis_matrix(&theta, q, qd);
    for r in 0..4 {
        for c in 0..4 {
            if (pm[(r, c)] - dm[(r, c)]).abs() > tolerance {
                out.push((Matrix::Inertia, r + 1, c + 1));
            }
            if (pc[(r, c)] - dc[(r, c)]).abs() > tolerance {
                out.push((Matrix::Coriolis, r + 1, c + 1));
            }
        }
    }
    out.sort_unstable();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exactly_m33_c13_c24_differ_from_the_derivation() {
        let p = HipRobotParams::table_x_example();
        // Generic states (no angle at a multiple of pi, all rates nonzero).
        let states = [
            (Vector4::new(0.9, -1.3, 0.4, 1.7), Vector4::new(0.1, 1.2, -2.5, 3.1)),
            (Vector4::new(0.2, 0.7, -1.1, 2.6), Vector4::new(-0.3, -0.8, 1.9, -1.4)),
        ];
        for (q, qd) in states {
            let diff = differing_entries(&p, &q, &qd, 1e-12);
            assert_eq!(
                diff,
                vec![(Matrix::Inertia, 3, 3), (Matrix::Coriolis, 1, 3), (Matrix::Coriolis, 2, 4)]
            );
        }
    }

    #[test]
    fn printed_m33_excess_is_the_double_counted_inertia() {
        let p = HipRobotParams::table_x_example();
        let q = Vector4::new(0.9, -1.3, 0.4, 1.7);
        let excess = printed_mass_matrix(&p, &q)[(2, 2)] - mass_matrix(&p.theta(), &q)[(2, 2)];
        let expected = p.foot_mass_kg * p.lengths.shank_m.powi(2)
            + p.shank_inertia_kg_m2
            + p.foot_inertia_kg_m2;
        approx::assert_relative_eq!(excess, expected, max_relative = 1e-12);
    }

    #[test]
    fn printed_c13_breaks_skew_symmetry() {
        // N = M' - 2C with the printed C: (N + N^T)(1,3) = 2 q4' (Th6 s34 + Th8 s4).
        let p = HipRobotParams::table_x_example();
        let th = p.theta();
        let q = Vector4::new(0.9, -1.3, 0.4, 1.7);
        let qd = Vector4::new(0.1, 1.2, -2.5, 3.1);
        let h = 1e-6;
        let mdot = (mass_matrix(&th, &(q + qd * h)) - mass_matrix(&th, &(q - qd * h))) / (2.0 * h);
        let mut c = coriolis_matrix(&th, &q, &qd);
        c[(0, 2)] = printed_coriolis_matrix(&th, &q, &qd)[(0, 2)];
        let n = mdot - 2.0 * c;
        let sym = n[(0, 2)] + n[(2, 0)];
        let expected = 2.0 * qd[3] * (th.get(6) * (q[2] + q[3]).sin() + th.get(8) * q[3].sin());
        approx::assert_relative_eq!(sym, expected, max_relative = 1e-6);
    }
}
