//! Robust tracking/impedance control (Thesis §5.2, eq. (5.5)-(5.19)).
//!
//! # The control law
//! The joints are split into `n_mc` *motion-controlled* (MC) joints, first,
//! and `n - n_mc` *impedance-controlled* (IC) joints, last (in the hip robot
//! q1, q2 are MC and q3, q4 IC). With the tracking error `q~ = q - q_d`:
//!
//! ```text
//! MC:  v = q_d' - Λ q~,            a = q_d'' - Λ q~',            r = q~' + Λ q~              (5.8)-(5.10)
//! IC:  v = q_d' - Λ q~ - F_r z,    a = q_d'' - Λ q~' - F_r z',   r = q~' + Λ q~ + F_r z      (5.11)-(5.13)
//!      z' = A z + K_p q~ + K_d q~' + K_f T_IC                                               (5.14)
//!      F_r = I^-1,  K_p = k + A I Λ,  K_d = b - I Λ + A I,  K_f = identity                  (5.15)-(5.17)
//! u = Y(q, q', v, a) Θ^ - K r + T                                                           (5.6)-(5.7)
//! Θ^ = Θ0 + δθ,  δθ = -ρ Y^T r / |Y^T r|  if |Y^T r| > ε,  else -(ρ/ε) Y^T r                (5.18)-(5.19)
//! ```
//!
//! # Conventions (documented choices)
//! - **External force.** `T_ext` is the external generalized force exactly as
//!   it appears on the left-hand side of (5.3), `M q'' + C q' + G + R + Te = u`
//!   (for ground contact `Te = -J^T F`, F the ground's force on the foot).
//!   `T_IC` is its IC part, so the target impedance (5.5)
//!   `I q~'' + b q~' + k q~ = -T_IC` is written in the same quantity the plant
//!   sees. As printed, (5.6)-(5.7) add `T_IC`, the external effects on the
//!   IC joints: [`ExternalCompensation::ImpedanceJointsOnly`] (the default)
//!   pads `T_IC` with zeros on the MC rows, so the hip slide and hip carry
//!   the ground load through their feedback. With
//!   [`ExternalCompensation::AllJoints`] the `T` of (5.6) is the whole
//!   measured `Te` (the MC joints then follow their trajectory "regardless
//!   of the force and torque requirements", Thesis §5.2); the load then
//!   cancels from the plant equation exactly and acts only through `z`.
//! - **K_f = identity.** Requiring `r -> 0` to reproduce (5.5): from `r = 0`,
//!   `z = -I (q~' + Λ q~)`; inserting in (5.14) with (5.15)-(5.17) gives
//!   `I q~'' + b q~' + k q~ = -K_f T_IC`, so (5.5) holds iff `K_f = 1`.
//! - **A.** Free in the thesis: on the manifold `r = 0` the error dynamics are
//!   `s² + (b/I) s + k/I` whatever `A` is (the characteristic polynomial of
//!   the `(q~, z)` system does not contain `A`). `A` only shapes the
//!   compensator's transient while `r != 0`. We take `A = -a` per IC joint
//!   with `a = 10 1/s` by default ([`DEFAULT_COMPENSATOR_RATE`]): slower than
//!   every passivity loop `K/M` of the hip robot, fast enough to forget an
//!   initial `z` within half a second, and it keeps `K_p = k - a I Λ` and
//!   `K_d = b - I Λ - a I` moderate for the gains of Table XIII.
//! - **ρ and ε.** Not given in the thesis. A single ball `|Θ - Θ0| <= ρ` is
//!   a poor uncertainty model for the hip robot: `|Θ0|` is dominated by the
//!   slide mass (52.5 kg) and friction (83 N), so a ρ covering 10 % of those
//!   lets the robust term move the foot parameters (Θ3, Θ8, Θ10 ≈ 0.04-0.1)
//!   by ±10 units, and outside the deadzone `|Y δθ| = ρ |Y|` reached 200 N m at
//!   the ankle in swing on the bundled stride. The default
//!   ([`RobustTerm::relative_to`]) therefore bounds each parameter,
//!   `|Θ_k - Θ0_k| <= ρ_k = 10 % |Θ0_k|` (an ellipsoid, see [`RobustTerm`]),
//!   which covers the ±10 % mass/inertia study; [`RobustTerm::new`] keeps the
//!   printed scalar form. With the deadzone, `V' <= -r^T K r + ε/4`, so `|r|`
//!   is ultimately bounded by `sqrt(ε / (4 K_min))`; inside the deadzone the
//!   term is a gain `Y diag(ρ_k²) Y^T / ε` on `r`. The default ε = 10 W
//!   ([`DEFAULT_EPSILON`]) makes that gain comparable with `K` on the slide
//!   (whose `|ρ_k Y_k|` is ~50 N) and negligible at the ankle; it bounds `|r|`
//!   by 0.13 1/s for `K_min = 150`.
//!
//! # References
//! - Thesis §5.2 (eq. (5.5)-(5.19)), after Azimi, Simon and Richter.
//! - M. W. Spong, "On the robust control of robot manipulators", IEEE TAC
//!   37(11), 1992 (the robust passivity-based term and its deadzone version).

use nalgebra::DMatrix;

use crate::error::{ControlError, check_len, check_positive};
use crate::plant::Plant;

/// Default compensator rate `a` in `A = -a` (1/s); see the module docs.
pub const DEFAULT_COMPENSATOR_RATE: f64 = 10.0;

/// Default ρ as a fraction of `|Θ0|`; see the module docs.
pub const DEFAULT_RHO_FRACTION: f64 = 0.1;

/// Default deadzone width ε of the per-parameter form (W); see the module docs.
pub const DEFAULT_EPSILON: f64 = 10.0;

/// The robust term (5.18)-(5.19): uncertainty bound ρ and deadzone ε.
///
/// Two forms:
/// - **scalar** ([`RobustTerm::new`]): exactly (5.19), for `|Θ - Θ0| <= ρ`;
/// - **per parameter** ([`RobustTerm::per_parameter`], and the default
///   [`RobustTerm::relative_to`]): for `Θ - Θ0 = diag(ρ_k) ψ`, `|ψ| <= 1`,
///   with `w = diag(ρ_k) Y^T r`,
///   `δθ = -diag(ρ_k) w / |w|` if `|w| > ε`, else `-diag(ρ_k) w / ε`.
///   With all `ρ_k = ρ` this is (5.19) with deadzone `ε / ρ`. The Lyapunov
///   argument is unchanged (`r^T Y (Θ~ + δθ) <= 0` outside the deadzone,
///   `V' <= -r^T K r + ε/4` inside), and `|w|` is a power (W).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobustTerm {
    rho: f64,
    epsilon: f64,
    bounds: Option<Vec<f64>>,
}

impl RobustTerm {
    /// A scalar robust term with bound `rho >= 0` (0 switches it off) and
    /// deadzone `epsilon > 0` (units of `|Y^T r|`), exactly (5.19).
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] for a negative or non-finite ρ or a
    /// non-positive ε.
    pub fn new(rho: f64, epsilon: f64) -> Result<Self, ControlError> {
        if !(rho.is_finite() && rho >= 0.0) {
            return Err(ControlError::InvalidParameter {
                parameter: "rho".into(),
                value: rho,
                reason: "must be finite and >= 0",
            });
        }
        check_positive("epsilon", epsilon)?;
        Ok(Self { rho, epsilon, bounds: None })
    }

    /// Per-parameter bounds `ρ_k >= 0` (units of each Θ_k) and a deadzone
    /// `epsilon > 0` on `|diag(ρ_k) Y^T r|` (W).
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] naming `rho[k]` or `epsilon`.
    pub fn per_parameter(bounds: Vec<f64>, epsilon: f64) -> Result<Self, ControlError> {
        for (k, &b) in bounds.iter().enumerate() {
            if !(b.is_finite() && b >= 0.0) {
                return Err(ControlError::InvalidParameter {
                    parameter: format!("rho[{k}]"),
                    value: b,
                    reason: "must be finite and >= 0",
                });
            }
        }
        check_positive("epsilon", epsilon)?;
        let rho = bounds.iter().map(|b| b * b).sum::<f64>().sqrt();
        Ok(Self { rho, epsilon, bounds: Some(bounds) })
    }

    /// The default: `ρ_k = fraction * |Θ0_k|` per parameter, ε =
    /// [`DEFAULT_EPSILON`] W.
    ///
    /// # Errors
    /// As [`RobustTerm::per_parameter`].
    pub fn relative_to(theta0: &[f64], fraction: f64) -> Result<Self, ControlError> {
        Self::per_parameter(theta0.iter().map(|t| fraction * t.abs()).collect(), DEFAULT_EPSILON)
    }

    /// No robust term (ρ = 0).
    pub fn off() -> Self {
        Self { rho: 0.0, epsilon: 1.0, bounds: None }
    }

    /// The bound on `|Θ - Θ0|` (scalar form), or the norm of the
    /// per-parameter bounds.
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// The per-parameter bounds, if any.
    pub fn bounds(&self) -> Option<&[f64]> {
        self.bounds.as_deref()
    }

    /// The deadzone width ε.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Writes δθ of (5.19) for `yt_r = Y^T r` into `out` (same length).
    pub fn delta_theta(&self, yt_r: &[f64], out: &mut [f64]) {
        match &self.bounds {
            None => {
                let norm = yt_r.iter().map(|x| x * x).sum::<f64>().sqrt();
                // (5.19): outside the deadzone -ρ w/|w|, inside -(ρ/ε) w.
                let scale =
                    if norm > self.epsilon { -self.rho / norm } else { -self.rho / self.epsilon };
                for (o, &x) in out.iter_mut().zip(yt_r) {
                    *o = scale * x;
                }
            }
            Some(b) => {
                let norm = yt_r.iter().zip(b).map(|(x, r)| (r * x) * (r * x)).sum::<f64>().sqrt();
                let scale = if norm > self.epsilon { -1.0 / norm } else { -1.0 / self.epsilon };
                for ((o, &x), r) in out.iter_mut().zip(yt_r).zip(b) {
                    *o = scale * r * r * x;
                }
            }
        }
    }
}

/// Which external loads the feedforward `T` of (5.6) compensates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ExternalCompensation {
    /// The whole measured `Te` on every joint: it cancels from the plant
    /// equation exactly and acts only through `z` (see the module docs).
    AllJoints,
    /// As printed in (5.6)-(5.7): only the IC joints' `T_IC` (MC entries
    /// zero); the MC joints carry the load through their feedback (default).
    #[default]
    ImpedanceJointsOnly,
}

/// Target impedance of one IC joint (5.5): `I q~'' + b q~' + k q~ = -T_IC`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Impedance {
    /// Desired inertia `I` (kg m² for a revolute joint).
    pub inertia: f64,
    /// Desired damping `b` (N m s/rad).
    pub damping: f64,
    /// Desired stiffness `k` (N m/rad).
    pub stiffness: f64,
}

/// The gains of one operating point: `Λ` and `K` for every joint, and the
/// target impedance of every IC joint.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GainSet {
    /// Diagonal of `Λ` (1/s), one per joint.
    pub lambda: Vec<f64>,
    /// Diagonal of `K` (N s/m or N m s/rad), one per joint.
    pub k: Vec<f64>,
    /// Target impedance, one per IC joint (joints `n_mc..n`).
    pub impedance: Vec<Impedance>,
}

impl GainSet {
    /// Checks lengths against a plant of `dof` joints with `n_mc` MC joints
    /// and that every gain is finite and positive.
    ///
    /// # Errors
    /// [`ControlError::DimensionMismatch`] or [`ControlError::InvalidParameter`]
    /// naming the gain (`lambda[2]`, `impedance[0].stiffness`, ...).
    pub fn validate(&self, dof: usize, n_mc: usize) -> Result<(), ControlError> {
        check_len("lambda", dof, self.lambda.len())?;
        check_len("k", dof, self.k.len())?;
        check_len("impedance", dof - n_mc, self.impedance.len())?;
        for (i, &l) in self.lambda.iter().enumerate() {
            check_positive(format!("lambda[{i}]"), l)?;
        }
        for (i, &k) in self.k.iter().enumerate() {
            check_positive(format!("k[{i}]"), k)?;
        }
        for (j, imp) in self.impedance.iter().enumerate() {
            check_positive(format!("impedance[{j}].inertia"), imp.inertia)?;
            check_positive(format!("impedance[{j}].damping"), imp.damping)?;
            check_positive(format!("impedance[{j}].stiffness"), imp.stiffness)?;
        }
        Ok(())
    }
}

/// The desired trajectory at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Desired<'a> {
    /// `q_d` (rad or m).
    pub q: &'a [f64],
    /// `q_d'`.
    pub qd: &'a [f64],
    /// `q_d''`.
    pub qdd: &'a [f64],
}

/// The non-switched part of the controller: Θ0, the robust term, `A`, the
/// MC/IC split and the compensation mode.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobustControlLaw {
    n: usize,
    n_mc: usize,
    theta0: Vec<f64>,
    robust: RobustTerm,
    compensator_rate: Vec<f64>,
    compensation: ExternalCompensation,
}

/// Intermediate values of one evaluation of the law, for logging and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct LawDiagnostics {
    /// The sliding variable `r` (5.10), (5.13).
    pub r: Vec<f64>,
    /// `|Y^T r|`.
    pub yt_r_norm: f64,
}

/// Work buffers for [`RobustControlLaw::evaluate`]; one per simulation thread.
#[derive(Debug, Clone)]
pub struct LawWork {
    y: DMatrix<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    r: Vec<f64>,
    w: Vec<f64>,
    dtheta: Vec<f64>,
}

impl LawWork {
    /// Buffers for `dof` joints and `param_count` parameters.
    pub fn new(dof: usize, param_count: usize) -> Self {
        Self {
            y: DMatrix::zeros(dof, param_count),
            v: vec![0.0; dof],
            a: vec![0.0; dof],
            r: vec![0.0; dof],
            w: vec![0.0; param_count],
            dtheta: vec![0.0; param_count],
        }
    }

    /// `r` of the last evaluation.
    pub fn r(&self) -> &[f64] {
        &self.r
    }

    /// `|Y^T r|` of the last evaluation.
    pub fn yt_r_norm(&self) -> f64 {
        self.w.iter().map(|x| x * x).sum::<f64>().sqrt()
    }
}

impl RobustControlLaw {
    /// Builds the law for a plant of `dof` joints whose first `n_mc` are
    /// motion controlled, with nominal parameters `theta0`.
    /// `A = -DEFAULT_COMPENSATOR_RATE` for every IC joint.
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] if `n_mc > dof` or Θ0 is not finite.
    ///
    /// # Example
    /// ```
    /// use controllers::robust::{RobustControlLaw, RobustTerm};
    /// let law = RobustControlLaw::new(2, 1, vec![1.0; 7], RobustTerm::off())?;
    /// assert_eq!(law.impedance_joints(), 1);
    /// # Ok::<(), controllers::ControlError>(())
    /// ```
    pub fn new(
        dof: usize,
        n_mc: usize,
        theta0: Vec<f64>,
        robust: RobustTerm,
    ) -> Result<Self, ControlError> {
        if n_mc > dof {
            return Err(ControlError::InvalidParameter {
                parameter: "n_mc".into(),
                value: n_mc as f64,
                reason: "more motion-controlled joints than joints",
            });
        }
        if let Some(i) = theta0.iter().position(|t| !t.is_finite()) {
            return Err(ControlError::InvalidParameter {
                parameter: format!("theta0[{i}]"),
                value: theta0[i],
                reason: "must be finite",
            });
        }
        Ok(Self {
            n: dof,
            n_mc,
            theta0,
            robust,
            compensator_rate: vec![DEFAULT_COMPENSATOR_RATE; dof - n_mc],
            compensation: ExternalCompensation::default(),
        })
    }

    /// Sets the compensator rates `a_j > 0` (`A = -diag(a)`, 1/s).
    ///
    /// # Errors
    /// Wrong length or a non-positive rate.
    pub fn with_compensator_rates(mut self, rates: Vec<f64>) -> Result<Self, ControlError> {
        check_len("compensator_rates", self.n - self.n_mc, rates.len())?;
        for (j, &a) in rates.iter().enumerate() {
            check_positive(format!("compensator_rates[{j}]"), a)?;
        }
        self.compensator_rate = rates;
        Ok(self)
    }

    /// Sets which external loads are compensated in (5.6).
    pub fn with_compensation(mut self, mode: ExternalCompensation) -> Self {
        self.compensation = mode;
        self
    }

    /// Which external loads are compensated in (5.6).
    pub fn compensation(&self) -> ExternalCompensation {
        self.compensation
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Number of MC joints (the first ones).
    pub fn motion_joints(&self) -> usize {
        self.n_mc
    }

    /// Number of IC joints (the last ones) = compensator states.
    pub fn impedance_joints(&self) -> usize {
        self.n - self.n_mc
    }

    /// The nominal parameters Θ0.
    pub fn theta0(&self) -> &[f64] {
        &self.theta0
    }

    /// The robust term.
    pub fn robust(&self) -> &RobustTerm {
        &self.robust
    }

    /// Compensator matrices of IC joint `j` for `gains`: `(A, K_p, K_d)` of
    /// (5.14), (5.16), (5.17) (`F_r = 1/I`, `K_f = 1`).
    pub fn compensator(&self, gains: &GainSet, j: usize) -> (f64, f64, f64) {
        let imp = gains.impedance[j];
        let lambda = gains.lambda[self.n_mc + j];
        let a = -self.compensator_rate[j];
        // (5.16) K_p = k + A I Λ; (5.17) K_d = b - I Λ + A I.
        let kp = imp.stiffness + a * imp.inertia * lambda;
        let kd = imp.damping - imp.inertia * lambda + a * imp.inertia;
        (a, kp, kd)
    }

    /// Evaluates the law: writes the control `u` (n) and the compensator
    /// derivative `z'` (n - n_mc), given the measured state `q, q'`, the
    /// compensator state `z`, and the measured external generalized force
    /// `t_ext` (n, the `Te` of (5.3)).
    ///
    /// Gains are taken as valid (see [`GainSet::validate`]); slices must have
    /// the plant's sizes.
    #[allow(clippy::too_many_arguments, reason = "one argument per signal of (5.6)-(5.14)")]
    pub fn evaluate<P: Plant + ?Sized>(
        &self,
        plant: &P,
        gains: &GainSet,
        q: &[f64],
        qd: &[f64],
        desired: Desired<'_>,
        z: &[f64],
        t_ext: &[f64],
        u: &mut [f64],
        z_dot: &mut [f64],
        work: &mut LawWork,
    ) {
        self.evaluate_held(plant, gains, q, qd, desired, z, t_ext, &[], u, z_dot, work);
    }

    /// [`RobustControlLaw::evaluate`] with the compensator of IC joint `j` held by
    /// the fraction `hold[j]` in `[0, 1]`: `z_j' = (1 - hold_j) (A z_j + K_p q~
    /// + K_d q~' + T_IC,j)`, and `a_j` of (5.12) uses that `z_j'`, so that the
    /// virtual acceleration stays the derivative of the virtual velocity and
    /// the other rows of `Y(q, q', v, a)` see no acceleration of a
    /// compensator that is not integrating. This is the conditional
    /// integration of anti-windup ([`crate::physics::AntiWindup`]). A `hold`
    /// shorter than the IC joints (e.g. empty) holds none of the rest; where
    /// every hold is 0 the arithmetic is exactly that of
    /// [`RobustControlLaw::evaluate`].
    #[allow(clippy::too_many_arguments, reason = "one argument per signal of (5.6)-(5.14)")]
    pub fn evaluate_held<P: Plant + ?Sized>(
        &self,
        plant: &P,
        gains: &GainSet,
        q: &[f64],
        qd: &[f64],
        desired: Desired<'_>,
        z: &[f64],
        t_ext: &[f64],
        hold: &[f64],
        u: &mut [f64],
        z_dot: &mut [f64],
        work: &mut LawWork,
    ) {
        let (n, n_mc) = (self.n, self.n_mc);
        for i in 0..n {
            let e = q[i] - desired.q[i];
            let ed = qd[i] - desired.qd[i];
            let lambda = gains.lambda[i];
            if i < n_mc {
                // (5.8)-(5.10)
                work.v[i] = desired.qd[i] - lambda * e;
                work.a[i] = desired.qdd[i] - lambda * ed;
                work.r[i] = ed + lambda * e;
            } else {
                let j = i - n_mc;
                let (a_c, kp, kd) = self.compensator(gains, j);
                let fr = 1.0 / gains.impedance[j].inertia; // (5.15)
                // (5.14) with K_f = 1, less the anti-windup hold.
                z_dot[j] = a_c * z[j] + kp * e + kd * ed + t_ext[i];
                if let Some(&h) = hold.get(j)
                    && h != 0.0
                {
                    z_dot[j] *= 1.0 - h;
                }
                // (5.11)-(5.13)
                work.v[i] = desired.qd[i] - lambda * e - fr * z[j];
                work.a[i] = desired.qdd[i] - lambda * ed - fr * z_dot[j];
                work.r[i] = ed + lambda * e + fr * z[j];
            }
        }
        plant.regressor(q, qd, &work.v, &work.a, &mut work.y);
        let p = self.theta0.len();
        // w = Y^T r
        for k in 0..p {
            let mut s = 0.0;
            for i in 0..n {
                s += work.y[(i, k)] * work.r[i];
            }
            work.w[k] = s;
        }
        self.robust.delta_theta(&work.w, &mut work.dtheta);
        // (5.7) u = Y (Θ0 + δθ) - K r + T
        for i in 0..n {
            let mut s = 0.0;
            for k in 0..p {
                s += work.y[(i, k)] * (self.theta0[k] + work.dtheta[k]);
            }
            let feedforward = match self.compensation {
                ExternalCompensation::AllJoints => t_ext[i],
                ExternalCompensation::ImpedanceJointsOnly if i >= n_mc => t_ext[i],
                ExternalCompensation::ImpedanceJointsOnly => 0.0,
            };
            u[i] = s - gains.k[i] * work.r[i] + feedforward;
        }
    }

    /// The compensator state that makes `r = 0` for IC joint `j`:
    /// `z = -I (q~' + Λ q~)` (used to start a simulation on the impedance
    /// manifold).
    pub fn z_on_manifold(&self, gains: &GainSet, j: usize, error: f64, error_rate: f64) -> f64 {
        let i = self.n_mc + j;
        -gains.impedance[j].inertia * (error_rate + gains.lambda[i] * error)
    }
}

#[cfg(test)]
mod tests {
    //! Closed-loop tests on the two-link arm. The reference is a pair of
    //! sinusoids of leg-like amplitude; every expected value comes from the
    //! theory (a closed-form step response or a Lyapunov bound), not from
    //! this code.
    use std::ops::ControlFlow;

    use super::*;
    use crate::sim::FixedGainLoop;
    use crate::toy::{TwoLinkArm, TwoLinkParams};

    fn reference(t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let w = 2.0 * std::f64::consts::PI;
        q[0] = -1.2 + 0.3 * (w * t).sin();
        qd[0] = 0.3 * w * (w * t).cos();
        qdd[0] = -0.3 * w * w * (w * t).sin();
        q[1] = 0.5 - 0.4 * (w * t).cos();
        qd[1] = 0.4 * w * (w * t).sin();
        qdd[1] = 0.4 * w * w * (w * t).cos();
    }

    fn no_load(_t: f64, _q: &[f64], _qd: &[f64], te: &mut [f64]) {
        te.fill(0.0);
    }

    fn motion_gains() -> GainSet {
        GainSet { lambda: vec![20.0, 20.0], k: vec![30.0, 15.0], impedance: vec![] }
    }

    /// Max |q - q_d| over t in [t_from, t_end] (both joints).
    fn max_error_after<P: Plant>(
        plant: &P,
        law: &RobustControlLaw,
        gains: &GainSet,
        y0: &[f64],
        t_from: f64,
        t_end: f64,
    ) -> f64 {
        let sys = FixedGainLoop::new(plant, law, gains, reference, no_load);
        let mut worst: f64 = 0.0;
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        ode::integrate_rk4(&sys, 0.0, y0, t_end, 1e-3, |t, y| {
            if t >= t_from {
                reference(t, &mut q, &mut qd, &mut qdd);
                worst = worst.max((y[0] - q[0]).abs()).max((y[1] - q[1]).abs());
            }
            ControlFlow::Continue(())
        })
        .unwrap();
        worst
    }

    #[test]
    fn exact_parameters_tracking_error_converges() {
        // Passivity: with Θ0 = Θ, M r' + (C + K) r = Y δθ and r^T Y δθ <= 0,
        // so r -> 0 exponentially and q~ -> 0 (rate min(Λ, K/M)). Starting
        // 0.2 rad off, after 3 s the error must be below 1e-6 rad.
        let arm = TwoLinkArm::new(TwoLinkParams::leg_like()).unwrap();
        let theta0 = arm.parameters().to_vec();
        for robust in [RobustTerm::off(), RobustTerm::relative_to(&theta0, 0.1).unwrap()] {
            let rho = robust.rho();
            let law = RobustControlLaw::new(2, 2, theta0.clone(), robust).unwrap();
            let y0 = [-1.0, 0.3, 0.0, 0.0];
            let err = max_error_after(&arm, &law, &motion_gains(), &y0, 3.0, 4.0);
            assert!(err < 1e-6, "rho = {rho}: error {err} rad after 3 s");
        }
    }

    #[test]
    fn robust_term_bounds_the_error_with_perturbed_parameters() {
        // The true arm is 10 % heavier (and then 10 % lighter) than the
        // controller believes. With ρ >= |Θ - Θ0| the deadzone law guarantees
        // |r|² <= ρ ε / (4 K_min) ultimately, hence |q~| <= |r|max / Λ.
        let nominal = TwoLinkArm::new(TwoLinkParams::leg_like()).unwrap();
        let theta0 = nominal.parameters().to_vec();
        for scale in [1.1, 0.9] {
            let truth = TwoLinkArm::new(TwoLinkParams::leg_like().with_mass_scale(scale)).unwrap();
            let mismatch: f64 = theta0
                .iter()
                .zip(truth.parameters())
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            let robust = RobustTerm::new(1.05 * mismatch, 0.05).unwrap();
            assert!(robust.rho() >= mismatch);
            let gains = motion_gains();
            let y0 = [-1.2, 0.1, 0.0, 0.0];
            let law_off = RobustControlLaw::new(2, 2, theta0.clone(), RobustTerm::off()).unwrap();
            let law_on = RobustControlLaw::new(2, 2, theta0.clone(), robust.clone()).unwrap();
            let err_off = max_error_after(&truth, &law_off, &gains, &y0, 2.0, 4.0);
            let err_on = max_error_after(&truth, &law_on, &gains, &y0, 2.0, 4.0);
            let k_min = 15.0;
            let r_bound = (robust.rho() * robust.epsilon() / (4.0 * k_min)).sqrt();
            // |q~| from r through q~' + Λ q~ = r: |q~| <= r_bound / Λ after transients.
            let q_bound = r_bound / 20.0;
            assert!(
                err_on <= q_bound,
                "scale {scale}: error {err_on} rad > Lyapunov bound {q_bound}"
            );
            assert!(
                err_on < err_off,
                "scale {scale}: robust {err_on} not better than nominal {err_off}"
            );
        }
    }

    #[test]
    fn impedance_joint_reproduces_the_target_impedance() {
        // Joint 1 MC, joint 2 IC. A constant external torque Te2 = T0 acts
        // from t = 0 and the reference of joint 2 is constant. Started on
        // r = 0 with exact parameters, r stays 0, so the error obeys (5.5):
        // I e'' + b e' + k e = -T0, e(0) = e0, e'(0) = 0, whose closed form is
        // e(t) = e_ss + (e0 - e_ss) exp(-ζ ω t) (cos ω_d t + ζ ω / ω_d sin ω_d t),
        // e_ss = -T0 / k.
        let arm = TwoLinkArm::new(TwoLinkParams::leg_like()).unwrap();
        let law = RobustControlLaw::new(
            2,
            1,
            arm.parameters().to_vec(),
            RobustTerm::relative_to(arm.parameters(), 0.1).unwrap(),
        )
        .unwrap()
        // The MC joint's 5 N load is fed forward too, so it tracks exactly
        // and the IC joint sees only its own load.
        .with_compensation(ExternalCompensation::AllJoints);
        let imp = Impedance { inertia: 0.5, damping: 4.0, stiffness: 200.0 };
        let gains = GainSet { lambda: vec![20.0, 30.0], k: vec![30.0, 10.0], impedance: vec![imp] };
        gains.validate(2, 1).unwrap();
        let t0 = 3.0;
        let q2_ref = 0.6;
        let reference = |t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]| {
            q[0] = -1.2 + 0.2 * t.sin();
            qd[0] = 0.2 * t.cos();
            qdd[0] = -0.2 * t.sin();
            q[1] = q2_ref;
            qd[1] = 0.0;
            qdd[1] = 0.0;
        };
        let load = |_t: f64, _q: &[f64], _qd: &[f64], te: &mut [f64]| {
            te[0] = 5.0;
            te[1] = t0;
        };
        let sys = FixedGainLoop::new(&arm, &law, &gains, reference, load);
        let e0 = 0.05;
        let z0 = law.z_on_manifold(&gains, 0, e0, 0.0);
        let y0 = [-1.2, q2_ref + e0, 0.2, 0.0, z0];
        let omega = (imp.stiffness / imp.inertia).sqrt();
        let zeta = imp.damping / (2.0 * (imp.stiffness * imp.inertia).sqrt());
        let omega_d = omega * (1.0 - zeta * zeta).sqrt();
        let e_ss = -t0 / imp.stiffness;
        let exact = |t: f64| {
            e_ss + (e0 - e_ss)
                * (-zeta * omega * t).exp()
                * ((omega_d * t).cos() + zeta * omega / omega_d * (omega_d * t).sin())
        };
        let mut worst: f64 = 0.0;
        ode::integrate_rk4(&sys, 0.0, &y0, 2.0, 1e-4, |t, y| {
            worst = worst.max((y[1] - q2_ref - exact(t)).abs());
            ControlFlow::Continue(())
        })
        .unwrap();
        // The response swings by ~0.065 rad; a wrong K_p, K_d or K_f shows up
        // at that scale, integration error is below 1e-9.
        assert!(worst < 1e-7, "impedance response differs from (5.5) by {worst} rad");
    }

    #[test]
    fn k_f_other_than_identity_would_break_the_impedance() {
        // Sanity of the derivation: the steady state of the IC joint under a
        // constant load is -T0/k only because K_f = 1; check the steady state
        // from a generic start (r != 0) for two loads, with the robust term on.
        let arm = TwoLinkArm::new(TwoLinkParams::leg_like()).unwrap();
        let law = RobustControlLaw::new(
            2,
            1,
            arm.parameters().to_vec(),
            RobustTerm::relative_to(arm.parameters(), 0.1).unwrap(),
        )
        .unwrap();
        let imp = Impedance { inertia: 0.2, damping: 6.0, stiffness: 300.0 };
        let gains = GainSet { lambda: vec![20.0, 25.0], k: vec![30.0, 10.0], impedance: vec![imp] };
        for t_load in [2.0, -4.0] {
            let reference = |_t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]| {
                q.copy_from_slice(&[-1.0, 0.4]);
                qd.fill(0.0);
                qdd.fill(0.0);
            };
            let load = move |_t: f64, _q: &[f64], _qd: &[f64], te: &mut [f64]| {
                te[0] = 0.0;
                te[1] = t_load;
            };
            let sys = FixedGainLoop::new(&arm, &law, &gains, reference, load);
            let run =
                ode::integrate_rk4(&sys, 0.0, &[-1.0, 0.5, 0.0, 0.0, 0.0], 6.0, 1e-3, |_, _| {
                    ControlFlow::Continue(())
                })
                .unwrap();
            let e = run.y_final[1] - 0.4;
            approx::assert_abs_diff_eq!(e, -t_load / imp.stiffness, epsilon = 1e-6);
        }
    }

    #[test]
    fn deadzone_term_is_continuous_at_epsilon() {
        let term = RobustTerm::new(2.0, 0.5).unwrap();
        let (mut inside, mut outside) = ([0.0; 2], [0.0; 2]);
        term.delta_theta(&[0.3, 0.4 - 1e-12], &mut inside);
        term.delta_theta(&[0.3, 0.4 + 1e-12], &mut outside);
        for k in 0..2 {
            approx::assert_abs_diff_eq!(inside[k], outside[k], epsilon = 1e-9);
        }
        // Outside the deadzone |δθ| = ρ.
        term.delta_theta(&[3.0, 4.0], &mut outside);
        approx::assert_abs_diff_eq!(outside[0], -1.2, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(outside[1], -1.6, epsilon = 1e-12);
    }

    #[test]
    fn uniform_per_parameter_bounds_are_the_printed_law_with_scaled_deadzone() {
        // diag(ρ) with all ρ_k = ρ and deadzone ε equals (5.19) with ε/ρ,
        // inside and outside the deadzone.
        let (rho, eps) = (2.5, 3.0);
        let per = RobustTerm::per_parameter(vec![rho; 3], eps).unwrap();
        let scalar = RobustTerm::new(rho, eps / rho).unwrap();
        for w in [[0.1, -0.2, 0.3], [3.0, -4.0, 12.0]] {
            let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
            per.delta_theta(&w, &mut a);
            scalar.delta_theta(&w, &mut b);
            for k in 0..3 {
                approx::assert_relative_eq!(a[k], b[k], max_relative = 1e-12);
            }
        }
        assert!(
            matches!(RobustTerm::per_parameter(vec![1.0, -1.0], 1.0), Err(ControlError::InvalidParameter { parameter, .. }) if parameter == "rho[1]")
        );
    }

    #[test]
    fn invalid_settings_are_typed_errors() {
        assert!(
            matches!(RobustTerm::new(-1.0, 1.0), Err(ControlError::InvalidParameter { parameter, .. }) if parameter == "rho")
        );
        assert!(
            matches!(RobustTerm::new(1.0, 0.0), Err(ControlError::InvalidParameter { parameter, .. }) if parameter == "epsilon")
        );
        let bad = GainSet {
            lambda: vec![1.0, 1.0],
            k: vec![1.0, 1.0],
            impedance: vec![Impedance { inertia: 0.0, damping: 1.0, stiffness: 1.0 }],
        };
        assert!(
            matches!(bad.validate(2, 1), Err(ControlError::InvalidParameter { parameter, .. }) if parameter == "impedance[0].inertia")
        );
        assert!(matches!(
            motion_gains().validate(3, 1),
            Err(ControlError::DimensionMismatch { what: "lambda", .. })
        ));
    }
}
