//! Power through nonlinear and lossy elements: a derivative-causality
//! chain through a nonlinear integral storage element against its hand
//! solution, and a lossy transformer outside any loop choosing its
//! efficiency by the direction of power. (Power on every bond of the knee
//! actuator's graph is checked in the `actuator` crate's
//! `tests/bondgraph_library.rs`, at the thesis' tables defined there.)

use bondgraph::{BondGraph, Constitutive, Law, Modulus, Source, TfConvention};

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
