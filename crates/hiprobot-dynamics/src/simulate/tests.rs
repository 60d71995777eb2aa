//! Tests of `simulate`.
use super::*;
use crate::ground::NoContact;
use crate::{HipRobotParams, SlideFriction};

fn model() -> RobotModel {
    match RobotModel::new(HipRobotParams::table_x_example(), SlideFriction::smoothed_default()) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn energy_accumulators_do_not_feed_back() {
    // Perturbing an accumulator leaves f unchanged; perturbing q or q'
    // does not (the foot is on a floor, so even q1 matters).
    let m = model();
    let ctl = ControlFn(|i: &ControlInput<'_>| -i.qd * 3.0);
    let q0 = Vector4::new(1.0, -1.2, -0.4, 1.7);
    let floor = crate::ground::PenaltyGround::stiff_floor(
        crate::kinematics::toe_position(m.params(), &q0).y + 0.01,
    );
    let sys = ClosedLoopSystem::new(&m, &floor, &ctl);
    let l = sys.layout();
    let y = sys.initial_state(0.0, &q0, &Vector4::new(0.01, 0.1, -0.2, 0.05));
    let y = y.unwrap_or_else(|e| panic!("{e}"));
    let mut f0 = vec![0.0; l.dim()];
    ode::OdeSystem::rhs(&sys, 0.0, &y, &mut f0);
    for i in 0..l.dim() {
        let mut yp = y.clone();
        yp[i] += 1e-3;
        let mut f1 = vec![0.0; l.dim()];
        ode::OdeSystem::rhs(&sys, 0.0, &yp, &mut f1);
        let changed = f0.iter().zip(&f1).any(|(a, b)| (a - b).abs() > 0.0);
        assert_eq!(changed, l.feeds_back(i), "state {i}");
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let mut sim = Simulation::new(model(), NoContact, ZeroTorque);
    let q0 = Vector4::new(1.0, -1.5, 0.0, 1.5);
    let bad = SimulationConfig { step_s: 0.0, ..SimulationConfig::stride(0.1) };
    assert!(matches!(
        sim.run(0.0, &q0, &Vector4::zeros(), &bad),
        Err(DynamicsError::InvalidParameter { parameter: "step_s", .. })
    ));
    let q_nan = Vector4::new(1.0, f64::NAN, 0.0, 1.5);
    assert!(matches!(
        sim.run(0.0, &q_nan, &Vector4::zeros(), &SimulationConfig::stride(0.1)),
        Err(DynamicsError::NonFiniteInput { what: "q0", index: 1, .. })
    ));
}

#[test]
fn a_nan_controller_is_reported_as_divergence() {
    let nan = ControlFn(|_: &ControlInput<'_>| Vector4::repeat(f64::NAN));
    let mut sim = Simulation::new(model(), NoContact, nan);
    let q0 = Vector4::new(1.0, -1.5, 0.0, 1.5);
    let res = sim.run(0.0, &q0, &Vector4::zeros(), &SimulationConfig::stride(0.1));
    assert!(matches!(res, Err(DynamicsError::Integration(ode::OdeError::NonFiniteState { .. }))));
}

#[test]
fn controller_can_stop_the_run() {
    struct StopAt(f64);
    impl ControlLaw for StopAt {
        fn torque(&self, _: &ControlInput<'_>, _: &[f64], _: &mut [f64]) -> Vector4<f64> {
            Vector4::zeros()
        }
        fn after_step(&mut self, input: &ControlInput<'_>, _: &[f64]) -> ControlFlow<()> {
            if input.t >= self.0 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
        }
    }
    let mut sim = Simulation::new(model(), NoContact, StopAt(0.05));
    let q0 = Vector4::new(1.0, -1.5, 0.0, 1.5);
    let rec = sim.run(0.0, &q0, &Vector4::zeros(), &SimulationConfig::stride(0.2));
    let rec = rec.unwrap_or_else(|e| panic!("{e}"));
    assert!(rec.stopped_by_controller);
    assert_eq!(rec.steps, 50);
    assert_eq!(rec.samples.len(), 51);
}
