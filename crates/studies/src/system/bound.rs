//! Upper bounds on the electrical energy a knee actuator can regenerate on
//! one stride, from the knee's angle and moment alone (`docs/system.md`).
//!
//! With `P(t) = M_k φ_k'` the power the leg gives the actuator:
//! 1. **Negative knee work** `W- = ∫ max(0, P) dt`: no actuator harvests
//!    more than the leg gives it while the knee absorbs (energy conservation;
//!    the capacitor lending energy back for the positive-work phases only
//!    lowers the net).
//! 2. **Net lossless** `W = ∫ P dt - ΔE_spring`: an actuator that must also
//!    supply the knee's positive work from the capacitor (the actuator is
//!    the knee's only torque source) keeps at most the net, the parallel
//!    spring's energy change removed (zero on a periodic stride).
//! 3. **With the armature loss at the best current**: the motor carries
//!    `T = M_k - K φ_k` through a transmission `φ_k' = n θ_m'`; its current
//!    is `i = n T / α` (rotor and nut inertia neglected: their kinetic energy
//!    returns over a periodic stride, and their torque is the designer's to
//!    shape), so the armature loses `R n^2 T^2 / α^2`. The motor speed
//!    `|θ_m'| = |φ_k'| / n` may not exceed `ω_max`, so at every instant
//!    `n >= |φ_k'| / ω_max`, and no transmission, however it varies with the
//!    angle, loses less than `R (φ_k' T / (α ω_max))^2`. With the spring
//!    chosen to minimize that loss plus its energy change, `W - loss` bounds
//!    what any crank-slider, screw, spring and DC-DC stage with this motor
//!    can put in the capacitor (friction and converter losses only lower it).

use serde::Serialize;

/// The knee motor's constants the bound needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoundMotor {
    /// Torque constant `α` (N m/A).
    pub motor_constant_nm_per_a: f64,
    /// Armature resistance `R` (ohm).
    pub armature_resistance_ohm: f64,
    /// Largest motor speed `ω_max` (rad/s).
    pub max_speed_rad_per_s: f64,
}

/// The three bounds of the module doc on one stride (J).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RegenerationBound {
    /// `∫ max(0, M_k φ_k') dt` (J).
    pub negative_work_j: f64,
    /// `∫ M_k φ_k' dt` less the best spring's energy change (J).
    pub net_lossless_j: f64,
    /// The net less the armature loss at the best current (J): the bound
    /// every design is reported against.
    pub with_armature_loss_j: f64,
    /// The least armature loss (J).
    pub least_armature_loss_j: f64,
    /// The spring stiffness that gives it (N m/rad, >= 0).
    pub best_spring_nm_per_rad: f64,
}

/// The bounds on a stride sampled at `time_s` with knee flexion `phi`
/// (rad), its rate `phi_dot` (rad/s) and the internal knee moment `moment`
/// (N m), by the trapezoidal rule.
///
/// Returns `None` for fewer than two samples or mismatched lengths.
pub fn regeneration_bound(
    time_s: &[f64],
    phi: &[f64],
    phi_dot: &[f64],
    moment: &[f64],
    motor: &BoundMotor,
) -> Option<RegenerationBound> {
    let n = time_s.len();
    if n < 2 || phi.len() != n || phi_dot.len() != n || moment.len() != n {
        return None;
    }
    let trapezoid = |f: &dyn Fn(usize) -> f64| {
        (1..n).map(|k| 0.5 * (f(k - 1) + f(k)) * (time_s[k] - time_s[k - 1])).sum::<f64>()
    };
    let power = |k: usize| moment[k] * phi_dot[k];
    let negative_work = trapezoid(&|k| power(k).max(0.0));
    let work = trapezoid(&power);
    // loss(K) = c ∫ w (M - K φ)^2, w = φ'^2, c = R / (α ω_max)^2;
    // spring(K) = K Δ(φ^2)/2. Minimize loss + spring over K >= 0.
    let c = motor.armature_resistance_ohm
        / (motor.motor_constant_nm_per_a * motor.max_speed_rad_per_s).powi(2);
    let w = |k: usize| phi_dot[k] * phi_dot[k];
    let a = trapezoid(&|k| w(k) * phi[k] * phi[k]);
    let b = trapezoid(&|k| w(k) * moment[k] * phi[k]);
    let half_dphi2 = 0.5 * (phi[n - 1] * phi[n - 1] - phi[0] * phi[0]);
    let spring = if a > 0.0 { ((2.0 * c * b - half_dphi2) / (2.0 * c * a)).max(0.0) } else { 0.0 };
    let loss = c * trapezoid(&|k| {
        let t = moment[k] - spring * phi[k];
        w(k) * t * t
    });
    let net = work - spring * half_dphi2;
    Some(RegenerationBound {
        negative_work_j: negative_work,
        net_lossless_j: net,
        with_armature_loss_j: net - loss,
        least_armature_loss_j: loss,
        best_spring_nm_per_rad: spring,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A knee that absorbs on half a cycle and gives back on the other:
    /// `M = M0 sin(wt)`, `φ' = V sin(wt)`: `P = M0 V sin^2`, all absorbed,
    /// `W- = W = M0 V T/2` over a period; with `φ = -V/w cos(wt)` the best
    /// spring and loss follow from the closed-form integrals.
    #[test]
    fn the_bounds_match_closed_forms() {
        let (m0, v, w) = (40.0, 3.0, 2.0 * std::f64::consts::PI);
        let n = 20001;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
        let phi: Vec<f64> = t.iter().map(|&t| -v / w * (w * t).cos()).collect();
        let phid: Vec<f64> = t.iter().map(|&t| v * (w * t).sin()).collect();
        let m: Vec<f64> = t.iter().map(|&t| m0 * (w * t).sin()).collect();
        let motor = BoundMotor {
            motor_constant_nm_per_a: 0.05,
            armature_resistance_ohm: 0.1,
            max_speed_rad_per_s: 500.0,
        };
        let b = regeneration_bound(&t, &phi, &phid, &m, &motor).unwrap();
        let work = m0 * v * 0.5;
        assert!((b.negative_work_j - work).abs() < 1e-6, "{b:?}");
        assert!((b.net_lossless_j - work).abs() < 1e-6, "{b:?}");
        // ∫ φ'^2 M φ = -M0 V^3/w ∫ sin^3 cos = 0: the best spring is 0, and
        // the loss is c M0^2 V^2 ∫ sin^4 = c M0^2 V^2 3/8.
        let c = 0.1 / (0.05f64 * 500.0).powi(2);
        assert!(b.best_spring_nm_per_rad.abs() < 1e-6, "{b:?}");
        let loss = c * m0 * m0 * v * v * 3.0 / 8.0;
        assert!((b.least_armature_loss_j - loss).abs() < 1e-6 * loss, "{b:?}");
        assert!(b.with_armature_loss_j < b.net_lossless_j);
    }

    /// A knee that only gives energy (motoring): nothing to absorb.
    #[test]
    fn a_motoring_knee_has_no_negative_work() {
        let t = [0.0, 0.5, 1.0];
        let b = regeneration_bound(
            &t,
            &[0.0, 0.1, 0.2],
            &[0.2, 0.2, 0.2],
            &[-5.0, -5.0, -5.0],
            &BoundMotor {
                motor_constant_nm_per_a: 0.05,
                armature_resistance_ohm: 0.1,
                max_speed_rad_per_s: 500.0,
            },
        )
        .unwrap();
        assert!(b.negative_work_j.abs() < 1e-300, "{b:?}");
        assert!(b.net_lossless_j < 0.0 && b.with_armature_loss_j < b.net_lossless_j);
        assert!(regeneration_bound(&t, &[0.0], &[0.0], &[0.0], &b_motor()).is_none());
    }

    fn b_motor() -> BoundMotor {
        BoundMotor {
            motor_constant_nm_per_a: 1.0,
            armature_resistance_ohm: 1.0,
            max_speed_rad_per_s: 1.0,
        }
    }
}
