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
use crate::geometry::{CrankSlider, CrankSliderModulus};
use crate::params::{ComplexFrictionParams, DesignParams, FixedParams};

mod anchor;
mod inversion;

pub(crate) use anchor::Anchor;
pub(crate) use inversion::ReferenceTerms;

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
pub struct ModelEvaluation {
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
    pub fn modulus(&self, knee_angle_rad: f64) -> Result<CrankSliderModulus, Infeasibility> {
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
    ) -> Result<ModelEvaluation, Infeasibility> {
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
    ) -> Result<ModelEvaluation, Infeasibility> {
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
        Ok(ModelEvaluation {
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

    /// Friction torque on an imposed branch (see [`Self::evaluate_on_branch`]).
    #[inline]
    fn friction_on_branch(&self, positive: bool) -> f64 {
        if positive { self.tau_compression } else { -self.tau_extension }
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

#[cfg(test)]
mod tests;
