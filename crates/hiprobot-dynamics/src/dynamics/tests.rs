//! Tests of `dynamics`.
use super::*;

/// A small deterministic generator (SplitMix64) for random arguments.
pub(crate) struct SplitMix(u64);
impl SplitMix {
    pub(crate) fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
    pub(crate) fn vec4(&mut self, lo: f64, hi: f64) -> Vector4<f64> {
        Vector4::new(
            self.uniform(lo, hi),
            self.uniform(lo, hi),
            self.uniform(lo, hi),
            self.uniform(lo, hi),
        )
    }
}

fn model() -> RobotModel {
    match RobotModel::new(HipRobotParams::table_x_example(), SlideFriction::smoothed_default()) {
        Ok(m) => m,
        Err(e) => panic!("example model invalid: {e}"),
    }
}

/// Independent reference: M from the link Jacobians J_i^T m_i J_i +
/// I_i J_w^T J_w, computed numerically from the CG positions (central
/// differences), not from Theta.
fn mass_matrix_from_links(p: &HipRobotParams, q: &Vector4<f64>) -> Matrix4<f64> {
    let cg = |q: &Vector4<f64>| -> [[f64; 2]; 4] {
        let (l2, l3) = (p.lengths.thigh_m, p.lengths.shank_m);
        let (t2, t3, t4) = (q[1], q[1] + q[2], q[1] + q[2] + q[3]);
        let k = [l2 * t2.cos(), q[0] + l2 * t2.sin()];
        let a = [k[0] + l3 * t3.cos(), k[1] + l3 * t3.sin()];
        [
            [0.0, q[0]],
            [p.thigh_cg_m * t2.cos(), q[0] + p.thigh_cg_m * t2.sin()],
            [k[0] + p.shank_cg_m * t3.cos(), k[1] + p.shank_cg_m * t3.sin()],
            [a[0] + p.foot_cg_m * t4.cos(), a[1] + p.foot_cg_m * t4.sin()],
        ]
    };
    let masses = [p.slide_mass_kg, p.thigh_mass_kg, p.shank_mass_kg, p.foot_mass_kg];
    let inertias = [0.0, p.thigh_inertia_kg_m2, p.shank_inertia_kg_m2, p.foot_inertia_kg_m2];
    // Angular-velocity Jacobians of the absolute link angles.
    let jw =
        [[0.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0], [0.0, 1.0, 1.0, 1.0]];
    let h = 1e-6;
    let mut jac = [[[0.0; 4]; 2]; 4];
    for k in 0..4 {
        let mut qp = *q;
        let mut qm = *q;
        qp[k] += h;
        qm[k] -= h;
        let (cp, cm) = (cg(&qp), cg(&qm));
        for i in 0..4 {
            for d in 0..2 {
                jac[i][d][k] = (cp[i][d] - cm[i][d]) / (2.0 * h);
            }
        }
    }
    let mut m = Matrix4::zeros();
    for i in 0..4 {
        for r in 0..4 {
            for c in 0..4 {
                m[(r, c)] += masses[i]
                    * (jac[i][0][r] * jac[i][0][c] + jac[i][1][r] * jac[i][1][c])
                    + inertias[i] * jw[i][r] * jw[i][c];
            }
        }
    }
    m
}

#[test]
fn mass_matrix_matches_independent_link_sum() {
    // FD Jacobians have ~1e-10 error; M entries are O(0.1..50) kg.
    let m = model();
    let mut rng = SplitMix(11);
    for _ in 0..50 {
        let q = rng.vec4(-3.0, 3.0);
        let a = mass_matrix(m.theta(), &q);
        let b = mass_matrix_from_links(m.params(), &q);
        approx::assert_relative_eq!(a, b, epsilon = 1e-7);
    }
}

#[test]
fn mass_matrix_is_spd_on_a_grid() {
    let m = model();
    let mut count = 0;
    for i in 0..9 {
        for j in 0..9 {
            for k in 0..9 {
                let q = Vector4::new(
                    0.5,
                    -3.1 + 0.775 * f64::from(i),
                    -3.1 + 0.775 * f64::from(j),
                    -3.1 + 0.775 * f64::from(k),
                );
                let mm = mass_matrix(m.theta(), &q);
                approx::assert_relative_eq!(mm, mm.transpose(), epsilon = 0.0);
                let eig = mm.symmetric_eigenvalues();
                assert!(eig.min() > 1e-4, "M not PD at {q:?}: {eig:?}");
                assert!(Cholesky4::new(&mm).is_ok());
                count += 1;
            }
        }
    }
    assert_eq!(count, 729);
}

#[test]
fn cholesky_solves_and_rejects_indefinite() {
    let m = model();
    let mut rng = SplitMix(5);
    for _ in 0..20 {
        let q = rng.vec4(-3.0, 3.0);
        let mm = mass_matrix(m.theta(), &q);
        let b = rng.vec4(-10.0, 10.0);
        let chol = Cholesky4::new(&mm).ok();
        let x = chol.map(|c| c.solve(&b));
        let x = x.unwrap_or_else(Vector4::zeros);
        approx::assert_relative_eq!(mm * x, b, epsilon = 1e-10, max_relative = 1e-12);
        let l = chol.map(|c| c.l()).unwrap_or_else(Matrix4::zeros);
        approx::assert_relative_eq!(l * l.transpose(), mm, epsilon = 1e-12);
    }
    let mut bad = Matrix4::identity();
    bad[(2, 2)] = -1.0;
    assert!(matches!(Cholesky4::new(&bad), Err((2, v)) if v < 0.0));
}

#[test]
fn coriolis_matches_christoffel_symbols_of_finite_difference_m() {
    // C_kj = sum_i Gamma_kji q_i', Gamma from central differences of M.
    let m = model();
    let mut rng = SplitMix(21);
    let h = 1e-6;
    for _ in 0..30 {
        let q = rng.vec4(-3.0, 3.0);
        let qd = rng.vec4(-5.0, 5.0);
        let mut dm = [Matrix4::zeros(); 4];
        for (i, d) in dm.iter_mut().enumerate() {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            *d = (mass_matrix(m.theta(), &qp) - mass_matrix(m.theta(), &qm)) / (2.0 * h);
        }
        let mut c_ref = Matrix4::zeros();
        for k in 0..4 {
            for j in 0..4 {
                for i in 0..4 {
                    c_ref[(k, j)] += 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * qd[i];
                }
            }
        }
        let c = coriolis_matrix(m.theta(), &q, &qd);
        approx::assert_relative_eq!(c, c_ref, epsilon = 1e-7);
    }
}

#[test]
fn m_dot_minus_two_c_is_skew_symmetric() {
    // M' = dM/dq . q' by central differences along q'; N = M' - 2C must
    // satisfy N + N^T = 0. The printed C(1,3) would give |N + N^T| ~ Th8.
    let m = model();
    let mut rng = SplitMix(3);
    let h = 1e-6;
    for _ in 0..50 {
        let q = rng.vec4(-3.0, 3.0);
        let qd = rng.vec4(-5.0, 5.0);
        let mdot = (mass_matrix(m.theta(), &(q + qd * h)) - mass_matrix(m.theta(), &(q - qd * h)))
            / (2.0 * h);
        let n = mdot - 2.0 * coriolis_matrix(m.theta(), &q, &qd);
        approx::assert_relative_eq!(n + n.transpose(), Matrix4::zeros(), epsilon = 1e-7);
    }
}

#[test]
fn gravity_is_gradient_of_potential() {
    let m = model();
    let mut rng = SplitMix(8);
    let h = 1e-6;
    for _ in 0..30 {
        let q = rng.vec4(-3.0, 3.0);
        let g = gravity_vector(m.theta(), m.gravity_z_m_per_s2(), &q);
        for k in 0..4 {
            let mut qp = q;
            let mut qm = q;
            qp[k] += h;
            qm[k] -= h;
            let d = (potential_energy(m.theta(), m.gravity_z_m_per_s2(), &qp)
                - potential_energy(m.theta(), m.gravity_z_m_per_s2(), &qm))
                / (2.0 * h);
            approx::assert_relative_eq!(g[k], d, epsilon = 1e-6);
        }
    }
}

#[test]
fn regressor_identity_at_random_arguments() {
    let mut rng = SplitMix(42);
    for friction in [
        SlideFriction::Sign,
        SlideFriction::smoothed_default(),
        SlideFriction::Karnopp { stick_velocity_m_per_s: 1e-3 },
    ] {
        let m = match RobotModel::new(HipRobotParams::table_x_example(), friction) {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        };
        for _ in 0..200 {
            let q = rng.vec4(-3.2, 3.2);
            let qd = rng.vec4(-6.0, 6.0);
            let v = rng.vec4(-6.0, 6.0);
            let a = rng.vec4(-50.0, 50.0);
            let y = m.regressor(&q, &qd, &v, &a);
            let lhs = y * m.theta().to_vector();
            let t = m.terms(&q, &qd);
            let rhs = t.mass * a + t.coriolis * v + t.gravity + m.loss(&qd);
            approx::assert_relative_eq!(lhs, rhs, epsilon = 1e-10, max_relative = 1e-12);
        }
    }
}

#[test]
fn released_at_rest_falls_with_g_and_no_joint_acceleration() {
    // A free (in z) chain at rest under uniform gravity: q'' = (g_z, 0, 0, 0)
    // exactly, since M e1 g_z = -G column by column (module doc).
    let m = match RobotModel::new(
        HipRobotParams::table_x_example().conservative(true),
        SlideFriction::smoothed_default(),
    ) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let mut rng = SplitMix(9);
    for _ in 0..20 {
        let q = rng.vec4(-3.0, 3.0);
        let acc = m.forward_dynamics(&q, &Vector4::zeros(), &Vector4::zeros());
        let qdd = acc.map(|a| a.qdd).unwrap_or_else(|_| Vector4::repeat(f64::NAN));
        approx::assert_relative_eq!(qdd, Vector4::new(-9.81, 0.0, 0.0, 0.0), epsilon = 1e-11);
    }
}

#[test]
fn forward_and_inverse_dynamics_round_trip() {
    let mut rng = SplitMix(77);
    for friction in
        [SlideFriction::smoothed_default(), SlideFriction::Karnopp { stick_velocity_m_per_s: 1e-3 }]
    {
        let m = match RobotModel::new(HipRobotParams::table_x_example(), friction) {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        };
        for _ in 0..50 {
            let q = rng.vec4(-3.0, 3.0);
            // Keep q1' outside the Karnopp band (the stick branch is not
            // invertible pointwise; tested below).
            let mut qd = rng.vec4(-3.0, 3.0);
            qd[0] = 0.1 + qd[0].abs();
            let qdd = rng.vec4(-20.0, 20.0);
            let ext = rng.vec4(-100.0, 100.0);
            let u = m.inverse_dynamics(&q, &qd, &qdd, &ext);
            let acc = m.forward_dynamics(&q, &qd, &(u + ext));
            let back = acc.map(|a| a.qdd).unwrap_or_else(|_| Vector4::repeat(f64::NAN));
            approx::assert_relative_eq!(back, qdd, epsilon = 1e-9, max_relative = 1e-10);
        }
    }
}

#[test]
fn karnopp_sticks_under_small_load_and_slips_under_large() {
    // Gravity off, everything at rest, a push u1 on the slide: below the
    // friction limit the slide sticks with R(1) = u1 (q1'' = 0); above it
    // it slips with q1'' = (M^-1)_11 (u1 - f sign(u1)), M^-1 from
    // nalgebra's general inverse (an independent computation).
    let m = match RobotModel::new(
        HipRobotParams::table_x_example().conservative(false),
        SlideFriction::Karnopp { stick_velocity_m_per_s: 1e-3 },
    ) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let mut p = *m.params();
    p.slide_friction_n = 83.33;
    let m = match RobotModel::new(p, m.friction()) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let q = Vector4::new(0.9, -1.5, 0.1, 1.6);
    let zero = Vector4::zeros();
    let minv = mass_matrix(m.theta(), &q).try_inverse().unwrap_or_else(Matrix4::zeros);
    let u = Vector4::new(-50.0, 0.0, 0.0, 0.0);
    let acc = m.forward_dynamics(&q, &zero, &u).ok();
    let (qdd1, stuck, force) =
        acc.map_or((f64::NAN, false, f64::NAN), |a| (a.qdd[0], a.stuck, a.slide_friction_n));
    assert!(qdd1.abs() < 1e-12 && stuck, "{qdd1} {stuck}");
    approx::assert_relative_eq!(force, -50.0, max_relative = 1e-12);
    let u = Vector4::new(-200.0, 0.0, 0.0, 0.0);
    let acc = m.forward_dynamics(&q, &zero, &u).ok();
    let (qdd1, stuck, force) =
        acc.map_or((f64::NAN, true, f64::NAN), |a| (a.qdd[0], a.stuck, a.slide_friction_n));
    assert!(!stuck);
    approx::assert_relative_eq!(force, -83.33, max_relative = 1e-12);
    approx::assert_relative_eq!(qdd1, minv[(0, 0)] * (-200.0 + 83.33), max_relative = 1e-10);
}

#[test]
fn friction_validation() {
    assert!(matches!(
        SlideFriction::Tanh { velocity_scale_m_per_s: 0.0 }.validate(),
        Err(DynamicsError::InvalidParameter { parameter: "velocity_scale_m_per_s", .. })
    ));
    assert!(matches!(
        RobotModel::new(
            HipRobotParams::table_x_example(),
            SlideFriction::Karnopp { stick_velocity_m_per_s: f64::NAN }
        ),
        Err(DynamicsError::InvalidParameter { parameter: "stick_velocity_m_per_s", .. })
    ));
    approx::assert_relative_eq!(sign(0.0), 0.0);
    approx::assert_relative_eq!(sign(-2.0), -1.0);
}
