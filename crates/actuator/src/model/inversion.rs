//! The reference side of the u-inversion (Appendix C, (C.8)-(C.9)): what
//! one reference sample gives a design, independent of the plant state.

use super::{Actuator, Friction, InversionTerms, ModulusTerms};
use crate::error::Infeasibility;
use crate::reference::KneeSample;

impl Actuator {
    /// The u-inversion terms (Appendix C, (C.8)-(C.9)) at one reference sample.
    ///
    /// # Errors
    /// [`Infeasibility`] if the geometry is infeasible at the reference angle.
    #[inline]
    pub fn inversion_terms(&self, reference: &KneeSample) -> Result<InversionTerms, Infeasibility> {
        self.inversion_terms_on_branch(reference, None)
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
    pub(super) fn g_taylor(&self, m: &ModulusTerms) -> ([f64; 4], f64) {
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
