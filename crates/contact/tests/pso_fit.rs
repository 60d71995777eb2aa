//! The thesis' PSO (Table VII) on the contact fit recovers known parameters.
//!
//! A stride is synthesized from known novel-model parameters (heel and toe
//! trajectories shaped like walking: heel strike, foot flat, heel rise, toe
//! off), so the global minimum of (4.10) is exactly 0 at the truth. From each
//! of five seeds, the Table VII swarm (50 x 75) followed by the Nelder-Mead
//! polish must recover the truth (cost < 1e-3 N, parameters to 1e-4
//! relative); the damping-free initial variant must stay far off (> 20 N) —
//! the comparison the thesis makes between Figs. 31 and 36.

use contact::filter::DerivativeFilter;
use contact::fit::{ContactFitProblem, ModelVariant, ParameterRanges, PreparedStride, StrideInput};
use contact::model::{BeltFriction, ContactPoint, NovelModel, NovelParams};
use evo_opt::{MultiStartOptions, Pso, PsoSettings, RunOptions, multi_start};
use std::f64::consts::PI;

fn bump(t: f64, t0: f64, t1: f64) -> f64 {
    if t <= t0 || t >= t1 { 0.0 } else { (PI * (t - t0) / (t1 - t0)).sin().powi(2) }
}

#[test]
fn table_vii_pso_recovers_synthetic_truth() {
    let n = 121;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    // Heel: down over 0.0-0.35 s, up from 0.55 s; toe: down 0.1-0.6 s, up at 0.75 s.
    let heel: Vec<f64> = time.iter().map(|&t| 0.08 - 0.035 * bump(t, -0.1, 0.75).sqrt()).collect();
    let toe: Vec<f64> = time.iter().map(|&t| 0.07 - 0.03 * bump(t, 0.0, 0.9).sqrt()).collect();
    let vx = vec![-1.0; n];
    let truth = NovelParams {
        threshold_m: 0.055,
        k_heel_n_per_m: -40_000.0,
        k_toe_n_per_m: -60_000.0,
        b_heel: 600.0,
        b_toe: 0.0,
    };
    let filter = DerivativeFilter::thesis();
    let model = NovelModel::new(truth, BeltFriction::thesis(-1.0).unwrap(), filter).unwrap();
    // Forces from the crate's own sampled filter path at the truth.
    let zeros = vec![0.0; n];
    let probe = StrideInput {
        time_s: &time,
        heel_height_m: &heel,
        toe_height_m: &toe,
        heel_horizontal_velocity_m_per_s: &vx,
        toe_horizontal_velocity_m_per_s: &vx,
        measured_vertical_grf_n: &zeros,
        cost_window: 0..n,
    };
    let sim = PreparedStride::new(&probe, filter).unwrap().simulate(&model);
    let measured: Vec<f64> = sim.forces.iter().map(|f| f.total_vertical_n()).collect();
    let peak = measured.iter().copied().fold(0.0, f64::max);
    assert!(peak > 800.0, "synthetic stride too light: {peak} N");
    // The valve matters at the truth (else the comparison below is void).
    let undamped = NovelModel::new(
        NovelParams { b_heel: 0.0, ..truth },
        BeltFriction::thesis(-1.0).unwrap(),
        filter,
    )
    .unwrap();
    let valve_effect = sim
        .forces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            undamped.vertical_force(ContactPoint::Heel, heel[i], sim.heel_filtered_rate_m_per_s[i])
                - f.heel.vertical_n
        })
        .fold(0.0, f64::max);
    assert!(valve_effect > 100.0, "valve effect {valve_effect} N");

    let input = StrideInput { measured_vertical_grf_n: &measured, cost_window: 20..n, ..probe };
    let stride = PreparedStride::new(&input, filter).unwrap();
    assert!(stride.cost(&truth) < 1e-12);
    let ranges = ParameterRanges::table_viii().with_threshold(0.03, 0.10);
    let pso = Pso::new(PsoSettings::thesis_contact()).unwrap();
    let novel = ContactFitProblem::new(stride.clone(), ModelVariant::Novel, ranges).unwrap();
    let mut best_pso = f64::INFINITY;
    let mut by_seed = Vec::new();
    for seed in 1..=5 {
        let r = pso
            .minimize(&novel, RunOptions { parallel: false, ..RunOptions::seeded(seed) })
            .unwrap();
        best_pso = best_pso.min(r.best_cost);
        let polished = novel.polish(&r.best_values, 5).unwrap();
        let p = novel.decode(&polished.values).unwrap();
        eprintln!(
            "seed {seed}: PSO {:.2} N, polished {:.2e} N, {p:?}",
            r.best_cost, polished.cost_n
        );
        assert!(polished.cost_n <= r.best_cost);
        assert!(polished.cost_n < 1e-3, "seed {seed}: polished cost {} N", polished.cost_n);
        assert!((p.threshold_m - truth.threshold_m).abs() < 1e-6, "threshold {}", p.threshold_m);
        assert!(
            (p.k_heel_n_per_m / truth.k_heel_n_per_m - 1.0).abs() < 1e-4,
            "k_heel {}",
            p.k_heel_n_per_m
        );
        assert!(
            (p.k_toe_n_per_m / truth.k_toe_n_per_m - 1.0).abs() < 1e-4,
            "k_toe {}",
            p.k_toe_n_per_m
        );
        assert!((p.b_heel / truth.b_heel - 1.0).abs() < 1e-4, "b_heel {}", p.b_heel);
        by_seed.push((r, polished));
    }
    // The same five trials through evo_opt::multi_start, on threads, with
    // the polish's options: the same runs and polishes, bit for bit.
    let options = MultiStartOptions {
        polish: Some(ContactFitProblem::polish_options(5)),
        ..MultiStartOptions::first_seeds(5)
    };
    let trials = multi_start(&pso, &novel, &options).unwrap();
    for (t, (r, polished)) in trials.trials.iter().zip(&by_seed) {
        assert_eq!(&t.result, r, "seed {}", t.seed);
        let p = t.polished.as_ref().unwrap();
        assert_eq!(p.cost.to_bits(), polished.cost_n.to_bits(), "seed {}", t.seed);
        assert_eq!(p.values, polished.values, "seed {}", t.seed);
        assert_eq!(p.evaluations, polished.evaluations, "seed {}", t.seed);
    }
    // The swarm alone gets within 10 % of the peak force (it stops early:
    // kappa = 0.45 contracts it within a few dozen generations).
    assert!(best_pso < 0.1 * peak, "best PSO cost {best_pso} N");
    // Without damping the model cannot reproduce the damped truth.
    let initial = ContactFitProblem::new(stride, ModelVariant::Initial, ranges).unwrap();
    let r =
        pso.minimize(&initial, RunOptions { parallel: false, ..RunOptions::seeded(1) }).unwrap();
    let polished = initial.polish(&r.best_values, 5).unwrap();
    eprintln!("initial variant: PSO {:.2} N, polished {:.2} N", r.best_cost, polished.cost_n);
    assert!(polished.cost_n > 20.0, "initial variant fits a damped truth: {} N", polished.cost_n);
}
