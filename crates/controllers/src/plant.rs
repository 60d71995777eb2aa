//! The plant interface the controllers are generic over.
//!
//! A controller of this crate needs only what robotics textbooks call the
//! *linearity-in-parameters* form of the rigid-body equations (Thesis eq.
//! (5.3)-(5.4)):
//!
//! ```text
//! M(q) q'' + C(q, q') q' + G(q) + R(q') + Te = u
//! Y(q, q', v, a) Θ = M(q) a + C(q, q') v + G(q) + R(q')
//! ```
//!
//! [`Plant`] exposes exactly these pieces. `Te` (the external generalized
//! force, on the left-hand side as printed in (5.3)) is not part of the trait:
//! it comes from the environment (contact model) in the closed-loop
//! simulation.
//!
//! Any robot model can be driven by the controllers by implementing [`Plant`]:
//! the hip robot of Chapter V (through `hiprobot-dynamics`) and the
//! [`TwoLinkArm`](crate::toy::TwoLinkArm) used in this crate's tests.

use nalgebra::DMatrix;

use crate::error::ControlError;

/// A rigid-body plant in linearity-in-parameters form (Thesis eq. (5.3)-(5.4)).
///
/// Implementations write into caller-owned buffers so that a control loop
/// does not allocate. All matrices are `dof x dof` except the regressor,
/// which is `dof x param_count`.
pub trait Plant {
    /// Number of generalized coordinates `n`.
    fn dof(&self) -> usize;
    /// Number of dynamic parameters (length of Θ).
    fn param_count(&self) -> usize;
    /// The plant's own parameter vector Θ (SI units, per the plant's docs).
    fn parameters(&self) -> &[f64];
    /// Inertia matrix `M(q)` (symmetric positive definite).
    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>);
    /// Coriolis/centripetal matrix `C(q, q')`, with `M' - 2C` skew-symmetric.
    fn coriolis_matrix(&self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>);
    /// Gravity vector `G(q)`.
    fn gravity(&self, q: &[f64], g: &mut [f64]);
    /// Friction and damping vector `R(q')`.
    fn losses(&self, qd: &[f64], r: &mut [f64]);
    /// Regressor `Y(q, q', v, a)` with `Y Θ = M(q) a + C(q, q') v + G(q) + R(q')`
    /// (Thesis eq. (5.4), (5.7)).
    fn regressor(&self, q: &[f64], qd: &[f64], v: &[f64], a: &[f64], y: &mut DMatrix<f64>);
}

/// Work buffers for [`forward_dynamics`]; one per simulation thread.
#[derive(Debug, Clone)]
pub struct DynamicsWork {
    m: DMatrix<f64>,
    c: DMatrix<f64>,
    g: Vec<f64>,
    r: Vec<f64>,
}

impl DynamicsWork {
    /// Buffers for a plant of `dof` coordinates.
    pub fn new(dof: usize) -> Self {
        Self {
            m: DMatrix::zeros(dof, dof),
            c: DMatrix::zeros(dof, dof),
            g: vec![0.0; dof],
            r: vec![0.0; dof],
        }
    }
}

/// Forward dynamics of (5.3): `q'' = M^-1 (u - Te - C q' - G - R)`, solved
/// by an in-place Cholesky factorization (no inverse is formed).
///
/// `tau` is the net applied generalized force `u - Te`.
///
/// Generic over any [`Plant`] of `n` coordinates: the fixed-gain loop of
/// [`crate::sim`] and the two-link arm of [`crate::toy`] use it. The hip
/// robot's closed loop ([`crate::hip`]) integrates the robot's own
/// [`hiprobot_dynamics::dynamics::forward_dynamics`] instead, because that
/// one also has the stick branch of the Karnopp slide friction, a force set
/// by the other forces that no `R(q')` of the [`Plant`] trait can express.
///
/// # Errors
/// [`ControlError::SingularMassMatrix`] when `M(q)` is not positive definite.
pub fn forward_dynamics<P: Plant + ?Sized>(
    plant: &P,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
    work: &mut DynamicsWork,
) -> Result<(), ControlError> {
    let n = plant.dof();
    plant.mass_matrix(q, &mut work.m);
    plant.coriolis_matrix(q, qd, &mut work.c);
    plant.gravity(q, &mut work.g);
    plant.losses(qd, &mut work.r);
    for i in 0..n {
        let mut cqd = 0.0;
        for j in 0..n {
            cqd += work.c[(i, j)] * qd[j];
        }
        qdd[i] = tau[i] - cqd - work.g[i] - work.r[i];
    }
    cholesky_solve_in_place(&mut work.m, qdd)
}

/// Solves `A x = b` for symmetric positive definite `A`, overwriting `A` with
/// its Cholesky factor (lower triangle) and `b` with `x`.
///
/// # Errors
/// [`ControlError::SingularMassMatrix`] when a pivot is not positive.
pub(crate) fn cholesky_solve_in_place(
    a: &mut DMatrix<f64>,
    b: &mut [f64],
) -> Result<(), ControlError> {
    let n = b.len();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(ControlError::SingularMassMatrix { pivot: j, value: d });
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    // Forward substitution L y = b.
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[(i, k)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    // Back substitution L^T x = y.
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= a[(k, i)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    Ok(())
}

/// Kinetic energy `1/2 q'^T M(q) q'` (J).
pub fn kinetic_energy<P: Plant + ?Sized>(
    plant: &P,
    q: &[f64],
    qd: &[f64],
    m: &mut DMatrix<f64>,
) -> f64 {
    plant.mass_matrix(q, m);
    let n = plant.dof();
    let mut e = 0.0;
    for i in 0..n {
        for j in 0..n {
            e += qd[i] * m[(i, j)] * qd[j];
        }
    }
    0.5 * e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_known_system() {
        // A = [[4, 2], [2, 3]], x = [1, -2] -> b = [0, -4].
        let mut a = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
        let mut b = [0.0, -4.0];
        cholesky_solve_in_place(&mut a, &mut b).unwrap();
        approx::assert_abs_diff_eq!(b[0], 1.0, epsilon = 1e-14);
        approx::assert_abs_diff_eq!(b[1], -2.0, epsilon = 1e-14);
    }

    #[test]
    fn cholesky_rejects_an_indefinite_matrix() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let mut b = [1.0, 1.0];
        let res = cholesky_solve_in_place(&mut a, &mut b);
        assert!(matches!(res, Err(ControlError::SingularMassMatrix { pivot: 1, .. })));
    }
}
