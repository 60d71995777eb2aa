//! Criterion bench: one closed-loop stride of the Chapter V system on the
//! real Chapter V stride (the bundled CSU trial's first toe-off to toe-off
//! stride, the contact model fitted to it, heel leveled: what `reproduce
//! chapter5` optimizes on), for the Table XIV candidate 2 seed and the
//! optimized seed-1 gains of `reproduce chapter5`
//! (`tests/data/chapter5_seed1_gains.json`), integrated with the default
//! (`Tolerances::chapter5`: ROS34PW2) and with the earlier ROS2 setting
//! (`Tolerances::ros2`). The setup (IK, inverse dynamics, contact fit) is
//! built once, outside the measurement.

use std::hint::black_box;
use std::time::Duration;

use controllers::hip::{Integration, Tolerances};
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use studies::chapter5::{FRICTION_SMOOTHING_M_PER_S, bundled_stride};

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(300))
}

fn optimized_gains() -> SwitchedGains {
    let text = include_str!("../tests/data/chapter5_seed1_gains.json");
    let value: serde_json::Value = serde_json::from_str(text).expect("the test data is JSON");
    let gains: Vec<f64> = value["gains"]
        .as_array()
        .expect("a gains array")
        .iter()
        .map(|g| g.as_f64().expect("a number"))
        .collect();
    SwitchedGains::from_vector(&gains, TABLE_XV_HIP).expect("50 valid gains")
}

fn stride(c: &mut Criterion) {
    let base = bundled_stride(true, FRICTION_SMOOTHING_M_PER_S).expect("the bundled stride builds");
    let seed = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP)
        .expect("Table XIV gains are valid");
    let optimized = optimized_gains();
    let mut group = c.benchmark_group("chapter5_stride");
    for (gains_name, gains) in [("table_xiv_2", &seed), ("optimized_seed1", &optimized)] {
        for (integration_name, integration) in [
            ("default_ros34pw2", Integration::chapter5()),
            ("ros2", Integration::Adaptive(Tolerances::ros2())),
        ] {
            let mut setup = base.setup.clone();
            setup.integration = integration;
            let name = format!("{gains_name}/{integration_name}");
            group.bench_with_input(BenchmarkId::from_parameter(name), &setup, |b, s| {
                b.iter(|| black_box(s.simulate(black_box(gains)).expect("valid setup").cost.cost))
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = stride
}
criterion_main!(benches);
