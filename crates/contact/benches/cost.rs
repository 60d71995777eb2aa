//! One evaluation of the contact fit's cost (4.10), the optimizer's inner
//! loop, on a 120-sample stride (100 Hz, toe-off to toe-off like the bundled
//! CSU stride), plus stride preparation (the derivative filter (4.7), run
//! once per stride) and one whole Table VII PSO run (50 x 76 evaluations).

use std::hint::black_box;
use std::time::Duration;

use contact::filter::DerivativeFilter;
use contact::fit::{ContactFitProblem, ModelVariant, ParameterRanges, PreparedStride, StrideInput};
use contact::model::NovelParams;
use criterion::{Criterion, criterion_group, criterion_main};
use evo_opt::{Pso, PsoSettings, RunOptions};

/// Time, heel height, toe height, horizontal velocity and vertical GRF.
type Series = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn stride(n: usize) -> Series {
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let phase = |t: f64| (std::f64::consts::PI * t / 1.2).sin();
    let heel: Vec<f64> = t.iter().map(|&t| 0.07 - 0.03 * phase(t).powi(3)).collect();
    let toe: Vec<f64> = t.iter().map(|&t| 0.06 - 0.025 * phase(t - 0.1).max(0.0)).collect();
    let vx = vec![-1.0; n];
    let grf: Vec<f64> = t.iter().map(|&t| 700.0 * phase(t - 0.1).max(0.0).powi(2)).collect();
    (t, heel, toe, vx, grf)
}

fn ci() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300))
}

fn benches(c: &mut Criterion) {
    let (t, heel, toe, vx, grf) = stride(120);
    let input = StrideInput {
        time_s: &t,
        heel_height_m: &heel,
        toe_height_m: &toe,
        heel_horizontal_velocity_m_per_s: &vx,
        toe_horizontal_velocity_m_per_s: &vx,
        measured_vertical_grf_n: &grf,
        cost_window: 0..t.len(),
    };
    let filter = DerivativeFilter::thesis();
    let prepared = PreparedStride::new(&input, filter).unwrap();
    let params = NovelParams {
        threshold_m: 0.05,
        k_heel_n_per_m: -30_000.0,
        k_toe_n_per_m: -50_000.0,
        b_heel: 100.0,
        b_toe: 2.0,
    };
    let mut group = c.benchmark_group("contact_fit");
    group.bench_function("cost_eval_120_samples", |b| {
        b.iter(|| black_box(&prepared).cost(black_box(&params)))
    });
    group.bench_function("prepare_stride_120_samples", |b| {
        b.iter(|| PreparedStride::new(black_box(&input), filter).unwrap())
    });
    let problem = ContactFitProblem::new(
        prepared.clone(),
        ModelVariant::Novel,
        ParameterRanges::table_viii().with_threshold(0.03, 0.10),
    )
    .unwrap();
    let pso = Pso::new(PsoSettings::thesis_contact()).unwrap();
    group.bench_function("pso_table_vii_run", |b| {
        b.iter(|| {
            pso.minimize(&problem, RunOptions { parallel: false, ..RunOptions::seeded(1) })
                .unwrap()
                .best_cost
        })
    });
    group.finish();
}

criterion_group! { name = contact_benches; config = ci(); targets = benches }
criterion_main!(contact_benches);
