//! Evidence for the seed-3 question of `docs/chapter3.md`: the
//! generalized-friction BBO of `reproduce chapter3` (Table II budget, BBO
//! step 1/480 s) re-implemented step by step, so that details of the
//! published BBO variants can be switched one at a time and compared over
//! the same seeds. Variant `ours` must reproduce `evo_opt::Bbo` bit for bit
//! (checked for every seed against the library run).
//!
//! Variants (one change each against `ours`):
//! - `norm`: Simon's 2008 `BBO.m` normalises the immigration rate of every
//!   candidate to `[0, 1]` over the population (`lambdaScale`), so the best
//!   candidate never immigrates;
//! - `rank`: Simon's later `BBO.m` (book code) uses `mu_i = (n - i)/(n + 1)`
//!   (rank `i = 0` best), `lambda = 1 - mu`, for every candidate, feasible or
//!   not;
//! - `stale`: `ClearDups` as in the reference code: after elitism, a later
//!   duplicate of an earlier candidate gets one variable redrawn and keeps
//!   the (stale) cost of the original until it is evaluated in the next
//!   generation;
//! - `snap`: the lead as a continuous gene in Table III's `[1, 6.35]` mm/rev
//!   (initial draw and mutation uniform there), snapped to the nearest
//!   value of the discrete set.
//!
//! Also prints the five Table V parameter sets simulated by our model, and
//! trials 2-4 with `a`, `d`, `phi_l`, `K` varied within their printed digits.
//!
//! `REGEN_LEG_DATA_DIR=path/to/data cargo run --release -p actuator
//! --example bbo_variants -- [first_seed] [last_seed] [variant,...]`

#[path = "../tests/common/mod.rs"]
mod common;

use actuator::design::DesignProblem;
use actuator::model::{Actuator, Friction, GENERALIZED_SCREW_EFFICIENCY};
use actuator::params::DesignParams;
use actuator::simulate::simulate_stride;
use evo_opt::{Bbo, BboSettings, Problem, Rng, RunOptions, Variable};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Variant {
    Ours,
    Norm,
    Rank,
    Stale,
    Snap,
}

impl Variant {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "ours" => Self::Ours,
            "norm" => Self::Norm,
            "rank" => Self::Rank,
            "stale" => Self::Stale,
            "snap" => Self::Snap,
            _ => return None,
        })
    }
}

const LEAD: usize = 6;

/// One run's outcome.
struct Outcome {
    best_cost: f64,
    best: Vec<f64>,
    infeasible: usize,
    evaluations: usize,
}

fn random_gene(problem: &DesignProblem, j: usize, rng: &mut Rng, variant: Variant) -> f64 {
    match &problem.space().variables()[j] {
        Variable::Continuous { lower, upper, .. } => rng.uniform(*lower, *upper),
        Variable::Discrete { values, .. } => {
            if variant == Variant::Snap {
                let x = rng.uniform(values[0], values[values.len() - 1]);
                snap_index(values, x)
            } else {
                rng.below(values.len()) as f64
            }
        }
        _ => unreachable!("Table III has no other variable kind"),
    }
}

/// Index of the value nearest to `x` (the lower one on a tie).
fn snap_index(values: &[f64], x: f64) -> f64 {
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if (v - x).abs() < (values[best] - x).abs() {
            best = i;
        }
    }
    best as f64
}

fn cost(problem: &DesignProblem, genome: &[f64]) -> f64 {
    let values = problem.space().decode(genome);
    problem.design_cost(&problem.param(&values))
}

fn sort(pop: &mut Vec<Vec<f64>>, costs: &mut Vec<f64>) {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
    *pop = order.iter().map(|&i| std::mem::take(&mut pop[i])).collect();
    *costs = order.iter().map(|&i| costs[i]).collect();
}

fn same(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn run(problem: &DesignProblem, seed: u64, variant: Variant, s: &BboSettings) -> Outcome {
    let n = s.population_size;
    let dim = problem.space().dim();
    let mut rng = Rng::seed_from_u64(seed);
    let mut pop: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..dim).map(|j| random_gene(problem, j, &mut rng, variant)).collect())
        .collect();
    let mut costs: Vec<f64> = pop.iter().map(|g| cost(problem, g)).collect();
    let mut evaluations = n;
    let mut infeasible = costs.iter().filter(|c| c.is_infinite()).count();
    sort(&mut pop, &mut costs);
    for _ in 0..s.generations {
        let elites: Vec<(Vec<f64>, f64)> =
            (0..s.elites).map(|i| (pop[i].clone(), costs[i])).collect();
        // Rates.
        let (lambda, mu): (Vec<f64>, Vec<f64>) = match variant {
            Variant::Rank => (0..n)
                .map(|i| {
                    let m = (n - i) as f64 / (n + 1) as f64;
                    (1.0 - m, m)
                })
                .unzip(),
            _ => {
                let mu: Vec<f64> = costs
                    .iter()
                    .enumerate()
                    .map(|(i, c)| if c.is_finite() { (n - 1 - i) as f64 / n as f64 } else { 0.0 })
                    .collect();
                let mut lambda: Vec<f64> = mu.iter().map(|m| 1.0 - m).collect();
                if variant == Variant::Norm {
                    let lo = lambda.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = lambda.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    if hi > lo {
                        lambda.iter_mut().for_each(|l| *l = (*l - lo) / (hi - lo));
                    }
                }
                (lambda, mu)
            }
        };
        let mu_sum: f64 = mu.iter().sum();
        let mut islands = pop.clone();
        for (k, island) in islands.iter_mut().enumerate() {
            for (j, gene) in island.iter_mut().enumerate() {
                if rng.next_f64() < lambda[k] {
                    let r = rng.next_f64() * mu_sum;
                    let (mut e, mut cum) = (0, mu[0]);
                    while r > cum && e + 1 < n {
                        e += 1;
                        cum += mu[e];
                    }
                    *gene = pop[e][j];
                }
            }
        }
        for island in &mut islands {
            for (j, gene) in island.iter_mut().enumerate() {
                if s.mutation_probability > rng.next_f64() {
                    *gene = random_gene(problem, j, &mut rng, variant);
                }
            }
        }
        if variant != Variant::Stale {
            for j in 0..islands.len() {
                let (earlier, rest) = islands.split_at_mut(j);
                let island = &mut rest[0];
                let dup = elites.iter().any(|(e, _)| same(e, island))
                    || earlier.iter().any(|e| same(e, island));
                if dup {
                    let v = rng.below(dim);
                    island[v] = random_gene(problem, v, &mut rng, variant);
                }
            }
        }
        // Evaluate: a stale-cost duplicate of the last generation is evaluated now.
        let new_costs: Vec<f64> = islands.iter().map(|g| cost(problem, g)).collect();
        evaluations += n;
        infeasible += new_costs.iter().filter(|c| c.is_infinite()).count();
        pop = islands;
        costs = new_costs;
        sort(&mut pop, &mut costs);
        for (t, (g, c)) in elites.into_iter().enumerate() {
            pop[n - 1 - t] = g;
            costs[n - 1 - t] = c;
        }
        if variant == Variant::Stale {
            // Reference ClearDups: compare every later candidate with every earlier one.
            for i in 0..n {
                for j in i + 1..n {
                    if same(&pop[i], &pop[j]) {
                        let v = rng.below(dim);
                        let g = random_gene(problem, v, &mut rng, variant);
                        pop[j][v] = g;
                    }
                }
            }
        }
        sort(&mut pop, &mut costs);
    }
    if variant == Variant::Stale {
        // The best may carry a stale cost: report its true cost.
        let true_costs: Vec<f64> = pop.iter().map(|g| cost(problem, g)).collect();
        costs = true_costs;
        sort(&mut pop, &mut costs);
    }
    Outcome { best_cost: costs[0], best: problem.space().decode(&pop[0]), infeasible, evaluations }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = gait_data::data_dirs::shared_data_dir() else {
        return Err("needs REGEN_LEG_DATA_DIR (the CC stride)".into());
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let first: u64 = args.first().map_or(Ok(1), |s| s.parse())?;
    let last: u64 = args.get(1).map_or(Ok(10), |s| s.parse())?;
    let variants: Vec<Variant> = args
        .get(2)
        .map_or("ours,norm,rank,stale,snap", String::as_str)
        .split(',')
        .map(|v| Variant::parse(v).ok_or(format!("unknown variant {v}")))
        .collect::<Result<_, _>>()?;

    let report = common::cc_reference(&dir, 16);
    println!("Table V parameter sets in our generalized model (report step h):");
    for trial in 1..=5 {
        let d = DesignParams::table_v_trial(trial).ok_or("trial")?;
        match simulate_stride(&Actuator::generalized(d)?, &report) {
            Ok(sim) => println!(
                "  trial {trial}: lead {} mm/rev, charge gain {:.5} C, max |u| {:.4}, energy {:.3} J, friction {:.3} J",
                d.lead_mm_per_rev,
                sim.summary.charge_gain_c,
                sim.summary.max_abs_converter_ratio,
                sim.summary.capacitor_energy_gain_j,
                sim.summary.friction_loss_j
            ),
            Err(e) => println!("  trial {trial}: lead {} mm/rev, {e}", d.lead_mm_per_rev),
        }
    }

    // Table V rounding: a, d, phi_l, K over +-half their last printed digit.
    println!(
        "Table V trials 2-4 with a, d, phi_l, K varied within their printed digits (7 x 7 x 7 x 3):"
    );
    for trial in 2..=4 {
        let d0 = DesignParams::table_v_trial(trial).ok_or("trial")?;
        let (mut best, mut feasible, mut total, mut lowest_u) =
            (f64::NEG_INFINITY, 0, 0, f64::INFINITY);
        let f = |i: usize, n: usize| 2.0 * i as f64 / (n - 1) as f64 - 1.0;
        for (i, j, k, m) in (0..7).flat_map(|i| {
            (0..7).flat_map(move |j| (0..7).flat_map(move |k| (0..3).map(move |m| (i, j, k, m))))
        }) {
            let d = DesignParams {
                link_a_m: d0.link_a_m + 0.0005 * f(i, 7),
                link_d_m: d0.link_d_m + 0.005 * f(j, 7),
                phi_l_rad: d0.phi_l_rad + 0.005 * f(k, 7),
                spring_stiffness_nm_per_rad: d0.spring_stiffness_nm_per_rad + 0.005 * f(m, 3),
                ..d0
            };
            total += 1;
            match simulate_stride(&Actuator::generalized(d)?, &report) {
                Ok(sim) => {
                    feasible += 1;
                    best = best.max(sim.summary.charge_gain_c);
                }
                Err(actuator::ActuatorError::Infeasible(
                    actuator::Infeasibility::ConverterRatioOutOfRange { u_abs, .. },
                )) => lowest_u = lowest_u.min(u_abs),
                Err(_) => {}
            }
        }
        println!(
            "  trial {trial}: feasible {feasible}/{total}, best charge gain {best:.5} C, lowest |u| of the infeasible {lowest_u:.4}"
        );
    }

    let problem = DesignProblem::new(
        common::cc_reference(&dir, 8),
        Friction::Generalized { efficiency: GENERALIZED_SCREW_EFFICIENCY },
    )?;
    let settings = BboSettings::thesis_actuator();
    let jobs: Vec<(u64, Variant)> =
        variants.iter().flat_map(|&v| (first..=last).map(move |s| (s, v))).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(seed, variant)) = jobs.get(i) else { break };
                    let start = std::time::Instant::now();
                    let o = run(&problem, seed, variant, &settings);
                    let check = (variant == Variant::Ours).then(|| {
                        let lib = Bbo::new(settings.clone())
                            .and_then(|b| {
                                b.minimize(&problem, RunOptions { parallel: false, ..RunOptions::seeded(seed) })
                            })
                            .map(|r| r.best_cost.to_bits() == o.best_cost.to_bits());
                        matches!(lib, Ok(true))
                    });
                    let line = format!(
                        "{variant:?} seed {seed:2}: charge gain {:.5} C, lead {} mm/rev, infeasible {}/{}, {:.1} s{}",
                        -o.best_cost,
                        o.best[LEAD],
                        o.infeasible,
                        o.evaluations,
                        start.elapsed().as_secs_f64(),
                        match check {
                            Some(true) => ", = evo_opt::Bbo",
                            Some(false) => ", DIFFERS from evo_opt::Bbo",
                            None => "",
                        }
                    );
                    eprintln!("{line}");
                    results.lock().map(|mut r| r.push((variant as usize, seed, line))).ok();
                }
            });
        }
    });
    let mut results = results.into_inner().map_err(|_| "poisoned")?;
    results.sort_by_key(|r| (r.0, r.1));
    for (_, _, line) in results {
        println!("{line}");
    }
    Ok(())
}
