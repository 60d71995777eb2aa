//! Power on every bond at arbitrary states: junctions and lossless
//! two-ports conserve power exactly, the lossy screw transformer loses
//! `1 - η` of the power through it in either direction, and storage
//! elements charge at `e·f`. A derivative-causality chain through a
//! nonlinear integral storage element is checked against its hand solution.

mod common;

use std::f64::consts::PI;
use std::sync::Arc;

use bondgraph::library::{ActuatorInputs, ScrewFriction, actuator_graph};
use bondgraph::{BondGraph, Constitutive, ElementKind, Law, Modulus, Source, TfConvention};

fn inputs() -> ActuatorInputs {
    ActuatorInputs {
        knee_moment: Source::function(|t: f64| 60.0 * (2.0 * PI * t).sin()),
        modulus_g: Arc::new(|phi: f64| 25.0 + 10.0 * phi.cos()),
        converter_u: Modulus::of_time(|t: f64| 0.6 * (4.0 * t).cos()),
    }
}

#[test]
fn junctions_and_two_ports_conserve_power_and_the_screw_loses_ten_percent() {
    let params = common::actuator_params();
    let act =
        actuator_graph(&params, inputs(), ScrewFriction::Efficiency { efficiency: 0.9 }).unwrap();
    let model = act.graph.compile().unwrap();
    let (mut forward, mut backward) = (0, 0);
    for k in 0..200 {
        let s = k as f64;
        let t = 0.013 * s;
        let x = [
            0.6 + 0.5 * (0.7 * s).sin(),
            1.29e-4 * 400.0 * (1.3 * s).cos(),
            6726.0 + 10.0 * (0.3 * s).sin(),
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

/// A nonlinear flywheel `f = Φ(p) = p/J1 + ε p³` in integral causality
/// drives, through a gear n, an inertia J2 in derivative causality:
/// `p1' (1 + J2 Φ'(p1)/n²) = T`. The chain needs `Φ'`, exact or by
/// central difference.
#[test]
fn derivative_chain_through_nonlinear_storage() {
    let (j1, eps, j2, n, torque) = (0.01, 50.0, 0.03, 2.0, 0.7);
    for exact in [true, false] {
        let mut law = Law::new(move |p: f64| p / j1 + eps * p * p * p);
        if exact {
            law = law.with_derivative(move |p: f64| 1.0 / j1 + 3.0 * eps * p * p);
        }
        let mut g = BondGraph::new();
        let se = g.add_se("T", Source::constant(torque));
        let a = g.add_one("w1");
        let i1 = g.add_i("J1", Constitutive::Nonlinear(law)).unwrap();
        let tf = g.add_tf("n", Modulus::Constant(n), TfConvention::EffortInToOut).unwrap();
        let b = g.add_one("w2");
        let i2 = g.add_i("J2", Constitutive::Linear(j2)).unwrap();
        for (x, y) in [(se, a), (a, i1), (a, tf), (tf, b), (b, i2)] {
            g.bond(x, y).unwrap();
        }
        let model = g.compile().unwrap();
        let mut dp = [0.0];
        for p in [-0.3, -0.05, 0.0, 0.1, 0.4] {
            model.derivatives(0.0, &[p], &mut dp).unwrap();
            let dphi = 1.0 / j1 + 3.0 * eps * p * p;
            let want = torque / (1.0 + j2 * dphi / (n * n));
            let tol = if exact { 1e-14 } else { 1e-8 };
            assert!(
                (dp[0] - want).abs() <= tol * want.abs(),
                "exact = {exact}, p = {p}: {} vs {want}",
                dp[0]
            );
        }
    }
}

/// A lossy transformer outside any loop: the power direction is known
/// before the efficiency is applied, and the right branch is found from
/// either initial guess (first call, then after a direction change).
#[test]
fn explicit_lossy_transformer_switches_branch() {
    let mut g = BondGraph::new();
    let se = g.add_se("V", Source::function(|t: f64| if t < 1.0 { 2.0 } else { -2.0 }));
    let tf =
        g.add_lossy_tf("gear", Modulus::Constant(3.0), TfConvention::EffortInToOut, 0.8).unwrap();
    let j = g.add_one("w");
    let inertia = g.add_i("J", Constitutive::Linear(0.5)).unwrap();
    for (x, y) in [(se, tf), (tf, j), (j, inertia)] {
        g.bond(x, y).unwrap();
    }
    let model = g.compile().unwrap();
    let mut dp = [0.0];
    // Spinning forward, source pushing forward: power flows in → out, η = 0.8.
    model.derivatives(0.0, &[1.0], &mut dp).unwrap();
    assert!((dp[0] - 0.8 * 3.0 * 2.0).abs() < 1e-15);
    // Source pushing backward against forward spin: power flows out → in,
    // η = 1/0.8.
    model.derivatives(2.0, &[1.0], &mut dp).unwrap();
    assert!((dp[0] + 3.0 * 2.0 / 0.8).abs() < 1e-14);
    // Back to forward.
    model.derivatives(0.0, &[1.0], &mut dp).unwrap();
    assert!((dp[0] - 0.8 * 3.0 * 2.0).abs() < 1e-15);
    assert_eq!(model.mode_conflicts(), 0);
}
