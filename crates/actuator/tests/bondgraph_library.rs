//! The knee actuator of Thesis Figure 13 built by `bondgraph::library`'s
//! `actuator_graph` at thesis Table I with the Table IV design
//! ([`table_iv_bond_graph_params`]), against state equations derived by hand
//! here: (3.7)-(3.9) for the frictionless screw, (3.12)-(3.14) with the
//! Coulomb friction of (3.10), and (3.20)-(3.22) with the generalized
//! friction of (3.15)-(3.19). Both sides are evaluated at 300 seeded random
//! states and times; they must agree to 1e-12 relative to the size of the
//! terms. Then the graph's causality, its energy balance over an RK4 run,
//! and the power on every bond.
//!
//! What a wrong graph would produce: dropping the ballnut mass (derivative
//! causality) changes `θ_m''` by `m l² / J_m` ≈ 1 %; a sign error in a
//! junction changes a term at order one; applying η to the kinematic
//! relation instead of the kinetic one changes `m l² η` into `m l² / η`.
//!
//! These tests live in `actuator`, not in `bondgraph`, because the thesis
//! tables are defined here and `bondgraph` depends on no crate of the leg.

use std::f64::consts::PI;
use std::ops::ControlFlow;
use std::sync::Arc;

use actuator::bond_graph::table_iv_bond_graph_params;
use actuator::params::{DesignParams, FixedParams};
use bondgraph::library::{ActuatorInputs, ActuatorParams, ScrewFriction, actuator_graph};
use bondgraph::{ElementKind, LoopCause, Modulus, Source};

/// Table IV crank-slider geometry with Table I's c = 0.
const A: f64 = DesignParams::table_iv().link_a_m;
const D: f64 = DesignParams::table_iv().link_d_m;
const C_LINK: f64 = FixedParams::table_i().link_c_m;
const GAMMA: f64 = DesignParams::table_iv().gamma_rad;
const PHI_L: f64 = DesignParams::table_iv().phi_l_rad;

/// Table IV initial capacitor charge q_C0 (C).
const Q_C0: f64 = DesignParams::table_iv().initial_charge_c;

/// The graph's parameters are Table I's motor and nut with Table IV's
/// spring, capacitor and lead, field by field, at the values the thesis
/// prints (Table I: α 0.054 N m/A, R 0.0821 Ω, J_m 1.29e-4 kg m², m 2.1 kg;
/// Table IV: C 221.54 F, K 47.64 N m/rad, l 5.08 mm/rev).
#[test]
fn table_iv_bond_graph_params_are_the_printed_tables() {
    let printed = ActuatorParams {
        motor_constant_nm_per_a: 0.054,
        armature_resistance_ohm: 0.0821,
        motor_inertia_kg_m2: 1.29e-4,
        nut_mass_kg: 2.1,
        lead_m_per_rad: 5.08e-3 / (2.0 * PI),
        knee_spring_nm_per_rad: 47.64,
        capacitance_f: 221.54,
    };
    // The derived `PartialEq` compares every field exactly.
    assert_eq!(table_iv_bond_graph_params(), printed);
}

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
    let params = table_iv_bond_graph_params();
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
    let act = actuator_graph(&table_iv_bond_graph_params(), inputs(), ScrewFriction::None).unwrap();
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
    let act_f = actuator_graph(&table_iv_bond_graph_params(), inputs(), coulomb).unwrap();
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
    let params = table_iv_bond_graph_params();
    for friction in [
        ScrewFriction::None,
        ScrewFriction::Coulomb { positive_speed_torque_nm: 0.012, negative_speed_torque_nm: 0.009 },
        ScrewFriction::Efficiency { efficiency: 0.9 },
    ] {
        let act = actuator_graph(&params, inputs(), friction).unwrap();
        let model = act.graph.compile().unwrap();
        let x0 = [0.2, 0.0, Q_C0];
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

/// Knee moment, modulus and converter ratio of the power test.
fn power_inputs() -> ActuatorInputs {
    ActuatorInputs {
        knee_moment: Source::function(|t: f64| 60.0 * (2.0 * PI * t).sin()),
        modulus_g: Arc::new(|phi: f64| 25.0 + 10.0 * phi.cos()),
        converter_u: Modulus::of_time(|t: f64| 0.6 * (4.0 * t).cos()),
    }
}

/// Power on every bond at arbitrary states: junctions and lossless
/// two-ports conserve power exactly, the lossy screw transformer loses
/// `1 - η` of the power through it in either direction, and storage
/// elements charge at `e·f`.
#[test]
fn junctions_and_two_ports_conserve_power_and_the_screw_loses_ten_percent() {
    let params = table_iv_bond_graph_params();
    let act =
        actuator_graph(&params, power_inputs(), ScrewFriction::Efficiency { efficiency: 0.9 })
            .unwrap();
    let model = act.graph.compile().unwrap();
    let (mut forward, mut backward) = (0, 0);
    for k in 0..200 {
        let s = k as f64;
        let t = 0.013 * s;
        let x = [
            0.6 + 0.5 * (0.7 * s).sin(),
            params.motor_inertia_kg_m2 * 400.0 * (1.3 * s).cos(),
            Q_C0 + 10.0 * (0.3 * s).sin(),
        ];
        let snap = model.snapshot(t, &x).unwrap();
        let scale: f64 = snap.power.iter().map(|p| p.abs()).sum::<f64>().max(1e-300);
        for (i, el) in act.graph.elements().iter().enumerate() {
            let p_in = snap.element_power_in[i];
            match el.kind {
                ElementKind::Zero
                | ElementKind::One
                | ElementKind::Tf { .. }
                | ElementKind::Gy { .. } => {
                    assert!(
                        p_in.abs() <= 1e-13 * scale,
                        "{} does not conserve power: {p_in} W",
                        el.name
                    );
                }
                _ => {}
            }
        }
        // Screw: bond 6 in (nut side), bond 7 out (motor side).
        let p6 = snap.power(act.bonds[5]);
        let p7 = snap.power(act.bonds[6]);
        if p6 > 0.0 {
            forward += 1;
            assert!((p7 - 0.9 * p6).abs() <= 1e-12 * p6.abs(), "back-driving: {p7} vs 0.9 x {p6}");
        } else {
            backward += 1;
            assert!((p6 - 0.9 * p7).abs() <= 1e-12 * p7.abs(), "motor driving: {p6} vs 0.9 x {p7}");
        }
        // Storage charges at e f: the capacitor's q' is its bond flow.
        let q_dot = snap.state_derivative[2];
        assert!((q_dot - snap.flow(act.bonds[12])).abs() <= 1e-15 * q_dot.abs().max(1.0));
    }
    assert!(forward > 20 && backward > 20, "both power directions sampled: {forward} / {backward}");
}
