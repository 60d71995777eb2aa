//! Benchmark table of `docs/evo-opt-benchmarks.md`: BBO, PSO and CMA-ES on
//! sphere, Rosenbrock, Rastrigin, Ackley and a mixed discrete problem, in 2,
//! 10 and 30 dimensions, 20 seeds each, at the thesis' budgets.
//!
//! Run in release mode (a few minutes on 2 cores):
//! `cargo run --release -p evo-opt --example benchmark_table -- [--write docs/evo-opt-benchmarks.md] [--seeds 20]`
//!
//! Without `--write` the table is printed to standard output; with it, the
//! text between the `BEGIN TABLE` and `END TABLE` markers of the file is
//! replaced (written atomically through a temporary file and a rename).
#![allow(
    clippy::disallowed_methods,
    reason = "the example rewrites its own tables in the docs through a temporary file and a rename"
)]

use std::error::Error;
use std::f64::consts::{E, PI};
use std::fmt::Write as _;
use std::time::Instant;

use evo_opt::{
    Bbo, BboSettings, Cmaes, CmaesSettings, FnProblem, OptimizationResult, Pso, PsoSettings,
    RunOptions, SearchSpace, Variable,
};
use rayon::prelude::*;

/// Success: best cost within this absolute distance of the known optimum.
const SUCCESS_TOLERANCE: f64 = 1e-4;
const LEADS_MM_PER_REV: [f64; 10] = [1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35];

struct Benchmark {
    name: &'static str,
    domain: &'static str,
    space: fn(usize) -> SearchSpace,
    cost: fn(&[f64]) -> f64,
}

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2).map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2)).sum()
}

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64 + x.iter().map(|v| v * v - 10.0 * (2.0 * PI * v).cos()).sum::<f64>()
}

fn ackley(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let s2 = x.iter().map(|v| v * v).sum::<f64>() / n;
    let sc = x.iter().map(|v| (2.0 * PI * v).cos()).sum::<f64>() / n;
    -20.0 * (-0.2 * s2.sqrt()).exp() - sc.exp() + 20.0 + E
}

/// Even variables continuous in [-5.12, 5.12] (optimum 1), odd variables a
/// ballscrew lead (optimum 5.08 mm/rev, next to 5 and 6): a cusp in the lead.
fn mixed(v: &[f64]) -> f64 {
    v.iter()
        .enumerate()
        .map(|(i, x)| if i % 2 == 0 { (x - 1.0).powi(2) } else { (x - 5.08).abs() })
        .sum()
}

fn uniform(lo: f64, hi: f64) -> impl Fn(usize) -> SearchSpace {
    move |d| SearchSpace::uniform(d, lo, hi).expect("valid bounds")
}

fn mixed_space(d: usize) -> SearchSpace {
    SearchSpace::new(
        (0..d)
            .map(|i| {
                if i % 2 == 0 {
                    Variable::continuous(format!("x{i}"), -5.12, 5.12)
                } else {
                    Variable::discrete(format!("lead{i}_mm_per_rev"), LEADS_MM_PER_REV.to_vec())
                }
            })
            .collect(),
    )
    .expect("valid space")
}

fn benchmarks() -> Vec<Benchmark> {
    vec![
        Benchmark {
            name: "sphere",
            domain: "[-5.12, 5.12]",
            space: |d| uniform(-5.12, 5.12)(d),
            cost: sphere,
        },
        Benchmark {
            name: "Rosenbrock",
            domain: "[-5, 10]",
            space: |d| uniform(-5.0, 10.0)(d),
            cost: rosenbrock,
        },
        Benchmark {
            name: "Rastrigin",
            domain: "[-5.12, 5.12]",
            space: |d| uniform(-5.12, 5.12)(d),
            cost: rastrigin,
        },
        Benchmark {
            name: "Ackley",
            domain: "[-32.768, 32.768]",
            space: |d| uniform(-32.768, 32.768)(d),
            cost: ackley,
        },
        Benchmark {
            name: "mixed (leads)",
            domain: "[-5.12, 5.12] x leads",
            space: mixed_space,
            cost: mixed,
        },
    ]
}

#[derive(Clone, Copy)]
enum Config {
    BboTableII,
    BboTableXII,
    PsoTableVII,
    CmaesAt(usize),
}

impl Config {
    fn label(self) -> String {
        match self {
            Self::BboTableII => "BBO Table II (200 x 100)".into(),
            Self::BboTableXII => "BBO Table XII (50 x 200)".into(),
            Self::PsoTableVII => "PSO Table VII (50 x 75)".into(),
            Self::CmaesAt(e) => format!("CMA-ES, {e} evaluations"),
        }
    }

    fn run(
        self,
        problem: &FnProblem<fn(&[f64]) -> f64>,
        dim: usize,
        seed: u64,
    ) -> OptimizationResult {
        let options = RunOptions { parallel: false, ..RunOptions::seeded(seed) };
        let r =
            match self {
                Self::BboTableII => Bbo::new(BboSettings::thesis_actuator())
                    .and_then(|b| b.minimize(problem, options)),
                Self::BboTableXII => Bbo::new(BboSettings::thesis_controller())
                    .and_then(|b| b.minimize(problem, options)),
                Self::PsoTableVII => Pso::new(PsoSettings::thesis_contact())
                    .and_then(|p| p.minimize(problem, options)),
                Self::CmaesAt(evaluations) => {
                    let mut s = CmaesSettings::hansen_default(dim, 1);
                    s.generations = evaluations / s.population_size - 1;
                    Cmaes::new(s).and_then(|c| c.minimize(problem, options))
                }
            };
        r.expect("benchmark run")
    }
}

fn run() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut write_to = None;
    let mut seeds = 20u64;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--write" => {
                write_to = Some(args.get(i + 1).ok_or("--write needs a path")?.clone());
                i += 1;
            }
            "--seeds" => {
                seeds = args.get(i + 1).ok_or("--seeds needs a number")?.parse()?;
                i += 1;
            }
            other => return Err(format!("unknown argument `{other}`").into()),
        }
        i += 1;
    }
    let configs = [
        Config::BboTableII,
        Config::BboTableXII,
        Config::PsoTableVII,
        Config::CmaesAt(20_200),
        Config::CmaesAt(3_800),
    ];
    let mut table = String::new();
    writeln!(
        table,
        "Success: best cost within {SUCCESS_TOLERANCE:e} of the optimum (0 for every function). {seeds} seeds (0..{seeds}) per cell."
    )?;
    writeln!(
        table,
        "Each cell: success rate, mean best cost (median in brackets), mean evaluations.\n"
    )?;
    write!(table, "| function | domain | D |")?;
    for c in configs {
        write!(table, " {} |", c.label())?;
    }
    writeln!(table)?;
    write!(table, "|---|---|---|")?;
    for _ in configs {
        write!(table, "---|")?;
    }
    writeln!(table)?;
    let started = Instant::now();
    for b in benchmarks() {
        for dim in [2usize, 10, 30] {
            let problem: FnProblem<fn(&[f64]) -> f64> = FnProblem::new((b.space)(dim), b.cost);
            write!(table, "| {} | {} | {dim} |", b.name, b.domain)?;
            for c in configs {
                let results: Vec<OptimizationResult> =
                    (0..seeds).into_par_iter().map(|s| c.run(&problem, dim, s)).collect();
                let best: Vec<f64> = results.iter().map(|r| r.best_cost).collect();
                let successes = best.iter().filter(|&&v| v <= SUCCESS_TOLERANCE).count();
                let mean = best.iter().sum::<f64>() / best.len() as f64;
                let mut sorted = best.clone();
                sorted.sort_by(f64::total_cmp);
                let median = if sorted.len() % 2 == 1 {
                    sorted[sorted.len() / 2]
                } else {
                    0.5 * (sorted[sorted.len() / 2 - 1] + sorted[sorted.len() / 2])
                };
                let evals = results.iter().map(|r| r.evaluations).sum::<usize>() / results.len();
                write!(table, " {successes}/{seeds}, {mean:.2e} ({median:.2e}), {evals} |")?;
                eprintln!(
                    "[{:>6.1} s] {} D={dim} {}: {successes}/{seeds} mean {mean:.3e}",
                    started.elapsed().as_secs_f64(),
                    b.name,
                    c.label()
                );
            }
            writeln!(table)?;
        }
    }
    match write_to {
        None => print!("{table}"),
        Some(path) => {
            let doc = std::fs::read_to_string(&path)?;
            let (begin, end) =
                ("<!-- BEGIN TABLE (generated by benchmark_table) -->", "<!-- END TABLE -->");
            let a = doc.find(begin).ok_or("BEGIN TABLE marker not found")? + begin.len();
            let z = doc.find(end).ok_or("END TABLE marker not found")?;
            let new = format!("{}\n{table}{}", &doc[..a], &doc[z..]);
            let tmp = format!("{path}.tmp{}", std::process::id());
            std::fs::write(&tmp, new)?;
            std::fs::rename(&tmp, &path)?;
            eprintln!("wrote {path}");
        }
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("benchmark_table: {e}");
        std::process::exit(1);
    }
}
