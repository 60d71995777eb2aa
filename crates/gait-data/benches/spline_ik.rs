//! Benchmarks of the kinematics side of `gait-data`: spline fit + evaluation
//! (thesis §2.1/§2.2.4) and IK per frame (thesis §2.2.2), Nelder-Mead
//! (`fminsearch`, as the thesis) against Levenberg-Marquardt.
//!
//! CI-sized configuration (10 samples, 1 s); run `cargo bench -p gait-data
//! --bench spline_ik` for numbers.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
use gait_data::gaps::{GapPolicy, fill_trial_gaps};
use gait_data::ik::{
    IkMethod, InitialGuess, MarkerModel, WalkingDirection, solve_frame, solve_trial,
};
use gait_data::readers::csu::read_csu_trial;
use gait_data::resample::resample_signal;
use gait_data::spline::SplineDerivatives;
use gait_data::subject::{LegMarkers, SubjectDimensions};

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300))
}

fn splines(c: &mut Criterion) {
    let mut group = c.benchmark_group("spline");
    for n in [55_usize, 301, 3000] {
        // A gait-like signal at 100 Hz.
        let t: Vec<f64> = (0..n).map(|k| k as f64 / 100.0).collect();
        let y: Vec<f64> = t.iter().map(|t| (6.0 * t).sin() + 0.3 * (13.0 * t).cos()).collect();
        let fine: Vec<f64> = (0..10 * n).map(|k| k as f64 / 1000.0).collect();
        group.bench_with_input(BenchmarkId::new("fit_with_derivatives", n), &n, |b, _| {
            b.iter(|| {
                SplineDerivatives::fit(black_box(&t), black_box(&y))
                    .map(|s| s.acceleration.pieces())
            })
        });
        let s = SplineDerivatives::fit(&t, &y).unwrap();
        group.bench_with_input(BenchmarkId::new("evaluate_10x_sorted", n), &n, |b, _| {
            b.iter(|| s.position.evaluate_many(black_box(&fine)))
        });
        group.bench_with_input(BenchmarkId::new("va_resample_factor3", n), &n, |b, _| {
            b.iter(|| resample_signal(black_box(&t), black_box(&y), 3).map(|r| r.acceleration[0]))
        });
    }
    group.finish();
}

fn ik(c: &mut Criterion) {
    let mut trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    fill_trial_gaps(&mut trial, &[], &GapPolicy::default_for_markers()).unwrap();
    let markers = LegMarkers::from_trial(&trial, "R").unwrap();
    let dims = SubjectDimensions::from_walking(&markers).unwrap().dimensions;
    let model = MarkerModel::new(&dims, WalkingDirection::PositiveX).unwrap();
    // Warm starts as in the trial: frame k from the LM solution of frame k - 1.
    let lm = IkMethod::levenberg_marquardt();
    let sol = solve_trial(&model, &markers, &lm, InitialGuess::ThesisStanding).unwrap();
    let pairs: Vec<_> =
        (1..markers.len()).step_by(10).map(|k| (markers.frames[k], sol.frames[k - 1].q)).collect();
    let mut group = c.benchmark_group("ik_per_frame_warm_start");
    let methods = [
        ("levenberg_marquardt", lm.clone()),
        ("nelder_mead_fminsearch_defaults", IkMethod::thesis_nelder_mead()),
        ("nelder_mead_tight", IkMethod::precise_nelder_mead()),
    ];
    for (name, method) in &methods {
        group.bench_function(BenchmarkId::new(*name, pairs.len()), |b| {
            b.iter(|| {
                let mut cost = 0.0;
                for (frame, q0) in &pairs {
                    cost += solve_frame(&model, black_box(frame), black_box(q0), method)
                        .unwrap()
                        .cost_m2;
                }
                cost
            })
        });
    }
    group.finish();
    let mut group = c.benchmark_group("ik_trial");
    group.bench_function("levenberg_marquardt_301_frames", |b| {
        b.iter(|| {
            solve_trial(&model, black_box(&markers), &lm, InitialGuess::ThesisStanding)
                .unwrap()
                .rms_m
        })
    });
    group.finish();
}

criterion_group! { name = benches; config = config(); targets = splines, ik }
criterion_main!(benches);
