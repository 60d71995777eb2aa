//! Optimizer benches.
//!
//! - `overhead_per_evaluation`: whole runs on a trivial cost (the sphere), so
//!   that the time is the optimizer's own work; criterion reports it as
//!   evaluations per second (throughput), i.e. the overhead per evaluation.
//! - `thread_speedup`: one BBO generation (32 evaluations with the initial
//!   population) on a cost of about 1 ms of calibrated busy work, serial and
//!   in rayon pools of 1 and 2 threads, and on a cost that sleeps 1 ms, in
//!   pools of 1, 2 and 4 threads; the ratio of medians is the speed-up.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use evo_opt::{
    Bbo, BboSettings, Cmaes, CmaesSettings, FnProblem, OptimizationResult, Pso, PsoSettings,
    RunOptions, SearchSpace,
};

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300))
}

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn serial(seed: u64) -> RunOptions<'static> {
    RunOptions { parallel: false, ..RunOptions::seeded(seed) }
}

fn overhead(c: &mut Criterion) {
    let mut group = c.benchmark_group("overhead_per_evaluation");
    type Runner = Box<dyn Fn() -> OptimizationResult>;
    let cases: Vec<(&str, usize, usize, Runner)> = vec![
        ("bbo_table_ii_8d", 8, 200 * 11, {
            let p = FnProblem::new(SearchSpace::uniform(8, -5.0, 5.0).unwrap(), sphere);
            let b = Bbo::new(BboSettings { generations: 10, ..BboSettings::thesis_actuator() })
                .unwrap();
            Box::new(move || b.minimize(&p, serial(1)).unwrap())
        }),
        ("bbo_table_xii_50d", 50, 50 * 21, {
            let p = FnProblem::new(SearchSpace::uniform(50, -5.0, 5.0).unwrap(), sphere);
            let b = Bbo::new(BboSettings { generations: 20, ..BboSettings::thesis_controller() })
                .unwrap();
            Box::new(move || b.minimize(&p, serial(1)).unwrap())
        }),
        ("pso_table_vii_5d", 5, 50 * 76, {
            let p = FnProblem::new(SearchSpace::uniform(5, -5.0, 5.0).unwrap(), sphere);
            let o = Pso::new(PsoSettings::thesis_contact()).unwrap();
            Box::new(move || o.minimize(&p, serial(1)).unwrap())
        }),
        ("cmaes_8d", 8, 10 * 101, {
            let p = FnProblem::new(SearchSpace::uniform(8, -5.0, 5.0).unwrap(), sphere);
            let o = Cmaes::new(CmaesSettings::hansen_default(8, 100)).unwrap();
            Box::new(move || o.minimize(&p, serial(1)).unwrap())
        }),
        ("cmaes_50d", 50, 15 * 41, {
            let p = FnProblem::new(SearchSpace::uniform(50, -5.0, 5.0).unwrap(), sphere);
            let o = Cmaes::new(CmaesSettings::hansen_default(50, 40)).unwrap();
            Box::new(move || o.minimize(&p, serial(1)).unwrap())
        }),
    ];
    for (name, dim, evaluations, run) in &cases {
        assert_eq!(run().evaluations, *evaluations, "{name}");
        group.throughput(Throughput::Elements(*evaluations as u64));
        group.bench_function(BenchmarkId::new(*name, dim), |b| b.iter(|| black_box(run())));
    }
    group.finish();
}

/// Deterministic busy work: `n` dependent multiply-adds and a sine.
fn busy(x: &[f64], n: u64) -> f64 {
    let mut s = black_box(x[0]);
    for _ in 0..n {
        s = s.mul_add(0.999_999_9, 1e-7);
    }
    s.sin() + sphere(x)
}

/// Iterations of `busy` that take about 1 ms on this machine (fastest of 5
/// timings, so that a busy machine does not shrink the cost).
fn calibrate() -> u64 {
    let n = 200_000;
    let fastest = (0..5)
        .map(|_| {
            let start = Instant::now();
            black_box(busy(&[0.5], n));
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    ((1e-3 * n as f64 / fastest) as u64).max(1)
}

fn thread_speedup(c: &mut Criterion) {
    let n = calibrate();
    let p =
        FnProblem::new(SearchSpace::uniform(8, -5.0, 5.0).unwrap(), move |x: &[f64]| busy(x, n));
    let bbo = Bbo::new(BboSettings {
        population_size: 16,
        generations: 1,
        ..BboSettings::thesis_actuator()
    })
    .unwrap();
    let mut group = c.benchmark_group("thread_speedup");
    group.throughput(Throughput::Elements(32));
    group.bench_function("bbo_32_evals_1ms/serial", |b| {
        b.iter(|| black_box(bbo.minimize(&p, serial(3)).unwrap()))
    });
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        group.bench_function(BenchmarkId::new("bbo_32_evals_1ms/threads", threads), |b| {
            b.iter(|| pool.install(|| black_box(bbo.minimize(&p, RunOptions::seeded(3)).unwrap())))
        });
    }
    // The same generation on a cost that sleeps 1 ms: it needs no CPU, so the
    // ratio shows how well the evaluations overlap even on a loaded machine.
    let sleepy = FnProblem::new(SearchSpace::uniform(8, -5.0, 5.0).unwrap(), |x: &[f64]| {
        std::thread::sleep(Duration::from_millis(1));
        sphere(x)
    });
    for threads in [1usize, 2, 4] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        group.bench_function(BenchmarkId::new("bbo_32_evals_sleep_1ms/threads", threads), |b| {
            b.iter(|| {
                pool.install(|| black_box(bbo.minimize(&sleepy, RunOptions::seeded(3)).unwrap()))
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = overhead, thread_speedup
}
criterion_main!(benches);
