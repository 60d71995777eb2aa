//! The hand-derived state equations against independent checks, on a
//! synthetic stride (no shared data needed):
//!
//! - instantaneous power balance of every model at random states: the human
//!   power `M_k phi_k'` equals the stored-energy rates plus the armature and
//!   friction losses. A wrong sign or factor in (3.8)/(3.13)/(3.21) breaks it
//!   by O(1) W;
//! - the generalized model's eta is consistent with the sign of the power
//!   through the screw that it produces (the algebraic loop of §3.3.3);
//! - the u-inversion reproduces the reference acceleration exactly;
//! - over a stride, energy closes to 1e-6 of the energy moved (basic,
//!   complex) and the generalized imbalance equals the friction loss to 1e-3 J;
//! - the cost path and the full simulation agree; infeasible designs are typed.

mod common;

use actuator::model::{Actuator, ActuatorState, Friction};
use actuator::params::{DesignParams, FixedParams};
use actuator::reference::KneeSample;
use actuator::simulate::{charge_gain, simulate_stride};
use actuator::{ActuatorError, Infeasibility};
use common::{TestRng, synthetic_reference};

/// Table IV with a higher capacitor voltage (54 V) so that the synthetic
/// stride, which is not the one Table IV was optimized for, keeps |u| <= 1.
fn synthetic_design() -> DesignParams {
    DesignParams { initial_charge_c: 12000.0, ..DesignParams::table_iv() }
}

fn models() -> Vec<Actuator> {
    let d = synthetic_design();
    vec![
        Actuator::basic(d).unwrap(),
        Actuator::complex(d, 142.1).unwrap(),
        Actuator::generalized(d).unwrap(),
    ]
}

#[test]
fn instantaneous_power_balance_at_random_states() {
    let mut rng = TestRng(0x1234_5678);
    let f = FixedParams::table_i();
    for act in models() {
        let d = *act.design();
        let l = act.lead_m_per_rad();
        for _ in 0..500 {
            let s = ActuatorState {
                knee_angle_rad: rng.uniform(0.0, 1.2),
                motor_speed_rad_per_s: rng.uniform(-800.0, 800.0),
                capacitor_charge_c: rng.uniform(5000.0, 8000.0),
            };
            let m_k = rng.uniform(-80.0, 80.0);
            let u = rng.uniform(-1.0, 1.0);
            let e = act.evaluate(&s, m_k, u).unwrap();
            let (phi, w, q) = (s.knee_angle_rad, s.motor_speed_rad_per_s, s.capacitor_charge_c);
            let p_human = m_k * e.knee_velocity_rad_per_s;
            let p_spring = d.spring_stiffness_nm_per_rad * phi * e.knee_velocity_rad_per_s;
            let p_kinetic = (f.motor_inertia_kg_m2 + f.nut_mass_kg * l * l)
                * w
                * e.motor_acceleration_rad_per_s2;
            let p_arm = f.armature_resistance_ohm * e.armature_current_a.powi(2);
            let p_cap = q / d.capacitance_f * e.capacitor_current_a;
            let p_fric = match act.friction() {
                Friction::None => 0.0,
                Friction::Complex(_) => e.friction_torque_nm * w,
                Friction::Generalized { .. } => (1.0 - e.eta) * e.screw_force_n * l * w,
            };
            assert!(p_fric >= 0.0, "friction generates power: {p_fric}");
            let scale = p_human.abs() + p_arm + p_cap.abs() + p_kinetic.abs() + 1.0;
            let residual = p_human - p_spring - p_kinetic - p_arm - p_cap - p_fric;
            assert!(residual.abs() < 1e-10 * scale, "{:?}: residual {residual} W", act.kind());
        }
    }
}

#[test]
fn generalized_eta_is_consistent_with_the_power_it_produces() {
    let mut rng = TestRng(99);
    let act = Actuator::generalized(DesignParams::table_iv()).unwrap();
    let (mut back, mut driven) = (0, 0);
    for _ in 0..2000 {
        let s = ActuatorState {
            knee_angle_rad: rng.uniform(0.0, 1.2),
            motor_speed_rad_per_s: rng.uniform(-800.0, 800.0),
            capacitor_charge_c: rng.uniform(5000.0, 8000.0),
        };
        let e = act.evaluate(&s, rng.uniform(-80.0, 80.0), rng.uniform(-1.0, 1.0)).unwrap();
        // Power through the TF from the nut side, recomputed from the result.
        let m = act.fixed().nut_mass_kg;
        let l = act.lead_m_per_rad();
        let e6 = e.axial_force_n - m * l * e.motor_acceleration_rad_per_s2;
        assert!((e6 - e.screw_force_n).abs() < 1e-9 * e6.abs().max(1.0));
        let p = e6 * l * s.motor_speed_rad_per_s;
        if p > 0.0 {
            back += 1;
            assert!((e.eta - 0.9).abs() < 1e-15, "back-driven but eta = {}", e.eta);
        } else if p < 0.0 {
            driven += 1;
            assert!((e.eta - 1.0 / 0.9).abs() < 1e-15, "driven but eta = {}", e.eta);
        }
    }
    assert!(back > 100 && driven > 100, "both branches exercised: {back} / {driven}");
}

#[test]
fn inversion_reproduces_the_reference_motion() {
    let mut rng = TestRng(7);
    for act in models() {
        for _ in 0..200 {
            let r = KneeSample {
                knee_angle_rad: rng.uniform(0.05, 1.1),
                knee_velocity_rad_per_s: rng.uniform(-6.0, 6.0),
                knee_acceleration_rad_per_s2: rng.uniform(-100.0, 100.0),
                knee_moment_nm: rng.uniform(-80.0, 80.0),
            };
            let inv = act.inversion_terms(&r).unwrap();
            let q = rng.uniform(5000.0, 8000.0);
            let s = ActuatorState {
                knee_angle_rad: r.knee_angle_rad,
                motor_speed_rad_per_s: inv.motor_speed_rad_per_s,
                capacitor_charge_c: q,
            };
            let e = act.evaluate(&s, r.knee_moment_nm, inv.u_times_charge_c / q).unwrap();
            let tol = 1e-9 * (1.0 + inv.motor_acceleration_rad_per_s2.abs());
            assert!(
                (e.motor_acceleration_rad_per_s2 - inv.motor_acceleration_rad_per_s2).abs() < tol,
                "{:?}",
                act.kind()
            );
            assert!((e.knee_velocity_rad_per_s - r.knee_velocity_rad_per_s).abs() < 1e-12);
            // d(phi')/dt = G' phi' l w + G l w' must equal phi''.
            let md = act.modulus(r.knee_angle_rad).unwrap();
            let l = act.lead_m_per_rad();
            let phi2 = md.dg_dphi_per_m * r.knee_velocity_rad_per_s * l * inv.motor_speed_rad_per_s
                + md.g_rad_per_m * l * inv.motor_acceleration_rad_per_s2;
            assert!((phi2 - r.knee_acceleration_rad_per_s2).abs() < 1e-9 * (1.0 + phi2.abs()));
            // (C.8): d(q^2)/dt = 2 q i_C when u q = w.
            let rate = 2.0 * q * e.capacitor_current_a;
            assert!((rate - inv.charge_squared_rate).abs() < 1e-9 * (1.0 + rate.abs()));
        }
    }
}

#[test]
fn stride_energy_balance_and_tracking() {
    let r = synthetic_reference(16);
    for act in models() {
        let sim = simulate_stride(&act, &r).unwrap();
        let s = sim.summary;
        let kind = act.kind();
        // The steps are split at the Coulomb jump (complex) and the eta
        // switch (generalized), so every model tracks like the smooth one.
        let tracking_tol = 1e-6;
        assert!(s.tracking_rms_rad < tracking_tol, "{kind:?}: tracking {}", s.tracking_rms_rad);
        match act.friction() {
            Friction::Generalized { .. } => {
                assert!(s.friction_loss_j > 0.1, "{kind:?} friction {}", s.friction_loss_j);
                assert!(
                    (s.imbalance_without_friction_j - s.friction_loss_j).abs() < 1e-3,
                    "imbalance {} vs friction {}",
                    s.imbalance_without_friction_j,
                    s.friction_loss_j
                );
            }
            _ => {
                assert!(
                    s.energy_residual_j.abs() < 1e-6 * s.energy_moved_j,
                    "{kind:?}: residual {} J of {} J moved",
                    s.energy_residual_j,
                    s.energy_moved_j
                );
            }
        }
        // The cost path integrates the same four states with the same steps.
        let gain = charge_gain(&act, &r).unwrap();
        assert!((gain - s.charge_gain_c).abs() < 1e-12, "{gain} vs {}", s.charge_gain_c);
        // Record lengths: one row per node.
        assert_eq!(sim.record.time_s.len(), r.steps() + 1);
        assert_eq!(sim.record.screw_efficiency.len(), r.steps() + 1);
    }
}

#[test]
fn charge_gain_converges_with_step() {
    let act = Actuator::basic(synthetic_design()).unwrap();
    let coarse = charge_gain(&act, &synthetic_reference(16)).unwrap();
    let fine = charge_gain(&act, &synthetic_reference(64)).unwrap();
    assert!((coarse - fine).abs() < 1e-5, "h: {coarse}, h/4: {fine}");
}

#[test]
fn infeasible_designs_are_typed() {
    let r = synthetic_reference(4);
    // A capacitor voltage far too low for the required torque: |u| > 1.
    let mut d = synthetic_design();
    d.initial_charge_c = 1.0;
    let act = Actuator::basic(d).unwrap();
    let res = charge_gain(&act, &r);
    assert!(
        matches!(
            res,
            Err(ActuatorError::Infeasible(Infeasibility::ConverterRatioOutOfRange { .. }))
        ),
        "{res:?}"
    );
    // phi_l such that theta2 crosses 0 within the stride: G not real.
    let mut d = synthetic_design();
    d.phi_l_rad = 2.6;
    let act = Actuator::basic(d).unwrap();
    let res = simulate_stride(&act, &r);
    assert!(
        matches!(res, Err(ActuatorError::Infeasible(Infeasibility::ModulusNotReal { .. }))),
        "{res:?}"
    );
    // Parameters out of range never reach the equations.
    let mut d = DesignParams::table_iv();
    d.link_d_m = 0.0;
    assert!(matches!(
        Actuator::basic(d),
        Err(ActuatorError::InvalidParameter { parameter: "link_d_m", .. })
    ));
}
