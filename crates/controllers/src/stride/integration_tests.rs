//! Error-controlled vs fixed-step integration of a stride with ground
//! contact (demonstration setup, contact threshold at 0.16 m so the foot
//! strikes during the cycle).
use super::*;

use crate::error::ControlError;
use crate::hip::Integration;
use crate::hip::Tolerances;
use crate::physics::LoopPhysics;
use crate::switched::SwitchedGains;
use crate::switched::{TABLE_XIV_CANDIDATES, TABLE_XV_HIP};

/// The integrator tests run the as-built loop (all-joint feedforward, `z`
/// carried unchanged): they need its hard impacts.
fn run(integration: Integration) -> StrideRun {
    let mut setup = demo_setup(Some(0.16)).unwrap();
    setup.integration = integration;
    setup.physics = LoopPhysics::as_built();
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
    setup.simulate(&gains).unwrap()
}

#[test]
fn error_control_matches_a_very_fine_fixed_step_at_a_fraction_of_the_steps() {
    // Reference: fixed ROS2 at 1/64 ms (64 000 steps; 1/16 ms differs by
    // 0.011 J, so this one is within ~1e-3 J); ΔE3 there is about
    // -75.6 J. Adaptive at 10x the ROS2 tolerances lands closer to it than
    // fixed 0.25 ms steps, in fewer steps.
    let fine = run(Integration::Fixed { substeps: 640, jacobian_every: 1 });
    let coarse_fixed = run(Integration::Fixed { substeps: 40, jacobian_every: 1 });
    let loose = run(Integration::Adaptive(Tolerances::ros2().scaled(10.0)));
    let default = run(Integration::Adaptive(Tolerances::ros2()));
    let tight = run(Integration::Adaptive(Tolerances::ros2().scaled(0.1)));
    for r in [&fine, &coarse_fixed, &loose, &default, &tight] {
        assert!(r.failure.is_none(), "{:?}", r.failure);
    }
    // The foot does strike: kilonewtons of GRF, tens of joules at the knee.
    assert!(fine.grf_vertical_n.iter().copied().fold(0.0, f64::max) > 1000.0);
    assert!(fine.cost.delta_e3_j.abs() > 10.0);
    let f = fine.cost;
    // Every tolerance level stays close to the fine fixed step (the FSM
    // is updated at step ends, so switch instants, and with them ΔE3,
    // carry an error of the order of the step near a switch).
    for (name, r) in [("loose", &loose), ("default", &default), ("tight", &tight)] {
        let c = r.cost;
        assert!((c.delta_e3_j - f.delta_e3_j).abs() < 0.05, "{name}: {c:?} vs {f:?}");
        assert!((c.q3_rms_rad - f.q3_rms_rad).abs() < 1e-5, "{name}: {c:?} vs {f:?}");
        assert!((c.q4_rms_rad - f.q4_rms_rad).abs() < 1e-5, "{name}: {c:?} vs {f:?}");
        assert!((c.cost - f.cost).abs() < 2e-3, "{name}: {c:?} vs {f:?}");
    }
    // Even the loose adaptive run beats the 0.25 ms fixed step in
    // accuracy with fewer steps; tighter tolerances take more steps.
    assert!(
        (loose.cost.delta_e3_j - f.delta_e3_j).abs()
            < (coarse_fixed.cost.delta_e3_j - f.delta_e3_j).abs()
    );
    assert!(loose.stats.accepted_steps < coarse_fixed.stats.accepted_steps);
    assert!(loose.stats.accepted_steps < default.stats.accepted_steps);
    assert!(default.stats.accepted_steps < tight.stats.accepted_steps);
    assert!(loose.stats.rejected_steps > 0 && loose.stats.min_step_s < 2.5e-4);
}

#[test]
fn third_order_error_control_matches_the_fine_fixed_step_too() {
    // ROS34PW2 at 10x looser, default and 10x tighter Chapter V
    // tolerances against the same 1/64 ms fixed ROS2 reference, within
    // the bounds of the ROS2 test above; tighter tolerances take more
    // steps, and the steps grow more slowly with the tolerance than
    // ROS2's (third order: ~2.15x per decade against ~3.2x).
    use crate::hip::Method;
    let fine = run(Integration::Fixed { substeps: 640, jacobian_every: 1 });
    let third = |scale: f64| {
        run(Integration::Adaptive(Tolerances::ros2().scaled(scale).with_method(Method::Ros34pw2)))
    };
    let (loose, default, tight) = (third(10.0), third(1.0), third(0.1));
    let f = fine.cost;
    for (name, r) in [("loose", &loose), ("default", &default), ("tight", &tight)] {
        assert!(r.failure.is_none(), "{name}: {:?}", r.failure);
        let c = r.cost;
        assert!((c.delta_e3_j - f.delta_e3_j).abs() < 0.05, "{name}: {c:?} vs {f:?}");
        assert!((c.q3_rms_rad - f.q3_rms_rad).abs() < 1e-5, "{name}: {c:?} vs {f:?}");
        assert!((c.q4_rms_rad - f.q4_rms_rad).abs() < 1e-5, "{name}: {c:?} vs {f:?}");
        assert!((c.cost - f.cost).abs() < 2e-3, "{name}: {c:?} vs {f:?}");
    }
    assert!(loose.stats.accepted_steps < default.stats.accepted_steps);
    assert!(default.stats.accepted_steps < tight.stats.accepted_steps);
    let ros2_tight = run(Integration::Adaptive(Tolerances::ros2().scaled(0.1)));
    assert!(
        tight.stats.accepted_steps < ros2_tight.stats.accepted_steps,
        "ROS34PW2 {:?} vs ROS2 {:?}",
        tight.stats,
        ros2_tight.stats
    );
}

#[test]
fn third_order_with_a_jacobian_every_second_step_converges_on_hard_impacts() {
    // ROS34PW2's embedded estimate can miss the error of a step whose
    // W holds a Jacobian from before an impact: with one reused for 8
    // steps, ΔE3 is 0.03-0.27 J off the 1/64 ms run at 1/20-1/500 of the
    // Chapter V tolerances on this stride; with one every 2 steps it is
    // within 1e-3 J at every level from x1 to x0.01.
    use crate::hip::Method;
    let fine = run(Integration::Fixed { substeps: 640, jacobian_every: 1 });
    for scale in [1.0, 0.1, 0.02] {
        let tol = Tolerances {
            jacobian_every: 2,
            ..Tolerances::ros2().scaled(scale).with_method(Method::Ros34pw2)
        };
        let r = run(Integration::Adaptive(tol));
        let error = r.cost.delta_e3_j - fine.cost.delta_e3_j;
        assert!(error.abs() < 2e-3, "x{scale}: ΔE3 {error:+.4} J off ({:?})", r.stats);
    }
    // The Chapter V default (ROS34PW2 at x0.01, Jacobian every 2 steps,
    // switches located) is as close. On this stride's kilonewton impacts
    // it takes more steps than ROS2 at x0.1; on the Chapter V strides it
    // takes fewer than ROS2 at x1 (`docs/chapter5.md`).
    let default = run(Integration::chapter5());
    let error = default.cost.delta_e3_j - fine.cost.delta_e3_j;
    assert!(error.abs() < 2e-3, "default: ΔE3 {error:+.4} J off ({:?})", default.stats);
    assert!(default.failure.is_none(), "{:?}", default.failure);
}

#[test]
fn located_switches_match_the_fine_fixed_step_switch_times() {
    // Without location a switch is taken at the end of the step that
    // crosses it (ROS34PW2 at 10x looser tolerances takes steps of up
    // to 1 ms); located to 1e-5 s, every switch is within 1e-5 s plus
    // the 1/64 ms reference step of the fine fixed-step run's (about
    // 1 ms off unlocated, a few µs located).
    use crate::hip::Method;
    let fine = run(Integration::Fixed { substeps: 640, jacobian_every: 1 });
    let loose = Tolerances::ros2().scaled(10.0).with_method(Method::Ros34pw2);
    let plain = run(Integration::Adaptive(loose));
    let located = run(Integration::Adaptive(Tolerances { switch_location_s: Some(1e-5), ..loose }));
    let worst = |r: &StrideRun| {
        assert_eq!(
            r.switches.len(),
            fine.switches.len(),
            "{:?} vs {:?}",
            r.switches,
            fine.switches
        );
        r.switches
            .iter()
            .zip(&fine.switches)
            .map(|((t, s), (tf, sf))| {
                assert_eq!(s, sf);
                (t - tf).abs()
            })
            .fold(0.0, f64::max)
    };
    assert!(fine.switches.len() >= 3, "{:?}", fine.switches);
    let (w_plain, w_located) = (worst(&plain), worst(&located));
    assert!(w_located < 1e-5 + 1.0 / 64_000.0 + 1e-9, "located: {w_located} s");
    assert!(w_plain > 2.0 * w_located, "plain {w_plain} s vs located {w_located} s");
    let bad = Tolerances { switch_location_s: Some(0.0), ..loose };
    let mut setup = demo_setup(Some(0.16)).unwrap();
    setup.integration = Integration::Adaptive(bad);
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
    assert!(matches!(setup.simulate(&gains), Err(ControlError::InvalidParameter { .. })));
}

#[test]
fn zero_substeps_is_a_typed_error() {
    let mut setup = demo_setup(None).unwrap();
    setup.integration = Integration::Fixed { substeps: 0, jacobian_every: 1 };
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
    assert!(matches!(setup.simulate(&gains), Err(ControlError::InvalidParameter { .. })));
}
