//! Tests of the Chapter III front study.

use super::front::*;
use super::*;
use actuator::design::design_from_values;
use actuator::model::Actuator;
use actuator::model::Friction;
use actuator::params::FixedParams;
use actuator::simulate::peak_reference_axial_force;

use crate::trial::TrialSpec;

/// A design-free point with the given objectives.
fn point(q: f64, f: f64, u: f64) -> FrontPoint {
    FrontPoint {
        design: vec![q, f, u],
        objectives: Objectives {
            charge_gain_c: q,
            peak_axial_force_n: f,
            max_abs_converter_ratio: u,
        },
    }
}

/// A small run on the bundled CSU stride (seconds in a test build).
fn small() -> Config {
    Config {
        stride: StrideSource::Trial { trial: TrialSpec::bundled(), stride: None },
        models: vec![ActuatorModel::Basic],
        nsga2: Nsga2Settings::deb2002(24, 6),
        bbo: BboSettings { population_size: 20, generations: 5, ..BboSettings::thesis_actuator() },
        bbo_seeds: vec![1],
        ..Config::default()
    }
}

/// Hand-made charge-force front (q in C, F in N): A (0.1, 100),
/// B (0.3, 150), C (0.35, 300), D (0.4, 500), plus E (0.2, 200),
/// dominated by B, and a second copy of B's design.
/// Range-scaled (q - 0.1) / 0.3 and (F - 100) / 400: B is at
/// (2/3, 1/8), distance (2/3 - 1/8) / sqrt 2 = 0.3830 from the chord;
/// C at (5/6, 1/2), 0.2357: the knee is B. q*(400 N) = 0.35 (C), and a
/// 20 % lighter screw than D's 500 N costs 0.4 - 0.35 = 0.05 C (12.5 %).
#[test]
fn front_knee_and_lighter_screw_by_hand() {
    let (a, b, c, d, e) = (
        point(0.1, 100.0, 0.5),
        point(0.3, 150.0, 0.5),
        point(0.35, 300.0, 0.5),
        point(0.4, 500.0, 0.5),
        point(0.2, 200.0, 0.5),
    );
    let all = vec![d.clone(), e, b.clone(), a.clone(), c.clone(), b.clone()];
    let front = by_increasing_force(non_dominated_front(all, 2));
    assert_eq!(front, vec![a, b.clone(), c.clone(), d]);
    let (i, distance) = knee(&front);
    assert_eq!(front[i], b);
    assert!((distance - (2.0 / 3.0 - 0.125) / 2f64.sqrt()).abs() < 1e-12, "{distance}");
    assert_eq!(best_at_force(&front, 400.0), Some(&c));
    assert_eq!(best_at_force(&front, 99.0), None);
    let l = lighter_screw(&front, "D".into(), 500.0, 0.2);
    assert!((l.lighter_force_n - 400.0).abs() < 1e-9);
    assert!((l.charge_cost_c - 0.05).abs() < 1e-12, "{l:?}");
    assert!((l.charge_cost_fraction - 0.125).abs() < 1e-12, "{l:?}");
    // In three objectives a smaller max |u| keeps E on the front.
    let mut three = front.clone();
    three.push(point(0.2, 200.0, 0.1));
    assert_eq!(non_dominated_front(three, 3).len(), 5);
}

#[test]
fn same_seed_gives_the_same_front_whatever_the_threads() {
    let a = run(&small()).unwrap();
    let b = run(&Config { parallel: false, ..small() }).unwrap();
    let (fa, fb) = (&a.models[0], &b.models[0]);
    assert!(!fa.three_objectives.front.is_empty());
    let bits = |m: &ModelFront| {
        m.three_objectives
            .front
            .iter()
            .chain(&m.charge_force_front)
            .flat_map(|p| {
                p.design
                    .iter()
                    .chain(&p.objectives.minimized())
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<u64>>()
    };
    assert_eq!(bits(fa), bits(fb));
    assert_eq!(a.table(), b.table());
    let dir = std::env::temp_dir().join(format!("regen-leg-chapter3-front-{}", std::process::id()));
    a.write(&dir).unwrap();
    for f in [
        "summary.json",
        "table.txt",
        "basic_front.csv",
        "basic_charge_force_front.csv",
        "basic_front.svg",
        "index.html",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every front point, simulated afresh through the actuator's own
/// stride simulation, has the objectives the front reports (to the
/// bit); the design problem's cost path (3.23) gives the same charge
/// gain; its stride closes the energy balance and tracks the reference;
/// its peak axial force is the sizing load (3.25) of the actuator's
/// reference pass (the half-step samples of the BBO grid are the nodes
/// of the grid twice as fine, where the simulated knee angle differs
/// from the reference by the tracking error only). And no front point
/// is dominated by the Chapter III BBO optimum (Table II budget, seed 1)
/// evaluated on the same objectives.
#[test]
fn front_points_reevaluate_and_no_bbo_optimum_dominates_them() {
    let config = Config {
        stride: StrideSource::Auto,
        nsga2: Nsga2Settings::deb2002(40, 15),
        bbo: BboSettings::thesis_actuator(),
        ..small()
    };
    let report = run(&config).unwrap();
    let m = &report.models[0];
    let (stride, _) = load_stride(&config.stride).unwrap();
    let reference = stride.reference(config.substeps).unwrap();
    let fine = stride.reference(2 * config.substeps).unwrap();
    let problem = DesignProblem::new(reference.clone(), ActuatorModel::Basic.friction()).unwrap();
    let points: Vec<&FrontPoint> =
        m.three_objectives.front.iter().chain(&m.charge_force_front).collect();
    assert!(points.len() > 10, "{}", points.len());
    for p in points {
        let act =
            Actuator::new(FixedParams::table_i(), design_from_values(&p.design), Friction::None)
                .unwrap();
        let s = simulate_stride(&act, &reference).unwrap().summary;
        let o = p.objectives;
        assert_eq!(s.charge_gain_c.to_bits(), o.charge_gain_c.to_bits());
        assert_eq!(s.peak_axial_force_n.to_bits(), o.peak_axial_force_n.to_bits());
        assert_eq!(s.max_abs_converter_ratio.to_bits(), o.max_abs_converter_ratio.to_bits());
        let cost = problem.design_cost(&design_from_values(&p.design));
        assert!(
            (cost + o.charge_gain_c).abs() <= 1e-12 * o.charge_gain_c.abs().max(1e-3),
            "{cost} vs {o:?}"
        );
        assert!(o.charge_gain_c >= 0.0 && o.max_abs_converter_ratio <= 1.0, "{o:?}");
        assert!(s.energy_residual_j.abs() <= 1e-5 * s.energy_moved_j, "{s:?}");
        assert!(s.max_tracking_error_rad <= 1e-5, "{s:?}");
        let sizing = peak_reference_axial_force(&act, &reference).unwrap();
        assert!(o.peak_axial_force_n <= sizing * (1.0 + 1e-6), "{o:?} vs {sizing}");
        let on_half_steps = simulate_stride(&act, &fine).unwrap().summary.peak_axial_force_n;
        assert!((on_half_steps - sizing).abs() <= 1e-5 * sizing, "{on_half_steps} vs {sizing}");
    }
    let bbo = m.placed.iter().find(|p| p.name == "chapter 3 BBO seed 1").unwrap();
    let optimum = evaluate_design(&problem, &bbo.design).unwrap().minimized();
    let dominated = m
        .three_objectives
        .front
        .iter()
        .filter(|p| dominates(&optimum, &p.objectives.minimized(), 3))
        .count();
    assert_eq!(dominated, 0);
    assert!(matches!(bbo.placement, Placement::Feasible { dominates_front_points: 0, .. }));
}

#[test]
fn bad_options_are_named() {
    for (config, name) in [
        (Config { models: vec![], ..small() }, "models"),
        (Config { lighter_screw_fraction: 1.0, ..small() }, "lighter_screw_fraction"),
        (Config { reference_point: [0.0, f64::INFINITY, 1.0], ..small() }, "reference_point"),
    ] {
        let e = run(&config).unwrap_err();
        assert!(matches!(e, StudyError::Option { option, .. } if option == name), "{e}");
    }
}
