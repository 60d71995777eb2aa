//! Crank-slider geometry and kinematics, thesis §3.1.1, eqs. (3.1)-(3.6).
//!
//! # Conventions
//! - `theta2 = pi - phi_l - phi_k` (3.1), `phi_k` the knee flexion angle.
//! - Screw length (3.4), as re-derived from the loop equations (3.2)
//!   (docs/thesis-reading.md: the printed (3.4) is garbled):
//!   `b = -c cos(gamma) + sqrt(a^2 + d^2 - 2 a d cos(theta2) - c^2 sin^2(gamma))`.
//! - Inverse (3.3): `theta2 = pi + acos(x)`, `x = (-a^2 + b^2 + 2 b c cos(gamma)
//!   + c^2 - d^2) / (2 a d)`. Squaring the loop equations shows `x = -cos(theta2)`
//!   for every `c`, so (3.3) returns the branch `theta2 in [pi, 2 pi]`, the
//!   mirror image (`theta2 -> 2 pi - theta2`) of the same mechanism.
//! - Modulus (3.6): the printed, positive expression
//!   `G = (b + c cos(gamma)) / (a d sqrt(1 - x^2)) = sqrt(S) / (a d |sin(theta2)|)`.
//!   It is `d(phi_k)/db` on the branch of (3.3) (docs/thesis-reading.md: the printed
//!   `d(theta2)/db` has the opposite sign), which is what (3.7) uses:
//!   `phi_k' = G l theta_m'`. On that branch screw extension (`b' > 0`) is
//!   knee flexion; the model never uses `b` itself, only `G`.
//!
//! Feasibility is typed ([`Infeasibility`]), never NaN: `b` real needs
//! `S >= 0`, `G` real and finite needs `|x| < 1` and `S > 0`.

use crate::error::Infeasibility;
use std::f64::consts::PI;

/// The crank-slider linkage: lengths `a`, `c`, `d` (m), angles `gamma`,
/// `phi_l` (rad). See the module doc for the conventions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrankSlider {
    /// Link a (m), > 0.
    pub a_m: f64,
    /// Link c (m), >= 0 (Table I: 0).
    pub c_m: f64,
    /// Shank length d (m), > 0.
    pub d_m: f64,
    /// Angle gamma (rad) between link c and the screw.
    pub gamma_rad: f64,
    /// Angle phi_l (rad) of the triangular link at the knee.
    pub phi_l_rad: f64,
}

/// The modulus and its knee-angle derivative at one knee angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrankSliderModulus {
    /// Screw length b (m), (3.4).
    pub screw_length_m: f64,
    /// G = d(phi_k)/db (rad/m), (3.6).
    pub g_rad_per_m: f64,
    /// dG/d(phi_k) (1/m), used for the motor acceleration in the u-inversion.
    pub dg_dphi_per_m: f64,
}

impl CrankSlider {
    /// Crank angle of thesis eq. (3.1): `theta2 = pi - phi_l - phi_k` (rad).
    pub fn theta2_of_knee_angle(&self, knee_angle_rad: f64) -> f64 {
        PI - self.phi_l_rad - knee_angle_rad
    }

    fn radicand(&self, theta2_rad: f64) -> f64 {
        let (a, c, d) = (self.a_m, self.c_m, self.d_m);
        let sg = self.gamma_rad.sin();
        a * a + d * d - 2.0 * a * d * theta2_rad.cos() - c * c * sg * sg
    }

    /// Screw length `b(theta2)` (m), thesis eq. (3.4) (re-derived form).
    ///
    /// # Example
    /// ```
    /// use actuator::geometry::CrankSlider;
    /// let cs = CrankSlider { a_m: 0.3, c_m: 0.0, d_m: 0.4, gamma_rad: 0.0, phi_l_rad: 0.0 };
    /// // Right angle at the crank: 3-4-5 triangle.
    /// let b = cs.screw_length(std::f64::consts::FRAC_PI_2).unwrap();
    /// assert!((b - 0.5).abs() < 1e-12);
    /// ```
    pub fn screw_length(&self, theta2_rad: f64) -> Result<f64, Infeasibility> {
        let s = self.radicand(theta2_rad);
        if s.is_nan() || s < 0.0 {
            return Err(Infeasibility::ScrewLengthNotReal { theta2_rad, radicand: s });
        }
        Ok(s.sqrt() - self.c_m * self.gamma_rad.cos())
    }

    /// Crank angle from the screw length, thesis eq. (3.3) as printed:
    /// `theta2 = pi + acos(x)`, on the branch `[pi, 2 pi]`.
    pub fn theta2_of_screw_length(&self, screw_length_m: f64) -> Result<f64, Infeasibility> {
        let x = self.acos_argument(screw_length_m);
        if !(-1.0..=1.0).contains(&x) {
            return Err(Infeasibility::ModulusNotReal { theta2_rad: f64::NAN, acos_argument: x });
        }
        Ok(PI + x.acos())
    }

    /// Knee angle from the screw length: (3.1) with (3.3), on the branch of (3.3).
    pub fn knee_angle_of_screw_length(&self, screw_length_m: f64) -> Result<f64, Infeasibility> {
        Ok(PI - self.phi_l_rad - self.theta2_of_screw_length(screw_length_m)?)
    }

    fn acos_argument(&self, b: f64) -> f64 {
        let (a, c, d) = (self.a_m, self.c_m, self.d_m);
        (-a * a + b * b + 2.0 * b * c * self.gamma_rad.cos() + c * c - d * d) / (2.0 * a * d)
    }

    /// Modulus `G = d(phi_k)/db` from the screw length, thesis eq. (3.6) as printed.
    pub fn modulus_of_screw_length(&self, screw_length_m: f64) -> Result<f64, Infeasibility> {
        let x = self.acos_argument(screw_length_m);
        let one_minus = 1.0 - x * x;
        if one_minus.is_nan() || one_minus <= 0.0 {
            return Err(Infeasibility::ModulusNotReal { theta2_rad: f64::NAN, acos_argument: x });
        }
        let g = (screw_length_m + self.c_m * self.gamma_rad.cos())
            / (self.a_m * self.d_m * one_minus.sqrt());
        if !g.is_finite() || g <= 0.0 {
            return Err(Infeasibility::ModulusNotReal { theta2_rad: f64::NAN, acos_argument: x });
        }
        Ok(g)
    }

    /// `b`, `G` and `dG/d(phi_k)` at a knee angle (the hot path of every
    /// model: one `sin_cos` and one `sqrt`).
    ///
    /// Uses `x = -cos(theta2)`, so `G = sqrt(S) / (a d |sin(theta2)|)` with
    /// `S` the radicand of (3.4); differentiating,
    /// `dG/dtheta2 = sgn(sin) (a d sin^2 / sqrt(S) - sqrt(S) cos) / (a d sin^2)`
    /// and `dG/dphi_k = -dG/dtheta2` by (3.1).
    #[inline]
    pub fn modulus(&self, knee_angle_rad: f64) -> Result<CrankSliderModulus, Infeasibility> {
        let theta2 = self.theta2_of_knee_angle(knee_angle_rad);
        let (sn, cs) = theta2.sin_cos();
        let (a, c, d) = (self.a_m, self.c_m, self.d_m);
        let sg = self.gamma_rad.sin();
        let s = a * a + d * d - 2.0 * a * d * cs - c * c * sg * sg;
        if s.is_nan() || s < 0.0 {
            return Err(Infeasibility::ScrewLengthNotReal { theta2_rad: theta2, radicand: s });
        }
        let ad = a * d;
        let sin2 = sn * sn;
        // |x| < 1 strictly  <=>  sin^2(theta2) > 0; G finite and > 0 needs S > 0.
        if sin2 <= 0.0 || s <= 0.0 || ad.is_nan() || ad <= 0.0 {
            return Err(Infeasibility::ModulusNotReal { theta2_rad: theta2, acos_argument: -cs });
        }
        let root = s.sqrt();
        let g = root / (ad * sn.abs());
        let dg_dtheta2 = sn.signum() * (ad * sin2 / root - root * cs) / (ad * sin2);
        Ok(CrankSliderModulus {
            screw_length_m: root - c * self.gamma_rad.cos(),
            g_rad_per_m: g,
            dg_dphi_per_m: -dg_dtheta2,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table_iv() -> CrankSlider {
        CrankSlider { a_m: 0.055, c_m: 0.0, d_m: 0.25, gamma_rad: 1.32, phi_l_rad: 1.17 }
    }

    fn with_c() -> CrankSlider {
        CrankSlider { a_m: 0.06, c_m: 0.02, d_m: 0.25, gamma_rad: 0.7, phi_l_rad: 1.1 }
    }

    /// G is d(phi_k)/db on the branch of (3.3): central difference of
    /// phi_k(b) = pi - phi_l - theta2(b). Step 1e-7 m, tolerance 1e-6
    /// relative (truncation ~ h^2 G''' / 6 is far below).
    #[test]
    fn modulus_matches_finite_difference_of_knee_angle_of_b() {
        for cs in [table_iv(), with_c()] {
            for i in 0..40 {
                let phi = -0.1 + 1.4 * f64::from(i) / 39.0;
                let m = cs.modulus(phi).unwrap();
                let b = m.screw_length_m;
                let h = 1e-7;
                let fd = (cs.knee_angle_of_screw_length(b + h).unwrap()
                    - cs.knee_angle_of_screw_length(b - h).unwrap())
                    / (2.0 * h);
                let rel = (fd - m.g_rad_per_m).abs() / m.g_rad_per_m;
                assert!(rel < 1e-6, "phi {phi}: G {} fd {fd}", m.g_rad_per_m);
                // The printed (3.6) from b agrees with the hot-path form.
                let g36 = cs.modulus_of_screw_length(b).unwrap();
                assert!((g36 - m.g_rad_per_m).abs() < 1e-10 * g36);
            }
        }
    }

    /// dG/dphi against a central difference of G(phi), step 1e-6 rad,
    /// tolerance 1e-6 relative to max(|dG|, G).
    #[test]
    fn modulus_derivative_matches_finite_difference() {
        for cs in [table_iv(), with_c()] {
            for i in 0..40 {
                let phi = -0.1 + 1.4 * f64::from(i) / 39.0;
                let h = 1e-6;
                let gp = cs.modulus(phi + h).unwrap().g_rad_per_m;
                let gm = cs.modulus(phi - h).unwrap().g_rad_per_m;
                let m = cs.modulus(phi).unwrap();
                let fd = (gp - gm) / (2.0 * h);
                let scale = m.dg_dphi_per_m.abs().max(m.g_rad_per_m);
                assert!((fd - m.dg_dphi_per_m).abs() < 1e-6 * scale, "{fd} vs {}", m.dg_dphi_per_m);
            }
        }
    }

    /// Round trip b(theta2) -> theta2(b) on the branch of (3.3), and the
    /// mirror relation off it; and b from the loop equations (3.2) directly.
    #[test]
    fn screw_length_round_trip_and_loop_closure() {
        for cs in [table_iv(), with_c()] {
            for i in 1..40 {
                let theta2 = PI + PI * f64::from(i) / 40.0; // (pi, 2 pi)
                let b = cs.screw_length(theta2).unwrap();
                let back = cs.theta2_of_screw_length(b).unwrap();
                assert!((back - theta2).abs() < 1e-9, "{theta2} -> {back}");
                let mirror = cs.theta2_of_screw_length(cs.screw_length(2.0 * PI - theta2).unwrap());
                assert!((mirror.unwrap() - theta2).abs() < 1e-9);
                // Loop closure (3.2): a e^{i theta2} - b e^{i theta3} - c e^{i theta4} - d = 0
                // with theta3 = theta4 + gamma: solve theta4 from the x-y equations.
                let (a, c, d, g) = (cs.a_m, cs.c_m, cs.d_m, cs.gamma_rad);
                let (px, py) = (a * theta2.cos() - d, a * theta2.sin());
                // b e^{i(theta4+gamma)} + c e^{i theta4} = e^{i theta4} (b e^{i gamma} + c)
                let (wx, wy) = (b * g.cos() + c, b * g.sin());
                let mag = (wx * wx + wy * wy).sqrt();
                let pmag = (px * px + py * py).sqrt();
                assert!((mag - pmag).abs() < 1e-12, "loop closure |{mag} - {pmag}|");
            }
        }
    }

    #[test]
    fn infeasible_geometry_is_typed_not_nan() {
        // theta2 = 0 (phi_k = pi - phi_l): sin = 0, G infinite.
        let cs = table_iv();
        let r = cs.modulus(PI - cs.phi_l_rad);
        assert!(matches!(r, Err(Infeasibility::ModulusNotReal { .. })));
        // Radicand negative: c large, gamma = pi/2, a = d small.
        let cs2 =
            CrankSlider { a_m: 0.01, c_m: 0.1, d_m: 0.01, gamma_rad: PI / 2.0, phi_l_rad: 1.0 };
        assert!(matches!(cs2.modulus(0.3), Err(Infeasibility::ScrewLengthNotReal { .. })));
        assert!(matches!(cs2.screw_length(1.0), Err(Infeasibility::ScrewLengthNotReal { .. })));
        // A length the mechanism cannot reach.
        assert!(matches!(
            cs.theta2_of_screw_length(1.0),
            Err(Infeasibility::ModulusNotReal { .. })
        ));
        // a = 0: no division by zero leaks out.
        let cs3 = CrankSlider { a_m: 0.0, ..table_iv() };
        assert!(cs3.modulus(0.5).is_err());
    }
}
