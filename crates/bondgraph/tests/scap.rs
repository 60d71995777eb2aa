//! Causality assignment (SCAP) and its reports: derivative causality,
//! algebraic loops (solved, and checked against a hand solution), and the
//! typed errors for graphs that cannot be assigned or evaluated.

use bondgraph::{
    BondGraph, BondGraphError, BondVariable, Constitutive, ElementId, Law, LoopCause, Modulus,
    Source, TfConvention,
};

/// Voltage source, inductor L and resistor R1 in series into node B; from
/// B, R2 to ground in parallel with R3 in series with a capacitor. After
/// the storage elements no causality is forced on R2 and R3: SCAP must
/// choose one arbitrarily, which makes the node voltage an algebraic loop.
struct Ladder {
    graph: BondGraph,
    r2: ElementId,
    r3: ElementId,
}

const V: f64 = 5.0;
const L: f64 = 0.2;
const R1: f64 = 3.0;
const R2: f64 = 7.0;
const R3: f64 = 2.0;
const CAP: f64 = 0.05;

fn ladder(r2_law: Constitutive) -> Ladder {
    let mut g = BondGraph::new();
    let se = g.add_se("V", Source::constant(V));
    let a = g.add_one("i_L");
    let ind = g.add_i("L", Constitutive::Linear(L)).unwrap();
    let r1 = g.add_r("R1", Constitutive::Linear(R1)).unwrap();
    let b = g.add_zero("v_B");
    let r2 = g.add_r("R2", r2_law).unwrap();
    let cj = g.add_one("i_3");
    let r3 = g.add_r("R3", Constitutive::Linear(R3)).unwrap();
    let cap = g.add_c("C", Constitutive::Linear(CAP)).unwrap();
    for (x, y) in [(se, a), (a, ind), (a, r1), (a, b), (b, r2), (b, cj), (cj, r3), (cj, cap)] {
        g.bond(x, y).unwrap();
    }
    Ladder { graph: g, r2, r3 }
}

fn seeded_states() -> Vec<[f64; 2]> {
    (0..50).map(|k| [0.3 * ((k as f64) * 0.7).sin(), 0.02 * ((k as f64) * 1.3).cos()]).collect()
}

#[test]
fn resistive_loop_is_reported_and_solved() {
    let lad = ladder(Constitutive::Linear(R2));
    let report = lad.graph.causality().unwrap();
    assert_eq!(report.arbitrary_resistors, vec![lad.r2]);
    assert!(report.derivative_storage.is_empty());
    assert_eq!(report.algebraic_loops.len(), 1);
    assert_eq!(report.algebraic_loops[0].cause, LoopCause::Resistive);
    let _ = lad.r3;
    let model = lad.graph.compile().unwrap();
    let mut dx = [0.0; 2];
    for x in seeded_states() {
        model.derivatives(0.0, &x, &mut dx).unwrap();
        // Hand solution: node B, i_L = e_B/R2 + (e_B - e_C)/R3.
        let (il, ec) = (x[0] / L, x[1] / CAP);
        let eb = (il + ec / R3) / (1.0 / R2 + 1.0 / R3);
        let want = [V - R1 * il - eb, (eb - ec) / R3];
        for i in 0..2 {
            assert!(
                (dx[i] - want[i]).abs() <= 1e-13 * (1.0 + want[i].abs()),
                "{i}: {} vs {}",
                dx[i],
                want[i]
            );
        }
    }
}

/// The same loop with a cubic R2 (`e = R2 f + k f³`): Newton inside the
/// evaluation against bisection on the scalar node equation.
#[test]
fn nonlinear_resistive_loop_is_solved_by_newton() {
    let k = 40.0;
    let lad = ladder(Constitutive::Nonlinear(Law::new(move |f| R2 * f + k * f * f * f)));
    let model = lad.graph.compile().unwrap();
    let mut dx = [0.0; 2];
    for x in seeded_states() {
        model.derivatives(0.0, &x, &mut dx).unwrap();
        let (il, ec) = (x[0] / L, x[1] / CAP);
        // g(i2) = i2 - i_L + (Φ(i2) - e_C)/R3 is increasing: bisect.
        let phi = |f: f64| R2 * f + k * f * f * f;
        let gfun = |i2: f64| i2 - il + (phi(i2) - ec) / R3;
        let (mut lo, mut hi) = (-100.0, 100.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if gfun(mid) > 0.0 { hi = mid } else { lo = mid }
        }
        let eb = phi(0.5 * (lo + hi));
        let want = [V - R1 * il - eb, (eb - ec) / R3];
        for i in 0..2 {
            assert!(
                (dx[i] - want[i]).abs() <= 1e-10 * (1.0 + want[i].abs()),
                "{i}: {} vs {}",
                dx[i],
                want[i]
            );
        }
    }
}

#[test]
fn derivative_causality_is_reported() {
    let mut g = BondGraph::new();
    let se = g.add_se("T", Source::constant(1.0));
    let a = g.add_one("w1");
    let j1 = g.add_i("J1", Constitutive::Linear(1.0)).unwrap();
    let tf = g.add_tf("n", Modulus::Constant(3.0), TfConvention::EffortInToOut).unwrap();
    let b = g.add_one("w2");
    let j2 = g.add_i("J2", Constitutive::Linear(2.0)).unwrap();
    for (x, y) in [(se, a), (a, j1), (a, tf), (tf, b), (b, j2)] {
        g.bond(x, y).unwrap();
    }
    let report = g.causality().unwrap();
    assert_eq!(report.integral_storage, vec![j1]);
    assert_eq!(report.derivative_storage, vec![j2]);
    assert!(report.is_derivative(j2));
    assert_eq!(report.algebraic_loops.len(), 1);
    let lp = &report.algebraic_loops[0];
    assert_eq!(lp.cause, LoopCause::DerivativeCausality);
    assert!(matches!(lp.tear_variable, BondVariable::Effort | BondVariable::FlowRate));
    // J_eff = J1 + J2/n² = 1 + 2/9.
    let model = g.compile().unwrap();
    let mut dp = [0.0];
    model.derivatives(0.0, &[0.0], &mut dp).unwrap();
    assert!((dp[0] - 1.0 / (1.0 + 2.0 / 9.0)).abs() < 1e-15);
}

/// A flow source driving a mass: the mass is in derivative causality and
/// its effort is `m ds/dt`, with the source's own derivative or a central
/// difference.
#[test]
fn flow_source_into_mass_uses_the_source_rate() {
    for with_derivative in [false, true] {
        let mut src = Source::function(|t: f64| (3.0 * t).sin());
        if with_derivative {
            src = src.with_derivative(|t: f64| 3.0 * (3.0 * t).cos());
        }
        let mut g = BondGraph::new();
        let sf = g.add_sf("v", src);
        let m = g.add_i("m", Constitutive::Linear(2.0)).unwrap();
        let bond = g.bond(sf, m).unwrap();
        let model = g.compile().unwrap();
        assert_eq!(model.dim(), 0);
        let snap = model.snapshot(0.4, &[]).unwrap();
        let want = 2.0 * 3.0 * (1.2f64).cos();
        let tol = if with_derivative { 1e-14 } else { 1e-8 };
        assert!((snap.effort(bond) - want).abs() < tol, "{} vs {want}", snap.effort(bond));
    }
}

#[test]
fn two_effort_sources_on_a_zero_junction_conflict() {
    let mut g = BondGraph::new();
    let a = g.add_se("V1", Source::constant(1.0));
    let b = g.add_se("V2", Source::constant(2.0));
    let z = g.add_zero("node");
    g.bond(a, z).unwrap();
    g.bond(b, z).unwrap();
    let err = g.compile().unwrap_err();
    assert!(matches!(err, BondGraphError::CausalConflict { .. }), "{err}");
    assert!(err.to_string().contains("node"), "the message names the junction: {err}");
}

#[test]
fn nonlinear_r_without_inverse_in_conductance_is_an_error() {
    let mut g = BondGraph::new();
    let se = g.add_se("V", Source::constant(1.0));
    let r = g.add_r("diode", Constitutive::Nonlinear(Law::new(|i: f64| i.powi(3)))).unwrap();
    g.bond(se, r).unwrap();
    assert!(
        matches!(g.compile(), Err(BondGraphError::MissingInverseLaw { ref element }) if element == "diode")
    );
}

#[test]
fn modulated_tf_in_a_derivative_chain_is_unsupported() {
    let mut g = BondGraph::new();
    let a = g.add_one("w1");
    let j1 = g.add_i("J1", Constitutive::Linear(1.0)).unwrap();
    let tf = g.add_tf("n(t)", Modulus::of_time(|t| 1.0 + t), TfConvention::EffortInToOut).unwrap();
    let b = g.add_one("w2");
    let j2 = g.add_i("J2", Constitutive::Linear(2.0)).unwrap();
    for (x, y) in [(a, j1), (a, tf), (tf, b), (b, j2)] {
        g.bond(x, y).unwrap();
    }
    assert!(
        matches!(g.compile(), Err(BondGraphError::Unsupported { ref element, .. }) if element == "n(t)")
    );
}

#[test]
fn malformed_graphs_are_typed_errors() {
    let mut g = BondGraph::new();
    assert!(matches!(
        g.add_c("C", Constitutive::Linear(-1.0)),
        Err(BondGraphError::InvalidParameter { parameter: "capacitance", .. })
    ));
    assert!(matches!(
        g.add_lossy_tf("screw", Modulus::Constant(1.0), TfConvention::EffortInToOut, 1.5),
        Err(BondGraphError::InvalidParameter { parameter: "efficiency", .. })
    ));
    let c = g.add_c("C", Constitutive::Linear(1.0)).unwrap();
    assert!(matches!(g.bond(c, c), Err(BondGraphError::SelfBond { .. })));
    let mut other = BondGraph::new();
    other.add_one("a");
    let foreign = other.add_one("b");
    assert!(matches!(
        g.bond(c, foreign),
        Err(BondGraphError::UnknownElement { index: 1, count: 1 })
    ));
    // A C with two bonds.
    let j = g.add_one("j");
    g.bond(j, c).unwrap();
    let k = g.add_zero("k");
    g.bond(k, c).unwrap();
    assert!(matches!(g.compile(), Err(BondGraphError::PortCount { kind: "C", found: 2, .. })));
    // A TF with both bonds pointing in.
    let mut h = BondGraph::new();
    let s1 = h.add_se("a", Source::constant(1.0));
    let s2 = h.add_se("b", Source::constant(1.0));
    let tf = h.add_tf("tf", Modulus::Constant(2.0), TfConvention::EffortInToOut).unwrap();
    h.bond(s1, tf).unwrap();
    h.bond(s2, tf).unwrap();
    assert!(matches!(h.compile(), Err(BondGraphError::TwoPortOrientation { .. })));
    // Wrong state length.
    let mut m = BondGraph::new();
    let cc = m.add_c("C", Constitutive::Linear(1.0)).unwrap();
    let rr = m.add_r("R", Constitutive::Linear(1.0)).unwrap();
    let z = m.add_zero("z");
    m.bond(z, cc).unwrap();
    m.bond(z, rr).unwrap();
    let model = m.compile().unwrap();
    let mut dx = [0.0; 2];
    assert!(matches!(
        model.derivatives(0.0, &[1.0, 2.0], &mut dx),
        Err(BondGraphError::DimensionMismatch { what: "x", expected: 1, found: 2 })
    ));
}

/// A NaN from a modulus is reported as a non-finite derivative, not
/// returned silently.
#[test]
fn non_finite_derivatives_are_errors() {
    let mut g = BondGraph::new();
    let se = g.add_se("V", Source::constant(1.0));
    let tf = g.add_tf("bad", Modulus::of_time(|_| f64::NAN), TfConvention::EffortInToOut).unwrap();
    let one = g.add_one("i");
    let ind = g.add_i("L", Constitutive::Linear(1.0)).unwrap();
    for (x, y) in [(se, tf), (tf, one), (one, ind)] {
        g.bond(x, y).unwrap();
    }
    let model = g.compile().unwrap();
    let mut dx = [0.0];
    assert!(matches!(
        model.derivatives(0.0, &[0.0], &mut dx),
        Err(BondGraphError::NonFiniteDerivative { index: 0, .. })
    ));
}

#[test]
fn dot_output_shows_strokes_and_loops() {
    let lad = ladder(Constitutive::Linear(R2));
    let report = lad.graph.causality().unwrap();
    let dot = lad.graph.to_dot(Some(&report));
    assert_eq!(dot.matches(" -> ").count(), lad.graph.bonds().len());
    assert!(dot.contains("style=dashed"), "loop bonds are dashed:\n{dot}");
    assert!(dot.contains("R: R2\", fontcolor=orange"));
    // Bond 0 (Se -> 1): the Se sets the effort, so the stroke is at the head.
    assert!(dot.contains("n0 -> n1 [label=\"0\", dir=forward, arrowhead=teelnormal"));
    let plain = lad.graph.to_dot(None);
    assert!(!plain.contains("tee"));
}

/// Reports serialize to JSON (for the `regen-leg` report writers), with
/// element and bond ids as their indices.
#[test]
fn reports_serialize_to_json() {
    let lad = ladder(Constitutive::Linear(R2));
    let report = lad.graph.causality().unwrap();
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["arbitrary_resistors"], serde_json::json!([lad.r2.index()]));
    assert_eq!(json["algebraic_loops"][0]["cause"], "Resistive");
    let model = lad.graph.compile().unwrap();
    let snap = model.snapshot(0.0, &[0.1, 0.01]).unwrap();
    let json = serde_json::to_value(&snap).unwrap();
    assert_eq!(json["power"].as_array().unwrap().len(), lad.graph.bonds().len());
}
