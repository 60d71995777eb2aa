//! Parameters of the actuator: the fixed motor and linkage values of thesis
//! Table I, the designed values of Tables III-V, and the ballscrew friction
//! data of §3.3.2.
//!
//! # Units
//! Everything is SI. The one exception is [`DesignParams::lead_mm_per_rev`],
//! kept in the unit of the thesis' tables (mm/rev) because the BBO chooses it
//! from a discrete catalogue; every equation uses
//! [`DesignParams::lead_m_per_rad`], `l_SI = l_mm * 1e-3 / (2 pi)` m/rad
//! (docs/thesis-reading.md: "Units and conventions").

use crate::error::ActuatorError;
use std::f64::consts::PI;

/// The discrete ballscrew leads searched by the BBO (mm/rev), thesis §3.3.1.
pub const LEADS_MM_PER_REV: [f64; 10] = [1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35];

/// Convert a screw lead from mm/rev to the SI transformer modulus (m/rad).
///
/// # Example
/// ```
/// let l = actuator::params::lead_si(5.08);
/// assert!((l - 5.08e-3 / (2.0 * std::f64::consts::PI)).abs() < 1e-15);
/// ```
pub fn lead_si(lead_mm_per_rev: f64) -> f64 {
    lead_mm_per_rev * 1e-3 / (2.0 * PI)
}

/// Fixed parameters of every actuator model (thesis Table I: Maxon RE 65).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedParams {
    /// Motor torque constant alpha (N m/A), also the back-EMF constant (V s/rad).
    pub motor_constant_nm_per_a: f64,
    /// Armature resistance R (ohm).
    pub armature_resistance_ohm: f64,
    /// Motor rotor inertia J_m (kg m^2).
    pub motor_inertia_kg_m2: f64,
    /// Estimated ballnut mass m (kg); the thesis uses the motor mass.
    pub nut_mass_kg: f64,
    /// Crank-slider link length c (m); zero in the thesis.
    pub link_c_m: f64,
}

impl FixedParams {
    /// Thesis Table I: alpha 0.054 N m/A, R 0.0821 ohm, J_m 1.29e-4 kg m^2,
    /// m 2.1 kg, c = 0.
    pub const fn table_i() -> Self {
        Self {
            motor_constant_nm_per_a: 0.054,
            armature_resistance_ohm: 0.0821,
            motor_inertia_kg_m2: 1.29e-4,
            nut_mass_kg: 2.1,
            link_c_m: 0.0,
        }
    }

    /// Check ranges: alpha, R, J_m > 0; m, c >= 0; all finite.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        positive("motor_constant_nm_per_a", self.motor_constant_nm_per_a)?;
        positive("armature_resistance_ohm", self.armature_resistance_ohm)?;
        positive("motor_inertia_kg_m2", self.motor_inertia_kg_m2)?;
        non_negative("nut_mass_kg", self.nut_mass_kg)?;
        non_negative("link_c_m", self.link_c_m)
    }
}

/// The designed parameters (thesis Table III's decision variables).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignParams {
    /// Supercapacitor capacitance C (F).
    pub capacitance_f: f64,
    /// Knee torsion spring stiffness K (N m/rad), zero torque at zero flexion.
    pub spring_stiffness_nm_per_rad: f64,
    /// Triangular-link side a joining the shank to the ballscrew (m).
    pub link_a_m: f64,
    /// Shank length d between the crank-slider pivots (m).
    pub link_d_m: f64,
    /// Angle gamma between link c and the screw (rad); irrelevant when c = 0.
    pub gamma_rad: f64,
    /// Angle phi_l of the triangular link at the knee (rad), thesis eq. (3.1).
    pub phi_l_rad: f64,
    /// Ballscrew lead l (mm/rev), as tabulated.
    pub lead_mm_per_rev: f64,
    /// Initial capacitor charge q_C0 (C).
    pub initial_charge_c: f64,
}

impl DesignParams {
    /// Thesis Table IV: the example optimum of the basic model.
    pub const fn table_iv() -> Self {
        Self {
            capacitance_f: 221.54,
            spring_stiffness_nm_per_rad: 47.64,
            link_a_m: 0.055,
            link_d_m: 0.25,
            gamma_rad: 1.32,
            phi_l_rad: 1.17,
            lead_mm_per_rev: 5.08,
            initial_charge_c: 6726.0,
        }
    }

    /// Thesis Table V, trials 1-5 (generalized-friction optimum), as printed
    /// (two or three significant digits: see `docs/chapter3.md`).
    ///
    /// Returns `None` for a trial number outside 1..=5.
    pub const fn table_v_trial(trial: usize) -> Option<Self> {
        let row = match trial {
            1 => [122.89, 32.32, 0.061, 0.30, 0.49, 1.32, 5.0, 4078.0],
            2 => [140.82, 31.16, 0.091, 0.23, 2.43, 1.35, 2.0, 4503.0],
            3 => [70.39, 32.18, 0.061, 0.30, 0.58, 1.32, 5.0, 2332.0],
            4 => [117.40, 32.15, 0.062, 0.30, 2.26, 1.33, 5.08, 3933.0],
            5 => [151.62, 30.69, 0.036, 0.29, 2.71, 1.28, 3.0, 4930.0],
            _ => return None,
        };
        Some(Self {
            capacitance_f: row[0],
            spring_stiffness_nm_per_rad: row[1],
            link_a_m: row[2],
            link_d_m: row[3],
            gamma_rad: row[4],
            phi_l_rad: row[5],
            lead_mm_per_rev: row[6],
            initial_charge_c: row[7],
        })
    }

    /// The lead as the SI modulus of the screw transformer (m/rad).
    pub fn lead_m_per_rad(&self) -> f64 {
        lead_si(self.lead_mm_per_rev)
    }

    /// Initial capacitor voltage q_C0 / C (V).
    pub fn initial_voltage_v(&self) -> f64 {
        self.initial_charge_c / self.capacitance_f
    }

    /// Check ranges: C, a, d, lead, q_C0 > 0; K >= 0; angles finite.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        positive("capacitance_f", self.capacitance_f)?;
        non_negative("spring_stiffness_nm_per_rad", self.spring_stiffness_nm_per_rad)?;
        positive("link_a_m", self.link_a_m)?;
        positive("link_d_m", self.link_d_m)?;
        finite("gamma_rad", self.gamma_rad)?;
        finite("phi_l_rad", self.phi_l_rad)?;
        positive("lead_mm_per_rev", self.lead_mm_per_rev)?;
        positive("initial_charge_c", self.initial_charge_c)
    }
}

/// Ballscrew data for the complex friction model (thesis §3.3.2, eq. (3.11)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComplexFrictionParams {
    /// Preload F_P (N): 10 % of the peak axial force, thesis eq. (3.25) ff.
    pub preload_n: f64,
    /// Pitch (ball-circle) radius R_pitch (m).
    pub pitch_radius_m: f64,
    /// Friction coefficient mu (-).
    pub friction_coefficient: f64,
    /// Thread angle alpha (rad).
    pub thread_angle_rad: f64,
}

impl ComplexFrictionParams {
    /// The Nook Industries PowerTrac 0631-0200 screw of §3.3.2: ball-circle
    /// radius 8.01 mm, mu = 0.005 (high-precision, light preload), thread
    /// angle 45 deg; the preload is given (10 % of the peak axial force).
    pub fn nook_powertrac_0631(preload_n: f64) -> Self {
        Self {
            preload_n,
            pitch_radius_m: 0.00801,
            friction_coefficient: 0.005,
            thread_angle_rad: PI / 4.0,
        }
    }

    /// The preload rule of §3.3.2: 10 % of the peak axial force (N).
    pub fn preload_from_peak_axial_force(peak_axial_force_n: f64) -> f64 {
        0.1 * peak_axial_force_n.abs()
    }

    /// Check ranges: preload >= 0, radius > 0, mu >= 0, angle in [0, pi/2).
    pub fn validate(&self) -> Result<(), ActuatorError> {
        non_negative("preload_n", self.preload_n)?;
        positive("pitch_radius_m", self.pitch_radius_m)?;
        non_negative("friction_coefficient", self.friction_coefficient)?;
        if !(0.0..PI / 2.0).contains(&self.thread_angle_rad) {
            return Err(ActuatorError::InvalidParameter {
                parameter: "thread_angle_rad",
                value: self.thread_angle_rad,
                reason: "must be in [0, pi/2)",
            });
        }
        Ok(())
    }

    /// Friction torque magnitude |tau_fric| (N m) of thesis eq. (3.11) for a
    /// given SI lead (m/rad), on extension (upper signs) or compression
    /// (lower signs):
    /// `tau = F_P R (2 pi R mu +- l cos a) / (2 pi R cos a -+ mu l)`.
    ///
    /// Returns the absolute value, as (3.10) uses it.
    pub fn torque_magnitude_nm(&self, lead_m_per_rad: f64, extension: bool) -> f64 {
        let r = self.pitch_radius_m;
        let mu = self.friction_coefficient;
        let c = self.thread_angle_rad.cos();
        let l = lead_m_per_rad;
        let sign = if extension { 1.0 } else { -1.0 };
        let num = 2.0 * PI * r * mu + sign * l * c;
        let den = 2.0 * PI * r * c - sign * mu * l;
        (self.preload_n * r * num / den).abs()
    }
}

pub(crate) fn positive(parameter: &'static str, value: f64) -> Result<(), ActuatorError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ActuatorError::InvalidParameter { parameter, value, reason: "must be finite and > 0" })
    }
}

pub(crate) fn non_negative(parameter: &'static str, value: f64) -> Result<(), ActuatorError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ActuatorError::InvalidParameter { parameter, value, reason: "must be finite and >= 0" })
    }
}

pub(crate) fn finite(parameter: &'static str, value: f64) -> Result<(), ActuatorError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ActuatorError::InvalidParameter { parameter, value, reason: "must be finite" })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_iv_charge_energy_check_from_reading_notes() {
        // docs/thesis-reading.md: with Table IV, E = q^2/(2C) and q0 = 6726 C, a gain of
        // 0.3932 C is 11.94 J. Independent of any simulation.
        let p = DesignParams::table_iv();
        let q0 = p.initial_charge_c;
        let e = ((q0 + 0.3932).powi(2) - q0 * q0) / (2.0 * p.capacitance_f);
        assert!((e - 11.94).abs() < 0.01, "E = {e}");
    }

    #[test]
    fn friction_torque_matches_hand_computation() {
        // F_P = 142.1 N, R = 8.01 mm, mu = 0.005, 45 deg, l = 5.08 mm/rev.
        // Hand: 2 pi R mu = 2.5164e-4 m; l cos a = 8.0851e-4 * 0.70711 = 5.7170e-4 m;
        // 2 pi R cos a = 0.035587 m; mu l = 4.0425e-6 m.
        // extension: 142.1 * 0.00801 * 8.2334e-4 / 0.035583 = 0.026337 N m
        // compression: 142.1 * 0.00801 * 3.2006e-4 / 0.035591 = 0.010236 N m
        let f = ComplexFrictionParams::nook_powertrac_0631(142.1);
        let l = lead_si(5.08);
        let ext = f.torque_magnitude_nm(l, true);
        let comp = f.torque_magnitude_nm(l, false);
        assert!((ext - 0.026337).abs() < 2e-5, "ext {ext}");
        assert!((comp - 0.010236).abs() < 2e-5, "comp {comp}");
    }

    #[test]
    fn invalid_parameters_are_typed() {
        let mut p = DesignParams::table_iv();
        p.link_a_m = 0.0;
        assert!(matches!(
            p.validate(),
            Err(ActuatorError::InvalidParameter { parameter: "link_a_m", .. })
        ));
        p = DesignParams::table_iv();
        p.capacitance_f = f64::NAN;
        assert!(matches!(
            p.validate(),
            Err(ActuatorError::InvalidParameter { parameter: "capacitance_f", .. })
        ));
        assert!(DesignParams::table_v_trial(6).is_none());
        assert!(FixedParams::table_i().validate().is_ok());
    }
}
