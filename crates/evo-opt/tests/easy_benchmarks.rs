//! Easy benchmark cases reach their known optimum at the thesis' budgets from
//! fixed seeds (the full table, with hard cases and 20 seeds, is
//! `examples/benchmark_table.rs`, written to `docs/evo-opt-benchmarks.md`).
//!
//! Each optimum is 0; the tolerances are stated per case and sit ten or more
//! times above the cost each algorithm reaches on these seeds, so a change
//! that breaks migration, the velocity update or the covariance adaptation
//! (which leaves the best cost orders of magnitude higher) fails.

use std::f64::consts::{E, PI};

use evo_opt::{
    Bbo, BboSettings, Cmaes, CmaesSettings, FnProblem, Pso, PsoSettings, RunOptions, SearchSpace,
};

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn ackley(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let s2 = x.iter().map(|v| v * v).sum::<f64>() / n;
    let sc = x.iter().map(|v| (2.0 * PI * v).cos()).sum::<f64>() / n;
    -20.0 * (-0.2 * s2.sqrt()).exp() - sc.exp() + 20.0 + E
}

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64 + x.iter().map(|v| v * v - 10.0 * (2.0 * PI * v).cos()).sum::<f64>()
}

#[track_caller]
fn check(name: &str, best: f64, tolerance: f64) {
    assert!(
        best.is_finite() && best <= tolerance,
        "{name}: best {best:e} above tolerance {tolerance:e}"
    );
}

/// BBO at Table II (200 x 100) on the 2-D sphere: about 1e-5 reached.
#[test]
fn bbo_table_ii_sphere_2d() {
    let p = FnProblem::new(SearchSpace::uniform(2, -5.12, 5.12).unwrap(), sphere);
    let bbo = Bbo::new(BboSettings::thesis_actuator()).unwrap();
    for seed in [0, 1] {
        check(
            "BBO sphere 2-D",
            bbo.minimize(&p, RunOptions::seeded(seed)).unwrap().best_cost,
            1e-3,
        );
    }
}

/// BBO at Table XII (50 x 200) on the 2-D Rastrigin: the global basin of a
/// multimodal function, to 0.1 (the nearest local minima are at about 1).
#[test]
fn bbo_table_xii_rastrigin_2d() {
    let p = FnProblem::new(SearchSpace::uniform(2, -5.12, 5.12).unwrap(), rastrigin);
    let bbo = Bbo::new(BboSettings::thesis_controller()).unwrap();
    check("BBO Rastrigin 2-D", bbo.minimize(&p, RunOptions::seeded(0)).unwrap().best_cost, 0.1);
}

/// PSO at Table VII (50 x 75) on the 10-D sphere and the 2-D Ackley function.
#[test]
fn pso_table_vii_sphere_and_ackley() {
    let pso = Pso::new(PsoSettings::thesis_contact()).unwrap();
    let p = FnProblem::new(SearchSpace::uniform(10, -5.12, 5.12).unwrap(), sphere);
    check("PSO sphere 10-D", pso.minimize(&p, RunOptions::seeded(0)).unwrap().best_cost, 1e-10);
    let p = FnProblem::new(SearchSpace::uniform(2, -32.768, 32.768).unwrap(), ackley);
    check("PSO Ackley 2-D", pso.minimize(&p, RunOptions::seeded(0)).unwrap().best_cost, 1e-10);
}

/// CMA-ES with the PSO budget (3 800 evaluations) on the 10-D Ackley function.
#[test]
fn cmaes_ackley_10d() {
    let mut s = CmaesSettings::hansen_default(10, 1);
    s.generations = 3_800 / s.population_size - 1;
    let p = FnProblem::new(SearchSpace::uniform(10, -32.768, 32.768).unwrap(), ackley);
    check(
        "CMA-ES Ackley 10-D",
        Cmaes::new(s).unwrap().minimize(&p, RunOptions::seeded(0)).unwrap().best_cost,
        1e-8,
    );
}
