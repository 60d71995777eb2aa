//! Benchmarks of the data side of `gait-data` on the bundled CSU trial
//! (301 frames, 100 Hz): reading the file, filling its gaps, detecting gait
//! events, and one full 2-D inverse-dynamics pass (`leg2d` at 6 Hz).
//!
//! CI-sized configuration (10 samples, 1 s measurement); CI runs it once
//! through `cargo test --benches --release`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
use gait_data::events::{EventConfig, detect_events};
use gait_data::gaps::{GapPolicy, fill_trial_gaps};
use gait_data::inverse_dynamics::{InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d};
use gait_data::readers::csu::read_csu_trial;

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300))
}

fn benches(c: &mut Criterion) {
    let path = bundled_csu_trial();
    let trial = read_csu_trial(&path, BUNDLED_CSU_BODY_MASS_KG).expect("bundled trial");
    let mut group = c.benchmark_group("csu_trial");
    group.bench_function("read_csu_trial", |b| {
        b.iter(|| read_csu_trial(black_box(&path), BUNDLED_CSU_BODY_MASS_KG).expect("read"))
    });
    let policy = GapPolicy::default_for_markers();
    group.bench_function("fill_gaps_spline", |b| {
        b.iter(|| {
            let mut t = trial.clone();
            fill_trial_gaps(&mut t, &[], black_box(&policy)).expect("fill")
        })
    });
    let fy = &trial.force_plate().expect("force plate").fy_n;
    let events = EventConfig::default_50n();
    group.bench_function("detect_events", |b| {
        b.iter(|| detect_events(&path, &trial.time_s, black_box(fy), &events).expect("events"))
    });
    let id = InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ);
    group.bench_function("inverse_dynamics_leg2d_6hz", |b| {
        b.iter(|| inverse_dynamics_2d(black_box(&trial), &id).expect("id"))
    });
    group.finish();
}

criterion_group! { name = data; config = config(); targets = benches }
criterion_main!(data);
