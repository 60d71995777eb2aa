//! The full simulation of one stride: per-step records, energy totals and
//! the screw efficiency.

use ode::Rk4;

use super::system::friction_power;
use super::{Outputs, StrideSystem};
#[cfg(doc)]
use super::{TRACKING_GUARD_RAD, charge_gain};
use crate::error::{ActuatorError, Infeasibility};
use crate::model::{Actuator, ModelKind};
use crate::reference::StrideReference;

/// Per-step outputs of a stride simulation (one entry per RK4 node), in SI.
/// Powers are positive when energy leaves the junction structure into the
/// element (stored or dissipated), except `power_human_w`, positive when the
/// human puts energy in (the SE convention of §3.1.2).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StrideRecord {
    /// Time (s).
    pub time_s: Vec<f64>,
    /// Reference knee angle (rad).
    pub knee_angle_ref_rad: Vec<f64>,
    /// Simulated knee angle (rad).
    pub knee_angle_rad: Vec<f64>,
    /// Motor speed (rad/s).
    pub motor_speed_rad_per_s: Vec<f64>,
    /// Capacitor charge (C).
    pub capacitor_charge_c: Vec<f64>,
    /// Capacitor voltage q/C (V).
    pub capacitor_voltage_v: Vec<f64>,
    /// Capacitor current (A).
    pub capacitor_current_a: Vec<f64>,
    /// Converter ratio u (-).
    pub converter_ratio: Vec<f64>,
    /// Axial force of (3.25), `G (M_k - K phi_k)` (N).
    pub axial_force_n: Vec<f64>,
    /// Force on the screw at the nut side, `e6` (N).
    pub screw_force_n: Vec<f64>,
    /// Screw efficiency eta in use (generalized model; 1 otherwise).
    pub eta: Vec<f64>,
    /// Human power into the actuator `M_k phi_k'` (W).
    pub power_human_w: Vec<f64>,
    /// Spring power `K phi phi'` (W).
    pub power_spring_w: Vec<f64>,
    /// Nut kinetic power `m l^2 w w'` (W).
    pub power_nut_w: Vec<f64>,
    /// Motor inertia power `J_m w w'` (W).
    pub power_motor_inertia_w: Vec<f64>,
    /// Armature loss `R i^2` (W).
    pub power_armature_w: Vec<f64>,
    /// Screw friction loss (W).
    pub power_friction_w: Vec<f64>,
    /// Capacitor power `(q/C) i_C` (W).
    pub power_capacitor_w: Vec<f64>,
    /// Human energy input since t0 (J).
    pub energy_human_j: Vec<f64>,
    /// Spring energy change (J).
    pub energy_spring_j: Vec<f64>,
    /// Nut kinetic energy change (J).
    pub energy_nut_j: Vec<f64>,
    /// Motor kinetic energy change (J).
    pub energy_motor_inertia_j: Vec<f64>,
    /// Armature loss since t0 (J).
    pub energy_armature_j: Vec<f64>,
    /// Friction loss since t0 (J).
    pub energy_friction_j: Vec<f64>,
    /// Capacitor energy change (J).
    pub energy_capacitor_j: Vec<f64>,
    /// Cumulative screw efficiency: energy leaving / energy entering the
    /// junction of the friction element (complex) or the TF (generalized),
    /// friction excluded (§3.3.2); NaN until energy has entered; 1 for the
    /// basic model.
    pub screw_efficiency: Vec<f64>,
}

/// Stride totals (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StrideSummary {
    /// q_C(T) - q_C(0) (C).
    pub charge_gain_c: f64,
    /// Capacitor energy change (J).
    pub capacitor_energy_gain_j: f64,
    /// Net human energy input `int M_k phi_k'` (J).
    pub human_energy_j: f64,
    /// Spring energy change (J).
    pub spring_energy_change_j: f64,
    /// Kinetic energy change of motor and nut (J).
    pub kinetic_energy_change_j: f64,
    /// Armature (copper) loss (J).
    pub armature_loss_j: f64,
    /// Screw friction loss (J).
    pub friction_loss_j: f64,
    /// `human - stored changes - armature loss` (J): zero for a
    /// power-conserving model, the friction loss otherwise.
    pub imbalance_without_friction_j: f64,
    /// `imbalance_without_friction - friction_loss` (J): the integration error.
    pub energy_residual_j: f64,
    /// `int |M_k phi_k'|` (J).
    pub energy_moved_j: f64,
    /// Peak |axial force| of (3.25) (N).
    pub peak_axial_force_n: f64,
    /// Tracking error (3.24), `sqrt(sum (phi_ref - phi_sim)^2)` over the
    /// original data samples (rad).
    pub tracking_rms_rad: f64,
    /// Root-mean-square tracking error over every step (rad).
    pub tracking_rms_per_step_rad: f64,
    /// Largest |phi_ref - phi_sim| over the steps (rad); above
    /// [`TRACKING_GUARD_RAD`] the open-loop control has lost the reference
    /// (an unstable design, rejected by [`charge_gain`]).
    pub max_tracking_error_rad: f64,
    /// Lowest cumulative screw efficiency after the first 5 % of the stride.
    pub min_screw_efficiency: f64,
    /// Largest |u| (-).
    pub max_abs_converter_ratio: f64,
}

/// A simulated stride: records and totals.
#[derive(Debug, Clone, PartialEq)]
pub struct StrideSimulation {
    /// Which model was simulated.
    pub model: ModelKind,
    /// Per-step outputs.
    pub record: StrideRecord,
    /// Totals.
    pub summary: StrideSummary,
}

/// Simulate one stride open-loop with all outputs.
///
/// # Errors
/// [`ActuatorError::Infeasible`] or [`ActuatorError::Integration`].
pub fn simulate_stride(
    actuator: &Actuator,
    reference: &StrideReference,
) -> Result<StrideSimulation, ActuatorError> {
    let sys = StrideSystem::new(actuator, reference, Outputs::Full)?;
    let y0 = sys.initial_state()?;
    let fixed = *actuator.fixed();
    let design = *actuator.design();
    let l = actuator.lead_m_per_rad();
    let (c, k) = (design.capacitance_f, design.spring_stiffness_nm_per_rad);
    let (jm, m) = (fixed.motor_inertia_kg_m2, fixed.nut_mass_kg);
    let mut rec = StrideRecord::default();
    let mut step = 0usize;
    let mut observe = |t: f64, y: &[f64]| -> Result<(), Infeasibility> {
        let (u, e, m_k) = sys.evaluate(t, y)?;
        let (phi, w, q) = (y[0], y[1], y[2]);
        let r = reference.at_step(step.min(reference.steps()));
        step += 1;
        rec.time_s.push(t);
        rec.knee_angle_ref_rad.push(r.knee_angle_rad);
        rec.knee_angle_rad.push(phi);
        rec.motor_speed_rad_per_s.push(w);
        rec.capacitor_charge_c.push(q);
        rec.capacitor_voltage_v.push(q / c);
        rec.capacitor_current_a.push(e.capacitor_current_a);
        rec.converter_ratio.push(u);
        rec.axial_force_n.push(e.axial_force_n);
        rec.screw_force_n.push(e.screw_force_n);
        rec.eta.push(e.eta);
        rec.power_human_w.push(m_k * e.knee_velocity_rad_per_s);
        rec.power_spring_w.push(k * phi * e.knee_velocity_rad_per_s);
        rec.power_nut_w.push(m * l * l * w * e.motor_acceleration_rad_per_s2);
        rec.power_motor_inertia_w.push(jm * w * e.motor_acceleration_rad_per_s2);
        rec.power_armature_w.push(fixed.armature_resistance_ohm * e.armature_current_a.powi(2));
        rec.power_friction_w.push(friction_power(actuator, w, &e));
        rec.power_capacitor_w.push(q / c * e.capacitor_current_a);
        rec.energy_human_j.push(y[4]);
        rec.energy_spring_j.push(0.5 * k * (phi * phi - y0[0] * y0[0]));
        rec.energy_nut_j.push(0.5 * m * l * l * (w * w - y0[1] * y0[1]));
        rec.energy_motor_inertia_j.push(0.5 * jm * (w * w - y0[1] * y0[1]));
        rec.energy_armature_j.push(y[5]);
        rec.energy_friction_j.push(y[6]);
        rec.energy_capacitor_j.push((q * q - y0[2] * y0[2]) / (2.0 * c));
        Ok(())
    };
    let mut y = y0.clone();
    let mut stepper = Rk4::new(y.len());
    observe(reference.t_start_s(), &y)?;
    for n in 0..reference.steps() {
        sys.advance(&mut stepper, n, &mut y)?;
        if let Some(why) = sys.infeasibility() {
            return Err(ActuatorError::Infeasible(why));
        }
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(ActuatorError::Integration(ode::OdeError::NonFiniteState {
                t: reference.time_of_step(n + 1),
                index,
            }));
        }
        observe(reference.time_of_step(n + 1), &y)?;
    }
    rec.screw_efficiency = screw_efficiency(actuator, &rec);
    let yf = &y;
    let n = rec.time_s.len() - 1;
    let stored = rec.energy_spring_j[n]
        + rec.energy_nut_j[n]
        + rec.energy_motor_inertia_j[n]
        + rec.energy_capacitor_j[n];
    let imbalance = yf[4] - stored - yf[5];
    let sq = |i: usize| (rec.knee_angle_ref_rad[i] - rec.knee_angle_rad[i]).powi(2);
    let tracking_rms_rad = reference.data_sample_indices().map(sq).sum::<f64>().sqrt();
    let tracking_rms_per_step_rad = ((0..=n).map(sq).sum::<f64>() / (n + 1) as f64).sqrt();
    let skip = n / 20;
    let min_eff = rec.screw_efficiency[skip..]
        .iter()
        .copied()
        .filter(|e| e.is_finite())
        .fold(f64::INFINITY, f64::min);
    let summary = StrideSummary {
        charge_gain_c: yf[2] - y0[2],
        capacitor_energy_gain_j: rec.energy_capacitor_j[n],
        human_energy_j: yf[4],
        spring_energy_change_j: rec.energy_spring_j[n],
        kinetic_energy_change_j: rec.energy_nut_j[n] + rec.energy_motor_inertia_j[n],
        armature_loss_j: yf[5],
        friction_loss_j: yf[6],
        imbalance_without_friction_j: imbalance,
        energy_residual_j: imbalance - yf[6],
        energy_moved_j: yf[7],
        peak_axial_force_n: rec.axial_force_n.iter().fold(0.0, |a: f64, f| a.max(f.abs())),
        tracking_rms_rad,
        tracking_rms_per_step_rad,
        max_tracking_error_rad: (0..=n).map(sq).fold(0.0, f64::max).sqrt(),
        min_screw_efficiency: if min_eff.is_finite() { min_eff } else { 1.0 },
        max_abs_converter_ratio: rec.converter_ratio.iter().fold(0.0, |a: f64, u| a.max(u.abs())),
    };
    Ok(StrideSimulation { model: actuator.kind(), record: rec, summary })
}

/// Cumulative screw efficiency (§3.3.2 for the complex model, §3.3.3 for the
/// generalized one), trapezoidal integration of the bond powers.
fn screw_efficiency(actuator: &Actuator, rec: &StrideRecord) -> Vec<f64> {
    let n = rec.time_s.len();
    let l = actuator.lead_m_per_rad();
    // (entering, exiting) power at node i, friction excluded.
    let flows = |i: usize| -> (f64, f64) {
        let w = rec.motor_speed_rad_per_s[i];
        match actuator.kind() {
            ModelKind::Basic => (1.0, 1.0),
            ModelKind::ComplexFriction => {
                // 1-junction of the motor inertia: bonds TF (in), I, GY (out), R (out).
                // P_GY = alpha i w = R i^2 + (q/C) i_C (the electrical side is
                // lossless but for R), well conditioned where w ~ 0.
                let p_gy = rec.power_armature_w[i] + rec.power_capacitor_w[i];
                let p_i = rec.power_motor_inertia_w[i];
                // Junction balance: P_TF = P_I + P_GY + P_R.
                let p_tf = p_i + p_gy + rec.power_friction_w[i];
                let enter = p_tf.max(0.0) + (-p_i).max(0.0) + (-p_gy).max(0.0);
                let exit = (-p_tf).max(0.0) + p_i.max(0.0) + p_gy.max(0.0);
                (enter, exit)
            }
            ModelKind::GeneralizedFriction => {
                // TF: nut side e6 l w in, motor side eta e6 l w out.
                let p_a = rec.screw_force_n[i] * l * w;
                let p_b = rec.eta[i] * p_a;
                (p_a.max(0.0) + (-p_b).max(0.0), p_b.max(0.0) + (-p_a).max(0.0))
            }
        }
    };
    let mut out = Vec::with_capacity(n);
    let (mut e_in, mut e_out) = (0.0, 0.0);
    let mut prev = flows(0);
    out.push(if actuator.kind() == ModelKind::Basic { 1.0 } else { f64::NAN });
    for i in 1..n {
        let cur = flows(i);
        let dt = rec.time_s[i] - rec.time_s[i - 1];
        e_in += 0.5 * dt * (prev.0 + cur.0);
        e_out += 0.5 * dt * (prev.1 + cur.1);
        prev = cur;
        out.push(if actuator.kind() == ModelKind::Basic {
            1.0
        } else if e_in > 0.0 {
            e_out / e_in
        } else {
            f64::NAN
        });
    }
    out
}
