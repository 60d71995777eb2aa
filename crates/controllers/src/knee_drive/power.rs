//! The powered ankle (motor, gearbox, DC-DC converter) on the knee's
//! supercapacitor, and the battery that holds the capacitor's voltage
//! inside its limits.
//!
//! # Ankle drive
//! The loop's ankle command `u4` (N m on `q4`) is delivered exactly (the
//! ankle stays the loop's torque source); what it costs electrically is
//! computed from the motor and gearbox behind it. With gear ratio `N`,
//! gearbox efficiency `η_g`, motor constant `α` and armature resistance `R`:
//! motor speed `ω_m = N q4'`; motor torque `τ_m = u4 / (N η_g)` when the
//! motor drives the ankle (`u4 q4' >= 0`) and `τ_m = η_g u4 / N` when the
//! ankle back-drives it; current `i = τ_m / α`; terminal power
//! `P_e = τ_m ω_m + R i^2`. The gearbox loses `τ_m ω_m - u4 q4' >= 0`. The
//! converter (efficiency `η_c`) draws `P_e / η_c` from the capacitor while
//! `P_e >= 0` and returns `η_c P_e` otherwise. The rotor's own inertia is
//! not modelled (the loop's ankle is a torque source).
//!
//! # Battery
//! With [`StorageLimits`], a battery (ideal, at the capacitor's voltage)
//! takes the capacitor's net inflow as the voltage rises into the band
//! `[V_max - δ, V_max]` (all of it at `V_max`) and supplies its net outflow
//! in `[V_min, V_min + δ]` (all of it at `V_min`): a continuous ramp, so the
//! loop's right-hand side stays continuous.

use crate::ControlError;

/// The powered ankle's motor, gearbox and converter.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AnkleDrive {
    /// Motor torque constant `α` (N m/A), also the back-EMF constant.
    pub motor_constant_nm_per_a: f64,
    /// Armature resistance `R` (ohm).
    pub armature_resistance_ohm: f64,
    /// Gear ratio `N` (motor speed / ankle speed).
    pub gear_ratio: f64,
    /// Gearbox efficiency `η_g` in (0, 1].
    pub gear_efficiency: f64,
    /// DC-DC converter efficiency `η_c` in (0, 1].
    pub converter_efficiency: f64,
}

/// Gearbox efficiency taken for the ankle (assumed, the thesis' 90 % of the
/// knee's ballscrew, §3.1.2).
pub const ANKLE_GEAR_EFFICIENCY: f64 = 0.9;

/// DC-DC converter efficiency taken for the ankle (assumed; the thesis'
/// knee DC-DC stage is an ideal transformer).
pub const ANKLE_CONVERTER_EFFICIENCY: f64 = 0.9;

impl AnkleDrive {
    /// The Chapter III knee motor (thesis Table I, Maxon RE 65:
    /// `α = 0.054 N m/A`, `R = 0.0821 ohm`) behind a gearbox of ratio
    /// `gear_ratio`, with [`ANKLE_GEAR_EFFICIENCY`] and
    /// [`ANKLE_CONVERTER_EFFICIENCY`].
    pub fn table_i_motor(gear_ratio: f64) -> Self {
        let m = actuator::params::FixedParams::table_i();
        Self {
            motor_constant_nm_per_a: m.motor_constant_nm_per_a,
            armature_resistance_ohm: m.armature_resistance_ohm,
            gear_ratio,
            gear_efficiency: ANKLE_GEAR_EFFICIENCY,
            converter_efficiency: ANKLE_CONVERTER_EFFICIENCY,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        crate::error::check_positive(
            "ankle.motor_constant_nm_per_a",
            self.motor_constant_nm_per_a,
        )?;
        crate::error::check_positive(
            "ankle.armature_resistance_ohm",
            self.armature_resistance_ohm,
        )?;
        crate::error::check_positive("ankle.gear_ratio", self.gear_ratio)?;
        for (name, v) in [
            ("ankle.gear_efficiency", self.gear_efficiency),
            ("ankle.converter_efficiency", self.converter_efficiency),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(ControlError::InvalidParameter {
                    parameter: name.into(),
                    value: v,
                    reason: "must be in (0, 1]",
                });
            }
        }
        Ok(())
    }

    /// The power flows for ankle torque `torque_nm` at ankle speed
    /// `speed_rad_per_s` (module doc).
    pub fn power(&self, torque_nm: f64, speed_rad_per_s: f64) -> AnklePower {
        let mechanical = torque_nm * speed_rad_per_s;
        let n = self.gear_ratio;
        let motor_torque = if mechanical >= 0.0 {
            torque_nm / (n * self.gear_efficiency)
        } else {
            torque_nm * self.gear_efficiency / n
        };
        let motor_power = motor_torque * n * speed_rad_per_s;
        let current = motor_torque / self.motor_constant_nm_per_a;
        let armature = self.armature_resistance_ohm * current * current;
        let electrical = motor_power + armature;
        let from_capacitor = if electrical >= 0.0 {
            electrical / self.converter_efficiency
        } else {
            electrical * self.converter_efficiency
        };
        AnklePower {
            mechanical_w: mechanical,
            gear_loss_w: motor_power - mechanical,
            armature_loss_w: armature,
            converter_loss_w: from_capacitor - electrical,
            from_capacitor_w: from_capacitor,
        }
    }
}

/// The ankle drive's power flows at one instant (W).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct AnklePower {
    /// `u4 q4'`: delivered to the ankle.
    pub mechanical_w: f64,
    /// Gearbox loss.
    pub gear_loss_w: f64,
    /// Armature loss.
    pub armature_loss_w: f64,
    /// Converter loss.
    pub converter_loss_w: f64,
    /// Drawn from the capacitor (negative: returned to it).
    pub from_capacitor_w: f64,
}

/// The capacitor's voltage limits, held by a battery (module doc).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StorageLimits {
    /// Lowest capacitor voltage (V).
    pub min_voltage_v: f64,
    /// Highest capacitor voltage (V).
    pub max_voltage_v: f64,
    /// Width of the battery's ramp inside each limit (V).
    pub band_v: f64,
}

impl StorageLimits {
    /// Checks `0 < V_min`, `V_min + 2 δ < V_max`, `δ > 0`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        crate::error::check_positive("storage.min_voltage_v", self.min_voltage_v)?;
        crate::error::check_positive("storage.band_v", self.band_v)?;
        if self.max_voltage_v.partial_cmp(&(self.min_voltage_v + 2.0 * self.band_v))
            != Some(std::cmp::Ordering::Greater)
        {
            return Err(ControlError::InvalidParameter {
                parameter: "storage.max_voltage_v".into(),
                value: self.max_voltage_v,
                reason: "must exceed min_voltage_v by more than two bands",
            });
        }
        Ok(())
    }

    /// The battery's current into the capacitor (A) at capacitor voltage
    /// `voltage_v` when the capacitor's other currents add to `net_a`.
    #[inline]
    pub fn battery_current_a(&self, voltage_v: f64, net_a: f64) -> f64 {
        let top = ((voltage_v - (self.max_voltage_v - self.band_v)) / self.band_v).clamp(0.0, 1.0);
        let bottom =
            (((self.min_voltage_v + self.band_v) - voltage_v) / self.band_v).clamp(0.0, 1.0);
        -net_a.max(0.0) * top + (-net_a).max(0.0) * bottom
    }
}
