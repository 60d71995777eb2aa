//! Prothero–Robinson problem `y' = λ (y - cos t) - sin t`, exact
//! solution `y = cos t` for `y(0) = 1`, with `λ = -1e6`: explicit methods
//! need `h < 3e-6`; ROS2 must be stable and accurate at `h = 1e-2`, and
//! second order on a mildly stiff linear system.
use super::*;

pub(super) fn prothero_robinson(lambda: f64) -> impl OdeSystem {
    crate::from_fn(1, move |t, y: &[f64], dy: &mut [f64]| {
        dy[0] = lambda * (y[0] - t.cos()) - t.sin()
    })
}

fn integrate(lambda: f64, h: f64, t_end: f64, refresh: usize) -> f64 {
    let sys = prothero_robinson(lambda);
    let mut st = Ros2::new(1, refresh);
    let mut y = [1.0];
    let n = (t_end / h).round() as usize;
    for k in 0..n {
        st.step(&sys, k as f64 * h, &mut y, h).unwrap();
    }
    (y[0] - t_end.cos()).abs()
}

#[test]
fn stable_and_accurate_on_a_very_stiff_problem() {
    // With the f_t term the error is ~1.5e-5 at h = 1e-2 (2nd order);
    // without it, 6.4e-3 (1st order).
    let err = integrate(-1e6, 1e-2, 2.0, 1);
    assert!(err < 5e-5, "error {err}");
    let ratio = integrate(-1e6, 2e-2, 2.0, 1) / err;
    assert!((3.5..4.5).contains(&ratio), "ratio {ratio}");
}

#[test]
fn stale_jacobian_keeps_second_order() {
    // J evaluated once every 50 (100) steps, f_t every step: still
    // second order (W-method) and as accurate as with a fresh J.
    let e1 = integrate(-1e6, 1e-2, 2.0, 50);
    let e2 = integrate(-1e6, 5e-3, 2.0, 100);
    assert!(e1 < 5e-5, "error {e1}");
    let ratio = e1 / e2;
    assert!((3.5..4.5).contains(&ratio), "ratio {ratio} ({e1}, {e2})");
}

#[test]
fn second_order_convergence() {
    // Two-state rotation y' = A y, A = [[0, 1], [-1, 0]] (non-stiff, so
    // the error is the method's truncation error): halving h must divide
    // the error by about 4 (we accept 3.5-4.5).
    let run = |h: f64, refresh: usize| {
        let sys = crate::from_fn(2, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        });
        let mut st = Ros2::new(2, refresh);
        let mut y = [1.0, 0.0];
        let n = (1.0 / h).round() as usize;
        for k in 0..n {
            st.step(&sys, k as f64 * h, &mut y, h).unwrap();
        }
        ((y[0] - 1f64.cos()).powi(2) + (y[1] + 1f64.sin()).powi(2)).sqrt()
    };
    for refresh in [1, 1000] {
        let (e1, e2) = (run(0.02, refresh), run(0.01, refresh));
        let ratio = e1 / e2;
        assert!((3.5..4.5).contains(&ratio), "refresh {refresh}: ratio {ratio} ({e1}, {e2})");
    }
}

#[test]
fn rejects_a_bad_step() {
    let sys = crate::from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
    let mut st = Ros2::new(1, 1);
    let mut y = [1.0];
    assert!(matches!(st.step(&sys, 0.0, &mut y, -1.0), Err(OdeError::InvalidStepSize { .. })));
}

/// Adaptive run of `method` to `t_end`; (max error vs exact, accepted
/// steps, rejected steps).
pub(super) fn adaptive_run(
    method: RosenbrockMethod,
    sys: &impl OdeSystem,
    y0: &[f64],
    t_end: f64,
    opts: RosenbrockOptions,
    exact: impl Fn(f64) -> Vec<f64>,
) -> (f64, usize, usize) {
    let mut ros = AdaptiveRosenbrock::new(sys, 0.0, y0, method, opts).unwrap();
    while ros.t() < t_end {
        ros.step(sys, t_end).unwrap();
    }
    assert_eq!(ros.t().to_bits(), t_end.to_bits(), "lands exactly on t_end");
    let e = exact(t_end);
    let err = ros.y().iter().zip(&e).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    (err, ros.accepted_steps(), ros.rejected_steps())
}

#[test]
fn adaptive_error_follows_the_tolerance() {
    // Non-stiff rotation: the global error must shrink with the
    // tolerance, and the step count grow like tol^(-1/2) (first-order
    // estimate of a second-order method: 10x tighter -> ~3.2x steps).
    let sys = crate::from_fn(2, |_t, y: &[f64], dy: &mut [f64]| {
        dy[0] = y[1];
        dy[1] = -y[0];
    });
    let exact = |t: f64| vec![t.cos(), -t.sin()];
    let mut last = (f64::INFINITY, 0usize);
    for tol in [1e-4, 1e-5, 1e-6, 1e-7] {
        let (err, steps, _) = adaptive_run(
            RosenbrockMethod::Ros2,
            &sys,
            &[1.0, 0.0],
            5.0,
            RosenbrockOptions::with_tolerances(tol, tol),
            exact,
        );
        assert!(err < 200.0 * tol, "tol {tol}: error {err}");
        assert!(err < last.0, "tol {tol}: error {err} not below {}", last.0);
        if last.1 > 0 {
            let ratio = steps as f64 / last.1 as f64;
            assert!((2.2..4.5).contains(&ratio), "tol {tol}: step ratio {ratio}");
        }
        last = (err, steps);
    }
}

#[test]
fn adaptive_takes_large_steps_on_a_stiff_problem() {
    // λ = -1e6: an explicit method needs ~1e6 steps over 2 s; ROS2 with
    // error control needs about a thousand (1174 when written; the
    // smooth solution's own accuracy sets them) and is accurate.
    let sys = prothero_robinson(-1e6);
    let exact = |t: f64| vec![t.cos()];
    let (err, steps, rejected) = adaptive_run(
        RosenbrockMethod::Ros2,
        &sys,
        &[1.0],
        2.0,
        RosenbrockOptions::with_tolerances(1e-6, 1e-8),
        exact,
    );
    assert!(err < 1e-5, "error {err}");
    assert!(steps < 3_000, "{steps} steps, {rejected} rejected");
}

#[test]
fn per_component_tolerance_controls_an_accumulator() {
    // y0' = -y0 (decay), y1' = y0² (an "energy" accumulator, exact
    // (1 - e^{-2t}) / 2). A loose atol on y0 with a tight one on y1 must
    // give y1 to its own tolerance.
    let sys = crate::from_fn(2, |_t, y: &[f64], dy: &mut [f64]| {
        dy[0] = -y[0];
        dy[1] = y[0] * y[0];
    });
    let exact = |t: f64| vec![(-t).exp(), 0.5 * (1.0 - (-2.0 * t).exp())];
    let loose = RosenbrockOptions {
        atol: vec![1e-3, 1e-3],
        ..RosenbrockOptions::with_tolerances(1e-12, 1.0)
    };
    let tight = RosenbrockOptions { atol: vec![1e-3, 1e-8], ..loose.clone() };
    let run = |o: RosenbrockOptions| {
        let mut ros =
            AdaptiveRosenbrock::new(&sys, 0.0, &[1.0, 0.0], RosenbrockMethod::Ros2, o).unwrap();
        while ros.t() < 3.0 {
            ros.step(&sys, 3.0).unwrap();
        }
        (ros.y()[1] - exact(3.0)[1]).abs()
    };
    let (e_loose, e_tight) = (run(loose), run(tight));
    assert!(e_tight < 1e-6, "tight accumulator error {e_tight}");
    assert!(e_loose > 10.0 * e_tight, "loose {e_loose} vs tight {e_tight}");
}

#[test]
fn jacobian_reuse_does_not_change_accuracy_much() {
    let sys = prothero_robinson(-1e4);
    let exact = |t: f64| vec![t.cos()];
    let every = |k| RosenbrockOptions {
        jacobian_every: k,
        ..RosenbrockOptions::with_tolerances(1e-7, 1e-9)
    };
    let (e1, s1, _) = adaptive_run(RosenbrockMethod::Ros2, &sys, &[1.0], 2.0, every(1), exact);
    let (e20, s20, _) = adaptive_run(RosenbrockMethod::Ros2, &sys, &[1.0], 2.0, every(20), exact);
    assert!(e1 < 1e-5 && e20 < 1e-5, "errors {e1}, {e20}");
    assert!(s20 < 2 * s1, "steps {s1} vs {s20}");
}

#[test]
fn skipped_zero_columns_give_the_same_result_with_fewer_calls() {
    // y2 accumulates y0² and feeds nothing back: skipping its column
    // (and solving its row by substitution) must give the same result to
    // rounding, and save one call per Jacobian.
    let sys = crate::from_fn(3, |_t, y: &[f64], dy: &mut [f64]| {
        dy[0] = y[1];
        dy[1] = -1e4 * y[0] - 50.0 * y[1];
        dy[2] = y[0] * y[0];
    });
    let run = |mask: Option<&[bool]>| {
        let mut st = Ros2::new(3, 1);
        if let Some(m) = mask {
            st = st.with_jacobian_columns(m).unwrap();
        }
        let mut y = [1.0, 0.0, 0.0];
        for k in 0..100 {
            st.step(&sys, k as f64 * 1e-3, &mut y, 1e-3).unwrap();
        }
        (y, st.rhs_calls())
    };
    let (full, full_calls) = run(None);
    let (skip, skip_calls) = run(Some(&[true, true, false]));
    for (a, b) in full.iter().zip(&skip) {
        assert!((a - b).abs() <= 1e-13 * a.abs().max(1e-3), "{full:?} vs {skip:?}");
    }
    assert_eq!(full_calls - skip_calls, 100);
    assert!(matches!(
        Ros2::new(3, 1).with_jacobian_columns(&[true]),
        Err(OdeError::DimensionMismatch { .. })
    ));
}

#[test]
fn step_budget_and_bad_options_are_typed_errors() {
    let sys = prothero_robinson(-1.0);
    let o = RosenbrockOptions { max_steps: 3, ..RosenbrockOptions::with_tolerances(1e-10, 1e-12) };
    let mut ros = AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], RosenbrockMethod::Ros2, o).unwrap();
    let mut result = Ok(0.0);
    for _ in 0..10 {
        result = ros.step(&sys, 10.0);
        if result.is_err() {
            break;
        }
    }
    assert!(matches!(result, Err(OdeError::TooManySteps { max_steps: 3, .. })), "{result:?}");
    let bad = RosenbrockOptions {
        atol: vec![1e-6, 1e-6],
        ..RosenbrockOptions::with_tolerances(1e-6, 1e-6)
    };
    assert!(matches!(
        AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], RosenbrockMethod::Ros2, bad),
        Err(OdeError::InvalidOption { parameter: "atol", .. })
    ));
    let bad =
        RosenbrockOptions { rtol: f64::NAN, ..RosenbrockOptions::with_tolerances(1e-6, 1e-6) };
    assert!(matches!(
        AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], RosenbrockMethod::Ros2, bad),
        Err(OdeError::InvalidOption { parameter: "rtol", .. })
    ));
}

#[test]
fn an_undone_step_is_redone_with_a_smaller_max_step() {
    // y' = -y: undo restores (t, y) exactly, once; redoing the interval
    // with max step 1e-3 lands on the same end with the exact solution.
    let sys = crate::from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
    for method in [RosenbrockMethod::Ros2, RosenbrockMethod::Ros34pw2] {
        let o = RosenbrockOptions::with_tolerances(1e-5, 1e-7);
        let mut ros = AdaptiveRosenbrock::new(&sys, 0.0, &[1.0], method, o).unwrap();
        assert!(!ros.undo_last_step(), "nothing to undo before the first step");
        for _ in 0..12 {
            ros.step(&sys, 1.0).unwrap();
        }
        let (t1, y1) = (ros.t(), ros.y()[0]);
        ros.step(&sys, 1.0).unwrap();
        let t2 = ros.t();
        assert!(t2 - t1 > 1e-3, "{method:?}: step {} too short for the test", t2 - t1);
        assert!(ros.undo_last_step());
        assert!(!ros.undo_last_step(), "only one step can be undone");
        assert_eq!((ros.t().to_bits(), ros.y()[0].to_bits()), (t1.to_bits(), y1.to_bits()));
        ros.set_max_step_s(1e-3).unwrap();
        let before = ros.accepted_steps();
        while ros.t() < t2 {
            ros.step(&sys, t2).unwrap();
            assert!(ros.last_step_s() <= 1e-3 * (1.0 + 1e-12));
        }
        assert!(ros.accepted_steps() - before >= ((t2 - t1) / 1e-3) as usize);
        assert!((ros.y()[0] - (-t2).exp()).abs() < 1e-4, "{method:?}");
        assert!(matches!(
            ros.set_max_step_s(0.0),
            Err(OdeError::InvalidOption { parameter: "max_step_s", .. })
        ));
        assert_eq!(ros.max_step_s().to_bits(), 1e-3f64.to_bits());
    }
}

#[test]
fn a_right_hand_side_that_turns_nan_is_reported_not_hidden() {
    // y' = -sqrt(y), y(0) = 1: y = (1 - t/2)² reaches 0 at t = 2, after
    // which every step lands on y < 0 and sqrt gives NaN. The run must
    // end in a typed error near t = 2 with a finite state, never reach
    // t = 3, with either method.
    let sys = crate::from_fn(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0].sqrt());
    for method in [RosenbrockMethod::Ros2, RosenbrockMethod::Ros34pw2] {
        let mut ros = AdaptiveRosenbrock::new(
            &sys,
            0.0,
            &[1.0],
            method,
            RosenbrockOptions::with_tolerances(1e-6, 1e-8),
        )
        .unwrap();
        let mut result = Ok(0.0);
        while result.is_ok() && ros.t() < 3.0 {
            result = ros.step(&sys, 3.0);
        }
        assert!(
            matches!(
                result,
                Err(OdeError::NonFiniteState { .. } | OdeError::StepSizeTooSmall { .. })
            ),
            "{method:?}: {result:?} at t = {}",
            ros.t()
        );
        assert!((1.9..2.01).contains(&ros.t()), "{method:?} stopped at t = {}", ros.t());
        assert!(ros.y().iter().all(|v| v.is_finite()));
    }
}
