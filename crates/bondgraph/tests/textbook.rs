//! Textbook bond graphs with closed-form solutions, simulated with RK4
//! through the shared `ode` layer: states against the analytic solution,
//! and the energy balance (sources in = storage change + dissipation)
//! closing to 1e-9 relative.
//!
//! A sign error in any junction sum or constitutive law changes the
//! trajectories at order one (wrong damping, wrong frequency, or
//! divergence), far above the 1e-8 tolerances used here; a missing factor in
//! the derivative-causality solve (two inertias) changes the time constant
//! by `J2 / (n² J1)` = 50 %.

use std::ops::ControlFlow;

use bondgraph::{BondGraph, Constitutive, Model, Modulus, Source, TfConvention};

fn go(_: f64, _: &[f64]) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

/// Samples `(t, x)` every `every` steps.
fn trajectory(
    model: &Model,
    x0: &[f64],
    t_end: f64,
    h: f64,
    every: usize,
) -> (Vec<(f64, Vec<f64>)>, f64) {
    let mut out = Vec::new();
    let mut k = 0usize;
    let run = model
        .simulate_rk4(0.0, x0, t_end, h, |t, x| {
            if k.is_multiple_of(every) {
                out.push((t, x.to_vec()));
            }
            k += 1;
            ControlFlow::Continue(())
        })
        .unwrap();
    (out, run.balance.relative_residual)
}

#[track_caller]
fn check_close(what: &str, t: f64, got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "{what} at t = {t}: got {got}, want {want} (tol {tol})");
}

/// Mass m on spring k with damper b, pushed by a constant force F from
/// rest at x0: `x(t) = F/k + e^{-ζω t}(a cos ω_d t + c sin ω_d t)`.
#[test]
fn mass_spring_damper_matches_closed_form() {
    let (m, k, b, force, x0) = (2.0, 50.0, 1.5, 3.0, 0.1);
    let mut g = BondGraph::new();
    let se = g.add_se("F", Source::constant(force));
    let v = g.add_one("v");
    let mass = g.add_i("m", Constitutive::Linear(m)).unwrap();
    let spring = g.add_c("k", Constitutive::Linear(1.0 / k)).unwrap();
    let damper = g.add_r("b", Constitutive::Linear(b)).unwrap();
    for e in [mass, spring, damper] {
        g.bond(v, e).unwrap();
    }
    g.bond(se, v).unwrap();
    let model = g.compile().unwrap();
    assert_eq!(model.state_elements(), &[mass, spring]);
    let wn = (k / m).sqrt();
    let zeta = b / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let a = x0 - force / k;
    let c = zeta * wn * a / wd;
    let (traj, rel) = trajectory(&model, &[0.0, x0], 3.0, 1e-4, 100);
    for (t, x) in &traj {
        let env = (-zeta * wn * t).exp();
        let pos = force / k + env * (a * (wd * t).cos() + c * (wd * t).sin());
        let vel = env
            * ((c * wd - zeta * wn * a) * (wd * t).cos()
                - (a * wd + zeta * wn * c) * (wd * t).sin());
        check_close("x", *t, x[1], pos, 1e-9);
        check_close("p", *t, x[0], m * vel, 1e-9);
    }
    assert!(rel < 1e-9, "energy balance relative residual {rel}");
}

/// Parallel RLC driven by a current step I (0-junction, flow source, R in
/// conductance causality): inductor current
/// `i_L = I (1 - e^{-αt}(cos ω_d t + α/ω_d sin ω_d t))`, `α = 1/(2RC)`.
#[test]
fn parallel_rlc_matches_closed_form() {
    let (r, l, c, i_src) = (50.0, 1e-2, 1e-4, 0.2);
    let mut g = BondGraph::new();
    let sf = g.add_sf("I", Source::constant(i_src));
    let node = g.add_zero("v");
    let res = g.add_r("R", Constitutive::Linear(r)).unwrap();
    let ind = g.add_i("L", Constitutive::Linear(l)).unwrap();
    let cap = g.add_c("C", Constitutive::Linear(c)).unwrap();
    g.bond(sf, node).unwrap();
    for e in [res, ind, cap] {
        g.bond(node, e).unwrap();
    }
    let model = g.compile().unwrap();
    assert_eq!(model.state_elements(), &[ind, cap]);
    let alpha = 1.0 / (2.0 * r * c);
    let w0 = 1.0 / (l * c).sqrt();
    let wd = (w0 * w0 - alpha * alpha).sqrt();
    let (traj, rel) = trajectory(&model, &[0.0, 0.0], 0.05, 2e-6, 500);
    for (t, x) in &traj {
        let env = (-alpha * t).exp();
        let il = i_src * (1.0 - env * ((wd * t).cos() + alpha / wd * (wd * t).sin()));
        let v = l * i_src * env * (w0 * w0 / wd) * (wd * t).sin();
        check_close("flux", *t, x[0], l * il, 1e-11);
        check_close("charge", *t, x[1], c * v, 1e-11);
    }
    assert!(rel < 1e-9, "energy balance relative residual {rel}");
}

/// DC motor (no inductance) driving an inertia with viscous friction and a
/// constant load torque: `J ω' = k (V - k ω)/R - b ω - T_L`, first order.
#[test]
fn dc_motor_with_load_matches_closed_form() {
    let (volt, ra, km, j, b, tl) = (12.0, 1.2, 0.05, 2e-4, 1e-4, 0.05);
    let mut g = BondGraph::new();
    let se = g.add_se("V", Source::constant(volt));
    let i = g.add_one("i");
    let res = g.add_r("R_a", Constitutive::Linear(ra)).unwrap();
    let gy = g.add_gy("k", Modulus::Constant(km)).unwrap();
    let w = g.add_one("w");
    let inertia = g.add_i("J", Constitutive::Linear(j)).unwrap();
    let fric = g.add_r("b", Constitutive::Linear(b)).unwrap();
    let load = g.add_se("T_L", Source::constant(tl));
    g.bond(se, i).unwrap();
    g.bond(i, res).unwrap();
    g.bond(i, gy).unwrap();
    g.bond(gy, w).unwrap();
    g.bond(w, inertia).unwrap();
    g.bond(w, fric).unwrap();
    let load_bond = g.bond(w, load).unwrap(); // the load absorbs T_L ω
    let model = g.compile().unwrap();
    let beff = b + km * km / ra;
    let tau = j / beff;
    let w_ss = (km * volt / ra - tl) / beff;
    let (traj, rel) = trajectory(&model, &[0.0], 0.05, 1e-6, 1000);
    for (t, x) in &traj {
        let omega = w_ss * (1.0 - (-t / tau).exp());
        check_close("p", *t, x[0], j * omega, 1e-12);
    }
    assert!(rel < 1e-9, "energy balance relative residual {rel}");
    // The load's power at steady state is T_L ω_ss, into the load.
    let snap = model.snapshot(1.0, &[j * w_ss]).unwrap();
    check_close("load power", 1.0, snap.power(load_bond), tl * w_ss, 1e-12);
}

/// Two inertias coupled by a gear `ω1 = n ω2`: J2 is in derivative
/// causality and the graph must reflect it to the driven side as
/// `J1 + J2/n²`; with torque T and damping b1, `ω1 = T/b (1 - e^{-t b/J_eff})`.
#[test]
fn two_inertias_through_tf_match_closed_form() {
    let (j1, j2, n, torque, b1) = (1e-3, 2e-3, 2.0, 0.3, 5e-3);
    let mut g = BondGraph::new();
    let se = g.add_se("T", Source::constant(torque));
    let a = g.add_one("w1");
    let i1 = g.add_i("J1", Constitutive::Linear(j1)).unwrap();
    let r1 = g.add_r("b1", Constitutive::Linear(b1)).unwrap();
    let tf = g.add_tf("n", Modulus::Constant(n), TfConvention::EffortInToOut).unwrap();
    let bb = g.add_one("w2");
    let i2 = g.add_i("J2", Constitutive::Linear(j2)).unwrap();
    g.bond(se, a).unwrap();
    g.bond(a, i1).unwrap();
    g.bond(a, r1).unwrap();
    g.bond(a, tf).unwrap();
    g.bond(tf, bb).unwrap();
    let b_j2 = g.bond(bb, i2).unwrap();
    let model = g.compile().unwrap();
    assert_eq!(model.state_elements(), &[i1]);
    assert!(model.causality().is_derivative(i2));
    let j_eff = j1 + j2 / (n * n);
    let (traj, rel) = trajectory(&model, &[0.0], 1.0, 1e-4, 100);
    for (t, x) in &traj {
        let w1 = torque / b1 * (1.0 - (-t * b1 / j_eff).exp());
        check_close("p1", *t, x[0], j1 * w1, 1e-12);
    }
    assert!(rel < 1e-9, "energy balance relative residual {rel}");
    // The derivative-causality inertia spins at ω1/n.
    let snap = model.snapshot(0.0, &[j1 * 4.0]).unwrap();
    check_close("w2", 0.0, snap.flow(b_j2), 4.0 / n, 1e-15);
}

/// A nonlinear (hardening) spring with an energy function: the energy
/// balance uses the state energy `k q²/2 + k3 q⁴/4`, independent of the
/// integrated port power, and must still close.
#[test]
fn duffing_oscillator_energy_balance_closes() {
    let (m, k, k3, b) = (1.0, 4.0, 40.0, 0.3);
    let mut g = BondGraph::new();
    let v = g.add_one("v");
    let mass = g.add_i("m", Constitutive::Linear(m)).unwrap();
    let law = bondgraph::Law::new(move |q| k * q + k3 * q * q * q)
        .with_energy(move |q| 0.5 * k * q * q + 0.25 * k3 * q.powi(4));
    let spring = g.add_c("k", Constitutive::Nonlinear(law)).unwrap();
    let damper = g.add_r("b", Constitutive::Linear(b)).unwrap();
    for e in [mass, spring, damper] {
        g.bond(v, e).unwrap();
    }
    let model = g.compile().unwrap();
    let run = model.simulate_rk4(0.0, &[0.0, 0.5], 5.0, 1e-4, go).unwrap();
    let bal = &run.balance;
    assert!(bal.relative_residual < 1e-9, "{bal:?}");
    assert!(bal.dissipated_j > 0.1, "the damper must have dissipated energy: {bal:?}");
    let spring_entry = &bal.elements[spring.index()];
    let from_state = spring_entry.stored_change_j.unwrap();
    assert!((from_state - spring_entry.energy_in_j).abs() < 1e-9);
}

/// A capacitor in derivative causality: two capacitors in parallel on one node
/// share the same voltage, so the second is in derivative causality; the
/// discharge through R has time constant `R (C1 + C2)`.
#[test]
fn parallel_capacitors_derivative_causality() {
    let (c1, c2, r, v0) = (1e-3, 3e-3, 100.0, 2.0);
    let mut g = BondGraph::new();
    let node = g.add_zero("v");
    let a = g.add_c("C1", Constitutive::Linear(c1)).unwrap();
    let bcap = g.add_c("C2", Constitutive::Linear(c2)).unwrap();
    let res = g.add_r("R", Constitutive::Linear(r)).unwrap();
    for e in [a, bcap, res] {
        g.bond(node, e).unwrap();
    }
    let model = g.compile().unwrap();
    assert!(model.causality().is_derivative(bcap));
    let tau = r * (c1 + c2);
    let (traj, rel) = trajectory(&model, &[c1 * v0], 1.0, 1e-4, 100);
    for (t, x) in &traj {
        check_close("q1", *t, x[0], c1 * v0 * (-t / tau).exp(), 1e-13);
    }
    assert!(rel < 1e-9, "energy balance relative residual {rel}");
}

/// The same oscillator through the adaptive Dormand–Prince integrator of
/// the `ode` crate, with the energy-augmented system: the model is a plain
/// `OdeSystem`, and the balance closes to the integrator's tolerance.
#[test]
fn adaptive_integration_with_energy_bookkeeping() {
    let (m, k, b) = (1.0, 9.0, 0.4);
    let mut g = BondGraph::new();
    let v = g.add_one("v");
    let mass = g.add_i("m", Constitutive::Linear(m)).unwrap();
    let spring = g.add_c("k", Constitutive::Linear(1.0 / k)).unwrap();
    let damper = g.add_r("b", Constitutive::Linear(b)).unwrap();
    for e in [mass, spring, damper] {
        g.bond(v, e).unwrap();
    }
    let model = g.compile().unwrap();
    let system = bondgraph::WithEnergy::new(&model);
    let x0 = [0.0, 0.2];
    let y0 = system.initial_state(&x0);
    let sol = ode::solve_dopri5(
        &system,
        0.0,
        &y0,
        4.0,
        ode::Dopri5Options::with_tolerances(1e-11, 1e-13),
        &[],
    )
    .unwrap();
    let y_end = sol.y.last().unwrap();
    let bal = model.energy_balance(0.0, &x0, 4.0, y_end).unwrap();
    assert!(bal.relative_residual < 1e-8, "{bal:?}");
    // Free vibration: everything stored initially is dissipated or still stored.
    assert!(bal.supplied_j.abs() < 1e-300);
    assert!(bal.dissipated_j > 0.0);
}

/// A compiled model can move to another thread (one clone per thread).
#[test]
fn model_is_send() {
    fn assert_send<T: Send>(_: &T) {}
    let mut g = BondGraph::new();
    let se = g.add_se("F", Source::constant(1.0));
    let mass = g.add_i("m", Constitutive::Linear(1.0)).unwrap();
    g.bond(se, mass).unwrap();
    let model = g.compile().unwrap();
    assert_send(&model);
    let copy = model.clone();
    let handle = std::thread::spawn(move || {
        let mut dp = [0.0];
        copy.derivatives(0.0, &[0.0], &mut dp).unwrap();
        dp[0]
    });
    assert!((handle.join().unwrap() - 1.0).abs() < 1e-15);
}

/// Power direction per bond: reversing the half arrows of the passive
/// elements (C, I, R) leaves the dynamics unchanged, because their laws are
/// written with power into the element; reversing a source's bond reverses
/// its action on the junction (the same as negating the source).
#[test]
fn reversing_bonds_keeps_passive_laws() {
    let (m, k, b, force) = (2.0, 50.0, 1.5, 3.0);
    let build = |reverse_passive: bool, reverse_source: bool, f: f64| {
        let mut g = BondGraph::new();
        let se = g.add_se("F", Source::constant(f));
        let v = g.add_one("v");
        let mass = g.add_i("m", Constitutive::Linear(m)).unwrap();
        let spring = g.add_c("k", Constitutive::Linear(1.0 / k)).unwrap();
        let damper = g
            .add_r(
                "b",
                Constitutive::Nonlinear(bondgraph::Law::new(move |w| b * w + 0.3 * w * w * w)),
            )
            .unwrap();
        for e in [mass, spring, damper] {
            if reverse_passive {
                g.bond(e, v).unwrap()
            } else {
                g.bond(v, e).unwrap()
            };
        }
        if reverse_source {
            g.bond(v, se).unwrap()
        } else {
            g.bond(se, v).unwrap()
        };
        g.compile().unwrap()
    };
    let reference = build(false, false, force);
    let reversed = build(true, false, force);
    let source_reversed = build(false, true, force);
    let negated = build(false, false, -force);
    let (mut d1, mut d2, mut d3, mut d4) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
    for s in 0..20 {
        let x = [0.7 * (s as f64).sin(), 0.05 * (1.7 * s as f64).cos()];
        reference.derivatives(0.0, &x, &mut d1).unwrap();
        reversed.derivatives(0.0, &x, &mut d2).unwrap();
        source_reversed.derivatives(0.0, &x, &mut d3).unwrap();
        negated.derivatives(0.0, &x, &mut d4).unwrap();
        for i in 0..2 {
            assert!(
                (d1[i] - d2[i]).abs() <= 1e-14 * (1.0 + d1[i].abs()),
                "passive reversal changed x'[{i}]"
            );
            assert!(
                (d3[i] - d4[i]).abs() <= 1e-14 * (1.0 + d3[i].abs()),
                "source reversal is not negation"
            );
        }
        // And the reference is the textbook equation m v' = F - k x - Φ(v).
        let vel = x[0] / m;
        let want = force - k * x[1] - (b * vel + 0.3 * vel.powi(3));
        assert!((d1[0] - want).abs() <= 1e-13 * (1.0 + want.abs()));
    }
    // The energy balance also holds with reversed bonds.
    let run = reversed.simulate_rk4(0.0, &[0.0, 0.1], 2.0, 1e-4, go).unwrap();
    assert!(run.balance.relative_residual < 1e-9, "{:?}", run.balance);
}
