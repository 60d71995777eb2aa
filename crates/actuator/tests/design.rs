//! The BBO design problem (Table III, cost (3.23)) on the synthetic stride:
//! the cost is minus the simulated charge gain, infeasible designs cost
//! +inf, a seeded run is reproducible and never worse than its seeded
//! start (elitism), and the Nelder-Mead polish never makes a design worse.

mod common;

use actuator::design::{DesignProblem, design_from_values, values_from_design};
use actuator::model::{Actuator, Friction};
use actuator::params::DesignParams;
use actuator::simulate::charge_gain;
use evo_opt::{Bbo, BboSettings, Problem, RunOptions};

/// Inside Table III, feasible on the synthetic stride (52.7 V).
fn start() -> DesignParams {
    DesignParams { capacitance_f: 150.0, initial_charge_c: 7900.0, ..DesignParams::table_iv() }
}

#[test]
fn cost_is_minus_charge_gain_and_infeasible_is_infinite() {
    let r = common::synthetic_reference(4);
    let p = DesignProblem::new(r.clone(), Friction::None).unwrap();
    let gain = charge_gain(&Actuator::basic(start()).unwrap(), &r).unwrap();
    assert!((p.design_cost(&start()) + gain).abs() < 1e-15);
    let mut bad = start();
    bad.link_a_m = 0.0; // Table III lower bound: invalid, not a panic or NaN
    assert!(p.design_cost(&bad).is_infinite());
    bad = start();
    bad.initial_charge_c = 1.0; // |u| > 1
    assert!(p.design_cost(&bad).is_infinite());
    let v = values_from_design(&start());
    assert_eq!(design_from_values(&v), start());
    assert_eq!(p.space().dim(), 8);
}

#[test]
fn seeded_bbo_is_reproducible_and_keeps_its_elite() {
    let r = common::synthetic_reference(4);
    let p = DesignProblem::new(r, Friction::None).unwrap();
    let settings =
        BboSettings { population_size: 20, generations: 5, ..BboSettings::thesis_actuator() };
    let run = |seed| {
        let options = RunOptions {
            initial_candidates: vec![values_from_design(&start())],
            ..RunOptions::seeded(seed)
        };
        Bbo::new(settings.clone()).unwrap().minimize(&p, options).unwrap()
    };
    let (a, b) = (run(7), run(7));
    assert_eq!(a.best_cost.to_bits(), b.best_cost.to_bits());
    assert!(a.best_cost <= p.design_cost(&start()));
    assert!(a.best_cost.is_finite());
}

#[test]
fn polish_never_worsens_and_keeps_the_lead() {
    let r = common::synthetic_reference(4);
    let p = DesignProblem::new(r, Friction::None).unwrap();
    let before = p.design_cost(&start());
    let polished = p.polish(&start(), 300).unwrap();
    assert!(polished.cost <= before, "{} > {before}", polished.cost);
    assert!((polished.cost - p.design_cost(&polished.design)).abs() < 1e-15);
    assert!((polished.design.lead_mm_per_rev - 5.08).abs() < 1e-15);
    // A real improvement: 52.7 V is far above the voltage the stride needs.
    assert!(polished.cost < before - 1e-3, "{} vs {before}", polished.cost);
}

/// The complex model designed with its screw sized per candidate: the cost
/// is the complex model's charge gain at the preload of the thesis' rule
/// (10 % of the peak axial force (3.25) of a simulation of that design),
/// and friction costs charge against the same design without it.
#[test]
fn complex_sized_problem_sizes_the_screw_per_candidate() {
    let r = common::synthetic_reference(4);
    let sized = DesignProblem::complex_sized(r.clone()).unwrap();
    assert_eq!(sized.kind().unwrap(), actuator::model::ModelKind::ComplexFriction);
    let basic = DesignProblem::new(r.clone(), Friction::None).unwrap();
    for capacitance_f in [120.0, 150.0, 200.0] {
        let d = DesignParams { capacitance_f, ..start() };
        let simulated_peak = actuator::simulate::simulate_stride(&Actuator::basic(d).unwrap(), &r)
            .unwrap()
            .summary
            .peak_axial_force_n;
        let preload =
            actuator::params::ComplexFrictionParams::preload_from_peak_axial_force(simulated_peak);
        let by_hand = charge_gain(&Actuator::complex(d, preload).unwrap(), &r).unwrap();
        let cost = sized.design_cost(&d);
        assert!((cost + by_hand).abs() < 1e-7 * by_hand.abs(), "{cost} vs {by_hand}");
        assert!(cost > basic.design_cost(&d), "friction must cost charge");
        let act = sized.actuator(d).unwrap();
        match act.friction() {
            Friction::Complex(p) => assert!((p.preload_n - preload).abs() < 1e-3),
            other => panic!("not the complex model: {other:?}"),
        }
    }
}

/// The checkpoint tag follows what the cost depends on: equal for equal
/// problems, different for another stride or friction model.
#[test]
fn problem_tag_covers_stride_and_model() {
    let r = common::synthetic_reference(4);
    let basic = DesignProblem::new(r.clone(), Friction::None).unwrap();
    assert_eq!(basic.tag(), DesignProblem::new(r.clone(), Friction::None).unwrap().tag());
    assert!(basic.tag().starts_with("actuator-design "), "{}", basic.tag());
    let finer = DesignProblem::new(common::synthetic_reference(5), Friction::None).unwrap();
    assert_ne!(basic.tag(), finer.tag());
    let complex = DesignProblem::complex_sized(r).unwrap();
    assert_ne!(basic.tag(), complex.tag());
}

/// `evo_opt::multi_start` with [`DesignProblem::polish_options`] gives the
/// same trials and polishes as single runs followed by
/// [`DesignProblem::polish`], bit for bit.
#[test]
fn multi_start_matches_single_runs_and_polish() {
    let r = common::synthetic_reference(4);
    let p = DesignProblem::new(r, Friction::None).unwrap();
    let bbo = Bbo::new(BboSettings {
        population_size: 16,
        generations: 4,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    let options = evo_opt::MultiStartOptions {
        initial_candidates: vec![values_from_design(&start())],
        polish: Some(DesignProblem::polish_options(120)),
        ..evo_opt::MultiStartOptions::with_seeds(vec![3, 8])
    };
    let runs = evo_opt::multi_start(&bbo, &p, &options).unwrap();
    for t in &runs.trials {
        let single = bbo
            .minimize(
                &p,
                RunOptions {
                    initial_candidates: vec![values_from_design(&start())],
                    ..RunOptions::seeded(t.seed)
                },
            )
            .unwrap();
        assert_eq!(t.result, single);
        let polished = p.polish(&design_from_values(&single.best_values), 120).unwrap();
        let q = t.polished.as_ref().unwrap();
        assert_eq!(design_from_values(&q.values), polished.design);
        assert_eq!(q.cost.to_bits(), polished.cost.to_bits());
        assert_eq!(q.evaluations, polished.evaluations);
        assert!(q.cost <= t.result.best_cost);
    }
}
