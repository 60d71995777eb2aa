//! Computed-torque tracking: with `u` from the model's own inverse dynamics
//! (no contact), the simulated robot reproduces the reference trajectories
//! to integration accuracy.
//!
//! The reference is a thesis-like stride (period 1.1 s; hip height 0.90 m
//! +- 2 cm twice per stride, hip +-20 deg about vertical, knee 0..63 deg
//! flexion, ankle +-9 deg), smooth so that RK4 keeps its fourth order.
//! The same check on the bundled CSU reference trajectories (through
//! `gait-data`) is `tests/bundled_reference.rs`; this file keeps a closed-form
//! reference so the order of convergence is not limited by spline knots.
//!
//! - Open loop (`u(t) = M(q_d) q_d'' + C(q_d, q_d') q_d' + G(q_d) + R(q_d')`):
//!   the exact solution is `q_d`, so the error is the RK4 global error: it
//!   must shrink by ~16x when the step halves (order 4; accepted 10..22) and
//!   be below 1e-8 rad at 1 ms. A sign error anywhere in M, C, G or R (or an
//!   inconsistency between forward and inverse dynamics) gives O(1) errors.
//! - Closed loop computed torque (`u = M(q)(q_d'' + K_d e' + K_p e) + C q' +
//!   G + R`): the error stays below 1e-8 over five strides.

use hiprobot_dynamics::ground::NoContact;
use hiprobot_dynamics::simulate::{ControlFn, ControlInput, Simulation, SimulationConfig};
use hiprobot_dynamics::{HipRobotParams, RobotModel, SlideFriction};
use nalgebra::Vector4;

#[path = "common/smooth_reference.rs"]
mod smooth_reference;
use smooth_reference::{PERIOD_S, reference};

fn model() -> RobotModel {
    RobotModel::new(HipRobotParams::table_x_example(), SlideFriction::smoothed_default())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Largest |q - q_d| over the run (m or rad).
fn open_loop_error(step_s: f64) -> f64 {
    let m = model();
    let ff = ControlFn(move |i: &ControlInput<'_>| {
        let (q, qd, qdd) = reference(i.t);
        m.inverse_dynamics(&q, &qd, &qdd, &Vector4::zeros())
    });
    let mut sim = Simulation::new(m, NoContact, ff);
    let (q0, qd0, _) = reference(0.0);
    let cfg = SimulationConfig { step_s, duration_s: PERIOD_S, record_every: 1 };
    let rec = sim.run(0.0, &q0, &qd0, &cfg).unwrap_or_else(|e| panic!("{e}"));
    rec.samples
        .iter()
        .map(|s| {
            let (q, _, _) = reference(s.t);
            (Vector4::from(s.q) - q).amax()
        })
        .fold(0.0, f64::max)
}

#[test]
fn open_loop_inverse_dynamics_reproduces_the_reference_with_fourth_order_error() {
    let e2 = open_loop_error(2e-3);
    let e1 = open_loop_error(1e-3);
    let ratio = e2 / e1;
    eprintln!("open-loop max error: {e2:e} (2 ms), {e1:e} (1 ms), ratio {ratio:.2}");
    assert!(e1 < 1e-8, "error at 1 ms: {e1:e}");
    assert!((10.0..22.0).contains(&ratio), "convergence ratio {ratio}");
}

#[test]
fn computed_torque_tracks_the_reference_to_integration_accuracy() {
    let m = model();
    let (kp, kd) = (400.0, 40.0);
    let ct = ControlFn(move |i: &ControlInput<'_>| {
        let (q, qd, qdd) = reference(i.t);
        let e = q - i.q;
        let ed = qd - i.qd;
        let a = qdd + ed * kd + e * kp;
        m.inverse_dynamics(i.q, i.qd, &a, &Vector4::zeros())
    });
    let mut sim = Simulation::new(m, NoContact, ct);
    let (q0, qd0, _) = reference(0.0);
    let cfg = SimulationConfig { step_s: 1e-3, duration_s: 5.0 * PERIOD_S, record_every: 1 };
    let rec = sim.run(0.0, &q0, &qd0, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let worst = rec
        .samples
        .iter()
        .map(|s| (Vector4::from(s.q) - reference(s.t).0).amax())
        .fold(0.0, f64::max);
    eprintln!("computed-torque max error over 5 strides: {worst:e}");
    assert!(worst < 1e-8, "tracking error {worst:e}");
    // The slide carries the leg: mean u1 is about the weight (within the
    // +-83 N friction and the inertial terms).
    let mean_u1 = rec.samples.iter().map(|s| s.u[0]).sum::<f64>() / rec.samples.len() as f64;
    assert!((mean_u1 - 52.5475 * 9.81).abs() < 60.0, "mean u1 {mean_u1} N");
}
