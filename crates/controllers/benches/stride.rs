//! Criterion bench: one closed-loop stride of the Chapter V system (hip robot,
//! contact, switched controller) on the demonstration setup, in the air and
//! with heel/toe contact for part of the cycle: error-controlled at the
//! Chapter V default (`Tolerances::chapter5`: ROS34PW2, switches located),
//! with the ROS2 setting (`Tolerances::ros2`) and with ROS34PW2 at
//! that setting's tolerances, and fixed ROS2 steps of 1 ms and 0.25 ms;
//! and the same stride with the controller sampled at 1 kHz and 500 Hz
//! (`ControllerTiming::Sampled`, in the air, gains capped for 1 kHz so both
//! rates hold them) beside its continuous run.

use std::hint::black_box;
use std::time::Duration;

use controllers::hip::{Integration, Method, Tolerances};
use controllers::physics::ControllerTiming;
use controllers::stride::demo_setup;
use controllers::switched::{
    SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, capped_for_sampling,
};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(300))
}

fn stride(c: &mut Criterion) {
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP)
        .expect("Table XIV gains are valid");
    let mut group = c.benchmark_group("closed_loop_stride_1s");
    let fixed = |substeps| Integration::Fixed { substeps, jacobian_every: 1 };
    let ros2 = Integration::Adaptive(Tolerances::ros2());
    let ros34pw2_at_ros2 = Integration::Adaptive(Tolerances::ros2().with_method(Method::Ros34pw2));
    for (name, threshold, integration) in [
        ("air_adaptive", None, Integration::chapter5()),
        ("contact_adaptive", Some(0.16), Integration::chapter5()),
        ("contact_adaptive_ros2", Some(0.16), ros2),
        ("contact_adaptive_ros34pw2_at_ros2_tolerances", Some(0.16), ros34pw2_at_ros2),
        ("contact_fixed_1ms", Some(0.16), fixed(10)),
        ("contact_fixed_0.25ms", Some(0.16), fixed(40)),
    ] {
        let mut setup = demo_setup(threshold).expect("demo setup is valid");
        setup.integration = integration;
        group.bench_with_input(BenchmarkId::from_parameter(name), &setup, |b, s| {
            b.iter(|| black_box(s.simulate(black_box(&gains)).expect("valid setup").cost.cost))
        });
    }
    group.finish();

    let mut group = c.benchmark_group("closed_loop_stride_1s_sampled");
    let setup = demo_setup(None).expect("demo setup is valid");
    let inverse = setup.largest_inverse_inertia().expect("regular mass matrix");
    let row = capped_for_sampling(TABLE_XIV_CANDIDATES[1], [inverse[2], inverse[3]], 1e-3);
    let held = SwitchedGains::repeated(row, TABLE_XV_HIP).expect("capped gains are valid");
    for (name, rate_hz) in [("continuous", None), ("1khz", Some(1000.0)), ("500hz", Some(500.0))] {
        let mut s = setup.clone();
        if let Some(rate_hz) = rate_hz {
            s.physics = s.physics.with_timing(ControllerTiming::Sampled { rate_hz });
        }
        group.bench_with_input(BenchmarkId::from_parameter(name), &s, |b, s| {
            b.iter(|| black_box(s.simulate(black_box(&held)).expect("valid setup").cost.cost))
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = config(); targets = stride }
criterion_main!(benches);
