//! NSGA-II and hypervolume benches.
//!
//! - `hypervolume`: exact hypervolume of mutually non-dominated points on the
//!   unit sphere's positive octant (3-D, 100 and 300 points) and on the
//!   quarter circle (2-D, 300 points), reference point all ones.
//! - `nsga2_overhead`: whole serial NSGA-II runs on ZDT1 (30 variables,
//!   population 100, 20 generations, hypervolume recorded every generation),
//!   whose cost is trivial, so the time is the optimizer's own work
//!   (sorting, crowding, operators, hypervolume); criterion reports
//!   evaluations per second.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use evo_opt::{
    FnMultiObjectiveProblem, MultiObjectiveOptions, Nsga2, Nsga2Settings, Rng, SearchSpace,
    hypervolume,
};

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(300))
}

/// `n` random points on the positive part of the unit sphere in `m`
/// dimensions (normalised absolute normals): mutually non-dominated.
fn sphere_points(n: usize, m: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let v: Vec<f64> = (0..m).map(|_| rng.normal().abs()).collect();
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            v.iter().map(|x| x / norm).collect()
        })
        .collect()
}

fn hypervolume_bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("hypervolume");
    for (m, n) in [(2, 300), (3, 100), (3, 300)] {
        let points = sphere_points(n, m, 1);
        let reference = vec![1.0; m];
        group.bench_with_input(BenchmarkId::new(format!("{m}d"), n), &points, |b, p| {
            b.iter(|| hypervolume(black_box(p), &reference).unwrap());
        });
    }
    group.finish();
}

fn overhead(c: &mut Criterion) {
    let mut group = c.benchmark_group("nsga2_overhead");
    let zdt1 = FnMultiObjectiveProblem::new(
        SearchSpace::uniform(30, 0.0, 1.0).unwrap(),
        2,
        |x: &[f64]| {
            let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / 29.0;
            vec![x[0], g * (1.0 - (x[0] / g).sqrt())]
        },
    );
    let nsga2 = Nsga2::new(Nsga2Settings {
        reference_point: Some(vec![1.0, 1.0]),
        ..Nsga2Settings::deb2002(100, 20)
    })
    .unwrap();
    group.throughput(Throughput::Elements(100 * 21));
    group.bench_function("zdt1_100x20", |b| {
        b.iter(|| {
            nsga2
                .minimize(
                    &zdt1,
                    MultiObjectiveOptions { parallel: false, ..MultiObjectiveOptions::seeded(1) },
                )
                .unwrap()
        });
    });
    group.finish();
}

criterion_group! { name = benches; config = config(); targets = hypervolume_bench, overhead }
criterion_main!(benches);
