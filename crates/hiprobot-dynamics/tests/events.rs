//! The closed-loop system works with the shared adaptive integrator
//! (`ode::solve_dopri5`) and its event location: heel touchdown is located
//! at the analytic free-fall time.
//!
//! Physics: friction and damping off, the joints held by PD springs exactly
//! at their initial angles, released at rest. Uniform gravity on a chain that
//! is free in z gives `q'' = (g_z, 0, 0, 0)` (no joint acceleration, so the
//! PD torques stay zero), so every point of the leg falls freely: the heel
//! reaches a floor `d` below it at `t = sqrt(2 d / 9.81)`. A wrong gravity
//! sign never touches down; a wrong coupling in M rotates the leg and shifts
//! the time by milliseconds, far above the 1e-7 s tolerance.

use std::f64::consts::FRAC_PI_2;

use hiprobot_dynamics::ground::PenaltyGround;
use hiprobot_dynamics::kinematics::heel_position;
use hiprobot_dynamics::simulate::{ClosedLoopSystem, ControlFn, ControlInput};
use hiprobot_dynamics::{HipRobotParams, RobotModel, SlideFriction};
use nalgebra::Vector4;
use ode::{Direction, Dopri5Options, Event, StopReason, solve_dopri5};

#[test]
fn heel_touchdown_is_located_at_the_free_fall_time() {
    let params = HipRobotParams::table_x_example().conservative(true);
    let model = RobotModel::new(params, SlideFriction::smoothed_default())
        .unwrap_or_else(|e| panic!("{e}"));
    let hold = Vector4::new(0.0, -FRAC_PI_2 + 0.2, -0.4, FRAC_PI_2 + 0.3);
    let pd = ControlFn(move |i: &ControlInput<'_>| {
        let mut u = Vector4::zeros();
        for k in 1..4 {
            u[k] = -1500.0 * (i.q[k] - hold[k]) - 30.0 * i.qd[k];
        }
        u
    });
    let q0 = Vector4::new(1.0, hold[1], hold[2], hold[3]);
    let gap = 0.03;
    let floor_z = heel_position(&params, &q0).y - gap;
    let floor = PenaltyGround::stiff_floor(floor_z);
    let system = ClosedLoopSystem::new(&model, &floor, &pd);
    let y0 = system.initial_state(0.0, &q0, &Vector4::zeros()).unwrap_or_else(|e| panic!("{e}"));
    let touchdown = Event::new(
        |_, y: &[f64]| heel_position(&params, &Vector4::new(y[0], y[1], y[2], y[3])).y - floor_z,
        Direction::Falling,
        true,
    );
    let options =
        Dopri5Options { max_step_s: 0.01, ..Dopri5Options::with_tolerances(1e-10, 1e-12) };
    let sol = solve_dopri5(&system, 0.0, &y0, 1.0, options, &[touchdown])
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(sol.stop, StopReason::Event { .. }), "{:?}", sol.stop);
    let hit = sol.events.first().unwrap_or_else(|| panic!("no touchdown"));
    let expected = (2.0 * gap / 9.81).sqrt();
    assert!((hit.t - expected).abs() < 1e-7, "touchdown at {} s, expected {expected} s", hit.t);
    // The joints did not move.
    for k in 1..4 {
        assert!((hit.y[k] - q0[k]).abs() < 1e-9);
    }
}
