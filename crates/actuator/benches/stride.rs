//! One stride simulation (all outputs) and one full cost evaluation
//! (u-inversion + open-loop RK4, [`actuator::simulate::charge_gain`]) per
//! model, on a synthetic 0.9 s stride at the BBO's step (54 data intervals x
//! 16 substeps = 864 RK4 steps), so the bench needs no shared data.

use std::hint::black_box;
use std::time::Duration;

use actuator::model::Actuator;
use actuator::params::DesignParams;
use actuator::reference::{KneeSample, StrideReference};
use actuator::simulate::{charge_gain, simulate_stride};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn reference() -> StrideReference {
    let w = 2.0 * std::f64::consts::PI / 0.9;
    StrideReference::from_fn(0.0, 0.9, 54, 16, |t| KneeSample {
        knee_angle_rad: 0.6 + 0.45 * (w * t).sin(),
        knee_velocity_rad_per_s: 0.45 * w * (w * t).cos(),
        knee_acceleration_rad_per_s2: -0.45 * w * w * (w * t).sin(),
        knee_moment_nm: 35.0 * (w * t + 0.6).sin() - 8.0,
    })
    .expect("synthetic reference")
}

fn models() -> Vec<Actuator> {
    let d = DesignParams { initial_charge_c: 12000.0, ..DesignParams::table_iv() };
    vec![
        Actuator::basic(d).expect("basic"),
        Actuator::complex(d, 142.1).expect("complex"),
        Actuator::generalized(d).expect("generalized"),
    ]
}

fn bench(c: &mut Criterion) {
    let r = reference();
    for act in models() {
        let mut group = c.benchmark_group(act.kind().name());
        group.bench_with_input(BenchmarkId::new("simulate_stride", r.steps()), &r, |b, r| {
            b.iter(|| simulate_stride(black_box(&act), r).expect("feasible"));
        });
        group.bench_with_input(BenchmarkId::new("cost_evaluation", r.steps()), &r, |b, r| {
            b.iter(|| charge_gain(black_box(&act), r).expect("feasible"));
        });
        group.finish();
    }
}

fn ci_config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300))
}

criterion_group! { name = benches; config = ci_config(); targets = bench }
criterion_main!(benches);
