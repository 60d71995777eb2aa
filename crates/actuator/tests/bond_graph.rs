//! The bond graphs of [`actuator::bond_graph`] (built with the `bondgraph`
//! API from Figures 13/15/48) against the hand-derived state equations
//! (3.7)-(3.9), (3.12)-(3.14), (3.20)-(3.22) of [`actuator::model`], at 300
//! seeded random states and times per model. Agreement to 1e-9 relative to
//! the largest term. A dropped nut mass would change theta_m'' by
//! m l^2/J_m ~ 1 %; a junction sign error changes a term at order one; eta
//! on the kinematic instead of the kinetic relation changes m l^2 eta into
//! m l^2 / eta (~20 % of the nut term).

mod common;

use actuator::bond_graph::actuator_bond_graph;
use actuator::model::{Actuator, ActuatorState};
use actuator::params::DesignParams;
use bondgraph::Source;
use common::TestRng;

fn knee_moment(t: f64) -> f64 {
    40.0 * (2.0 * std::f64::consts::PI * t).sin() - 15.0 * (5.0 * t).cos()
}

fn converter_u(t: f64) -> f64 {
    0.3 + 0.5 * (3.0 * t).sin()
}

#[test]
fn bond_graphs_match_hand_derived_equations_at_random_states() {
    let d = DesignParams::table_iv();
    for act in [
        Actuator::basic(d).unwrap(),
        Actuator::complex(d, 142.1).unwrap(),
        Actuator::generalized(d).unwrap(),
    ] {
        let graph = actuator_bond_graph(&act, Source::function(knee_moment), converter_u).unwrap();
        let m = &graph.model;
        assert_eq!(m.dim(), 3, "{:?}", act.kind());
        let i_phi = m.state_index(graph.knee_spring).unwrap();
        let i_p = m.state_index(graph.motor_inertia).unwrap();
        let i_q = m.state_index(graph.capacitor).unwrap();
        assert!(m.causality().is_derivative(graph.nut_mass), "nut mass in derivative causality");
        let jm = act.fixed().motor_inertia_kg_m2;
        let mut rng = TestRng(2024);
        for _ in 0..300 {
            let t = rng.uniform(0.0, 1.0);
            let s = ActuatorState {
                knee_angle_rad: rng.uniform(0.0, 1.2),
                motor_speed_rad_per_s: rng.uniform(-800.0, 800.0),
                capacitor_charge_c: rng.uniform(5000.0, 8000.0),
            };
            let mut x = [0.0; 3];
            x[i_phi] = s.knee_angle_rad;
            x[i_p] = jm * s.motor_speed_rad_per_s;
            x[i_q] = s.capacitor_charge_c;
            let mut dx = [0.0; 3];
            m.derivatives(t, &x, &mut dx).unwrap();
            let e = act.evaluate(&s, knee_moment(t), converter_u(t)).unwrap();
            let hand = [
                e.knee_velocity_rad_per_s,
                jm * e.motor_acceleration_rad_per_s2,
                e.capacitor_current_a,
            ];
            let graph_dx = [dx[i_phi], dx[i_p], dx[i_q]];
            for k in 0..3 {
                let scale = hand[k].abs().max(graph_dx[k].abs()).max(1e-3);
                assert!(
                    (hand[k] - graph_dx[k]).abs() < 1e-9 * scale,
                    "{:?} state {k}: hand {} graph {} at t = {t}, {s:?}",
                    act.kind(),
                    hand[k],
                    graph_dx[k]
                );
            }
        }
    }
}
