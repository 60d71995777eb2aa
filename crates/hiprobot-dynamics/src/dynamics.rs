//! Equations of motion of the hip robot with knee–ankle prosthesis and foot,
//! thesis eq. (5.3), derived here from the Lagrangian and written in the
//! parameters Theta of Appendix I; the regressor of eq. (5.4); forward and
//! inverse dynamics.
//!
//! # Model
//! ```text
//! M(q) q'' + C(q, q') q' + G(q) + R(q') = u + Q_ext,      Q_ext = J_h^T F_h + J_t^T F_t
//! ```
//! (thesis (5.3) with `T_e = -Q_ext`; see [`crate::ground`] for the sign).
//!
//! # Derivation (Lagrangian)
//! Coordinates `q = (q1, q2, q3, q4)`: slide height (m), thigh absolute
//! angle, knee and ankle relative angles (rad). Absolute angles `th2 = q2`,
//! `th3 = q2 + q3`, `th4 = q2 + q3 + q4`; absolute rates `w2 = q2'`,
//! `w3 = q2' + q3'`, `w4 = q2' + q3' + q4'`. Centres of gravity (x, z):
//!
//! ```text
//! link 1 (slide, m1):  (0,                                   q1)
//! link 2 (thigh, m2):  (c2 cos th2,                          q1 + c2 sin th2)
//! link 3 (shank, m3):  (l2 cos th2 + c3 cos th3,             q1 + l2 sin th2 + c3 sin th3)
//! link 4 (foot,  m4):  (l2 cos th2 + l3 cos th3 + c4 cos th4, q1 + l2 sin th2 + l3 sin th3 + c4 sin th4)
//! ```
//!
//! `T = sum_i (m_i |v_i|^2 + I_i w_i^2) / 2 = q'^T M(q) q' / 2` with
//! `M = sum_i m_i J_i^T J_i + I_i J_wi^T J_wi`. Expanding (`cos(a - b)`
//! terms from the products of link velocities) and collecting into Theta:
//!
//! ```text
//! M11 = Th1
//! M12 = Th2 cos th2 + Th4 cos th3 + Th3 cos th4      M13 = Th4 cos th3 + Th3 cos th4      M14 = Th3 cos th4
//! M22 = Th5 + 2 Th7 cos q3 + 2 Th6 cos(q3+q4) + 2 Th8 cos q4
//! M23 = Th9 + Th7 cos q3 + Th6 cos(q3+q4) + 2 Th8 cos q4
//! M24 = Th10 + Th6 cos(q3+q4) + Th8 cos q4
//! M33 = Th9 + 2 Th8 cos q4                           M34 = Th10 + Th8 cos q4              M44 = Th10
//! ```
//!
//! The potential is `V = -g_z sum_i m_i z_i = -g_z (Th1 q1 + Th2 sin th2 +
//! Th4 sin th3 + Th3 sin th4)` with the signed `g_z = -9.81 m/s²` (z up), so
//! `G = dV/dq`:
//!
//! ```text
//! G1 = -g_z Th1     G2 = -g_z (Th2 cos th2 + Th4 cos th3 + Th3 cos th4)
//! G3 = -g_z (Th4 cos th3 + Th3 cos th4)     G4 = -g_z Th3 cos th4
//! ```
//!
//! `C` comes from the Christoffel symbols of the first kind,
//! `C_kj = sum_i (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) q_i' / 2`, which makes
//! `M' - 2C` skew-symmetric. `M` does not depend on `q1`, and the first row
//! of `M` is the gradient of `sum m_i z_i`, so `dM_1j/dq_i` is symmetric in
//! `(i, j)`; hence `C_k1 = 0`, `q1'` never appears in `C`, and row 1 is
//! `C_1j = d(M_1j)/dt`. With `a = Th7 sin q3`, `b = Th6 sin(q3+q4)`,
//! `c = Th8 sin q4`:
//!
//! ```text
//! C12 = -(Th2 sin th2 w2 + Th4 sin th3 w3 + Th3 sin th4 w4)
//! C13 = -(Th4 sin th3 w3 + Th3 sin th4 w4)          C14 = -Th3 sin th4 w4
//! C22 = -(a + b) q3' - (b + c) q4'    C23 = -(a + b) (q2' + q3') - (b + c) q4'    C24 = -(b + c) w4
//! C32 = (a + b) q2' - c q4'           C33 = -c q4'                                C34 = -c w4
//! C42 = (b + c) q2' + c q3'           C43 = c w3                                  C44 = 0
//! ```
//!
//! `R = (Th12 sigma(q1'), Th11 q2', 0, 0)`: Coulomb slide friction and
//! viscous hip damping (Appendix I), `sigma` per [`SlideFriction`].
//!
//! # Comparison with Appendix I as printed
//! Every entry agrees with the printed Appendix I except (checked entry by
//! entry in `appendix_i`'s tests):
//! - **M(3,3)**: printed `Th9 + 2 Th8 cos q4 + m4 l3² + I3z + I4z`; the extra
//!   `m4 l3² + I3z + I4z` is already inside `Th9` (double count). Derived:
//!   `Th9 + 2 Th8 cos q4`.
//! - **C(1,3)**: printed with an extra `-q4' (Th6 sin(q3+q4) + Th8 sin q4)`.
//!   Row 1 (the slide) is `d(M_1j)/dt` and cannot contain `Th6`/`Th8`
//!   (products of the thigh/shank length with the foot CG distance, which
//!   never enter the vertical momentum); with that term `M' - 2C` is not
//!   skew-symmetric.
//! - **C(2,4)**: the text extraction shows only the `q2'` and `q3'` terms
//!   (the line ends in a stray `M`); the derivation, like the printed C(1,4)
//!   and C(3,4), has the third term: `C24 = -(Th6 sin(q3+q4) + Th8 sin q4) w4`.
//!
//! # Forward dynamics
//! `q''` is obtained by a hand-written Cholesky factorization of the 4x4
//! `M` (nalgebra static matrices, no allocation, no inverse), see
//! [`Cholesky4`].
//!
//! # References
//! - Thesis §5.1 eq. (5.3)-(5.4), Appendix I, Table X.
//! - M. W. Spong, S. Hutchinson, M. Vidyasagar, *Robot Modeling and
//!   Control*, Wiley 2006, §7.2-7.3 (Christoffel symbols, skew symmetry of
//!   `M' - 2C`, linearity in the parameters).

use nalgebra::{Matrix4, SMatrix, Vector4};

use crate::kinematics::LegTrig;
use crate::{DynamicsError, HipRobotParams, Theta};

/// The regressor type: 4 generalized forces by 12 parameters.
pub type Regressor = SMatrix<f64, 4, 12>;

/// How the slide's Coulomb friction `R(1) = Theta12 sign(q1')` is evaluated.
///
/// The printed `sign` is discontinuous at `q1' = 0`, where a fixed-step
/// integrator chatters. Two regularizations are offered:
/// - [`SlideFriction::Tanh`]: `Theta12 tanh(q1' / v_s)`, smooth; at `q1' =
///   2 v_s` it gives 96 % of the Coulomb force. It cannot hold the slide
///   still against a load (creeps at `~ v_s * atanh(load / f)`), and its slope
///   `f / v_s` bounds the step (`h * f / (v_s m) << 2.8` for RK4).
/// - [`SlideFriction::Karnopp`]: stick–slip after Karnopp (1985): inside a
///   band `|q1'| <= v_stick` the friction force is whatever keeps `q1'' = 0`
///   (solved from the dynamics with the same Cholesky factor), clamped to
///   `+-Theta12`; outside it is `Theta12 sign(q1')`. Static and kinetic
///   friction are equal (the thesis gives one value).
/// - [`SlideFriction::Sign`]: the printed form, `sign(0) = 0`, for regressors
///   and comparisons; integrating with it chatters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SlideFriction {
    /// `Theta12 sign(q1')` exactly as printed, `sign(0) = 0`.
    Sign,
    /// `Theta12 tanh(q1' / velocity_scale_m_per_s)`.
    Tanh {
        /// Velocity scale `v_s` (m/s), > 0.
        velocity_scale_m_per_s: f64,
    },
    /// Karnopp stick–slip with a stick band `|q1'| <= stick_velocity_m_per_s`.
    Karnopp {
        /// Half-width of the stick band (m/s), > 0.
        stick_velocity_m_per_s: f64,
    },
}

impl SlideFriction {
    /// The default used by the simulations of this workspace:
    /// `tanh(q1' / 0.01 m/s)`. Hip vertical speeds in walking reach about
    /// 0.3 m/s and reverse twice per stride; with `v_s = 0.01 m/s` the force
    /// is within 4 % of Coulomb above 2 cm/s, and the friction slope
    /// `f / (v_s Theta1) ~ 160 1/s` keeps RK4 at 1 ms steps far inside its
    /// stability region.
    pub fn smoothed_default() -> Self {
        Self::Tanh { velocity_scale_m_per_s: 0.01 }
    }

    /// Checks the velocity scales are finite and positive.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`].
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let (parameter, value) = match *self {
            Self::Sign => return Ok(()),
            Self::Tanh { velocity_scale_m_per_s } => {
                ("velocity_scale_m_per_s", velocity_scale_m_per_s)
            }
            Self::Karnopp { stick_velocity_m_per_s } => {
                ("stick_velocity_m_per_s", stick_velocity_m_per_s)
            }
        };
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(DynamicsError::InvalidParameter { parameter, value, reason: "must be > 0" })
        }
    }

    /// The friction shape `sigma(q1')` in `[-1, 1]` multiplying `Theta12`
    /// (for Karnopp: the slip branch, `sign`).
    #[inline]
    pub fn shape(&self, q1_dot_m_per_s: f64) -> f64 {
        match *self {
            Self::Tanh { velocity_scale_m_per_s } => {
                (q1_dot_m_per_s / velocity_scale_m_per_s).tanh()
            }
            Self::Sign | Self::Karnopp { .. } => sign(q1_dot_m_per_s),
        }
    }
}

/// `sign(x)` with `sign(0) = 0` (unlike `f64::signum`).
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Inertia matrix `M(q)` (thesis Appendix I, M(3,3) corrected; see the
/// module doc).
pub fn mass_matrix(theta: &Theta, q: &Vector4<f64>) -> Matrix4<f64> {
    mass_matrix_from_trig(theta, &LegTrig::new(q))
}

/// [`mass_matrix`] from precomputed trigonometric terms.
#[inline]
pub fn mass_matrix_from_trig(theta: &Theta, t: &LegTrig) -> Matrix4<f64> {
    let th = &theta.0;
    let m14 = th[2] * t.c234;
    let m13 = th[3] * t.c23 + m14;
    let m12 = th[1] * t.c2 + m13;
    let m22 = th[4] + 2.0 * th[6] * t.c3 + 2.0 * th[5] * t.c34 + 2.0 * th[7] * t.c4;
    let m23 = th[8] + th[6] * t.c3 + th[5] * t.c34 + 2.0 * th[7] * t.c4;
    let m24 = th[9] + th[5] * t.c34 + th[7] * t.c4;
    let m33 = th[8] + 2.0 * th[7] * t.c4;
    let m34 = th[9] + th[7] * t.c4;
    let m44 = th[9];
    Matrix4::new(
        th[0], m12, m13, m14, //
        m12, m22, m23, m24, //
        m13, m23, m33, m34, //
        m14, m24, m34, m44,
    )
}

/// Coriolis and centrifugal matrix `C(q, q')` from the Christoffel symbols
/// (module doc), so that `M' - 2C` is skew-symmetric.
pub fn coriolis_matrix(theta: &Theta, q: &Vector4<f64>, qd: &Vector4<f64>) -> Matrix4<f64> {
    coriolis_matrix_from_trig(theta, &LegTrig::new(q), qd)
}

/// [`coriolis_matrix`] from precomputed trigonometric terms.
#[inline]
pub fn coriolis_matrix_from_trig(theta: &Theta, t: &LegTrig, qd: &Vector4<f64>) -> Matrix4<f64> {
    let th = &theta.0;
    let (q2d, q3d, q4d) = (qd[1], qd[2], qd[3]);
    let w2 = q2d;
    let w3 = q2d + q3d;
    let w4 = w3 + q4d;
    let a = th[6] * t.s3;
    let b = th[5] * t.s34;
    let c = th[7] * t.s4;
    let p4 = th[2] * t.s234 * w4;
    let p3 = th[3] * t.s23 * w3 + p4;
    let p2 = th[1] * t.s2 * w2 + p3;
    Matrix4::new(
        0.0,
        -p2,
        -p3,
        -p4, //
        0.0,
        -(a + b) * q3d - (b + c) * q4d,
        -(a + b) * w3 - (b + c) * q4d,
        -(b + c) * w4, //
        0.0,
        (a + b) * q2d - c * q4d,
        -c * q4d,
        -c * w4, //
        0.0,
        (b + c) * q2d + c * q3d,
        c * w3,
        0.0,
    )
}

/// Gravity vector `G(q)` (Appendix I) with the signed `g_z` (m/s², z up,
/// -9.81 on Earth).
pub fn gravity_vector(theta: &Theta, gravity_z_m_per_s2: f64, q: &Vector4<f64>) -> Vector4<f64> {
    gravity_vector_from_trig(theta, gravity_z_m_per_s2, &LegTrig::new(q))
}

/// [`gravity_vector`] from precomputed trigonometric terms.
#[inline]
pub fn gravity_vector_from_trig(
    theta: &Theta,
    gravity_z_m_per_s2: f64,
    t: &LegTrig,
) -> Vector4<f64> {
    let th = &theta.0;
    let g = gravity_z_m_per_s2;
    let g4 = -g * th[2] * t.c234;
    let g3 = -g * th[3] * t.c23 + g4;
    let g2 = -g * th[1] * t.c2 + g3;
    Vector4::new(-g * th[0], g2, g3, g4)
}

/// Friction and damping vector `R(q')` (Appendix I):
/// `(Theta12 sigma(q1'), Theta11 q2', 0, 0)`.
///
/// For [`SlideFriction::Karnopp`] this is the slip branch; the stick force
/// depends on the whole dynamics and is computed by [`forward_dynamics`].
pub fn loss_vector(theta: &Theta, friction: SlideFriction, qd: &Vector4<f64>) -> Vector4<f64> {
    Vector4::new(theta.0[11] * friction.shape(qd[0]), theta.0[10] * qd[1], 0.0, 0.0)
}

/// Kinetic energy `q'^T M q' / 2` (J).
pub fn kinetic_energy(theta: &Theta, q: &Vector4<f64>, qd: &Vector4<f64>) -> f64 {
    0.5 * qd.dot(&(mass_matrix(theta, q) * qd))
}

/// Potential energy `-g_z (Th1 q1 + Th2 sin th2 + Th4 sin th3 + Th3 sin th4)`
/// (J), zero at `q1 = 0` with a horizontal leg.
pub fn potential_energy(theta: &Theta, gravity_z_m_per_s2: f64, q: &Vector4<f64>) -> f64 {
    let t = LegTrig::new(q);
    potential_energy_from_trig(theta, gravity_z_m_per_s2, q[0], &t)
}

#[inline]
pub(crate) fn potential_energy_from_trig(
    theta: &Theta,
    gravity_z_m_per_s2: f64,
    q1: f64,
    t: &LegTrig,
) -> f64 {
    let th = &theta.0;
    -gravity_z_m_per_s2 * (th[0] * q1 + th[1] * t.s2 + th[3] * t.s23 + th[2] * t.s234)
}

/// The regressor `Y(q, q', v, a)` of thesis eq. (5.4)/(5.7):
/// `Y Theta = M(q) a + C(q, q') v + G(q) + R(q')`, with `sigma` from
/// `friction` in column 12. With `v = q'` and `a = q''` it is the plant's
/// `Y(q, q', q'')` of (5.4).
///
/// Written out column by column from the module-doc entries (absolute
/// accelerations `A2 = a2`, `A3 = a2 + a3`, `A4 = a2 + a3 + a4` and likewise
/// `V2..V4` for `v`); the identity is tested at random arguments.
pub fn regressor(
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    v: &Vector4<f64>,
    a: &Vector4<f64>,
    gravity_z_m_per_s2: f64,
    friction: SlideFriction,
) -> Regressor {
    regressor_from_trig(&LegTrig::new(q), qd, v, a, gravity_z_m_per_s2, friction)
}

/// [`regressor`] from precomputed trigonometric terms of `q`.
#[inline]
pub fn regressor_from_trig(
    t: &LegTrig,
    qd: &Vector4<f64>,
    v: &Vector4<f64>,
    a: &Vector4<f64>,
    gravity_z_m_per_s2: f64,
    friction: SlideFriction,
) -> Regressor {
    let g = gravity_z_m_per_s2;
    let (q2d, q3d, q4d) = (qd[1], qd[2], qd[3]);
    let w3 = q2d + q3d;
    let w4 = w3 + q4d;
    let (a1, a2, a3, a4) = (a[0], a[1], a[2], a[3]);
    let (v2, v3, v4) = (v[1], v[2], v[3]);
    let big_a3 = a2 + a3;
    let big_a4 = big_a3 + a4;
    let big_v3 = v2 + v3;
    let big_v4 = big_v3 + v4;
    let mut y = Regressor::zeros();
    // Row 1: vertical momentum balance of the whole leg.
    y[(0, 0)] = a1 - g;
    y[(0, 1)] = t.c2 * a2 - t.s2 * q2d * v2;
    y[(0, 2)] = t.c234 * big_a4 - t.s234 * w4 * big_v4;
    y[(0, 3)] = t.c23 * big_a3 - t.s23 * w3 * big_v3;
    y[(0, 11)] = friction.shape(qd[0]);
    // Row 2: hip.
    y[(1, 1)] = t.c2 * (a1 - g);
    y[(1, 2)] = t.c234 * (a1 - g);
    y[(1, 3)] = t.c23 * (a1 - g);
    y[(1, 4)] = a2;
    y[(1, 5)] = t.c34 * (2.0 * a2 + a3 + a4) - t.s34 * ((q3d + q4d) * v2 + w4 * (v3 + v4));
    y[(1, 6)] = t.c3 * (2.0 * a2 + a3) - t.s3 * (q3d * v2 + w3 * v3);
    y[(1, 7)] = t.c4 * (2.0 * a2 + 2.0 * a3 + a4) - t.s4 * (q4d * v2 + q4d * v3 + w4 * v4);
    y[(1, 8)] = a3;
    y[(1, 9)] = a4;
    y[(1, 10)] = q2d;
    // Row 3: knee.
    y[(2, 2)] = t.c234 * (a1 - g);
    y[(2, 3)] = t.c23 * (a1 - g);
    y[(2, 5)] = t.c34 * a2 + t.s34 * q2d * v2;
    y[(2, 6)] = t.c3 * a2 + t.s3 * q2d * v2;
    y[(2, 7)] = t.c4 * (2.0 * a2 + 2.0 * a3 + a4) - t.s4 * (q4d * v2 + q4d * v3 + w4 * v4);
    y[(2, 8)] = a2 + a3;
    y[(2, 9)] = a4;
    // Row 4: ankle.
    y[(3, 2)] = t.c234 * (a1 - g);
    y[(3, 5)] = t.c34 * a2 + t.s34 * q2d * v2;
    y[(3, 7)] = t.c4 * (a2 + a3) + t.s4 * w3 * (v2 + v3);
    y[(3, 9)] = a2 + a3 + a4;
    y
}

/// Cholesky factor `L` (lower triangular, `M = L L^T`) of a symmetric
/// positive definite 4x4 matrix, hand-written and fully unrolled for the
/// static size: no allocation, no inverse, no bounds checks, 4 square roots
/// and 4 divisions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cholesky4 {
    /// Strict lower triangle `(l10, l20, l30, l21, l31, l32)`.
    lower: [f64; 6],
    /// Reciprocal diagonal `1 / l_ii`.
    inv_diag: [f64; 4],
}

#[inline]
fn pivot(j: usize, d: f64) -> Result<f64, (usize, f64)> {
    // `is_finite` rejects NaN and infinity, `<= 0` the rest.
    if !d.is_finite() || d <= 0.0 { Err((j, d)) } else { Ok(1.0 / d.sqrt()) }
}

impl Cholesky4 {
    /// Factors `m` (only its lower triangle is read). Returns the index and
    /// value of the first non-positive (or non-finite) pivot on failure.
    #[inline]
    pub fn new(m: &Matrix4<f64>) -> Result<Self, (usize, f64)> {
        let i0 = pivot(0, m[(0, 0)])?;
        let l10 = m[(1, 0)] * i0;
        let l20 = m[(2, 0)] * i0;
        let l30 = m[(3, 0)] * i0;
        let i1 = pivot(1, m[(1, 1)] - l10 * l10)?;
        let l21 = (m[(2, 1)] - l20 * l10) * i1;
        let l31 = (m[(3, 1)] - l30 * l10) * i1;
        let i2 = pivot(2, m[(2, 2)] - l20 * l20 - l21 * l21)?;
        let l32 = (m[(3, 2)] - l30 * l20 - l31 * l21) * i2;
        let i3 = pivot(3, m[(3, 3)] - l30 * l30 - l31 * l31 - l32 * l32)?;
        Ok(Self { lower: [l10, l20, l30, l21, l31, l32], inv_diag: [i0, i1, i2, i3] })
    }

    /// The lower-triangular factor `L` as a matrix.
    pub fn l(&self) -> Matrix4<f64> {
        let [l10, l20, l30, l21, l31, l32] = self.lower;
        let d = self.inv_diag.map(|v| 1.0 / v);
        Matrix4::new(
            d[0], 0.0, 0.0, 0.0, //
            l10, d[1], 0.0, 0.0, //
            l20, l21, d[2], 0.0, //
            l30, l31, l32, d[3],
        )
    }

    /// Solves `M x = b` by forward (`L y = b`) and back (`L^T x = y`)
    /// substitution.
    #[inline]
    pub fn solve(&self, b: &Vector4<f64>) -> Vector4<f64> {
        let [l10, l20, l30, l21, l31, l32] = self.lower;
        let [i0, i1, i2, i3] = self.inv_diag;
        let y0 = b[0] * i0;
        let y1 = (b[1] - l10 * y0) * i1;
        let y2 = (b[2] - l20 * y0 - l21 * y1) * i2;
        let y3 = (b[3] - l30 * y0 - l31 * y1 - l32 * y2) * i3;
        let x3 = y3 * i3;
        let x2 = (y2 - l32 * x3) * i2;
        let x1 = (y1 - l21 * x2 - l31 * x3) * i1;
        let x0 = (y0 - l10 * x1 - l20 * x2 - l30 * x3) * i0;
        Vector4::new(x0, x1, x2, x3)
    }
}

/// Everything the equations of motion need at one state, sharing one
/// trigonometric evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicTerms {
    /// Inertia matrix `M(q)`.
    pub mass: Matrix4<f64>,
    /// Coriolis matrix `C(q, q')`.
    pub coriolis: Matrix4<f64>,
    /// Gravity vector `G(q)`.
    pub gravity: Vector4<f64>,
}

impl DynamicTerms {
    /// Evaluates `M`, `C`, `G` at `(q, q')`.
    #[inline]
    pub fn new(
        theta: &Theta,
        gravity_z_m_per_s2: f64,
        q: &Vector4<f64>,
        qd: &Vector4<f64>,
    ) -> Self {
        Self::from_trig(theta, gravity_z_m_per_s2, &LegTrig::new(q), qd)
    }

    /// [`DynamicTerms::new`] from precomputed trigonometric terms.
    #[inline]
    pub fn from_trig(
        theta: &Theta,
        gravity_z_m_per_s2: f64,
        t: &LegTrig,
        qd: &Vector4<f64>,
    ) -> Self {
        Self {
            mass: mass_matrix_from_trig(theta, t),
            coriolis: coriolis_matrix_from_trig(theta, t, qd),
            gravity: gravity_vector_from_trig(theta, gravity_z_m_per_s2, t),
        }
    }
}

/// The result of [`forward_dynamics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Acceleration {
    /// Generalized accelerations `q''` (m/s², rad/s²).
    pub qdd: Vector4<f64>,
    /// Slide friction force actually applied, `R(1)` (N), opposing motion
    /// when positive with `q1' > 0`; power dissipated is `R(1) q1'`.
    pub slide_friction_n: f64,
    /// Whether the Karnopp model is in its stick branch.
    pub stuck: bool,
}

/// Forward dynamics `q'' = M^-1 (u + Q_ext - C q' - G - R)` (thesis (5.3)
/// with `T_e = -Q_ext`) by Cholesky solves, without forming `M^-1`.
///
/// `generalized_force` is `u + Q_ext`: actuator forces/torques plus the
/// generalized contact force `J_h^T F_h + J_t^T F_t`.
///
/// # Errors
/// [`DynamicsError::MassMatrixNotPositiveDefinite`] (impossible for the Theta
/// of valid [`HipRobotParams`]).
#[inline]
pub fn forward_dynamics(
    theta: &Theta,
    gravity_z_m_per_s2: f64,
    friction: SlideFriction,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    generalized_force: &Vector4<f64>,
) -> Result<Acceleration, DynamicsError> {
    let t = LegTrig::new(q);
    let terms = DynamicTerms::from_trig(theta, gravity_z_m_per_s2, &t, qd);
    forward_dynamics_from_terms(theta, friction, q, qd, &terms, generalized_force)
}

/// [`forward_dynamics`] from precomputed [`DynamicTerms`].
///
/// # Errors
/// As [`forward_dynamics`].
#[inline]
pub fn forward_dynamics_from_terms(
    theta: &Theta,
    friction: SlideFriction,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    terms: &DynamicTerms,
    generalized_force: &Vector4<f64>,
) -> Result<Acceleration, DynamicsError> {
    let chol = Cholesky4::new(&terms.mass).map_err(|(pivot, value)| {
        DynamicsError::MassMatrixNotPositiveDefinite { q: [q[0], q[1], q[2], q[3]], pivot, value }
    })?;
    // Everything except the slide friction.
    let mut rhs = generalized_force - terms.coriolis * qd - terms.gravity;
    rhs[1] -= theta.0[10] * qd[1];
    let f_max = theta.0[11];
    match friction {
        SlideFriction::Karnopp { stick_velocity_m_per_s }
            if qd[0].abs() <= stick_velocity_m_per_s =>
        {
            // Friction force F that makes q1'' = 0:  e1^T M^-1 (rhs - F e1) = 0.
            let free = chol.solve(&rhs);
            let unit = chol.solve(&Vector4::new(1.0, 0.0, 0.0, 0.0));
            let needed = free[0] / unit[0];
            let applied = needed.clamp(-f_max, f_max);
            let qdd = free - unit * applied;
            Ok(Acceleration { qdd, slide_friction_n: applied, stuck: needed.abs() <= f_max })
        }
        _ => {
            let applied = f_max * friction.shape(qd[0]);
            rhs[0] -= applied;
            Ok(Acceleration { qdd: chol.solve(&rhs), slide_friction_n: applied, stuck: false })
        }
    }
}

/// Inverse dynamics `u = M q'' + C q' + G + R - Q_ext` (thesis (5.3)).
pub fn inverse_dynamics(
    theta: &Theta,
    gravity_z_m_per_s2: f64,
    friction: SlideFriction,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    qdd: &Vector4<f64>,
    external_generalized_force: &Vector4<f64>,
) -> Vector4<f64> {
    inverse_dynamics_from_trig(
        theta,
        gravity_z_m_per_s2,
        friction,
        &LegTrig::new(q),
        qd,
        qdd,
        external_generalized_force,
    )
}

/// [`inverse_dynamics`] from precomputed trigonometric terms of `q`.
#[inline]
pub fn inverse_dynamics_from_trig(
    theta: &Theta,
    gravity_z_m_per_s2: f64,
    friction: SlideFriction,
    trig: &LegTrig,
    qd: &Vector4<f64>,
    qdd: &Vector4<f64>,
    external_generalized_force: &Vector4<f64>,
) -> Vector4<f64> {
    let terms = DynamicTerms::from_trig(theta, gravity_z_m_per_s2, trig, qd);
    terms.mass * qdd + terms.coriolis * qd + terms.gravity + loss_vector(theta, friction, qd)
        - external_generalized_force
}

/// Convenience: the Theta, gravity and friction of one robot.
///
/// # Example
/// Forward then inverse dynamics is a round trip: the generalized force
/// that produces the accelerations of `forward_dynamics` is the one put in.
/// ```
/// use hiprobot_dynamics::{FootGeometry, HipRobotParams, LinkLengths, RobotModel, SlideFriction};
/// use nalgebra::Vector4;
/// let lengths = LinkLengths { thigh_m: 0.42, shank_m: 0.43, foot_m: 0.25 };
/// let foot = FootGeometry { heel_distance_m: 0.08, toe_distance_m: 0.18, sole_height_m: -0.06 };
/// let robot = RobotModel::new(HipRobotParams::table_x(lengths, foot)?, SlideFriction::smoothed_default())?;
/// let q = Vector4::new(0.9, -1.4, -0.3, 1.6); // hip height (m), hip, knee, ankle (rad)
/// let qd = Vector4::new(0.1, 0.5, -1.0, 0.3);
/// let force = Vector4::new(420.0, 10.0, -5.0, 2.0); // N, N m, N m, N m
/// let a = robot.forward_dynamics(&q, &qd, &force)?;
/// let back = robot.inverse_dynamics(&q, &qd, &a.qdd, &Vector4::zeros());
/// assert!((back - force).norm() < 1e-8 * force.norm());
/// # Ok::<(), hiprobot_dynamics::DynamicsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobotModel {
    /// Physical parameters (validated by [`RobotModel::new`]).
    params: HipRobotParams,
    /// `params.theta()`, cached.
    theta: Theta,
    /// Slide friction model.
    friction: SlideFriction,
}

impl RobotModel {
    /// Validates and caches Theta.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] for invalid parameters or friction
    /// velocity scale.
    ///
    /// # Example
    /// ```
    /// use hiprobot_dynamics::{HipRobotParams, RobotModel, SlideFriction};
    /// let robot = RobotModel::new(HipRobotParams::table_x_example(), SlideFriction::smoothed_default())?;
    /// assert!((robot.theta().get(1) - 52.5475).abs() < 1e-12);
    /// # Ok::<(), hiprobot_dynamics::DynamicsError>(())
    /// ```
    pub fn new(params: HipRobotParams, friction: SlideFriction) -> Result<Self, DynamicsError> {
        params.validate()?;
        friction.validate()?;
        Ok(Self { params, theta: params.theta(), friction })
    }

    /// The physical parameters.
    pub fn params(&self) -> &HipRobotParams {
        &self.params
    }

    /// The parameter vector Theta.
    pub fn theta(&self) -> &Theta {
        &self.theta
    }

    /// The slide friction model.
    pub fn friction(&self) -> SlideFriction {
        self.friction
    }

    /// Signed gravity `g_z` (m/s²).
    pub fn gravity_z_m_per_s2(&self) -> f64 {
        self.params.gravity_z_m_per_s2
    }

    /// `M`, `C`, `G` at a state.
    pub fn terms(&self, q: &Vector4<f64>, qd: &Vector4<f64>) -> DynamicTerms {
        DynamicTerms::new(&self.theta, self.params.gravity_z_m_per_s2, q, qd)
    }

    /// `R(q')` with this model's friction shape.
    pub fn loss(&self, qd: &Vector4<f64>) -> Vector4<f64> {
        loss_vector(&self.theta, self.friction, qd)
    }

    /// Forward dynamics, see [`forward_dynamics`].
    ///
    /// # Errors
    /// As [`forward_dynamics`].
    pub fn forward_dynamics(
        &self,
        q: &Vector4<f64>,
        qd: &Vector4<f64>,
        generalized_force: &Vector4<f64>,
    ) -> Result<Acceleration, DynamicsError> {
        forward_dynamics(
            &self.theta,
            self.params.gravity_z_m_per_s2,
            self.friction,
            q,
            qd,
            generalized_force,
        )
    }

    /// Inverse dynamics, see [`inverse_dynamics`].
    pub fn inverse_dynamics(
        &self,
        q: &Vector4<f64>,
        qd: &Vector4<f64>,
        qdd: &Vector4<f64>,
        external_generalized_force: &Vector4<f64>,
    ) -> Vector4<f64> {
        inverse_dynamics(
            &self.theta,
            self.params.gravity_z_m_per_s2,
            self.friction,
            q,
            qd,
            qdd,
            external_generalized_force,
        )
    }

    /// Inverse dynamics from precomputed trigonometric terms of `q` (e.g.
    /// [`crate::simulate::ControlInput::trig`]).
    pub fn inverse_dynamics_from_trig(
        &self,
        trig: &LegTrig,
        qd: &Vector4<f64>,
        qdd: &Vector4<f64>,
        external_generalized_force: &Vector4<f64>,
    ) -> Vector4<f64> {
        inverse_dynamics_from_trig(
            &self.theta,
            self.params.gravity_z_m_per_s2,
            self.friction,
            trig,
            qd,
            qdd,
            external_generalized_force,
        )
    }

    /// The regressor at this model's gravity and friction shape.
    pub fn regressor(
        &self,
        q: &Vector4<f64>,
        qd: &Vector4<f64>,
        v: &Vector4<f64>,
        a: &Vector4<f64>,
    ) -> Regressor {
        regressor(q, qd, v, a, self.params.gravity_z_m_per_s2, self.friction)
    }

    /// [`RobotModel::regressor`] from precomputed trigonometric terms of `q`
    /// (the same bits as from `q`).
    pub fn regressor_from_trig(
        &self,
        trig: &LegTrig,
        qd: &Vector4<f64>,
        v: &Vector4<f64>,
        a: &Vector4<f64>,
    ) -> Regressor {
        regressor_from_trig(trig, qd, v, a, self.params.gravity_z_m_per_s2, self.friction)
    }

    /// Kinetic plus potential energy (J).
    pub fn mechanical_energy(&self, q: &Vector4<f64>, qd: &Vector4<f64>) -> f64 {
        kinetic_energy(&self.theta, q, qd)
            + potential_energy(&self.theta, self.params.gravity_z_m_per_s2, q)
    }
}

#[cfg(test)]
mod tests;
