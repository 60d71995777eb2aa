//! Criterion benches: one M/C/G evaluation, one forward-dynamics solve, one
//! closed-loop right-hand side, and one simulated stride (1.1 s at a 1 ms
//! RK4 step) with a model-based tracking controller and a spring floor the
//! foot touches for part of the stride. The realtime factor of a stride is
//! `1.1 s / median`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hiprobot_dynamics::dynamics::DynamicTerms;
use hiprobot_dynamics::ground::PenaltyGround;
use hiprobot_dynamics::kinematics::{heel_position, toe_position};
use hiprobot_dynamics::simulate::{
    ClosedLoopSystem, ControlFn, ControlInput, Simulation, SimulationConfig,
};
use hiprobot_dynamics::{HipRobotParams, RobotModel, SlideFriction};
use nalgebra::Vector4;
use ode::OdeSystem;

#[path = "../tests/common/smooth_reference.rs"]
mod smooth_reference;
use smooth_reference::{PERIOD_S, reference};

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300))
}

fn setup() -> (RobotModel, PenaltyGround) {
    let params = HipRobotParams::table_x_example();
    let model = RobotModel::new(params, SlideFriction::smoothed_default())
        .unwrap_or_else(|e| panic!("{e}"));
    // Floor 1 cm above the lowest heel/toe point of the reference: contact
    // during part of the stride.
    let lowest = (0..1100)
        .map(|i| {
            let q = reference(i as f64 * 1e-3).0;
            heel_position(&params, &q).y.min(toe_position(&params, &q).y)
        })
        .fold(f64::INFINITY, f64::min);
    (model, PenaltyGround::stiff_floor(lowest + 0.01))
}

/// Computed-torque tracking with a PD term (one inverse dynamics per call,
/// the cost profile of the Chapter V controller's `Y Theta` evaluation).
fn controller(model: RobotModel) -> impl Fn(&ControlInput<'_>) -> Vector4<f64> + Copy {
    move |i: &ControlInput<'_>| {
        let (q, qd, qdd) = reference(i.t);
        let a = qdd + (qd - i.qd) * 40.0 + (q - i.q) * 400.0;
        model.inverse_dynamics_from_trig(i.trig, i.qd, &a, &-i.external_torque_te())
    }
}

fn bench(c: &mut Criterion) {
    let (model, floor) = setup();
    let (q, qd, _) = reference(0.3);

    let mut g = c.benchmark_group("terms");
    g.bench_function("mass_coriolis_gravity", |b| {
        b.iter(|| {
            DynamicTerms::new(
                black_box(model.theta()),
                model.gravity_z_m_per_s2(),
                black_box(&q),
                black_box(&qd),
            )
        })
    });
    g.bench_function("forward_dynamics", |b| {
        let u = Vector4::new(500.0, 10.0, -5.0, 2.0);
        b.iter(|| model.forward_dynamics(black_box(&q), black_box(&qd), black_box(&u)))
    });
    g.finish();

    let ctl = ControlFn(controller(model));
    let system = ClosedLoopSystem::new(&model, &floor, &ctl);
    let y = system.initial_state(0.3, &q, &qd).unwrap_or_else(|e| panic!("{e}"));
    let mut dy = vec![0.0; y.len()];
    let mut g = c.benchmark_group("rhs");
    g.bench_function("closed_loop_contact_computed_torque", |b| {
        b.iter(|| system.rhs(black_box(0.3), black_box(&y), &mut dy))
    });
    g.finish();

    let mut g = c.benchmark_group("stride");
    let (q0, qd0, _) = reference(0.0);
    for record_every in [1usize, 10] {
        g.bench_with_input(
            BenchmarkId::new("rk4_1ms_1.1s_record_every", record_every),
            &record_every,
            |b, &record_every| {
                let mut sim = Simulation::new(model, floor, ControlFn(controller(model)));
                let cfg = SimulationConfig { step_s: 1e-3, duration_s: PERIOD_S, record_every };
                b.iter(|| sim.run(0.0, black_box(&q0), black_box(&qd0), &cfg))
            },
        );
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench
}
criterion_main!(benches);
