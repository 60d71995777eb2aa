//! The three actuator models of thesis §3.1.2 as hand-derived state
//! equations, and the u-inversion of §3.2 / Appendix C for each.
//!
//! State `x = (phi_k, theta_m', q_C)`: knee angle (rad), motor speed (rad/s),
//! capacitor charge (C). Input: knee moment `M_k(t)` (N m, the SE of
//! Figure 13) and converter ratio `u(t)` (the MTF). With `J = J_m + m eta l^2`:
//!
//! - basic, (3.7)-(3.9) (`eta = 1`, `Phi = 0`);
//! - complex friction, (3.12)-(3.14) with (3.10)-(3.11) (`eta = 1`);
//! - generalized friction, (3.20)-(3.22) (`Phi = 0`):
//!
//! ```text
//! phi_k'    = G l theta_m'
//! theta_m'' = (eta l G M_k - eta l G K phi_k - alpha^2/R theta_m' + alpha u q_C/(R C) - Phi(theta_m')) / J
//! i_C       = alpha u theta_m'/R - u^2 q_C/(R C)
//! ```
//!
//! # The efficiency switch (generalized friction) and its algebraic loop
//! The thesis switches `eta = 0.9` when power flows through the screw TF from
//! the nut to the motor (back-driving) and `eta = 1/0.9` when the motor drives
//! the screw; that power depends on `theta_m''`, which depends on `eta`. The
//! loop resolves in closed form: the nut-side effort of the TF (Appendix E,
//! `e6 = G (M_k - K phi_k) - m l theta_m''`) is
//! `e6 = (J_m F - m l E) / (J_m + m eta l^2)` with `F = G (M_k - K phi_k)` and
//! `E = -alpha^2/R theta_m' + alpha u q_C/(R C)`, whose sign does **not**
//! depend on `eta`. So `eta` is chosen from `sign((J_m F - m l E) theta_m')`:
//! both branches are evaluated implicitly and the consistent one is kept,
//! exactly, without the thesis' one-sample delay (which started at `eta = 1`).
//!
//! # u-inversion (Appendix C)
//! From the reference `phi_k, phi_k', phi_k''`: `theta_m' = phi_k'/(G l)`,
//! `theta_m'' = (phi_k'' - phi_k'^2 (dG/dphi)/G)/(G l)`, then (C.9)
//! `w = u q_C = (R C/alpha) (J theta_m'' - eta l G (M_k - K phi_k) +
//! alpha^2/R theta_m' + Phi(theta_m'))`, (C.8)
//! `q_C^2(t) = q_C0^2 + 2 int(-w^2/(R C) + alpha w theta_m'/R)`, and
//! `u = w / q_C`. Feasible only while `q_C^2 > 0` and `|u| <= 1` (§3.3.1).
//! For the complex and generalized models the final step differs only by
//! `Phi` and `eta`, as the thesis says; `eta` in the inversion is fixed by
//! the sign of the reference power through the TF, which is known.

use crate::error::{ActuatorError, Infeasibility};
use crate::geometry::{CrankSlider, Modulus};
use crate::params::{ComplexFrictionParams, DesignParams, FixedParams};
use crate::reference::KneeSample;

/// Ballscrew efficiency of the generalized friction model (manufacturer's
/// 90 %, thesis §3.1.2).
pub const GENERALIZED_SCREW_EFFICIENCY: f64 = 0.9;

/// Which friction model the ballscrew has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Friction {
    /// Basic model, Figure 13: an ideal screw.
    None,
    /// Complex friction, Figure 15: Coulomb torque (3.10)-(3.11) from the preload.
    Complex(ComplexFrictionParams),
    /// Generalized friction, Appendix E: efficiency `eta` and `1/eta`.
    Generalized {
        /// Screw efficiency (0, 1], 0.9 in the thesis.
        efficiency: f64,
    },
}

/// Short name of each model, for reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ModelKind {
    /// (3.7)-(3.9).
    Basic,
    /// (3.12)-(3.14).
    ComplexFriction,
    /// (3.20)-(3.22).
    GeneralizedFriction,
}

impl ModelKind {
    /// Lower-case name (`basic`, `complex`, `generalized`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Basic => "basic",
            Self::ComplexFriction => "complex",
            Self::GeneralizedFriction => "generalized",
        }
    }
}

/// The model state (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorState {
    /// Knee flexion angle phi_k (rad).
    pub knee_angle_rad: f64,
    /// Motor speed theta_m' (rad/s).
    pub motor_speed_rad_per_s: f64,
    /// Capacitor charge q_C (C).
    pub capacitor_charge_c: f64,
}

/// State derivative and the efforts and flows behind it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Evaluation {
    /// phi_k' (rad/s).
    pub knee_velocity_rad_per_s: f64,
    /// theta_m'' (rad/s^2).
    pub motor_acceleration_rad_per_s2: f64,
    /// i_C = q_C' (A).
    pub capacitor_current_a: f64,
    /// Crank-slider modulus G (rad/m).
    pub modulus_rad_per_m: f64,
    /// Crank-slider output force `G (M_k - K phi_k)` (N): the axial force
    /// of thesis eq. (3.25) (it includes the nut's inertial force).
    pub axial_force_n: f64,
    /// Force on the screw TF at the nut side, `e6` of Appendices B-E (N).
    pub screw_force_n: f64,
    /// Screw efficiency used (1 for the basic and complex models).
    pub eta: f64,
    /// Friction torque `Phi(theta_m')` (N m), complex model only.
    pub friction_torque_nm: f64,
    /// Armature current `(alpha theta_m' - u q_C/C)/R` (A).
    pub armature_current_a: f64,
}

/// The result of the inversion at one time: the quantities of (C.8)-(C.9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InversionTerms {
    /// `w = u q_C` of (C.9) (C).
    pub u_times_charge_c: f64,
    /// `d(q_C^2)/dt` of (C.8) (C^2/s).
    pub charge_squared_rate: f64,
    /// Reference motor speed `phi_k'/(G l)` (rad/s).
    pub motor_speed_rad_per_s: f64,
    /// Reference motor acceleration (rad/s^2).
    pub motor_acceleration_rad_per_s2: f64,
}

/// One actuator: fixed and designed parameters plus a friction model, with
/// the derived constants the equations need.
///
/// # Example
/// The three models of Ch. III at one design: friction can only lose
/// charge, so the basic model's gain bounds the other two.
/// ```
/// use actuator::model::Actuator;
/// use actuator::params::DesignParams;
/// use actuator::simulate::charge_gain;
/// use actuator::reference::{KneeSample, StrideReference};
/// // A smooth stand-in knee stride (1 s, 50 samples); real studies take the
/// // knee stride of a trial (`studies::knee_stride`).
/// let w = 2.0 * std::f64::consts::PI;
/// let stride = StrideReference::from_fn(0.0, 1.0, 50, 8, |t| KneeSample {
///     knee_angle_rad: 0.6 + 0.45 * (w * t).sin(),
///     knee_velocity_rad_per_s: 0.45 * w * (w * t).cos(),
///     knee_acceleration_rad_per_s2: -0.45 * w * w * (w * t).sin(),
///     knee_moment_nm: 35.0 * (w * t + 0.6).sin() - 8.0,
/// })?;
/// let design = DesignParams { initial_charge_c: 12000.0, ..DesignParams::table_iv() };
/// let basic = charge_gain(&Actuator::basic(design)?, &stride)?;
/// let generalized = charge_gain(&Actuator::generalized(design)?, &stride)?;
/// assert!(generalized < basic, "friction loses charge: {generalized} vs {basic} C");
/// # Ok::<(), actuator::ActuatorError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Actuator {
    fixed: FixedParams,
    design: DesignParams,
    friction: Friction,
    geometry: CrankSlider,
    lead: f64,
    /// Friction torque magnitudes on extension / compression (N m).
    tau_extension: f64,
    tau_compression: f64,
    k: Constants,
}

/// Derived constants, precomputed so the hot path has few divisions.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Constants {
    alpha: f64,
    jm: f64,
    m: f64,
    l: f64,
    spring: f64,
    inv_c: f64,
    inv_r: f64,
    alpha2_over_r: f64,
    alpha_over_rc: f64,
    rc_over_alpha: f64,
    inv_l: f64,
    /// 1/(a d), and the geometry terms of (3.4).
    inv_ad: f64,
    two_ad: f64,
    s_const: f64,
    c_cos_gamma: f64,
    pi_minus_phi_l: f64,
    /// sin and cos of `pi - phi_l`, so that `theta2 = (pi - phi_l) - phi_k`
    /// has its sine and cosine by angle addition from those of `phi_k`.
    sin_p: f64,
    cos_p: f64,
    /// eta when back-driven / driven (1, 1 without generalized friction).
    eta_back: f64,
    eta_driven: f64,
    /// 1/(J_m + m eta l^2) for the two etas.
    inv_j_back: f64,
    inv_j_driven: f64,
}

impl Actuator {
    /// Build and validate an actuator.
    ///
    /// # Errors
    /// [`ActuatorError::InvalidParameter`] naming the first bad parameter.
    ///
    /// # Example
    /// ```
    /// use actuator::model::{Actuator, Friction};
    /// use actuator::params::{DesignParams, FixedParams};
    /// let act = Actuator::new(FixedParams::table_i(), DesignParams::table_iv(), Friction::None).unwrap();
    /// assert!(act.lead_m_per_rad() > 8.0e-4);
    /// ```
    pub fn new(
        fixed: FixedParams,
        design: DesignParams,
        friction: Friction,
    ) -> Result<Self, ActuatorError> {
        fixed.validate()?;
        design.validate()?;
        let lead = design.lead_m_per_rad();
        let (mut tau_extension, mut tau_compression) = (0.0, 0.0);
        match friction {
            Friction::None => {}
            Friction::Complex(p) => {
                p.validate()?;
                tau_extension = p.torque_magnitude_nm(lead, true);
                tau_compression = p.torque_magnitude_nm(lead, false);
                if !(tau_extension.is_finite() && tau_compression.is_finite()) {
                    return Err(ActuatorError::InvalidParameter {
                        parameter: "lead_mm_per_rev",
                        value: design.lead_mm_per_rev,
                        reason: "makes the denominator of (3.11) vanish",
                    });
                }
            }
            Friction::Generalized { efficiency } => {
                if !(efficiency.is_finite() && efficiency > 0.0 && efficiency <= 1.0) {
                    return Err(ActuatorError::InvalidParameter {
                        parameter: "efficiency",
                        value: efficiency,
                        reason: "must be in (0, 1]",
                    });
                }
            }
        }
        let geometry = CrankSlider {
            a_m: design.link_a_m,
            c_m: fixed.link_c_m,
            d_m: design.link_d_m,
            gamma_rad: design.gamma_rad,
            phi_l_rad: design.phi_l_rad,
        };
        let (alpha, r, c) =
            (fixed.motor_constant_nm_per_a, fixed.armature_resistance_ohm, design.capacitance_f);
        let (jm, m) = (fixed.motor_inertia_kg_m2, fixed.nut_mass_kg);
        let (eta_back, eta_driven) = match friction {
            Friction::Generalized { efficiency } => (efficiency, 1.0 / efficiency),
            _ => (1.0, 1.0),
        };
        let (a, d, cl) = (design.link_a_m, design.link_d_m, fixed.link_c_m);
        let sg = design.gamma_rad.sin();
        let k = Constants {
            alpha,
            jm,
            m,
            l: lead,
            spring: design.spring_stiffness_nm_per_rad,
            inv_c: 1.0 / c,
            inv_r: 1.0 / r,
            alpha2_over_r: alpha * alpha / r,
            alpha_over_rc: alpha / (r * c),
            rc_over_alpha: r * c / alpha,
            inv_l: 1.0 / lead,
            inv_ad: 1.0 / (a * d),
            two_ad: 2.0 * a * d,
            s_const: a * a + d * d - cl * cl * sg * sg,
            c_cos_gamma: cl * design.gamma_rad.cos(),
            pi_minus_phi_l: std::f64::consts::PI - design.phi_l_rad,
            sin_p: (std::f64::consts::PI - design.phi_l_rad).sin(),
            cos_p: (std::f64::consts::PI - design.phi_l_rad).cos(),
            eta_back,
            eta_driven,
            inv_j_back: 1.0 / (jm + m * eta_back * lead * lead),
            inv_j_driven: 1.0 / (jm + m * eta_driven * lead * lead),
        };
        Ok(Self { fixed, design, friction, geometry, lead, tau_extension, tau_compression, k })
    }

    /// The basic model (Figure 13) with Table I.
    pub fn basic(design: DesignParams) -> Result<Self, ActuatorError> {
        Self::new(FixedParams::table_i(), design, Friction::None)
    }

    /// The complex friction model (Figure 15) with Table I and the Nook
    /// screw of §3.3.2 at the given preload (N).
    pub fn complex(design: DesignParams, preload_n: f64) -> Result<Self, ActuatorError> {
        Self::new(
            FixedParams::table_i(),
            design,
            Friction::Complex(ComplexFrictionParams::nook_powertrac_0631(preload_n)),
        )
    }

    /// The generalized friction model (Appendix E) with Table I and 90 %.
    pub fn generalized(design: DesignParams) -> Result<Self, ActuatorError> {
        Self::new(
            FixedParams::table_i(),
            design,
            Friction::Generalized { efficiency: GENERALIZED_SCREW_EFFICIENCY },
        )
    }

    /// Which model this is.
    pub fn kind(&self) -> ModelKind {
        match self.friction {
            Friction::None => ModelKind::Basic,
            Friction::Complex(_) => ModelKind::ComplexFriction,
            Friction::Generalized { .. } => ModelKind::GeneralizedFriction,
        }
    }
    /// Fixed parameters.
    pub fn fixed(&self) -> &FixedParams {
        &self.fixed
    }
    /// Designed parameters.
    pub fn design(&self) -> &DesignParams {
        &self.design
    }
    /// Friction model.
    pub fn friction(&self) -> &Friction {
        &self.friction
    }
    /// Crank-slider geometry.
    pub fn geometry(&self) -> &CrankSlider {
        &self.geometry
    }
    /// Screw lead l (m/rad).
    pub fn lead_m_per_rad(&self) -> f64 {
        self.lead
    }

    /// Coulomb friction torque of thesis eqs. (3.10)-(3.11):
    /// `Phi(theta_m') = |tau_fric| sign(theta_m')`; zero for the other
    /// models and at `theta_m' = 0`.
    ///
    /// Extension (upper signs of (3.11)) is **physical** screw lengthening.
    /// For the thesis' mechanism `theta2 = pi - phi_l - phi_k` lies in
    /// `(0, pi)`, where `db/dphi_k = -a d sin(theta2)/b < 0`: the screw
    /// lengthens when the knee extends, `phi_k' < 0`, i.e. `theta_m' < 0`
    /// with the positive `G` of (3.6). So `theta_m' < 0` uses the extension
    /// torque and `theta_m' > 0` the compression torque. This is also the only
    /// assignment that reproduces §3.3.2 (0.2618 C against 0.2620 C, lowest
    /// efficiency 97.0 %); the other gives 0.2585 C and 95.9 % (see
    /// `docs/chapter3.md`).
    #[inline]
    pub fn friction_torque_nm(&self, motor_speed_rad_per_s: f64) -> f64 {
        if motor_speed_rad_per_s > 0.0 {
            self.tau_compression
        } else if motor_speed_rad_per_s < 0.0 {
            -self.tau_extension
        } else {
            0.0
        }
    }

    /// Crank-slider modulus at a knee angle, with feasibility.
    #[inline]
    pub fn modulus(&self, knee_angle_rad: f64) -> Result<Modulus, Infeasibility> {
        self.geometry.modulus(knee_angle_rad)
    }

    /// `G` alone at a knee angle: the plant's hot path (one `sin_cos`, one
    /// `sqrt`, one division); same value and checks as [`Self::modulus`].
    #[inline(always)]
    fn g_only(&self, knee_angle_rad: f64, anchor: Option<&Anchor>) -> Result<f64, Infeasibility> {
        let k = &self.k;
        let theta2 = k.pi_minus_phi_l - knee_angle_rad;
        let (sn, cs) = match anchor {
            Some(a) => {
                if let Some(g) = a.g_near(knee_angle_rad) {
                    return Ok(g);
                }
                a.sin_cos_theta2(knee_angle_rad).unwrap_or_else(|| theta2.sin_cos())
            }
            None => theta2.sin_cos(),
        };
        let s = k.s_const - k.two_ad * cs;
        if s.is_nan() || s <= 0.0 || sn * sn <= 0.0 {
            return Err(self.modulus(knee_angle_rad).err().unwrap_or(
                Infeasibility::ModulusNotReal { theta2_rad: theta2, acos_argument: -cs },
            ));
        }
        Ok(s.sqrt() * k.inv_ad / sn.abs())
    }

    /// `G` and `dG/dphi_k` at a knee angle from the precomputed constants
    /// (one `sin_cos`, one `sqrt`): the same values and checks as
    /// [`Self::modulus`] (which recomputes `sin`/`cos` of `gamma` each call),
    /// for the reference side of the hot path.
    #[inline]
    #[cfg(test)]
    fn g_and_slope(&self, knee_angle_rad: f64) -> Result<(f64, f64), Infeasibility> {
        let theta2 = self.k.pi_minus_phi_l - knee_angle_rad;
        self.g_slope_from(knee_angle_rad, theta2.sin_cos()).map(|m| (m.g, m.dg_dphi))
    }

    /// `G`, `dG/dphi` and the reciprocals the reference side needs, from
    /// `sin`, `cos` of `theta2` (the checks of [`Self::modulus`]): one
    /// `sqrt` and two divisions.
    #[inline]
    fn g_slope_from(
        &self,
        knee_angle_rad: f64,
        (sn, cs): (f64, f64),
    ) -> Result<ModulusTerms, Infeasibility> {
        let k = &self.k;
        let s = k.s_const - k.two_ad * cs;
        if s.is_nan() || s <= 0.0 || sn * sn <= 0.0 {
            let theta2 = k.pi_minus_phi_l - knee_angle_rad;
            return self.modulus(knee_angle_rad).map(|m| {
                let (sn, cs) = theta2.sin_cos();
                let s = k.s_const - k.two_ad * cs;
                ModulusTerms {
                    g: m.g_rad_per_m,
                    inv_g: 1.0 / m.g_rad_per_m,
                    dg_dphi: m.dg_dphi_per_m,
                    sin_theta2: sn,
                    cos_theta2: cs,
                    inv_s: 1.0 / s,
                    inv_sin_theta2: 1.0 / sn,
                }
            });
        }
        let inv_root = 1.0 / s.sqrt();
        let inv_sn = 1.0 / sn;
        let root = s * inv_root;
        let g = root * k.inv_ad * inv_sn.abs();
        // dG/dtheta2 = sgn(sin) (1/sqrt(S) - sqrt(S) cos/(a d sin^2)), dG/dphi = -dG/dtheta2.
        let dg_dtheta2 = sn.signum() * (inv_root - root * cs * k.inv_ad * inv_sn * inv_sn);
        Ok(ModulusTerms {
            g,
            inv_g: inv_root * (0.5 * k.two_ad) * sn.abs(),
            dg_dphi: -dg_dtheta2,
            sin_theta2: sn,
            cos_theta2: cs,
            inv_s: inv_root * inv_root,
            inv_sin_theta2: inv_sn,
        })
    }

    /// The state equations of this model at one state (thesis eqs.
    /// (3.7)-(3.9), (3.12)-(3.14) or (3.20)-(3.22); see the module doc).
    ///
    /// # Errors
    /// [`Infeasibility`] if the geometry is infeasible at this knee angle.
    #[inline]
    pub fn evaluate(
        &self,
        state: &ActuatorState,
        knee_moment_nm: f64,
        u: f64,
    ) -> Result<Evaluation, Infeasibility> {
        self.evaluate_on_branch(state, knee_moment_nm, u, None, None)
    }

    /// [`Self::evaluate`] with the switch branch optionally imposed:
    /// `Some(true)` = the model's switching function is positive (complex:
    /// `theta_m' > 0`, compression torque; generalized: back-driven,
    /// `eta = 0.9`), `Some(false)` the other side, `None` = chosen from the
    /// state. A stride simulation imposes the branch of the reference on
    /// each sub-step between the located switch instants, so that every RK4
    /// stage of a sub-step sees one smooth right-hand side
    /// ([`crate::simulate`]).
    #[inline(always)]
    pub(crate) fn evaluate_on_branch(
        &self,
        state: &ActuatorState,
        knee_moment_nm: f64,
        u: f64,
        branch: Option<bool>,
        anchor: Option<&Anchor>,
    ) -> Result<Evaluation, Infeasibility> {
        let k = &self.k;
        let phi = state.knee_angle_rad;
        let omega = state.motor_speed_rad_per_s;
        let q = state.capacitor_charge_c;
        let g = self.g_only(phi, anchor)?;
        let axial = g * (knee_moment_nm - k.spring * phi);
        let friction = match branch {
            None => self.friction_torque_nm(omega),
            Some(positive) => self.friction_on_branch(positive),
        };
        // Electrical torque on the motor junction (and, complex model, the friction R):
        let electrical = -k.alpha2_over_r * omega + k.alpha_over_rc * u * q - friction;
        // eta from the sign of e6 * l * omega, e6 = (J_m F - m l E)/(J_m + m eta l^2),
        // whose sign does not depend on eta.
        let back = branch.unwrap_or((k.jm * axial - k.m * k.l * electrical) * omega >= 0.0);
        let (eta, inv_j) =
            if back { (k.eta_back, k.inv_j_back) } else { (k.eta_driven, k.inv_j_driven) };
        // (3.8) / (3.13) / (3.21):
        let accel = (eta * k.l * axial + electrical) * inv_j;
        let armature = (k.alpha * omega - u * q * k.inv_c) * k.inv_r;
        Ok(Evaluation {
            knee_velocity_rad_per_s: g * k.l * omega, // (3.7)
            motor_acceleration_rad_per_s2: accel,
            capacitor_current_a: u * armature, // (3.9) = alpha u w/R - u^2 q/(R C)
            modulus_rad_per_m: g,
            axial_force_n: axial,
            screw_force_n: axial - k.m * k.l * accel,
            eta,
            friction_torque_nm: friction,
            armature_current_a: armature,
        })
    }

    /// The u-inversion terms (Appendix C, (C.8)-(C.9)) at one reference sample.
    ///
    /// # Errors
    /// [`Infeasibility`] if the geometry is infeasible at the reference angle.
    #[inline]
    pub fn inversion_terms(&self, reference: &KneeSample) -> Result<InversionTerms, Infeasibility> {
        self.inversion_terms_on_branch(reference, None)
    }

    /// Friction torque on an imposed branch (see [`Self::evaluate_on_branch`]).
    #[inline]
    fn friction_on_branch(&self, positive: bool) -> f64 {
        if positive { self.tau_compression } else { -self.tau_extension }
    }

    /// The switching function of this model along the reference, as its two
    /// factors `(theta_m', e6)`: the branch is `theta_m' > 0` (complex) or
    /// `e6 theta_m' >= 0` (generalized, `e6 = G (M_k - K phi_k) - m l
    /// theta_m''` the nut-side screw force). `None` for the basic model,
    /// which has no switch. Both factors are smooth functions of time on a
    /// smooth reference, so their roots are the switch instants.
    ///
    /// # Errors
    /// [`Infeasibility`] if the geometry is infeasible at the reference angle.
    #[inline]
    pub fn switching_factors(
        &self,
        reference: &KneeSample,
    ) -> Result<Option<(f64, f64)>, Infeasibility> {
        match self.friction {
            Friction::None => Ok(None),
            _ => Ok(self.reference_terms(reference)?.switching_factors),
        }
    }

    /// Everything the inversion and the switch location need from one
    /// reference sample (one `sin_cos`, one `sqrt`): a stride simulation
    /// computes it once per half-step sample and design ([`crate::simulate`]).
    ///
    /// # Errors
    /// [`Infeasibility`] if the geometry is infeasible at the reference angle.
    #[inline]
    pub(crate) fn reference_terms(
        &self,
        reference: &KneeSample,
    ) -> Result<ReferenceTerms, Infeasibility> {
        let theta2 = self.k.pi_minus_phi_l - reference.knee_angle_rad;
        self.reference_terms_from(reference, theta2.sin_cos())
    }

    /// [`Self::reference_terms`] at a grid sample whose knee angle has the
    /// precomputed (design-independent) `sin`, `cos`: those of `theta2 =
    /// (pi - phi_l) - phi_k` follow by angle addition, without a `sin_cos`.
    #[inline]
    pub(crate) fn reference_terms_on_grid(
        &self,
        reference: &KneeSample,
        (sin_phi, cos_phi): (f64, f64),
    ) -> Result<ReferenceTerms, Infeasibility> {
        let k = &self.k;
        let sin_cos_theta2 =
            (k.sin_p * cos_phi - k.cos_p * sin_phi, k.cos_p * cos_phi + k.sin_p * sin_phi);
        self.reference_terms_from(reference, sin_cos_theta2)
    }

    #[inline]
    fn reference_terms_from(
        &self,
        reference: &KneeSample,
        sin_cos_theta2: (f64, f64),
    ) -> Result<ReferenceTerms, Infeasibility> {
        let k = &self.k;
        let modulus = self.g_slope_from(reference.knee_angle_rad, sin_cos_theta2)?;
        let ModulusTerms { g, inv_g, dg_dphi, sin_theta2, cos_theta2, .. } = modulus;
        let inv_gl = k.inv_l * inv_g;
        let dphi = reference.knee_velocity_rad_per_s;
        let omega = dphi * inv_gl;
        let accel =
            (reference.knee_acceleration_rad_per_s2 - dphi * dphi * dg_dphi * inv_g) * inv_gl;
        let axial = g * (reference.knee_moment_nm - k.spring * reference.knee_angle_rad);
        let switching_factors = match self.friction {
            Friction::None => None,
            Friction::Complex(_) => Some((omega, 1.0)),
            Friction::Generalized { .. } => Some((omega, axial - k.m * k.l * accel)),
        };
        let (g_taylor, g_taylor_radius_rad) = self.g_taylor(&modulus);
        Ok(ReferenceTerms {
            omega,
            accel,
            axial,
            switching_factors,
            sin_theta2,
            cos_theta2,
            g_taylor,
            g_taylor_radius_rad,
        })
    }

    /// Taylor coefficients of `G(phi_k)` at a feasible sample,
    /// `(G, dG/dphi, d2G/dphi2 / 2, d3G/dphi3 / 6)`, and the radius (rad) in
    /// which the cubic equals `G` to about one rounding.
    ///
    /// With `theta = theta2`, `G = sqrt(S)/(a d |sin theta|)`,
    /// `S = s0 - 2 a d cos theta` (3.3)-(3.6), and `S1, S2, S3` the
    /// derivatives of `S` in `theta`, the logarithmic derivatives of `G`
    /// are `L1 = S1/(2S) - cot`, `L2 = S2/(2S) - S1^2/(2S^2) + csc^2`,
    /// `L3 = S3/(2S) - 3 S1 S2/(2S^2) + S1^3/S^3 - 2 cos/sin^3`, so that the
    /// first three derivatives of `G` in `theta` are `G L1`,
    /// `G (L1^2 + L2)` and `G (L1^3 + 3 L1 L2 + L3)`; `d/dphi = -d/dtheta`.
    /// With `lambda` the scale on which `ln G` varies (bounded below) the
    /// remainder is about `(lambda eps)^4 / 24` relative; the radius
    /// `2e-4 / lambda` keeps it near 1e-16.
    #[inline]
    fn g_taylor(&self, m: &ModulusTerms) -> ([f64; 4], f64) {
        let k = &self.k;
        let (g, sn, cs, inv_s, inv_sn) =
            (m.g, m.sin_theta2, m.cos_theta2, m.inv_s, m.inv_sin_theta2);
        let (s1, s2, s3) = (k.two_ad * sn, k.two_ad * cs, -k.two_ad * sn);
        let cot = cs * inv_sn;
        let l1 = 0.5 * s1 * inv_s - cot;
        let l2 = 0.5 * s2 * inv_s - 0.5 * s1 * s1 * inv_s * inv_s + inv_sn * inv_sn;
        let l3 = 0.5 * s3 * inv_s - 1.5 * s1 * s2 * inv_s * inv_s
            + s1 * s1 * s1 * inv_s * inv_s * inv_s
            - 2.0 * cot * inv_sn * inv_sn;
        let coefficients =
            [g, -g * l1, 0.5 * g * (l1 * l1 + l2), -g * (l1 * l1 * l1 + 3.0 * l1 * l2 + l3) / 6.0];
        // A cheap upper bound of the scale: every derivative of `S` is at
        // most `2 a d`, so with `sigma = 2 a d / S` the logarithmic
        // derivatives of `sqrt(S)` scale at most like `sigma + sqrt(sigma)`,
        // those of `1/sin` like `1/|sin|`.
        let sigma = k.two_ad * inv_s;
        let lambda = inv_sn.abs() + sigma + sigma.sqrt();
        let radius = if lambda.is_finite() && inv_s > 0.0 { 2e-4 / lambda } else { 0.0 };
        (coefficients, radius)
    }

    /// [`Self::inversion_terms`] with the switch branch optionally imposed
    /// (see [`Self::evaluate_on_branch`]).
    #[inline]
    pub(crate) fn inversion_terms_on_branch(
        &self,
        reference: &KneeSample,
        branch: Option<bool>,
    ) -> Result<InversionTerms, Infeasibility> {
        Ok(self.inversion_from_terms(&self.reference_terms(reference)?, branch))
    }

    /// (C.8)-(C.9) from the reference-side terms of one sample.
    #[inline]
    pub(crate) fn inversion_from_terms(
        &self,
        terms: &ReferenceTerms,
        branch: Option<bool>,
    ) -> InversionTerms {
        let k = &self.k;
        let ReferenceTerms { omega, accel, axial, .. } = *terms;
        // Power through the TF from the nut: e6 l omega with e6 = F - m l theta_m''.
        let back = branch.unwrap_or((axial - k.m * k.l * accel) * omega >= 0.0);
        let (eta, inv_j) =
            if back { (k.eta_back, k.inv_j_back) } else { (k.eta_driven, k.inv_j_driven) };
        let friction = match branch {
            None => self.friction_torque_nm(omega),
            Some(positive) => self.friction_on_branch(positive),
        };
        // (C.9): w = u q_C = (R C/alpha)(J theta_m'' - eta l G (M_k - K phi_k) + alpha^2/R theta_m' + Phi)
        let w = k.rc_over_alpha
            * (accel / inv_j - eta * k.l * axial + k.alpha2_over_r * omega + friction);
        // (C.8), differentiated: d(q_C^2)/dt = 2 (-w^2/(R C) + alpha w theta_m'/R)
        let rate = 2.0 * w * (k.alpha * omega - w * k.inv_c) * k.inv_r;
        InversionTerms {
            u_times_charge_c: w,
            charge_squared_rate: rate,
            motor_speed_rad_per_s: omega,
            motor_acceleration_rad_per_s2: accel,
        }
    }
}

/// `G(phi_k)` at one angle with what the reference side derives from it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ModulusTerms {
    /// `G` (rad/m).
    g: f64,
    /// `1/G` (m/rad).
    inv_g: f64,
    /// `dG/dphi_k` (1/m).
    dg_dphi: f64,
    /// `sin(theta2)`, `cos(theta2)`.
    sin_theta2: f64,
    cos_theta2: f64,
    /// `1/S = 1/b^2` (1/m^2).
    inv_s: f64,
    /// `1/sin(theta2)`.
    inv_sin_theta2: f64,
}

/// The design-dependent terms of the inversion at one reference sample
/// (reference motor speed and acceleration, axial force, switching factors,
/// `sin(theta2)`), which do not depend on the plant state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct ReferenceTerms {
    /// Reference motor speed `phi_k'/(G l)` (rad/s).
    pub(crate) omega: f64,
    /// Reference motor acceleration (rad/s^2).
    pub(crate) accel: f64,
    /// `G (M_k - K phi_k)` on the reference (N).
    pub(crate) axial: f64,
    /// [`Actuator::switching_factors`] at this sample.
    pub(crate) switching_factors: Option<(f64, f64)>,
    /// `sin(theta2)` at the reference angle.
    pub(crate) sin_theta2: f64,
    /// `cos(theta2)` at the reference angle.
    pub(crate) cos_theta2: f64,
    /// Taylor coefficients of `G` in `phi_k` at the reference angle
    /// ([`Actuator::g_taylor`]).
    pub(crate) g_taylor: [f64; 4],
    /// Where the cubic of `g_taylor` may be used (rad from the sample).
    pub(crate) g_taylor_radius_rad: f64,
}

/// A reference sample near which the plant is evaluated: its knee angle
/// and the `sin`, `cos` of its `theta2`. An RK4 stage state stays within the
/// tracking error plus `O(h^2)` of the reference, so `sin`, `cos` of the
/// stage's `theta2 = theta2_ref - eps` follow by angle addition with a short
/// Taylor series in `eps = phi_k - phi_k,ref` (no `sin_cos` call).
///
/// `G` itself comes from its cubic Taylor polynomial at the sample when the
/// stage is within the polynomial's radius (typically 1e-4 rad; RK4 stages
/// are ~3e-5 rad from the sample at the BBO step): no `sqrt`, no division
/// on the stage chain, equal to the direct formula to ~1e-16 relative
/// (test `taylor_modulus_matches_the_direct_one`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Anchor {
    /// Reference knee angle (rad).
    pub(crate) knee_angle_rad: f64,
    /// `sin(theta2)`, `cos(theta2)` at that angle.
    pub(crate) sin_theta2: f64,
    pub(crate) cos_theta2: f64,
    /// `(G, dG/dphi, d2G/dphi2 / 2, d3G/dphi3 / 6)` at the sample.
    pub(crate) g_taylor: [f64; 4],
    /// Radius (rad) of the Taylor polynomial; 0 disables it.
    pub(crate) g_taylor_radius_rad: f64,
}

/// Largest `|phi_k - phi_k,ref|` (rad) for which [`Anchor::sin_cos_theta2`]
/// uses its series: at 1e-2 the first omitted terms, `eps^9/9!` and
/// `eps^10/10!`, are below 3e-24, far under one rounding of `sin_cos`.
const ANCHOR_MAX_EPS_RAD: f64 = 1e-2;

impl Anchor {
    /// `G` at knee angle `phi` from the Taylor cubic, or `None` outside its
    /// radius (or for NaN).
    #[inline(always)]
    pub(crate) fn g_near(&self, phi: f64) -> Option<f64> {
        let eps = phi - self.knee_angle_rad;
        if eps.abs() <= self.g_taylor_radius_rad {
            let [g0, g1, g2, g3] = self.g_taylor;
            Some(g0 + eps * (g1 + eps * (g2 + eps * g3)))
        } else {
            None
        }
    }

    /// `(sin, cos)` of `theta2` at knee angle `phi`, or `None` if `phi` is
    /// farther than [`ANCHOR_MAX_EPS_RAD`] from the anchor.
    #[inline]
    pub(crate) fn sin_cos_theta2(&self, phi: f64) -> Option<(f64, f64)> {
        let eps = phi - self.knee_angle_rad;
        if eps.is_nan() || eps.abs() > ANCHOR_MAX_EPS_RAD {
            return None;
        }
        let e2 = eps * eps;
        // sin(eps) to eps^7, cos(eps) to eps^8 (Horner).
        let sin_eps =
            eps * (1.0 - e2 * (1.0 / 6.0) * (1.0 - e2 * (1.0 / 20.0) * (1.0 - e2 * (1.0 / 42.0))));
        let cos_eps = 1.0
            - e2 * 0.5
                * (1.0 - e2 * (1.0 / 12.0) * (1.0 - e2 * (1.0 / 30.0) * (1.0 - e2 * (1.0 / 56.0))));
        // theta2 = theta2_ref - eps.
        Some((
            self.sin_theta2 * cos_eps - self.cos_theta2 * sin_eps,
            self.cos_theta2 * cos_eps + self.sin_theta2 * sin_eps,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid path of the reference side (sin/cos of `theta2` by angle
    /// addition from the stored sin/cos of the knee angle) equals the
    /// off-grid path (`sin_cos` of `theta2`) to 1e-12 relative in every term,
    /// for the three models, at every half-step sample of a stride sweeping
    /// the knee from -0.1 to 1.3 rad.
    #[test]
    fn grid_reference_terms_match_the_direct_ones() {
        let r = crate::reference::StrideReference::from_fn(0.0, 1.0, 20, 4, |t| KneeSample {
            knee_angle_rad: 0.6 - 0.7 * (6.0 * t).cos(),
            knee_velocity_rad_per_s: 4.2 * (6.0 * t).sin(),
            knee_acceleration_rad_per_s2: 25.2 * (6.0 * t).cos(),
            knee_moment_nm: 30.0 * (6.0 * t + 0.4).sin(),
        })
        .unwrap();
        let d = DesignParams::table_iv();
        let models = [
            Actuator::basic(d).unwrap(),
            Actuator::complex(d, 142.1).unwrap(),
            Actuator::generalized(d).unwrap(),
        ];
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300);
        for act in &models {
            for (s, &sc) in r.samples().iter().zip(r.sin_cos_knee_angle()) {
                let (grid, direct) =
                    (act.reference_terms_on_grid(s, sc).unwrap(), act.reference_terms(s).unwrap());
                assert!(close(grid.omega, direct.omega) && close(grid.accel, direct.accel));
                assert!(close(grid.axial, direct.axial), "{grid:?} {direct:?}");
                assert!(close(grid.sin_theta2, direct.sin_theta2));
                match (grid.switching_factors, direct.switching_factors) {
                    (None, None) => {}
                    (Some(g), Some(d)) => assert!(close(g.0, d.0) && close(g.1, d.1)),
                    other => panic!("{other:?}"),
                }
            }
        }
    }

    /// Angle addition with the short series of [`Anchor::sin_cos_theta2`]
    /// equals `sin_cos` of `theta2 = theta2_ref - eps` to 4e-16 (two
    /// roundings of values of magnitude <= 1) for `|eps| <= 1e-2`, over
    /// reference angles all around the circle; beyond that, or for NaN, it
    /// declines.
    #[test]
    fn anchored_sin_cos_matches_libm() {
        for i in 0..64 {
            let theta_ref = -3.1 + 6.2 * f64::from(i) / 63.0;
            let phi_ref = 0.3 + 0.01 * f64::from(i);
            let (sin_theta2, cos_theta2) = theta_ref.sin_cos();
            let anchor = Anchor {
                knee_angle_rad: phi_ref,
                sin_theta2,
                cos_theta2,
                g_taylor: [0.0; 4],
                g_taylor_radius_rad: 0.0,
            };
            for k in -50..=50 {
                let eps = 0.99e-2 * f64::from(k) / 50.0;
                let (s, c) = anchor.sin_cos_theta2(phi_ref + eps).unwrap();
                let (s0, c0) = (theta_ref - eps).sin_cos();
                assert!((s - s0).abs() <= 4e-16 && (c - c0).abs() <= 4e-16, "{theta_ref} {eps}");
            }
            assert_eq!(anchor.sin_cos_theta2(phi_ref + 1.1e-2), None);
            assert_eq!(anchor.sin_cos_theta2(f64::NAN), None);
        }
    }

    /// The Taylor cubic of `G` at a reference sample ([`Anchor::g_near`])
    /// equals the direct formula within its radius to a few roundings
    /// (2e-16 (4 + 1/|sin theta2| + (s0 + 2 a d)/S) relative: near a dead
    /// centre or a short screw the direct formula's own rounding grows so),
    /// for designs across Table III and
    /// angles up to near the dead centres, and
    /// declines beyond the radius; its first coefficient matches `dG/dphi`.
    #[test]
    fn taylor_modulus_matches_the_direct_one() {
        let mut worst: f64 = 0.0;
        let mut used = 0;
        for (a_m, d_m, phi_l_rad) in [(0.055, 0.25, 1.17), (0.03, 0.3, 1.2), (0.12, 0.15, 2.5)] {
            let design = DesignParams {
                link_a_m: a_m,
                link_d_m: d_m,
                phi_l_rad,
                ..DesignParams::table_iv()
            };
            let act = Actuator::basic(design).unwrap();
            for i in 0..400 {
                let phi_ref = -0.3 + 2.2 * f64::from(i) / 399.0;
                let theta2 = act.k.pi_minus_phi_l - phi_ref;
                let Ok(m) = act.g_slope_from(phi_ref, theta2.sin_cos()) else {
                    continue;
                };
                let (g, slope, sn, cs) = (m.g, m.dg_dphi, m.sin_theta2, m.cos_theta2);
                let (g_taylor, g_taylor_radius_rad) = act.g_taylor(&m);
                assert!((g_taylor[1] - slope).abs() <= 1e-12 * (g.abs() + slope.abs()));
                let anchor = Anchor {
                    knee_angle_rad: phi_ref,
                    sin_theta2: sn,
                    cos_theta2: cs,
                    g_taylor,
                    g_taylor_radius_rad,
                };
                for k in -20..=20 {
                    let eps = 0.999 * g_taylor_radius_rad * f64::from(k) / 20.0;
                    let Ok(direct) = act.g_only(phi_ref + eps, None) else { continue };
                    let near = anchor.g_near(phi_ref + eps).unwrap();
                    // The direct formula itself loses ~1e-16 / |sin(theta2)|
                    // relative near a dead centre (theta2 rounded) and
                    // ~1e-16 (s0 + 2 a d) / S where `S = b^2` cancels.
                    let s = act.k.s_const - act.k.two_ad * cs;
                    let conditioning =
                        4.0 + 1.0 / sn.abs() + (act.k.s_const.abs() + act.k.two_ad) / s;
                    worst = worst.max((near - direct).abs() / direct / conditioning);
                    used += 1;
                }
                assert_eq!(anchor.g_near(phi_ref + 1.01 * g_taylor_radius_rad), None);
                assert_eq!(anchor.g_near(f64::NAN), None);
            }
        }
        assert!(used > 20_000, "{used}");
        assert!(worst <= 2e-16, "worst scaled relative difference {worst:e}");
    }

    /// The fast `G`, `dG/dphi` of the reference side equal the geometry's
    /// [`CrankSlider::modulus`] (an independent formula, with `sin`/`cos` of
    /// `gamma` recomputed) to 1e-12 relative, with and without the offset `c`,
    /// and report the same infeasibility past a dead centre.
    #[test]
    fn fast_modulus_matches_geometry() {
        for c_m in [0.0, 0.02] {
            let fixed = FixedParams { link_c_m: c_m, ..FixedParams::table_i() };
            let act = Actuator::new(fixed, DesignParams::table_iv(), Friction::None).unwrap();
            for i in 0..200 {
                let phi = -0.2 + 1.6 * f64::from(i) / 199.0;
                let (g, slope) = act.g_and_slope(phi).unwrap();
                let m = act.modulus(phi).unwrap();
                assert!((g - m.g_rad_per_m).abs() <= 1e-12 * m.g_rad_per_m, "phi {phi}");
                assert!(
                    (slope - m.dg_dphi_per_m).abs() <= 1e-12 * (1.0 + m.dg_dphi_per_m.abs()),
                    "phi {phi}: {slope} vs {}",
                    m.dg_dphi_per_m
                );
            }
            // theta2 = pi - phi_l - phi = 0: a dead centre.
            let dead = std::f64::consts::PI - DesignParams::table_iv().phi_l_rad;
            assert_eq!(act.g_and_slope(dead).err(), act.modulus(dead).err());
        }
    }
}
