//! The integrators against problems with closed-form solutions.
//!
//! - Exponential decay `y' = -y`: RK4's global error must fall as `h^4`
//!   (a first-order method would show a ratio of 2 per halving, not 16), and
//!   DOPRI5 must meet its tolerance.
//! - Harmonic oscillator `x'' = -w^2 x`: the energy `(v^2 + w^2 x^2)/2` is
//!   conserved; RK4 with a fine step must keep its drift tiny.
//! - Events: a falling ball hits the ground at `sqrt(2 h / g)` exactly (the
//!   solution is a quadratic, which the dense output reproduces), and
//!   `exp(-t)` crosses 1/2 at `ln 2`.

use std::ops::ControlFlow;

use approx::assert_relative_eq;
use ode::{
    Direction, Dopri5Options, Event, OdeError, OdeSystem, Rk4, StopReason, from_fn, integrate_rk4,
    solve_dopri5,
};

fn decay() -> impl OdeSystem {
    from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0])
}

fn oscillator(omega: f64) -> impl OdeSystem {
    from_fn(2, move |_t, y: &[f64], dy: &mut [f64]| {
        dy[0] = y[1];
        dy[1] = -omega * omega * y[0];
    })
}

fn rk4_decay_error(step_s: f64) -> f64 {
    let run = integrate_rk4(&decay(), 0.0, &[1.0], 2.0, step_s, |_, _| ControlFlow::Continue(()))
        .expect("decay integrates");
    (run.y_final[0] - (-2.0f64).exp()).abs()
}

#[test]
fn rk4_converges_with_order_four() {
    let steps = [0.2, 0.1, 0.05, 0.025];
    let errors: Vec<f64> = steps.iter().map(|&h| rk4_decay_error(h)).collect();
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        eprintln!("RK4 observed order {order:.3} (errors {:.3e} -> {:.3e})", pair[0], pair[1]);
        assert!((3.8..4.2).contains(&order), "observed order {order} from errors {errors:?}");
    }
}

#[test]
fn rk4_lands_on_the_end_time_and_counts_steps() {
    let mut times = Vec::new();
    let run = integrate_rk4(&decay(), 0.0, &[1.0], 1.0, 0.3, |t, _| {
        times.push(t);
        ControlFlow::Continue(())
    })
    .expect("integrates");
    assert_eq!(run.steps, 4);
    assert_relative_eq!(run.step_s, 0.25);
    assert_eq!(times.len(), 5);
    assert_relative_eq!(*times.last().expect("samples"), 1.0);
    // An interval that is a whole number of steps keeps that number.
    let run = integrate_rk4(&decay(), 0.0, &[1.0], 1.0, 0.1, |_, _| ControlFlow::Continue(()))
        .expect("integrates");
    assert_eq!(run.steps, 10);
}

#[test]
fn rk4_observer_can_stop_the_run() {
    let run = integrate_rk4(&decay(), 0.0, &[1.0], 1.0, 0.01, |t, _| {
        if t >= 0.5 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    })
    .expect("integrates");
    assert!(run.stopped_by_observer);
    assert!((run.t_final - 0.5).abs() < 0.011);
}

#[test]
fn rk4_conserves_oscillator_energy() {
    let omega = 2.0 * std::f64::consts::PI;
    let energy = |y: &[f64]| 0.5 * (y[1] * y[1] + omega * omega * y[0] * y[0]);
    let y0 = [1.0, 0.0];
    let e0 = energy(&y0);
    let mut worst = 0.0f64;
    integrate_rk4(&oscillator(omega), 0.0, &y0, 10.0, 1e-3, |_, y| {
        worst = worst.max((energy(y) - e0).abs() / e0);
        ControlFlow::Continue(())
    })
    .expect("integrates");
    // RK4's energy error per period is O((w h)^5): about 1e-11 here.
    assert!(worst < 1e-9, "relative energy drift {worst}");
}

#[test]
fn dopri5_meets_its_tolerance_on_decay_and_oscillator() {
    for &tol in &[1e-6, 1e-9, 1e-12] {
        let sol =
            solve_dopri5(&decay(), 0.0, &[1.0], 5.0, Dopri5Options::with_tolerances(tol, tol), &[])
                .expect("decay integrates");
        let worst =
            sol.t.iter().zip(&sol.y).map(|(t, y)| (y[0] - (-t).exp()).abs()).fold(0.0f64, f64::max);
        assert!(worst < 20.0 * tol, "tol {tol}: error {worst}");
    }
    let omega = 3.0;
    let sol = solve_dopri5(
        &oscillator(omega),
        0.0,
        &[1.0, 0.0],
        10.0,
        Dopri5Options::with_tolerances(1e-11, 1e-11),
        &[],
    )
    .expect("oscillator integrates");
    let last = sol.y.last().expect("samples");
    assert_relative_eq!(last[0], (omega * 10.0).cos(), epsilon = 1e-8);
}

#[test]
fn dopri5_step_count_scales_like_a_fifth_order_method() {
    // Steps ~ tol^(-1/5): a factor 1e5 in tolerance costs about 10x the steps.
    let steps = |tol: f64| {
        solve_dopri5(
            &oscillator(1.0),
            0.0,
            &[1.0, 0.0],
            20.0,
            Dopri5Options::with_tolerances(tol, tol),
            &[],
        )
        .expect("integrates")
        .accepted_steps as f64
    };
    let ratio = steps(1e-12) / steps(1e-7);
    eprintln!("DOPRI5 steps at tol 1e-12 / 1e-7: {ratio:.2} (fifth order predicts 10^(5/5) = 10)");
    assert!((6.0..16.0).contains(&ratio), "step ratio {ratio}");
}

#[test]
fn dense_output_is_fourth_order_accurate_between_steps() {
    let sol = solve_dopri5(
        &oscillator(1.0),
        0.0,
        &[1.0, 0.0],
        6.0,
        Dopri5Options::with_tolerances(1e-10, 1e-10),
        &[],
    )
    .expect("integrates");
    for k in 0..600 {
        let t = 0.01 * f64::from(k);
        let y = sol.interpolate(t).expect("inside the interval");
        assert!((y[0] - t.cos()).abs() < 1e-8, "t = {t}: {} vs {}", y[0], t.cos());
    }
    assert!(sol.interpolate(6.5).is_none());
}

#[test]
fn terminal_event_locates_ground_contact_exactly() {
    let g = 9.81;
    let ball = from_fn(2, move |_t, y: &[f64], dy: &mut [f64]| {
        dy[0] = y[1];
        dy[1] = -g;
    });
    let ground = Event::new(|_t, y: &[f64]| y[0], Direction::Falling, true);
    let sol = solve_dopri5(
        &ball,
        0.0,
        &[2.0, 0.0],
        10.0,
        Dopri5Options::with_tolerances(1e-8, 1e-10),
        &[ground],
    )
    .expect("integrates");
    assert_eq!(sol.stop, StopReason::Event(0));
    let t_exact = (2.0 * 2.0 / g).sqrt();
    assert_relative_eq!(sol.events[0].t, t_exact, epsilon = 1e-12);
    assert_relative_eq!(*sol.t.last().expect("samples"), t_exact, epsilon = 1e-12);
    assert!(sol.y.last().expect("samples")[0].abs() < 1e-10);
}

#[test]
fn non_terminal_events_are_all_recorded_in_order() {
    // cos(t) crosses zero at pi/2 + k pi; rising ones at 3pi/2, 7pi/2, ...
    let osc = oscillator(1.0);
    let zero = Event::new(|_t, y: &[f64]| y[0], Direction::Either, false);
    let rising = Event::new(|_t, y: &[f64]| y[0], Direction::Rising, false);
    let half_decay = Event::new(|t, _y: &[f64]| (-t).exp() - 0.5, Direction::Falling, false);
    let sol = solve_dopri5(
        &osc,
        0.0,
        &[1.0, 0.0],
        12.0,
        Dopri5Options::with_tolerances(1e-11, 1e-12),
        &[zero, rising, half_decay],
    )
    .expect("integrates");
    let zeros: Vec<f64> = sol.events.iter().filter(|e| e.index == 0).map(|e| e.t).collect();
    let expected: Vec<f64> =
        (0..4).map(|k| std::f64::consts::FRAC_PI_2 + f64::from(k) * std::f64::consts::PI).collect();
    assert_eq!(zeros.len(), expected.len());
    for (z, e) in zeros.iter().zip(&expected) {
        assert_relative_eq!(*z, *e, epsilon = 1e-8);
    }
    let rises: Vec<f64> = sol.events.iter().filter(|e| e.index == 1).map(|e| e.t).collect();
    assert_eq!(rises.len(), 2);
    assert_relative_eq!(rises[0], 1.5 * std::f64::consts::PI, epsilon = 1e-8);
    let half: Vec<f64> = sol.events.iter().filter(|e| e.index == 2).map(|e| e.t).collect();
    assert_eq!(half.len(), 1);
    assert_relative_eq!(half[0], std::f64::consts::LN_2, epsilon = 1e-12);
    assert!(sol.events.windows(2).all(|w| w[0].t <= w[1].t));
}

#[test]
fn divergence_and_bad_input_are_typed_errors() {
    // y' = y^2 blows up at t = 1 from y(0) = 1.
    let blow_up = from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = y[0] * y[0]);
    let res = integrate_rk4(&blow_up, 0.0, &[1.0], 2.0, 0.1, |_, _| ControlFlow::Continue(()));
    assert!(matches!(res, Err(OdeError::NonFiniteState { index: 0, .. })), "{res:?}");
    let res =
        solve_dopri5(&blow_up, 0.0, &[1.0], 2.0, Dopri5Options::with_tolerances(1e-8, 1e-8), &[]);
    assert!(
        matches!(
            res,
            Err(OdeError::StepSizeTooSmall { .. }
                | OdeError::NonFiniteState { .. }
                | OdeError::TooManySteps { .. })
        ),
        "{res:?}"
    );
    let res = integrate_rk4(&decay(), 0.0, &[1.0, 2.0], 1.0, 0.1, |_, _| ControlFlow::Continue(()));
    assert!(matches!(res, Err(OdeError::DimensionMismatch { expected: 1, found: 2 })));
    let res = integrate_rk4(&decay(), 1.0, &[1.0], 0.0, 0.1, |_, _| ControlFlow::Continue(()));
    assert!(matches!(res, Err(OdeError::InvalidInterval { .. })));
    let res = Rk4::new(1).step(&decay(), 0.0, &mut [1.0], f64::NAN);
    assert!(matches!(res, Err(OdeError::InvalidStepSize { .. })));
    let res =
        solve_dopri5(&decay(), 0.0, &[1.0], 1.0, Dopri5Options::with_tolerances(-1.0, 1e-8), &[]);
    assert!(matches!(res, Err(OdeError::InvalidOption { parameter: "rtol", .. })));
}

/// Two end times that mean the same instant but were computed differently
/// (a dwell end `t_switch + 0.04` and a record time `t0 + k dt` a few units
/// in the last place apart): stepping to the first then to the second is one
/// arrival, never a step too small to represent, for both adaptive methods.
#[test]
fn end_times_equal_to_rounding_are_reached_without_a_step() {
    use ode::{AdaptiveRosenbrock, Dopri5, RosenbrockMethod, RosenbrockOptions};
    let sys = decay();
    for t0 in [0.03_f64, 7.97, 8.011, 11.71, 18.01] {
        for ulps in 1..=4 {
            let early: f64 = t0 + 0.04;
            let late = f64::from_bits(early.to_bits() + ulps);
            let ros_options = RosenbrockOptions::with_tolerances(1e-8, 1e-10);
            let mut ros =
                AdaptiveRosenbrock::new(&sys, t0, &[1.0], RosenbrockMethod::Ros34pw2, ros_options)
                    .unwrap();
            let dopri_options = Dopri5Options::with_tolerances(1e-8, 1e-10);
            let mut dopri = Dopri5::new(&sys, t0, &[1.0], dopri_options).unwrap();
            while ros.t() < early {
                ros.step(&sys, early).unwrap();
            }
            while dopri.t() < early {
                dopri.step(&sys, early).unwrap();
            }
            let (steps_ros, steps_dopri) = (ros.accepted_steps(), dopri.accepted_steps());
            assert_eq!(
                ros.step(&sys, late).unwrap().to_bits(),
                late.to_bits(),
                "t0 = {t0}, {ulps} ulps"
            );
            assert_eq!(
                dopri.step(&sys, late).unwrap().to_bits(),
                late.to_bits(),
                "t0 = {t0}, {ulps} ulps"
            );
            assert_eq!(ros.accepted_steps(), steps_ros);
            assert_eq!(dopri.accepted_steps(), steps_dopri);
            assert_relative_eq!(ros.y()[0], (-0.04f64).exp(), max_relative = 1e-7);
            assert_relative_eq!(dopri.y()[0], (-0.04f64).exp(), max_relative = 1e-7);
        }
    }
}
