//! Tests of the Morris and Sobol estimators against closed forms, and of
//! the published Morris design.

use std::f64::consts::PI;

use super::*;
use crate::FnProblem;

const A: f64 = 7.0;
const B: f64 = 0.1;

fn ishigami() -> FnProblem<impl Fn(&[f64]) -> f64 + Sync> {
    FnProblem::new(SearchSpace::uniform(3, -PI, PI).unwrap(), |x: &[f64]| {
        x[0].sin() + A * x[1].sin().powi(2) + B * x[2].powi(4) * x[0].sin()
    })
}

/// Closed forms (Ishigami & Homma 1990; Saltelli et al. 2008 §4.9) for
/// `x_i ~ U(-pi, pi)`: `V1 = (1 + b pi^4 / 5)^2 / 2`, `V2 = a^2 / 8`,
/// `V3 = 0`, `V13 = b^2 pi^8 (1/18 - 1/50)`, `V = V1 + V2 + V13`.
/// Returns (S, ST).
fn ishigami_exact() -> ([f64; 3], [f64; 3]) {
    let v1 = 0.5 * (1.0 + B * PI.powi(4) / 5.0).powi(2);
    let v2 = A * A / 8.0;
    let v13 = B * B * PI.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
    let v = v1 + v2 + v13;
    ([v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v])
}

#[test]
fn the_published_trajectories_are_the_ones_morris_evaluates() {
    let problem = ishigami();
    let settings = MorrisSettings { trajectories: 6, levels: 4, parallel: false };
    let result = morris(&problem, &settings, 11).unwrap();
    let plan = morris_trajectories(3, &settings, 11);
    assert_eq!(plan.len(), 6);
    let mut sums = [0.0; 3];
    for t in &plan {
        assert_eq!((t.points.len(), t.moves.len()), (4, 3));
        for (s, &(i, step)) in t.moves.iter().enumerate() {
            let f = |u: &[f64]| {
                let x: Vec<f64> = u.iter().map(|u| -PI + u * 2.0 * PI).collect();
                x[0].sin() + A * x[1].sin().powi(2) + B * x[2].powi(4) * x[0].sin()
            };
            sums[i] += ((f(&t.points[s + 1]) - f(&t.points[s])) / step).abs();
        }
    }
    for (i, index) in result.indices.iter().enumerate() {
        let by_hand = sums[i] / 6.0;
        assert!((index.mu_star - by_hand).abs() <= 1e-12 * by_hand.abs().max(1.0), "{i}");
    }
}

#[test]
fn ishigami_closed_forms_match_the_published_values() {
    // The published values (Saltelli et al. 2010, §4): a check of
    // the closed forms, not of the estimator.
    let (s, st) = ishigami_exact();
    assert!((s[0] - 0.3139).abs() < 1e-4 && (s[1] - 0.4424).abs() < 1e-4);
    assert!((st[0] - 0.5576).abs() < 1e-4 && (st[2] - 0.2437).abs() < 1e-4);
}

#[test]
fn sobol_recovers_ishigami_indices() {
    let settings = SobolSettings {
        base_samples: 1 << 14,
        bootstrap_resamples: 200,
        ..SobolSettings::default()
    };
    let r = sobol(&ishigami(), &settings, 11).unwrap();
    let (s, st) = ishigami_exact();
    assert_eq!(r.evaluations, (1 << 14) * 5);
    assert_eq!(r.dropped_rows, 0);
    for i in 0..3 {
        let got = &r.indices[i];
        assert!(
            (got.first_order - s[i]).abs() < 0.03,
            "S{} = {} vs {}",
            i + 1,
            got.first_order,
            s[i]
        );
        assert!((got.total - st[i]).abs() < 0.03, "ST{} = {} vs {}", i + 1, got.total, st[i]);
        assert!(
            got.first_order_ci[0] <= got.first_order && got.first_order <= got.first_order_ci[1]
        );
        assert!(got.total_ci[0] <= got.total && got.total <= got.total_ci[1]);
        // The intervals are narrow enough to mean something at this N.
        assert!(got.total_ci[1] - got.total_ci[0] < 0.06, "{got:?}");
    }
}

/// Sobol G function on [0, 1]^8 with a = (0, 1, 4.5, 9, 99, 99, 99, 99):
/// `V_i = 1 / (3 (1 + a_i)^2)`, `V = prod(1 + V_i) - 1`,
/// `S_i = V_i / V`, `ST_i = V_i prod_{j != i} (1 + V_j) / V`.
#[test]
fn sobol_recovers_g_function_indices() {
    let a = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0, 99.0, 99.0];
    let g = move |x: &[f64]| -> f64 {
        x.iter().zip(a).map(|(xi, ai)| ((4.0 * xi - 2.0).abs() + ai) / (1.0 + ai)).product()
    };
    let problem = FnProblem::new(SearchSpace::uniform(8, 0.0, 1.0).unwrap(), g);
    let vi: Vec<f64> = a.iter().map(|ai| 1.0 / (3.0 * (1.0 + ai) * (1.0 + ai))).collect();
    let v = vi.iter().map(|x| 1.0 + x).product::<f64>() - 1.0;
    let settings =
        SobolSettings { base_samples: 1 << 14, bootstrap_resamples: 0, ..SobolSettings::default() };
    let r = sobol(&problem, &settings, 5).unwrap();
    for i in 0..8 {
        let s = vi[i] / v;
        let st = vi[i] * (0..8).filter(|&j| j != i).map(|j| 1.0 + vi[j]).product::<f64>() / v;
        let got = &r.indices[i];
        assert!((got.first_order - s).abs() < 0.03, "S{i} = {} vs {s}", got.first_order);
        assert!((got.total - st).abs() < 0.03, "ST{i} = {} vs {st}", got.total);
        assert!(got.first_order_ci[0].is_nan(), "no bootstrap asked for");
    }
}

#[test]
fn sobol_intervals_shrink_with_n() {
    let width = |n: usize| {
        let s =
            SobolSettings { base_samples: n, bootstrap_resamples: 300, ..SobolSettings::default() };
        let r = sobol(&ishigami(), &s, 2).unwrap();
        r.indices.iter().map(|x| x.total_ci[1] - x.total_ci[0]).collect::<Vec<_>>()
    };
    let (small, large) = (width(256), width(4096));
    for i in 0..3 {
        // Expected ratio sqrt(16) = 4; ask for 2.
        assert!(large[i] < small[i] / 2.0, "ST{} width {} -> {}", i + 1, small[i], large[i]);
    }
}

#[test]
fn sobol_drops_whole_blocks_of_infeasible_rows() {
    // Infeasible where x1 >= 0.9. Row j is dropped iff A_j1 or B_j1 is in
    // the region (AB^(0) keeps A's x1, AB^(1) takes B's): P = 1 - 0.9^2.
    let problem = FnProblem::new(SearchSpace::uniform(2, 0.0, 1.0).unwrap(), |x: &[f64]| {
        if x[1] >= 0.9 { f64::INFINITY } else { x[0] }
    });
    let s =
        SobolSettings { base_samples: 4096, bootstrap_resamples: 50, ..SobolSettings::default() };
    let r = sobol(&problem, &s, 9).unwrap();
    let frac = r.dropped_rows as f64 / 4096.0;
    assert!((frac - 0.19).abs() < 0.02, "dropped fraction {frac}");
    assert_eq!(r.used_rows + r.dropped_rows, 4096);
    assert!(r.infeasible_evaluations > 0);
    // On the kept rows the cost is x0 alone.
    assert!((r.indices[0].first_order - 1.0).abs() < 0.05, "{:?}", r.indices[0]);
    assert!(r.indices[1].total.abs() < 1e-12, "{:?}", r.indices[1]);
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
}

#[test]
fn bit_identical_for_any_thread_count() {
    let s =
        SobolSettings { base_samples: 512, bootstrap_resamples: 50, ..SobolSettings::default() };
    let m = MorrisSettings { trajectories: 30, ..MorrisSettings::default() };
    let one =
        in_pool(1, || (sobol(&ishigami(), &s, 4).unwrap(), morris(&ishigami(), &m, 4).unwrap()));
    let three =
        in_pool(3, || (sobol(&ishigami(), &s, 4).unwrap(), morris(&ishigami(), &m, 4).unwrap()));
    let bits = |r: &SobolResult| -> Vec<u64> {
        r.indices
            .iter()
            .flat_map(|x| [x.first_order, x.total, x.first_order_ci[0], x.total_ci[1]])
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&one.0), bits(&three.0));
    assert_eq!(one.1, three.1);
    let serial = sobol(&ishigami(), &SobolSettings { parallel: false, ..s }, 4).unwrap();
    assert_eq!(bits(&one.0), bits(&serial));
}

#[test]
fn morris_linear_effects_are_the_coefficients_times_the_range() {
    // f = 3 x0 - 2 x1 on x0 in [0, 2], x1 in [1, 1.5]: every elementary
    // effect of x0 is 3 * 2 = 6, of x1 is -2 * 0.5 = -1, exactly (up to
    // rounding of the grid).
    let space = SearchSpace::new(vec![
        Variable::continuous("x0", 0.0, 2.0),
        Variable::continuous("x1", 1.0, 1.5),
    ])
    .unwrap();
    let problem = FnProblem::new(space, |x: &[f64]| 3.0 * x[0] - 2.0 * x[1]);
    let r = morris(&problem, &MorrisSettings::default(), 1).unwrap();
    assert!((r.indices[0].mu - 6.0).abs() < 1e-12 && (r.indices[0].mu_star - 6.0).abs() < 1e-12);
    assert!((r.indices[1].mu + 1.0).abs() < 1e-12 && (r.indices[1].mu_star - 1.0).abs() < 1e-12);
    assert!(r.indices[0].sigma < 1e-9);
    assert_eq!(r.evaluations, 20 * 3);
    assert_eq!(r.indices[0].effects, 20);
}

#[test]
fn morris_ranks_inert_variables_last() {
    // Variables 1 and 3 do not enter the cost.
    let problem = FnProblem::new(SearchSpace::uniform(5, -1.0, 1.0).unwrap(), |x: &[f64]| {
        x[0] + 4.0 * x[2] * x[2] + 0.5 * x[4] * x[0]
    });
    let r = morris(&problem, &MorrisSettings { trajectories: 40, ..MorrisSettings::default() }, 3)
        .unwrap();
    let rank = r.ranking();
    let last: Vec<usize> = rank[3..].to_vec();
    assert!(last.contains(&1) && last.contains(&3), "ranking {rank:?}");
    assert_eq!(r.indices[1].mu_star.to_bits(), 0.0f64.to_bits());
    assert_eq!(r.indices[3].mu_star.to_bits(), 0.0f64.to_bits());
    assert!(r.indices[4].mu_star > 0.1 && r.indices[4].sigma > 0.0, "interaction seen");
}

#[test]
fn morris_drops_effects_at_infeasible_points_and_samples_discrete_indices() {
    let space = SearchSpace::new(vec![
        Variable::continuous("x", 0.0, 1.0),
        Variable::discrete("lead", vec![1.0, 2.0, 4.0, 8.0]),
    ])
    .unwrap();
    let problem = FnProblem::new(space, |x: &[f64]| {
        assert!([1.0, 2.0, 4.0, 8.0].contains(&x[1]));
        if x[0] > 0.9 { f64::NAN } else { x[1] }
    });
    let r = morris(&problem, &MorrisSettings { trajectories: 50, ..MorrisSettings::default() }, 8)
        .unwrap();
    assert!(r.dropped_effects > 0 && r.nan_evaluations > 0);
    assert_eq!(r.indices[0].effects + r.indices[1].effects + r.dropped_effects, 100);
    assert!(r.indices[0].mu_star == 0.0 && r.indices[1].mu_star > 0.0);
}

#[test]
fn bad_settings_and_cost_errors_are_typed() {
    let p = ishigami();
    let bad = MorrisSettings { levels: 5, ..MorrisSettings::default() };
    assert!(matches!(
        morris(&p, &bad, 0),
        Err(EvoOptError::InvalidSetting { setting: "levels", .. })
    ));
    let bad = SobolSettings { confidence_level: 1.0, ..SobolSettings::default() };
    assert!(matches!(
        sobol(&p, &bad, 0),
        Err(EvoOptError::InvalidSetting { setting: "confidence_level", .. })
    ));
    let unbounded =
        FnProblem::new(SearchSpace::uniform(1, 0.0, 1.0).unwrap(), |_: &[f64]| f64::NEG_INFINITY);
    let e = sobol(&unbounded, &SobolSettings::default(), 0).unwrap_err();
    assert!(matches!(e, EvoOptError::SampleCost { sample: 0, .. }), "{e}");
}
