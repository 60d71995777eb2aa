//! The knee actuator of Thesis Figure 13 built as a bond graph
//! (`bondgraph::library`) against the hand-derived state equations:
//! (3.7)-(3.9) for the frictionless screw, (3.12)-(3.14) with the Coulomb
//! friction of (3.10), and (3.20)-(3.22) with the generalized friction of
//! (3.15)-(3.19). Both sides are evaluated at 300 seeded random states and
//! times; they must agree to 1e-12 relative to the size of the terms.
//!
//! What a wrong graph would produce: dropping the ballnut mass (derivative
//! causality) changes `θ_m''` by `m l² / J_m` ≈ 1 %; a sign error in a
//! junction changes a term at order one; applying η to the kinematic
//! relation instead of the kinetic one changes `m l² η` into `m l² / η`.

mod common;

use std::f64::consts::PI;
use std::ops::ControlFlow;
use std::sync::Arc;

use bondgraph::library::{ActuatorInputs, ActuatorParams, ScrewFriction, actuator_graph};
use bondgraph::{LoopCause, Modulus, Source};

/// Table IV crank-slider geometry (c = 0).
const A: f64 = 0.055;
const D: f64 = 0.25;
const C_LINK: f64 = 0.0;
const GAMMA: f64 = 1.32;
const PHI_L: f64 = 1.17;

/// `G = dφ_k/db` from (3.3)/(3.6) with `b(θ2)` from the loop equations
/// (docs/thesis-reading.md form of (3.4)) and `θ2 = π - φ_l - φ_k` (3.1).
fn modulus_g(phi_k: f64) -> f64 {
    let theta2 = PI - PHI_L - phi_k;
    let b = -C_LINK * GAMMA.cos()
        + (A * A + D * D - 2.0 * A * D * theta2.cos() - (C_LINK * GAMMA.sin()).powi(2)).sqrt();
    let arg =
        (-A * A + b * b + 2.0 * b * C_LINK * GAMMA.cos() + C_LINK * C_LINK - D * D) / (2.0 * A * D);
    (b + C_LINK * GAMMA.cos()) / (A * D * (1.0 - arg * arg).sqrt())
}

fn knee_moment(t: f64) -> f64 {
    40.0 * (2.0 * PI * t).sin() - 15.0 * (5.0 * t).cos()
}

fn duty(t: f64) -> f64 {
    0.3 + 0.5 * (3.0 * t).sin()
}

fn inputs() -> ActuatorInputs {
    ActuatorInputs {
        knee_moment: Source::function(knee_moment),
        modulus_g: Arc::new(modulus_g),
        converter_u: Modulus::of_time(duty),
    }
}

/// Seeded xorshift generator, uniform in [lo, hi).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// Hand-derived right-hand side in the graph's states
/// `[φ_k, p_m = J_m θ_m', q_C]`; returns `(derivatives, term scale)`.
fn hand(p: &ActuatorParams, friction: ScrewFriction, t: f64, x: [f64; 3]) -> ([f64; 3], f64) {
    let (alpha, r, jm, m, l, k, c) = (
        p.motor_constant_nm_per_a,
        p.armature_resistance_ohm,
        p.motor_inertia_kg_m2,
        p.nut_mass_kg,
        p.lead_m_per_rad,
        p.knee_spring_nm_per_rad,
        p.capacitance_f,
    );
    let (phi_k, q_c) = (x[0], x[2]);
    let theta_m_dot = x[1] / jm;
    let g = modulus_g(phi_k);
    let u = duty(t);
    let mk = knee_moment(t);
    // (3.7), (3.12), (3.20): φ_k' = G l θ_m'.
    let phi_dot = g * l * theta_m_dot;
    // (3.9), (3.14), (3.22): i_C = α u θ_m'/R - u² q_C/(R C).
    let i_c = alpha * u / r * theta_m_dot - u * u / (r * c) * q_c;
    let electrical = -alpha * alpha / r * theta_m_dot + alpha * u / (r * c) * q_c;
    let (theta_ddot, scale) = match friction {
        ScrewFriction::None => {
            // (3.8)
            let terms = [l * g * mk, -l * g * k * phi_k, electrical];
            (
                terms.iter().sum::<f64>() / (jm + m * l * l),
                terms.iter().map(|v| v.abs()).sum::<f64>(),
            )
        }
        ScrewFriction::Coulomb { positive_speed_torque_nm, negative_speed_torque_nm } => {
            // (3.13), Φ_fric(θ_m') = |τ| sign(θ_m') (3.10).
            let fric = if theta_m_dot > 0.0 {
                positive_speed_torque_nm
            } else if theta_m_dot < 0.0 {
                -negative_speed_torque_nm
            } else {
                0.0
            };
            let terms = [l * g * mk, -l * g * k * phi_k, electrical, -fric];
            (
                terms.iter().sum::<f64>() / (jm + m * l * l),
                terms.iter().map(|v| v.abs()).sum::<f64>(),
            )
        }
        ScrewFriction::Efficiency { efficiency } => {
            // Power from the nut into the screw, P = e6 f6 with
            // e6 = (J_m A - m l B)/(J_m + η m l²), A = G (M_k - K φ_k) the
            // force on the nut, B the electrical torque, f6 = l θ_m': its
            // sign does not depend on η. η = efficiency when P > 0
            // (back-driving), 1/efficiency when the motor drives (3.18)-(3.19).
            let force_on_nut = g * (mk - k * phi_k);
            let p_nut_to_screw = (jm * force_on_nut - m * l * electrical) * l * theta_m_dot;
            let eta = if p_nut_to_screw >= 0.0 { efficiency } else { 1.0 / efficiency };
            // (3.21)
            let terms = [eta * l * g * mk, -eta * l * g * k * phi_k, electrical];
            (
                terms.iter().sum::<f64>() / (jm + m * l * l * eta),
                terms.iter().map(|v| v.abs()).sum::<f64>(),
            )
        }
    };
    ([phi_dot, jm * theta_ddot, i_c], scale)
}

#[track_caller]
fn check_against_hand(friction: ScrewFriction) {
    let params = common::actuator_params();
    let act = actuator_graph(&params, inputs(), friction).unwrap();
    let model = act.graph.compile().unwrap();
    assert_eq!(model.state_elements(), &[act.knee_spring, act.motor_inertia, act.capacitor]);
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut dx = [0.0; 3];
    for _ in 0..300 {
        let t = rng.uniform(0.0, 1.2);
        let x = [
            rng.uniform(0.0, 1.2),
            params.motor_inertia_kg_m2 * rng.uniform(-600.0, 600.0),
            rng.uniform(6000.0, 7000.0),
        ];
        model.derivatives(t, &x, &mut dx).unwrap();
        let (want, scale) = hand(&params, friction, t, x);
        let jm = params.motor_inertia_kg_m2;
        let tol = [
            1e-12 * want[0].abs().max(1e-300),
            1e-12 * jm * scale / (jm + params.nut_mass_kg * params.lead_m_per_rad.powi(2) * 0.9),
            1e-12
                * (params.motor_constant_nm_per_a * duty(t) / params.armature_resistance_ohm
                    * x[1]
                    / jm)
                    .abs()
                    .max(
                        (duty(t).powi(2) * x[2]
                            / (params.armature_resistance_ohm * params.capacitance_f))
                            .abs(),
                    ),
        ];
        for i in 0..3 {
            assert!(
                (dx[i] - want[i]).abs() <= tol[i],
                "{friction:?}: state {i} at t = {t}, x = {x:?}: graph {} vs hand {} (tol {})",
                dx[i],
                want[i],
                tol[i]
            );
        }
    }
}

#[test]
fn basic_actuator_matches_eqs_3_7_to_3_9() {
    check_against_hand(ScrewFriction::None);
}

#[test]
fn coulomb_friction_actuator_matches_eqs_3_12_to_3_14() {
    check_against_hand(ScrewFriction::Coulomb {
        positive_speed_torque_nm: 0.012,
        negative_speed_torque_nm: 0.009,
    });
}

#[test]
fn generalized_friction_actuator_matches_eqs_3_20_to_3_22() {
    check_against_hand(ScrewFriction::Efficiency { efficiency: 0.9 });
}

#[test]
fn actuator_causality_is_the_thesis_one() {
    let act = actuator_graph(&common::actuator_params(), inputs(), ScrewFriction::None).unwrap();
    let report = act.graph.causality().unwrap();
    assert_eq!(report.derivative_storage, vec![act.nut_mass]);
    assert!(report.arbitrary_resistors.is_empty());
    // One loop, from the nut mass in derivative causality (B.4)-(B.5).
    assert_eq!(report.algebraic_loops.len(), 1);
    assert_eq!(report.algebraic_loops[0].cause, LoopCause::DerivativeCausality);
    assert!(report.algebraic_loops[0].bonds.contains(&act.bonds[4])); // bond 5
    let dot = act.graph.to_dot(Some(&report));
    assert!(dot.contains("I: m\", fontcolor=red"));
    // Figure 15: the Coulomb friction R changes neither the states nor adds
    // an algebraic loop (§3.1.2).
    let coulomb =
        ScrewFriction::Coulomb { positive_speed_torque_nm: 0.01, negative_speed_torque_nm: 0.01 };
    let act_f = actuator_graph(&common::actuator_params(), inputs(), coulomb).unwrap();
    let report_f = act_f.graph.causality().unwrap();
    assert_eq!(
        report_f.integral_storage,
        vec![act_f.knee_spring, act_f.motor_inertia, act_f.capacitor]
    );
    assert_eq!(report_f.algebraic_loops.len(), 1);
    assert_eq!(report_f.algebraic_loops[0].cause, LoopCause::DerivativeCausality);
    assert!(report_f.arbitrary_resistors.is_empty());
}

/// An RK4 stride-length simulation of every variant: the energy balance
/// (knee work in = spring + nut + motor + capacitor energy change + armature,
/// friction and screw losses) closes to 1e-9 relative.
#[test]
fn actuator_energy_balance_closes() {
    let params = common::actuator_params();
    for friction in [
        ScrewFriction::None,
        ScrewFriction::Coulomb { positive_speed_torque_nm: 0.012, negative_speed_torque_nm: 0.009 },
        ScrewFriction::Efficiency { efficiency: 0.9 },
    ] {
        let act = actuator_graph(&params, inputs(), friction).unwrap();
        let model = act.graph.compile().unwrap();
        let x0 = [0.2, 0.0, 6726.0];
        let run =
            model.simulate_rk4(0.0, &x0, 0.3, 2e-6, |_, _| ControlFlow::Continue(())).unwrap();
        let bal = &run.balance;
        assert!(bal.relative_residual < 1e-9, "{friction:?}: {bal:?}");
        assert!(bal.dissipated_j > 0.0, "{friction:?}: the armature must dissipate: {bal:?}");
        if !matches!(friction, ScrewFriction::None) {
            let loss = bal.elements[act.friction.unwrap_or(act.screw).index()].energy_in_j;
            assert!(loss > 0.0, "{friction:?}: the screw friction must dissipate, got {loss} J");
        }
        assert_eq!(model.mode_conflicts(), 0);
        match friction {
            ScrewFriction::Efficiency { .. } => {
                // Energy leaving the lossy screw is 0.9 of the energy
                // entering it, in whichever direction it flows.
                let eff = bal.through_efficiency(&act.graph, act.screw, &[]).unwrap();
                assert!((eff - 0.9).abs() < 1e-12, "screw efficiency {eff}");
            }
            ScrewFriction::Coulomb { .. } => {
                // Thesis §3.3.2: energy in and out of the friction junction,
                // excluding the friction bond; the difference is the friction
                // loss, and the efficiency lies in (0, 1).
                let fric = act.friction.unwrap();
                let (entering, leaving) = bal.through(&act.graph, act.motor_shaft, &[fric]);
                let loss = bal.elements[fric.index()].energy_in_j;
                assert!(
                    ((entering - leaving) - loss).abs() <= 1e-9 * entering,
                    "{entering} - {leaving} vs {loss}"
                );
                let eff = leaving / entering;
                assert!(eff > 0.0 && eff < 1.0, "ballscrew efficiency {eff}");
            }
            ScrewFriction::None => {
                let eff = bal.through_efficiency(&act.graph, act.screw, &[]).unwrap();
                assert!((eff - 1.0).abs() < 1e-12, "lossless screw efficiency {eff}");
            }
        }
    }
}
