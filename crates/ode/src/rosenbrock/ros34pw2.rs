//! ROS34PW2 (Rang & Angermann 2005): a third-order Rosenbrock W-method with
//! an embedded second-order solution.

#![allow(
    clippy::excessive_precision,
    reason = "coefficients to 17 significant digits, as published and as transformed"
)]

use super::{EmbeddedPair, Linearization, check_step};
use crate::{OdeError, OdeSystem, first_non_finite};

/// `γ`, the diagonal of the method's `Γ`.
const GAMMA: f64 = 4.358_665_215_084_590e-1;

/// `a_ij = (α Γ⁻¹)_ij`, `i > j` (Hairer–Wanner's transformed coefficients).
const A: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [2.0, 0.0, 0.0],
    [1.419_217_317_455_764_7, -2.592_322_116_729_697e-1, 0.0],
    [4.184_760_482_319_160_4, -2.851_920_173_554_959_3e-1, 2.294_280_360_279_041_8],
];

/// `c_ij = (diag(1/γ) - Γ⁻¹)_ij`, `i > j`.
const C: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [-4.588_560_720_558_083_6, 0.0, 0.0],
    [-4.184_760_482_319_160_4, 2.851_920_173_554_959_3e-1, 0.0],
    [-6.368_179_200_128_358, -6.795_620_944_466_837, 2.870_098_604_331_056],
];

/// `m = b Γ⁻¹`: the solution `y + Σ m_i u_i`. Stiffly accurate: `m` is the
/// last row of `a` followed by 1.
const M: [f64; 4] = [A[3][0], A[3][1], A[3][2], 1.0];

/// `m̂ = b̂ Γ⁻¹`: the embedded second-order solution.
const M_HAT: [f64; 4] =
    [3.907_010_534_671_192_3, 1.118_047_877_820_503_2, 5.216_502_326_114_907e-1, 0.5];

/// `α_i = Σ_j α_ij`: stage `i` is evaluated at `t + α_i h`.
const ALPHA_SUM: [f64; 4] = [0.0, 8.717_330_430_169_180_1e-1, 7.315_799_577_888_524e-1, 1.0];

/// `γ_i = Σ_j γ_ij` (diagonal included): the weight of `h f_t` in stage `i`.
const GAMMA_SUM: [f64; 4] =
    [4.358_665_215_084_590e-1, -4.358_665_215_084_590e-1, -4.133_333_762_338_865e-1, 0.0];

/// The ROS34PW2 stepper of Rang and Angermann (2005), with its work buffers
/// (no allocation per step), taking steps of a size the caller chooses.
///
/// # Method
/// In the coefficients of the paper (PETSc's `TSROSWRA34PW2`: `A` = `α`,
/// `Gamma` = `Γ` with `γ_ii = γ = 0.43586652150845900`, `b`, `bembed`), a
/// step is
///
/// ```text
/// (I - γ h J) k_i = h f(t + α_i h, y + Σ_{j<i} α_ij k_j) + γ_i h² f_t + h J Σ_{j<i} γ_ij k_j
/// y_{n+1} = y_n + Σ b_i k_i,    ŷ_{n+1} = y_n + Σ b̂_i k_i
/// ```
///
/// with `α_i = Σ_j α_ij`, `γ_i = Σ_{j<=i} γ_ij`. It is implemented in the
/// transformed variables `u_i = Σ_j γ_ij k_j` of Hairer and Wanner (§IV.7,
/// (7.25)), which need no product with `J`:
///
/// ```text
/// (I - γ h J) u_i = γ h (f(t + α_i h, y + Σ_{j<i} a_ij u_j) + γ_i h f_t) + γ Σ_{j<i} c_ij u_j
/// y_{n+1} = y_n + Σ m_i u_i
/// ```
///
/// with `(a_ij) = α Γ⁻¹`, `(c_ij) = diag(1/γ) - Γ⁻¹`, `m = b Γ⁻¹`,
/// `m̂ = b̂ Γ⁻¹` (the unit tests transform back and check the order
/// conditions). Properties:
///
/// - order 3 for **any** `J` (W-method: the eight conditions of the
///   trees with `f'` and `J` vertices), so the Jacobian can be reused over
///   steps; the embedded solution is of order 2 (for any `J` as well);
/// - stiffly accurate (`b_i = α_4i + γ_4i`, `α_4 = 1`: the solution is the
///   last stage), L-stable with the exact Jacobian;
/// - four stages: three right-hand sides (the first stage uses `f(t, y)`),
///   four solves with one LU of `W` per step size.
///
/// # References
/// - J. Rang, L. Angermann, "New Rosenbrock W-methods of order 3 for
///   partial differential algebraic equations of index 1", BIT Numer. Math.
///   45, 761-787, 2005.
/// - E. Hairer, G. Wanner, *Solving Ordinary Differential Equations II*, 2nd
///   ed., Springer 1996, §IV.7.
#[derive(Debug, Clone)]
pub struct Ros34pw2 {
    pub(super) lin: Linearization,
    f0: Vec<f64>,
    f_stage: Vec<f64>,
    stage: Vec<f64>,
    /// The four `u_i`, stage after stage (`4 n`).
    u: Vec<f64>,
}

impl Ros34pw2 {
    /// A stepper for `dim` states that refreshes the Jacobian every
    /// `refresh_every` steps (1 = every step; 0 is taken as 1).
    pub fn new(dim: usize, refresh_every: usize) -> Self {
        Self {
            lin: Linearization::new(dim, refresh_every),
            f0: vec![0.0; dim],
            f_stage: vec![0.0; dim],
            stage: vec![0.0; dim],
            u: vec![0.0; 4 * dim],
        }
    }

    /// See [`super::Ros2::with_jacobian_columns`].
    ///
    /// # Errors
    /// [`OdeError::DimensionMismatch`] if the mask's length is not the
    /// dimension.
    pub fn with_jacobian_columns(mut self, feeds_back: &[bool]) -> Result<Self, OdeError> {
        self.lin.set_columns(feeds_back)?;
        Ok(self)
    }

    /// Forces a Jacobian refresh at the next step (call after a discrete
    /// change of the system, such as a gain switch).
    pub fn invalidate(&mut self) {
        self.lin.invalidate();
    }

    /// Right-hand-side evaluations so far (including Jacobian columns).
    pub fn rhs_calls(&self) -> usize {
        self.lin.rhs_calls
    }

    /// Jacobian evaluations so far.
    pub fn jacobian_evaluations(&self) -> usize {
        self.lin.jacobians
    }

    /// Advances `y` from `t` to `t + h` in place.
    ///
    /// # Errors
    /// [`OdeError::DimensionMismatch`], [`OdeError::InvalidStepSize`], or
    /// [`OdeError::NonFiniteState`] if the new state (or `W`) is not finite.
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<(), OdeError> {
        check_step(self.lin.n, sys, y.len(), h)?;
        self.lin.prepare_step(sys, t, y, &mut self.f0);
        self.stages(sys, t, y, h)?;
        let n = self.lin.n;
        for i in 0..n {
            y[i] += (0..4).map(|s| M[s] * self.u[s * n + i]).sum::<f64>();
        }
        match first_non_finite(y) {
            Some(index) => Err(OdeError::NonFiniteState { t: t + h, index }),
            None => Ok(()),
        }
    }

    /// The four stages at `(t, y)` (with `f0 = f(t, y)`, `f_t` and `J` in
    /// place): factors `W` if `h` or `J` changed, leaves the `u_i`.
    fn stages<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        h: f64,
    ) -> Result<(), OdeError> {
        let n = self.lin.n;
        let gh = GAMMA * h;
        self.lin.ensure_factored(gh, t)?;
        for s in 0..4 {
            let (done, rest) = self.u.split_at_mut(s * n);
            let u_s = &mut rest[..n];
            if s > 0 {
                for i in 0..n {
                    self.stage[i] = y[i] + (0..s).map(|j| A[s][j] * done[j * n + i]).sum::<f64>();
                }
                sys.rhs(t + ALPHA_SUM[s] * h, &self.stage, &mut self.f_stage);
                self.lin.rhs_calls += 1;
            }
            let f = if s == 0 { &self.f0 } else { &self.f_stage };
            let gt = GAMMA_SUM[s] * h;
            for i in 0..n {
                let coupling: f64 = (0..s).map(|j| C[s][j] * done[j * n + i]).sum();
                u_s[i] = gh * (f[i] + gt * self.lin.f_t[i]) + GAMMA * coupling;
            }
            self.lin.solve(u_s);
        }
        Ok(())
    }
}

impl EmbeddedPair for Ros34pw2 {
    const ESTIMATE_ORDER: u32 = 3;

    fn parts(&mut self) -> (&mut Linearization, &mut [f64]) {
        (&mut self.lin, &mut self.f0)
    }

    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        h: f64,
        y_new: &mut [f64],
        error: &mut [f64],
    ) -> Result<(), OdeError> {
        self.stages(sys, t, y, h)?;
        let n = self.lin.n;
        for i in 0..n {
            let (mut step, mut e) = (0.0, 0.0);
            for s in 0..4 {
                let u = self.u[s * n + i];
                step += M[s] * u;
                e += (M[s] - M_HAT[s]) * u;
            }
            y_new[i] = y[i] + step;
            error[i] = e;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    //! The coefficients against the order conditions, and the method against
    //! closed-form solutions: Prothero–Robinson `y' = λ (y - cos t) - sin t`
    //! (`y = cos t`; linear, so its Jacobian never goes stale, but `f_t ~ λ`
    //! is large), and Kaps' problem `y1' = -(μ + 2) y1 + μ y2²`,
    //! `y2' = y1 - y2 - y2²` (`y1 = e^{-2t}`, `y2 = e^{-t}`; nonlinear and
    //! stiff for large `μ`, so a Jacobian from `t = 0` is a genuinely
    //! different `J` and tests the W-method property).
    use super::*;
    use crate::rosenbrock::tests::{adaptive_run, prothero_robinson};
    use crate::rosenbrock::{AdaptiveRosenbrock, RosenbrockMethod, RosenbrockOptions};

    /// PETSc `TSROSWRA34PW2` as published (`A`, `Gamma`, `b`, `bembed`).
    const PETSC_A: [[f64; 4]; 4] = [
        [0.0, 0.0, 0.0, 0.0],
        [8.7173304301691801e-01, 0.0, 0.0, 0.0],
        [8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ];
    const PETSC_GAMMA: [[f64; 4]; 4] = [
        [4.3586652150845900e-01, 0.0, 0.0, 0.0],
        [-8.7173304301691801e-01, 4.3586652150845900e-01, 0.0, 0.0],
        [-9.0338057013044082e-01, 5.4180672388095326e-02, 4.3586652150845900e-01, 0.0],
        [
            2.4212380706095346e-01,
            -1.2232505839045147e+00,
            5.4526025533510214e-01,
            4.3586652150845900e-01,
        ],
    ];
    const PETSC_B: [f64; 4] = [
        2.4212380706095346e-01,
        -1.2232505839045147e+00,
        1.5452602553351020e+00,
        4.3586652150845900e-01,
    ];
    const PETSC_B_HAT: [f64; 4] = [
        3.7810903145819369e-01,
        -9.6042292212423178e-02,
        5.0000000000000000e-01,
        2.1793326075422950e-01,
    ];

    type Mat = [[f64; 4]; 4];

    fn mat_mul(p: &Mat, q: &Mat) -> Mat {
        let mut r = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                r[i][j] = (0..4).map(|k| p[i][k] * q[k][j]).sum();
            }
        }
        r
    }

    fn mat_vec(p: &Mat, v: &[f64; 4]) -> [f64; 4] {
        let mut r = [0.0; 4];
        for i in 0..4 {
            r[i] = (0..4).map(|k| p[i][k] * v[k]).sum();
        }
        r
    }

    fn vec_mat(v: &[f64; 4], p: &Mat) -> [f64; 4] {
        let mut r = [0.0; 4];
        for j in 0..4 {
            r[j] = (0..4).map(|k| v[k] * p[k][j]).sum();
        }
        r
    }

    fn dot(u: &[f64; 4], v: &[f64; 4]) -> f64 {
        u.iter().zip(v).map(|(a, b)| a * b).sum()
    }

    /// Inverse of a lower triangular matrix by forward substitution.
    fn lower_inverse(l: &Mat) -> Mat {
        let mut inv = [[0.0; 4]; 4];
        for col in 0..4 {
            for i in 0..4 {
                let e = if i == col { 1.0 } else { 0.0 };
                let s: f64 = (0..i).map(|k| l[i][k] * inv[k][col]).sum();
                inv[i][col] = (e - s) / l[i][i];
            }
        }
        inv
    }

    /// The implemented (transformed) coefficients back in the paper's form:
    /// `Γ = (diag(1/γ) - C)⁻¹`, `α = a Γ`, `b = m Γ`, `b̂ = m̂ Γ`.
    fn untransformed() -> (Mat, Mat, [f64; 4], [f64; 4]) {
        let mut gamma_inv = [[0.0; 4]; 4];
        let mut a = [[0.0; 4]; 4];
        for i in 0..4 {
            gamma_inv[i][i] = 1.0 / GAMMA;
            for j in 0..i {
                gamma_inv[i][j] = -C[i][j];
                a[i][j] = A[i][j];
            }
        }
        let gamma = lower_inverse(&gamma_inv);
        (mat_mul(&a, &gamma), gamma, vec_mat(&M, &gamma), vec_mat(&M_HAT, &gamma))
    }

    /// Residuals of the W-method order conditions up to order 3 for weights
    /// `b` (Hairer–Wanner §IV.7; `J` arbitrary, so the `f'` and `J` vertices
    /// of a tree give separate conditions; `Γ` with its diagonal):
    /// `Σb = 1`; order 2: `bᵀα1 = 1/2`, `bᵀΓ1 = 0`; order 3:
    /// `bᵀ(α1)² = 1/3`, `bᵀαα1 = 1/6`, `bᵀαΓ1 = 0`, `bᵀΓα1 = 0`, `bᵀΓΓ1 = 0`.
    fn order_residuals(alpha: &Mat, gamma: &Mat, b: &[f64; 4]) -> [f64; 8] {
        let one = [1.0; 4];
        let a1 = mat_vec(alpha, &one);
        let g1 = mat_vec(gamma, &one);
        [
            dot(b, &one) - 1.0,
            dot(b, &a1) - 0.5,
            dot(b, &g1),
            dot(b, &a1.map(|x| x * x)) - 1.0 / 3.0,
            dot(b, &mat_vec(alpha, &a1)) - 1.0 / 6.0,
            dot(b, &mat_vec(alpha, &g1)),
            dot(b, &mat_vec(gamma, &a1)),
            dot(b, &mat_vec(gamma, &g1)),
        ]
    }

    #[test]
    fn coefficients_satisfy_the_w_order_conditions_and_stiff_accuracy() {
        let (alpha, gamma, b, b_hat) = untransformed();
        // The implemented coefficients are the published ones.
        for i in 0..4 {
            for j in 0..4 {
                assert!((alpha[i][j] - PETSC_A[i][j]).abs() < 1e-14, "alpha {i}{j}");
                assert!((gamma[i][j] - PETSC_GAMMA[i][j]).abs() < 1e-14, "gamma {i}{j}");
            }
            assert!((b[i] - PETSC_B[i]).abs() < 1e-14, "b {i}");
            assert!((b_hat[i] - PETSC_B_HAT[i]).abs() < 1e-14, "b_hat {i}");
            let alpha_sum: f64 = alpha[i].iter().sum();
            let gamma_sum: f64 = gamma[i].iter().sum();
            assert!((alpha_sum - ALPHA_SUM[i]).abs() < 1e-14, "alpha_{i}");
            assert!((gamma_sum - GAMMA_SUM[i]).abs() < 1e-14, "gamma_{i}");
        }
        // Order 3 for any J.
        let r = order_residuals(&alpha, &gamma, &b);
        assert!(r.iter().all(|x| x.abs() < 1e-14), "{r:?}");
        // Embedded: order 2 for any J, and not order 3 (else no estimate).
        let r = order_residuals(&alpha, &gamma, &b_hat);
        assert!(r[..3].iter().all(|x| x.abs() < 1e-14), "{r:?}");
        assert!(r[3..].iter().any(|x| x.abs() > 1e-2), "{r:?}");
        // Stiffly accurate: b is the last row of α + Γ, and α_4 = 1.
        for j in 0..4 {
            assert!((b[j] - alpha[3][j] - gamma[3][j]).abs() < 1e-14, "b_{j}");
        }
        assert!((ALPHA_SUM[3] - 1.0).abs() < 1e-15);
        // L-stable: the stability function R(z) = 1 + z bᵀ (I - z (α + Γ))⁻¹ 1
        // stays within 1 on the negative axis and vanishes at -∞.
        let r_of = |z: f64| {
            let mut w = [[0.0; 4]; 4];
            for i in 0..4 {
                for j in 0..4 {
                    let id = if i == j { 1.0 } else { 0.0 };
                    w[i][j] = id - z * (alpha[i][j] + gamma[i][j]);
                }
            }
            1.0 + z * dot(&b, &mat_vec(&lower_inverse(&w), &[1.0; 4]))
        };
        for k in 0..=60 {
            let z = -(10f64.powf(-3.0 + 0.2 * k as f64));
            assert!(r_of(z).abs() <= 1.0, "R({z}) = {}", r_of(z));
        }
        assert!(r_of(-1e12).abs() < 1e-9, "R(-inf) = {}", r_of(-1e12));
    }

    fn kaps(mu: f64) -> impl OdeSystem {
        crate::from_fn(2, move |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = -(mu + 2.0) * y[0] + mu * y[1] * y[1];
            dy[1] = y[0] - y[1] - y[1] * y[1];
        })
    }

    /// Fixed steps of `h` to `t_end`; max error against `exact`.
    fn fixed(
        sys: &impl OdeSystem,
        y0: &[f64],
        h: f64,
        t_end: f64,
        refresh: usize,
        exact: impl Fn(f64) -> Vec<f64>,
    ) -> f64 {
        let mut st = Ros34pw2::new(y0.len(), refresh);
        let mut y = y0.to_vec();
        let n = (t_end / h).round() as usize;
        for k in 0..n {
            st.step(sys, k as f64 * h, &mut y, h).unwrap();
        }
        y.iter().zip(exact(t_end)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn very_stiff_prothero_robinson_is_accurate_with_fresh_or_stale_jacobians() {
        // λ = -1e6, |λ h| = 1e4 at h = 1e-2, J refreshed every step or every
        // 50 (f_t every step). In this stiff limit the error is not the
        // classical third-order one but O(h² / |λ|) (measured when written:
        // 8.3e-12 at h = 1.25e-2, ratio 4.0 per halving from h = 0.2 down to
        // 1.6e-3, 100x larger at λ = -1e4; ROS2: 1.5e-5 at h = 1e-2). The
        // test pins that: tiny, second order in h, inverse in |λ|.
        let exact = |t: f64| vec![t.cos()];
        for refresh in [1, 50] {
            let e = |lambda: f64, h: f64| {
                fixed(&prothero_robinson(lambda), &[1.0], h, 2.0, refresh, exact)
            };
            let (e1, e2, e3) = (e(-1e6, 2e-2), e(-1e6, 1e-2), e(-1e6, 5e-3));
            assert!(e2 < 1e-10, "refresh {refresh}: error {e2}");
            for (coarse, fine) in [(e1, e2), (e2, e3)] {
                let ratio = coarse / fine;
                assert!(
                    (3.5..4.5).contains(&ratio),
                    "refresh {refresh}: ratio {ratio} ({coarse}, {fine})"
                );
            }
            let by_stiffness = e(-1e4, 1e-2) / e2;
            assert!((80.0..120.0).contains(&by_stiffness), "refresh {refresh}: {by_stiffness}");
        }
        // Mildly stiff (λ = -100, |λ h| ~ 0.2-0.6), the classical order 3
        // appears: the ratio climbs towards 8 as h shrinks.
        let sys = prothero_robinson(-100.0);
        let (e1, e2) = (
            fixed(&sys, &[1.0], 3.125e-3, 2.0, 1, exact),
            fixed(&sys, &[1.0], 1.5625e-3, 2.0, 1, exact),
        );
        assert!((6.5..9.0).contains(&(e1 / e2)), "ratio {} ({e1}, {e2})", e1 / e2);
    }

    #[test]
    fn third_order_on_a_nonlinear_stiff_problem_and_with_a_stale_jacobian() {
        // Kaps, μ = 1e6, fresh J: halving h divides the error by about 8.
        let exact = |t: f64| vec![(-2.0 * t).exp(), (-t).exp()];
        let ratios = |mu: f64, hs: [f64; 3], refresh: usize| {
            let e = hs.map(|h| fixed(&kaps(mu), &[1.0, 1.0], h, 1.0, refresh, exact));
            [e[0] / e[1], e[1] / e[2]]
        };
        for r in ratios(1e6, [4e-2, 2e-2, 1e-2], 1) {
            assert!((7.0..9.5).contains(&r), "fresh J, μ = 1e6: ratio {r}");
        }
        // The W-method property: with J from t = 0 only (μ = 10, so J(t)
        // moves away from it by O(1)), still third order (a Rosenbrock
        // method that needs the exact J would drop to order 1 or 2).
        for r in ratios(10.0, [2.5e-2, 1.25e-2, 6.25e-3], 1_000_000) {
            assert!((6.5..9.5).contains(&r), "J from t = 0, μ = 10: ratio {r}");
        }
        // Its limit: at μ = 1e6 the J from t = 0 is off by O(μ) in the stiff
        // coupling, h ‖J‖ is far from small, and the order is 2 (measured
        // when written; refreshed every step, 3 as above).
        for r in ratios(1e6, [4e-2, 2e-2, 1e-2], 1_000_000) {
            assert!((3.5..4.5).contains(&r), "J from t = 0, μ = 1e6: ratio {r}");
        }
    }

    #[test]
    fn adaptive_error_and_steps_follow_the_tolerance() {
        // Non-stiff rotation: the global error must shrink with the
        // tolerance, and the steps grow like tol^(-1/3) (second-order
        // estimate: 10x tighter -> ~2.15x steps, against ~3.2x for ROS2).
        let sys = crate::from_fn(2, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        });
        let exact = |t: f64| vec![t.cos(), -t.sin()];
        let mut last = (f64::INFINITY, 0usize);
        for tol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
            let opts = RosenbrockOptions::with_tolerances(tol, tol);
            let (err, steps, _) =
                adaptive_run(RosenbrockMethod::Ros34pw2, &sys, &[1.0, 0.0], 5.0, opts, exact);
            assert!(err < 100.0 * tol, "tol {tol}: error {err}");
            assert!(err < last.0, "tol {tol}: error {err} not below {}", last.0);
            if last.1 > 0 {
                let ratio = steps as f64 / last.1 as f64;
                assert!((1.7..2.7).contains(&ratio), "tol {tol}: step ratio {ratio}");
            }
            last = (err, steps);
        }
    }

    #[test]
    fn adaptive_takes_large_steps_on_stiff_problems() {
        // λ = -1e6 (explicit methods: ~1e6 steps over 2 s) and Kaps with
        // μ = 1e6: few steps, accurate.
        let (err, steps, rejected) = adaptive_run(
            RosenbrockMethod::Ros34pw2,
            &prothero_robinson(-1e6),
            &[1.0],
            2.0,
            RosenbrockOptions::with_tolerances(1e-6, 1e-8),
            |t| vec![t.cos()],
        );
        assert!(err < 1e-5, "error {err}");
        assert!(steps < 500, "{steps} steps, {rejected} rejected");
        let (err, steps, rejected) = adaptive_run(
            RosenbrockMethod::Ros34pw2,
            &kaps(1e6),
            &[1.0, 1.0],
            1.0,
            RosenbrockOptions::with_tolerances(1e-6, 1e-8),
            |t| vec![(-2.0 * t).exp(), (-t).exp()],
        );
        assert!(err < 1e-5, "error {err}");
        assert!(steps < 500, "{steps} steps, {rejected} rejected");
    }

    #[test]
    fn per_component_tolerance_controls_an_accumulator() {
        // y0' = -y0, y1' = y0² (an "energy" accumulator, exact
        // (1 - e^{-2t}) / 2): a tight atol on y1 alone must give y1 to it.
        let sys = crate::from_fn(2, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = -y[0];
            dy[1] = y[0] * y[0];
        });
        let exact = 0.5 * (1.0 - (-6.0f64).exp());
        let loose = RosenbrockOptions {
            atol: vec![1e-3, 1e-3],
            ..RosenbrockOptions::with_tolerances(1e-12, 1.0)
        };
        let tight = RosenbrockOptions { atol: vec![1e-3, 1e-8], ..loose.clone() };
        let run = |o: RosenbrockOptions| {
            let mut ros =
                AdaptiveRosenbrock::new(&sys, 0.0, &[1.0, 0.0], RosenbrockMethod::Ros34pw2, o)
                    .unwrap();
            while ros.t() < 3.0 {
                ros.step(&sys, 3.0).unwrap();
            }
            (ros.y()[1] - exact).abs()
        };
        let (e_loose, e_tight) = (run(loose), run(tight));
        assert!(e_tight < 1e-6, "tight accumulator error {e_tight}");
        assert!(e_loose > 10.0 * e_tight, "loose {e_loose} vs tight {e_tight}");
    }

    #[test]
    fn skipped_zero_columns_give_the_same_result_with_fewer_calls() {
        // y2 accumulates y0² and feeds nothing back: skipping its column
        // (and solving its row by substitution) must give the same result to
        // rounding, and save one call per Jacobian.
        let sys = crate::from_fn(3, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -1e4 * y[0] - 50.0 * y[1];
            dy[2] = y[0] * y[0];
        });
        let run = |mask: Option<&[bool]>| {
            let mut st = Ros34pw2::new(3, 1);
            if let Some(m) = mask {
                st = st.with_jacobian_columns(m).unwrap();
            }
            let mut y = [1.0, 0.0, 0.0];
            for k in 0..100 {
                st.step(&sys, k as f64 * 1e-3, &mut y, 1e-3).unwrap();
            }
            (y, st.rhs_calls(), st.jacobian_evaluations())
        };
        let (full, full_calls, jacobians) = run(None);
        let (skip, skip_calls, _) = run(Some(&[true, true, false]));
        for (a, b) in full.iter().zip(&skip) {
            assert!((a - b).abs() <= 1e-13 * a.abs().max(1e-3), "{full:?} vs {skip:?}");
        }
        assert_eq!(jacobians, 100);
        assert_eq!(full_calls - skip_calls, 100);
        // Per step: f0, f_t, three stages and three Jacobian columns.
        assert_eq!(full_calls, 100 * (5 + 3));
        assert!(matches!(
            Ros34pw2::new(3, 1).with_jacobian_columns(&[true]),
            Err(OdeError::DimensionMismatch { .. })
        ));
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let sys = prothero_robinson(-1.0);
        let mut st = Ros34pw2::new(1, 1);
        let mut y = [1.0];
        assert!(matches!(st.step(&sys, 0.0, &mut y, 0.0), Err(OdeError::InvalidStepSize { .. })));
        assert!(matches!(
            st.step(&sys, 0.0, &mut [1.0, 2.0], 0.1),
            Err(OdeError::DimensionMismatch { .. })
        ));
        let start = |o: RosenbrockOptions| {
            AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], RosenbrockMethod::Ros34pw2, o)
        };
        let base = RosenbrockOptions::with_tolerances(1e-6, 1e-6);
        let bad = [
            ("atol", RosenbrockOptions { atol: vec![1e-6, 1e-6], ..base.clone() }),
            ("atol", RosenbrockOptions { atol: vec![-1.0], ..base.clone() }),
            ("rtol", RosenbrockOptions { rtol: f64::NAN, ..base.clone() }),
            ("jacobian_every", RosenbrockOptions { jacobian_every: 0, ..base.clone() }),
            ("max_step_s", RosenbrockOptions { max_step_s: 0.0, ..base.clone() }),
        ];
        for (name, o) in bad {
            assert!(
                matches!(start(o.clone()), Err(OdeError::InvalidOption { parameter, .. }) if parameter == name),
                "{o:?}"
            );
        }
        let mut ros = start(RosenbrockOptions { max_steps: 3, ..base }).unwrap();
        let mut result = Ok(0.0);
        for _ in 0..10 {
            result = ros.step(&sys, 10.0);
            if result.is_err() {
                break;
            }
        }
        assert!(matches!(result, Err(OdeError::TooManySteps { max_steps: 3, .. })), "{result:?}");
    }
}
