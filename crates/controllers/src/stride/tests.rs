//! End-to-end check of the stride pipeline on a reference the exact
//! closed loop can follow: the hip robot in the air (contact threshold far
//! below the foot) tracking smooth sinusoids. Then the GRF error is exactly
//! 0, the tracking errors are integration errors, and the knee energy
//! must equal the one from inverse dynamics of the reference,
//! `-∫ u3 q3' dt` with `u = M q'' + C q' + G + R` (computed here by
//! Simpson's rule on the analytic trajectory, independently of the
//! simulation).
use super::*;
use evo_opt::{Problem, SearchSpace, Variable};
use hiprobot_dynamics::RobotModel;

use crate::fsm::{GaitState, TransitionTable};
use crate::hip::{Integration, TreadmillContact};
use crate::physics::LoopPhysics;
use crate::reference::SampledReference;
use crate::robust::RobustTerm;
use crate::switched::{GAIN_COUNT, SwitchedGains};
use crate::switched::{TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
use hiprobot_dynamics::{HipRobotParams, SlideFriction};

fn setup() -> StrideSetup {
    demo_setup(None).unwrap()
}

/// Saturating limits on the knee alone.
fn knee_only(knee: crate::physics::JointLimit) -> crate::physics::ActuatorLimits {
    use crate::physics::{ActuatorLimits, JointLimit, LimitPolicy};
    ActuatorLimits {
        joints: [JointLimit::UNLIMITED, JointLimit::UNLIMITED, knee, JointLimit::UNLIMITED],
        policy: LimitPolicy::Saturate,
    }
}

#[test]
fn exact_loop_in_the_air_reproduces_reference_energy_and_zero_grf() {
    let setup = setup();
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
    let run = setup.simulate(&gains).unwrap();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    let c = run.cost;
    assert!(c.q3_rms_rad < 5e-5 && c.q4_rms_rad < 5e-5, "{c:?}");
    approx::assert_abs_diff_eq!(c.grf_rms_n, 0.0);
    // The knee works hard on this reference (|E| = 6.7 J); the simulated
    // energy must match inverse dynamics to 0.01 J (the printed scalar
    // robust term with ε = 1 misses by 0.16 J: its high-gain effort on
    // integration-level errors; see the robust docs).
    assert!(setup.reference_energy_j.abs() > 0.5, "reference energy {}", setup.reference_energy_j);
    assert!(c.e3_cost_j < 0.01, "{c:?} vs {}", setup.reference_energy_j);
    // Unloaded all along: the FSM starts in a swing state and never
    // reaches stance.
    assert!(run.state.iter().all(|&s| s >= 3), "{:?}", run.switches);
    approx::assert_abs_diff_eq!(
        c.cost,
        c.q3_rms_rad + c.q4_rms_rad + c.e3_cost_j / 100.0 + c.grf_rms_n / 200.0,
        epsilon = 1e-12
    );
}

#[test]
fn drive_limits_saturate_torque_and_reject_speed() {
    // In the air the exact loop needs the reference's inverse-dynamics
    // torques; the unlimited run's peaks set the limits here.
    use crate::physics::{ActuatorLimits, JointLimit, LimitPolicy, LimitQuantity};
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
    let free = setup().simulate(&gains).unwrap();
    let knee_peak = free.peak_torque_nm[2];
    assert!(knee_peak > 1.0, "{:?}", free.peak_torque_nm);
    let cap = 0.95 * knee_peak;
    let knee = JointLimit { peak_torque: cap, ..JointLimit::UNLIMITED };
    let limits = knee_only(knee);
    let mut limited = setup();
    limited.physics = limited.physics.with_limits(limits);
    let run = limited.simulate(&gains).unwrap();
    // The command never exceeds the cap, and with the default
    // anti-windup the loop survives it (see the anti-windup test).
    assert!(run.peak_torque_nm[2] <= cap * (1.0 + 1e-12), "{} > {cap}", run.peak_torque_nm[2]);
    assert!(run.failure.is_none(), "{:?}", run.failure);
    // The same limit as infeasible, and a speed limit below the
    // reference's knee speed: typed failures, infinite cost.
    let mut strict = setup();
    strict.physics =
        strict.physics.with_limits(ActuatorLimits { policy: LimitPolicy::Infeasible, ..limits });
    let run = strict.simulate(&gains).unwrap();
    assert!(
        matches!(run.failure, Some(StrideFailure::LimitExceeded(v)) if v.joint == 2 && v.quantity == LimitQuantity::Torque),
        "{:?}",
        run.failure
    );
    assert!(run.cost.cost.is_infinite());
    let knee_speed = limited.reference.velocities(2).iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let slow = JointLimit { peak_speed: 0.5 * knee_speed, ..JointLimit::UNLIMITED };
    let mut slow_setup = setup();
    slow_setup.physics = slow_setup.physics.with_limits(knee_only(slow));
    let run = slow_setup.simulate(&gains).unwrap();
    assert!(
        matches!(run.failure, Some(StrideFailure::LimitExceeded(v)) if v.quantity == LimitQuantity::Speed),
        "{:?}",
        run.failure
    );
}

#[test]
fn an_angle_dependent_knee_drive_saturates_its_share_and_bounds_the_angle() {
    // A knee drive behind a transmission whose torque cap falls with the
    // angle, sized so the unlimited run needs more than it can give, and
    // a parallel spring: the delivered command keeps the drive's share
    // within the cap at every step end; a table that does not cover the
    // stride's knee angles makes the stride infeasible by angle.
    use crate::physics::{AngleEnvelope, JointLimit, LimitQuantity};
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
    let free = setup().simulate(&gains).unwrap();
    let q3 = &free.q[2];
    let (lo, hi) =
        q3.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &q| (a.min(q), b.max(q)));
    let knee_peak = free.peak_torque_nm[2];
    let spring = 5.0;
    let rest = 0.5 * (lo + hi);
    let envelope = AngleEnvelope::tabulate(lo - 0.2, hi + 0.2, spring, rest, |q| {
        // 0.9 of the peak at the low end down to 0.6 at the high end.
        let w = (q - lo + 0.2) / (hi - lo + 0.4);
        ((0.9 - 0.3 * w) * knee_peak, 1e3)
    })
    .unwrap();
    let knee = JointLimit { envelope: Some(envelope), ..JointLimit::UNLIMITED };
    let limits = knee_only(knee);
    let mut limited = setup();
    limited.physics = limited.physics.with_limits(limits);
    let run = limited.simulate(&gains).unwrap();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    assert!(run.peak_limit_use[2] <= 1.0 + 1e-12, "{:?}", run.peak_limit_use);
    assert!(run.peak_limit_use[2] > 0.999, "the cap was reached: {:?}", run.peak_limit_use);
    // The recorded samples: |u3 - spring(q3)| within the cap at q3.
    for k in 0..run.time_s.len() {
        let (q, u) = (run.q[2][k], run.u[2][k]);
        let share = knee.drive_torque(u, q).abs() / knee.caps_at(q).0;
        assert!(share <= 1.0 + 1e-9, "t {} share {share}", run.time_s[k]);
    }
    // Unlimited joints report no use.
    assert!(run.peak_limit_use[0].abs() < 1e-15);
    // A table that stops short of the stride's largest knee angle.
    let short =
        AngleEnvelope::tabulate(lo - 0.2, 0.5 * (lo + hi), 0.0, 0.0, |_| (1e4, 1e3)).unwrap();
    let mut narrow = setup();
    narrow.physics = narrow
        .physics
        .with_limits(knee_only(JointLimit { envelope: Some(short), ..JointLimit::UNLIMITED }));
    let run = narrow.simulate(&gains).unwrap();
    assert!(
        matches!(run.failure, Some(StrideFailure::LimitExceeded(v)) if v.joint == 2 && v.quantity == LimitQuantity::Angle),
        "{:?}",
        run.failure
    );
    assert!(run.cost.cost.is_infinite());
}

/// Largest `|q4 - q4_ref|` (rad) and largest q4 step between samples
/// (rad) of a run.
fn ankle_excursion(setup: &StrideSetup, run: &StrideRun) -> (f64, f64) {
    let reference = setup.q_reference(3);
    let err = run.q[3].iter().zip(reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let step = run.q[3].windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
    (err, step)
}

#[test]
fn anti_windup_keeps_the_ankle_when_the_knee_is_capped_below_need() {
    use crate::physics::{AntiWindup, JointLimit};
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
    let free = setup().simulate(&gains).unwrap();
    let (free_err, free_step) = ankle_excursion(&setup(), &free);
    let knee_peak = free.peak_torque_nm[2];
    let capped = |fraction: f64, anti_windup: AntiWindup| {
        let knee = JointLimit { peak_torque: fraction * knee_peak, ..JointLimit::UNLIMITED };
        let mut s = setup();
        s.physics = s.physics.with_limits(knee_only(knee)).with_anti_windup(anti_windup);
        let run = s.simulate(&gains).unwrap();
        let excursion =
            if run.failure.is_none() { ankle_excursion(&s, &run) } else { (f64::NAN, f64::NAN) };
        (run, excursion)
    };
    // Without anti-windup the knee's compensator winds up and, through
    // the knee terms of the ankle row of Y(v, a), throws the ankle more
    // than 10° between samples (measured: at 0.07 s with the knee capped
    // 5 % below need, at 0.01 s 20 % below). Held, the ankle stays within
    // 1 mrad of its reference (measured 0.03 / 0.39 mrad; 1e-6 mrad
    // unlimited) and moves no more between samples than unlimited.
    for fraction in [0.95, 0.8] {
        let (wound, _) = capped(fraction, AntiWindup::None);
        assert!(
            matches!(wound.failure, Some(StrideFailure::AnkleJump { .. })),
            "x{fraction}: {:?}",
            wound.failure
        );
        let (held, (err, step)) = capped(fraction, AntiWindup::ConditionalIntegration);
        assert!(held.failure.is_none(), "x{fraction}: {:?}", held.failure);
        assert!(held.peak_torque_nm[2] <= fraction * knee_peak * (1.0 + 1e-12));
        assert!(err < 1e-3, "x{fraction}: ankle {err} rad off (unlimited {free_err})");
        assert!(step < 1.001 * free_step, "x{fraction}: step {step} vs {free_step} rad");
        // The knee cannot follow: its error is what the cost sees.
        assert!(held.cost.q3_rms_rad > free.cost.q3_rms_rad);
    }
}

#[test]
fn without_saturation_anti_windup_is_bit_identical() {
    // Limits ten times the unlimited run's peaks never saturate: with or
    // without anti-windup, and without limits, the runs are equal bit for
    // bit (the saturated branch is never taken).
    use crate::physics::{ActuatorLimits, AntiWindup, JointLimit, LimitPolicy};
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
    let mut base = demo_setup(Some(0.16)).unwrap();
    base.physics = LoopPhysics::as_built();
    let free = base.simulate(&gains).unwrap();
    assert!(free.failure.is_none(), "{:?}", free.failure);
    let joints = [0, 1, 2, 3].map(|j| JointLimit {
        peak_torque: 10.0 * free.peak_torque_nm[j],
        ..JointLimit::UNLIMITED
    });
    let limits = ActuatorLimits { joints, policy: LimitPolicy::Saturate };
    for anti_windup in [AntiWindup::None, AntiWindup::ConditionalIntegration] {
        let mut s = base.clone();
        s.physics = s.physics.with_limits(limits).with_anti_windup(anti_windup);
        let mut run = s.simulate(&gains).unwrap();
        // The limited run reports its use of the caps (a tenth of each,
        // at the peak); everything else equals the unlimited run.
        for j in 0..4 {
            assert!((run.peak_limit_use[j] - 0.1).abs() < 1e-12, "{:?}", run.peak_limit_use);
        }
        run.peak_limit_use = free.peak_limit_use;
        assert_eq!(run, free, "{anti_windup:?}");
        assert_eq!(run.cost.cost.to_bits(), free.cost.cost.to_bits());
    }
}

#[test]
fn the_tag_changes_with_everything_the_cost_reads() {
    use contact::filter::DerivativeFilter;
    use contact::model::{BeltFriction, NovelModel, NovelParams};
    let base = demo_setup(Some(0.16)).unwrap();
    let tag = |s: &StrideSetup| GainProblem::new(s).unwrap().tag();
    let t0 = tag(&base);
    assert!(t0.starts_with("chapter5-gains "), "{t0}");
    assert_eq!(tag(&base.clone()), t0, "deterministic");
    let contact_with = |params: NovelParams, friction: BeltFriction, tau: f64| {
        TreadmillContact::new(
            NovelModel::new(params, friction, DerivativeFilter::new(tau).unwrap()).unwrap(),
        )
    };
    let m = *base.contact.model();
    let (p, f, tau) = (*m.params(), *m.friction(), m.filter().time_constant_s());
    let mut changes: Vec<(&str, StrideSetup)> = Vec::new();
    let mut push = |name, change: &dyn Fn(&mut StrideSetup)| {
        let mut s = base.clone();
        change(&mut s);
        changes.push((name, s));
    };
    push("reference sample", &|s| {
        let t = s.reference.time_s().to_vec();
        s.reference = SampledReference::from_fn(t, |t| {
            let mut a = demo_trajectory(t);
            a[0][2] += 1e-9;
            a
        })
        .unwrap();
    });
    push("GRF reference", &|s| s.grf_reference_n[7] += 1e-9);
    push("reference energy", &|s| s.reference_energy_j += 1e-12);
    push("plant", &|s| {
        let p = HipRobotParams::table_x_example().with_mass_scale(0.9);
        s.plant = RobotModel::new(p, SlideFriction::smoothed_default()).unwrap();
    });
    push("nominal", &|s| {
        let p = HipRobotParams::table_x_example().with_mass_scale(1.1);
        s.nominal = RobotModel::new(p, SlideFriction::smoothed_default()).unwrap();
    });
    push("contact threshold", &|s| {
        s.contact = contact_with(NovelParams { threshold_m: 0.161, ..p }, f, tau);
    });
    push("heel offset", &|s| s.contact = s.contact.with_heel_offset(0.03).unwrap());
    push("friction smoothing", &|s| {
        let smooth = BeltFriction::new(f.mu(), f.belt_surface_velocity_m_per_s(), 0.01).unwrap();
        s.contact = contact_with(p, smooth, tau);
    });
    push("friction coefficient", &|s| {
        let g = BeltFriction::new(
            0.25,
            f.belt_surface_velocity_m_per_s(),
            f.smoothing_velocity_m_per_s(),
        );
        s.contact = contact_with(p, g.unwrap(), tau);
    });
    push("derivative filter", &|s| s.contact = contact_with(p, f, 0.02));
    push("FSM table", &|s| {
        s.table = TransitionTable::with_thresholds(30.0, 25.0, -1.75, 0.04).unwrap();
    });
    push("FSM dwell", &|s| {
        s.table = TransitionTable::new(s.table.transitions().to_vec(), 0.05).unwrap();
    });
    push("sensing", &|s| s.sensing.ankle_offset_rad += 1e-3);
    push("robust term", &|s| s.robust = RobustTerm::off());
    push("hip gains", &|s| s.hip.k[0] *= 1.01);
    push("integration", &|s| s.integration = Integration::Adaptive(crate::hip::Tolerances::ros2()));
    push("initial state", &|s| s.initial_state = Some(GaitState::SwingExtension));
    push("switch rule", &|s| s.physics.switching = crate::physics::SwitchRule::AsBuilt);
    push("compensation", &|s| s.physics = LoopPhysics::as_built());
    push("limits", &|s| {
        use crate::physics::{ActuatorLimits, JointLimit};
        s.physics = s.physics.with_limits(ActuatorLimits::rig_with_knee(JointLimit::UNLIMITED));
    });
    push("anti-windup", &|s| {
        s.physics = s.physics.with_anti_windup(crate::physics::AntiWindup::None);
    });
    push("E3 target", &|s| {
        *s = s.clone().with_e3_target(E3Target::RobotWithoutGround, s.reference_energy_j);
    });
    let mut seen = std::collections::HashSet::from([t0.clone()]);
    for (name, s) in &changes {
        let t = tag(s);
        assert!(seen.insert(t.clone()), "{name}: tag {t} not new");
    }
    // Gain bounds: the space is Table XIII's; a problem over another
    // space hashes differently.
    let mut p2 = GainProblem::new(&base).unwrap();
    p2.space = SearchSpace::new(
        (0..GAIN_COUNT).map(|i| Variable::continuous(format!("x{i}"), 0.1, 2.0)).collect(),
    )
    .unwrap();
    assert_ne!(p2.tag(), t0);
}

#[test]
fn divergent_gains_give_infinite_cost_not_an_error() {
    // Through GainProblem: a gain vector out of (0, inf) is infeasible.
    let setup = setup();
    let problem = GainProblem::new(&setup).unwrap();
    let mut x = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap().to_vector();
    x[3] = -1.0;
    assert_eq!(problem.cost(&x).map(f64::is_infinite), Ok(true));
    assert_eq!(problem.space().dim(), 50);
}
