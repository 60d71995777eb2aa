//! The Chapter V loop's physics on the bundled stride with the seed-1
//! optimum (`tests/data/chapter5_seed1_gains.json`): the knee energy split
//! closes on the plant's own knee work, bumpless switching bounds the torque
//! jump at every FSM switch where the as-built loop has kilonewton-metre
//! spikes, and a loop whose FSM never leaves swing is a failure.

use controllers::physics::{LoopPhysics, SwitchRule};
use controllers::stride::StrideFailure;
use controllers::switched::{SwitchedGains, TABLE_XV_HIP};
use studies::chapter5::{BundledStride, FRICTION_SMOOTHING_M_PER_S, bundled_stride};
use studies::events::EVENT_LEVEL_N;

fn stride() -> BundledStride {
    bundled_stride(true, FRICTION_SMOOTHING_M_PER_S).unwrap()
}

fn seed1() -> SwitchedGains {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/chapter5_seed1_gains.json"),
    )
    .unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let gains: Vec<f64> = serde_json::from_value(json["gains"].clone()).unwrap();
    SwitchedGains::from_vector(&gains, TABLE_XV_HIP).unwrap()
}

#[test]
fn knee_energy_split_sums_to_the_knee_work_and_bumpless_switching_bounds_the_jumps() {
    let s = stride();
    let gains = seed1();
    let as_built = LoopPhysics::as_built();
    for physics in [
        as_built,
        LoopPhysics { switching: SwitchRule::ContinuousR, ..as_built },
        LoopPhysics::chapter5(),
    ] {
        let mut setup = s.setup.clone();
        setup.physics = physics.with_knee_energy_split();
        let run = setup.simulate(&gains).unwrap();
        assert!(run.failure.is_none(), "{physics:?}: {:?}", run.failure);
        let e = run.knee_energy.as_ref().unwrap();
        // The parts are integrated as separate states, the total is the
        // plant's knee work state: they agree to rounding because the split
        // is an exact pointwise identity of the knee row (measured ~1e-12 J);
        // 1e-6 J is the knee-work tolerance of the integrator.
        assert!((e.stride.total_j - run.cost.delta_e3_j).abs() < 1e-12);
        assert!(e.stride.residual_j.abs() < 1e-6, "{physics:?}: {:?}", e.stride);
        let per_state_total: f64 = e.per_state.iter().map(|p| p.total_j).sum();
        assert!(
            (per_state_total - e.stride.total_j).abs() < 1e-6,
            "{per_state_total} vs {:?}",
            e.stride
        );
        // The reference part over the stride (less the switching windows) is
        // the robot's inverse dynamics along the reference without ground
        // force; with five 5 ms windows it differs from the whole-stride value
        // by what those 25 ms carry (well under 1 J on this stride).
        let robot = setup.reference_energy_robot();
        assert!((e.stride.reference_tracking_j - robot.without_ground_j).abs() < 0.5);
        assert!(run.switch_log.len() >= 4, "{:?}", run.switches);
        let worst_knee = run.switch_log.iter().map(|r| r.torque_jump()[2]).fold(0.0, f64::max);
        if physics.switching == SwitchRule::AsBuilt {
            // The as-built loop's early -> middle stance spike (tens of kN m).
            assert!(worst_knee > 5_000.0, "as built: {worst_knee} N m");
        } else {
            // r continuous: every switch's knee torque jump (at the switch and
            // in the 5 ms after) stays below 100 N m, the order of the knee's
            // peak moment in walking (measured 17-40 N m).
            assert!(worst_knee < 100.0, "{physics:?}: {worst_knee} N m at a switch");
        }
    }
}

#[test]
fn toe_off_times_are_reported_for_both() {
    let s = stride();
    let run = s.setup.simulate(&seed1()).unwrap();
    let toe = run.toe_off_times(&s.setup.grf_reference_n, EVENT_LEVEL_N);
    let (sim, measured) = (toe.simulated_s.unwrap(), toe.measured_s.unwrap());
    // The measured stride ends at its toe off (9.16 s); the simulated toe
    // unloads earlier, because the contact model replayed on the reference
    // kinematics itself unloads at 9.11 s (`docs/chapter5.md`).
    assert!((measured - s.stride_s.1).abs() < 0.011, "{measured} vs {:?}", s.stride_s);
    assert!(sim < measured, "{sim} {measured}");
    let replay = s.setup.reference_contact_vertical_n();
    let t = s.setup.reference.time_s();
    let replay_off = (1..t.len())
        .rev()
        .find(|&k| replay[k - 1] >= EVENT_LEVEL_N && replay[k] < EVENT_LEVEL_N)
        .map(|k| t[k]);
    assert!(replay_off.is_some_and(|r| r < measured), "{replay_off:?}");
}

#[test]
fn a_loop_that_never_leaves_swing_fails() {
    // Thresholds no load reaches: the FSM stays in swing while the measured
    // GRF has a whole stance.
    let s = stride();
    let mut setup = s.setup.clone();
    setup.table =
        controllers::fsm::TransitionTable::with_thresholds(1e9, 1e9, -10.0, 0.04).unwrap();
    let run = setup.simulate(&seed1()).unwrap();
    assert_eq!(run.failure, Some(StrideFailure::NeverLeftSwing));
    assert!(run.cost.cost.is_infinite());
}

/// The plant with every mass and inertia scaled by `scale`.
fn scaled_plant(
    setup: &controllers::stride::StrideSetup,
    scale: f64,
) -> controllers::stride::StrideSetup {
    let p = setup.plant.params().with_mass_scale(scale);
    let mut s = setup.clone();
    s.plant = hiprobot_dynamics::RobotModel::new(p, setup.plant.friction()).unwrap();
    s
}

fn gains_file(name: &str) -> SwitchedGains {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name),
    )
    .unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let gains: Vec<f64> = serde_json::from_value(json["gains"].clone()).unwrap();
    SwitchedGains::from_vector(&gains, TABLE_XV_HIP).unwrap()
}

/// A stride whose FSM dwell end meets a record time: the gains of
/// `tests/data/chapter5_ros34pw2_fails_at_mass_0.9_gains.json` (the seed-5
/// optimum of a ROS34PW2 BBO run) on the plant with masses and inertias x
/// 0.9, on the as-built loop, switch into middle stance at 8.47 s, so the
/// 40 ms dwell ends at the record time 8.51 s (the two computed apart by a
/// rounding on the trial's clock, an underflowing 1e-15 s step for an
/// integrator on it). Asserted: no failure, no ROS2 fallback, and the cost
/// of an independent ROS2 run at `Tolerances::ros2` x 0.1 to 2e-3.
#[test]
fn the_stride_whose_dwell_end_met_a_record_time_passes_with_ros34pw2() {
    use controllers::hip::{Integration, Tolerances};
    let s = stride();
    let gains = gains_file("chapter5_ros34pw2_fails_at_mass_0.9_gains.json");
    let mut setup = scaled_plant(&s.setup, 0.9);
    setup.physics = LoopPhysics::as_built();
    let default = setup.simulate(&gains).unwrap();
    assert!(default.failure.is_none(), "{:?}", default.failure);
    assert!(!default.stats.fell_back_to_ros2, "{:?}", default.stats);
    let switch_at = |t: f64| default.switches.iter().any(|&(ts, _)| (ts - t).abs() < 1e-9);
    assert!(switch_at(8.47), "{:?}", default.switches);
    setup.integration = Integration::Adaptive(Tolerances::ros2().scaled(0.1));
    let ros2 = setup.simulate(&gains).unwrap();
    let (a, b) = (default.cost.cost, ros2.cost.cost);
    assert!(a.is_finite() && (a - b).abs() < 2e-3, "ROS34PW2 {a} vs ROS2 {b}");
}

#[test]
fn a_knee_capped_below_need_saturates_without_winding_up_on_the_real_stride() {
    // Table XVII trial 1 on the default loop needs about 50 N m at the knee;
    // capped 5 % below its unlimited peak (saturating) the stride stays
    // feasible with or without anti-windup, and its cost moves by less than
    // 0.01 (measured when written: 1.40173 against 1.40195). Here the two
    // runs are equal: the knee saturates briefly and z' never points further
    // into saturation, so conditional integration never holds z (unlike the
    // demonstration stride of `controllers`, where it must).
    use controllers::physics::{ActuatorLimits, AntiWindup, JointLimit, LimitPolicy};
    use controllers::switched::TABLE_XVII;
    let s = stride();
    let gains = SwitchedGains::new(TABLE_XV_HIP, TABLE_XVII[0]).unwrap();
    let mut setup = s.setup.clone();
    setup.physics = LoopPhysics::chapter5();
    let free = setup.simulate(&gains).unwrap();
    assert!(free.failure.is_none(), "{:?}", free.failure);
    let cap = 0.95 * free.peak_torque_nm[2];
    let knee = JointLimit { peak_torque: cap, ..JointLimit::UNLIMITED };
    let limits = ActuatorLimits {
        joints: [JointLimit::UNLIMITED, JointLimit::UNLIMITED, knee, JointLimit::UNLIMITED],
        policy: LimitPolicy::Saturate,
    };
    for anti_windup in [AntiWindup::ConditionalIntegration, AntiWindup::None] {
        let mut limited = setup.clone();
        limited.physics = setup.physics.with_limits(limits).with_anti_windup(anti_windup);
        let run = limited.simulate(&gains).unwrap();
        assert!(run.failure.is_none(), "{anti_windup:?}: {:?}", run.failure);
        assert!(run.peak_torque_nm[2] <= cap * (1.0 + 1e-12));
        let (c, f) = (run.cost.cost, free.cost.cost);
        assert!((c - f).abs() < 0.01, "{anti_windup:?}: {c} vs {f}");
    }
}

#[test]
fn the_knee_drive_maps_the_chapter3_knee_onto_q3_and_carries_the_human_stride() {
    use studies::chapter5::knee_drive::{
        ENVELOPE_MARGIN_RAD, robot_knee_angle_rad, robot_knee_torque_nm,
    };
    let s = stride();
    // The IK's q3 and the inverse dynamics' knee flexion angle are two
    // estimates of one angle from the same markers: q3 = -phi_k.
    let q3 = s.setup.reference.positions(2);
    assert_eq!(q3.len(), s.knee_flexion_rad.len());
    let off = q3
        .iter()
        .zip(&s.knee_flexion_rad)
        .map(|(q, &phi)| (q - robot_knee_angle_rad(phi)).abs())
        .fold(0.0, f64::max);
    assert!(off < 0.03, "q3 vs -phi_k: {off} rad");
    let drive = studies::chapter5::study::stride_knee_drive(&s).unwrap();
    let knee = drive.limit;
    let envelope = knee.envelope.unwrap();
    // The ballscrew is sized to the stride's peak times the load factor:
    // along the human knee the drive's share of the torque reaches 1 / f_w
    // of its cap once and never exceeds it (to the table's interpolation
    // error; G varies by 15 % over the stroke).
    let mut worst = 0.0f64;
    for (&phi, &m) in s.knee_flexion_rad.iter().zip(&s.knee_moment_nm) {
        let q = robot_knee_angle_rad(phi);
        let u3 = robot_knee_torque_nm(m);
        let share = knee.drive_torque(u3, q).abs() / knee.caps_at(q).0;
        worst = worst.max(share);
    }
    let expected = 1.0 / studies::chapter5::knee_drive::SCREW_LOAD_FACTOR;
    assert!((worst - expected).abs() < 2e-3, "peak share of the cap along the human knee: {worst}");
    assert!((drive.rated_axial_force_n / drive.peak_axial_force_n - 1.0 / expected).abs() < 1e-12);
    // The human knee moves within the motor's speed cap (about 0.77 of it),
    // and the envelope covers the stride's angles with the stated margin.
    assert!(drive.human_speed_share > 0.5 && drive.human_speed_share < 1.0, "{drive:?}");
    let (lo, hi) =
        q3.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &q| (a.min(q), b.max(q)));
    assert!(envelope.angle_min_rad < lo - 0.9 * ENVELOPE_MARGIN_RAD);
    assert!(envelope.angle_max_rad > hi + 0.9 * ENVELOPE_MARGIN_RAD);
    // Power in both conventions: -u3 q3' = M_k phi_k'.
    let (phi0, phi1, m) = (0.3, 0.31, 20.0);
    let q_dot = robot_knee_angle_rad(phi1) - robot_knee_angle_rad(phi0);
    assert!((-robot_knee_torque_nm(m) * q_dot - m * (phi1 - phi0)).abs() < 1e-15);
}

/// The controllers the BBO optimized on the default loop
/// (`tests/data/chapter5_limited_seed*_gains.json`, `reproduce chapter5`
/// with `--physics limited`): on that loop each one walks the stride once
/// around the FSM ring, keeps every drive within its torque cap at every
/// accepted step (the saturated command; speed caps make a run infeasible),
/// and its knee energy split closes.
#[test]
fn optimized_controllers_keep_to_the_drive_limits_and_close_their_knee_energy() {
    use studies::chapter5::PhysicsChoice;
    let s = stride();
    let physics = PhysicsChoice::Limited.physics(&s).unwrap();
    let limits = physics.limits.expect("the default loop has drive limits");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut checked = 0;
    for seed in 1..=5 {
        let path = dir.join(format!("chapter5_limited_seed{seed}_gains.json"));
        if !path.exists() {
            continue;
        }
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let gains: Vec<f64> = serde_json::from_value(json["gains"].clone()).unwrap();
        let gains = SwitchedGains::from_vector(&gains, TABLE_XV_HIP).unwrap();
        let mut setup = s.setup.clone();
        setup.physics = physics.with_knee_energy_split();
        let run = setup.simulate(&gains).unwrap();
        assert!(run.failure.is_none(), "seed {seed}: {:?}", run.failure);
        let states: Vec<usize> = run.switches.iter().map(|(_, st)| st.index()).collect();
        for state in 0..5 {
            assert!(
                states.contains(&state),
                "seed {seed}: state {state} never entered: {states:?}"
            );
        }
        for j in 0..4 {
            assert!(
                run.peak_limit_use[j] <= 1.0 + 1e-9,
                "seed {seed}: joint {j} uses {} of its cap",
                run.peak_limit_use[j]
            );
        }
        // The recorded (delivered) commands, sample by sample.
        for k in 0..run.time_s.len() {
            for j in 0..4 {
                let l = &limits.joints[j];
                let (q, u) = (run.q[j][k], run.u[j][k]);
                let share = l.drive_torque(u, q).abs() / l.caps_at(q).0;
                assert!(
                    share <= 1.0 + 1e-9,
                    "seed {seed}: joint {j} at {} s: {share}",
                    run.time_s[k]
                );
            }
        }
        // The torque jumps at the switches are reported (summary.json), not
        // bounded here: `r` continuous keeps the compensator from jumping, but
        // the change of `K r` and of `Lambda` in `q_r''` is left, and on the
        // seed-4 optimum the late-stance -> swing switch moves the delivered
        // knee torque by 113 N m, more than the drive's largest cap
        // (docs/chapter5.md, "Results on the default loop").
        let e = run.knee_energy.as_ref().unwrap();
        assert!(e.stride.residual_j.abs() < 1e-6, "seed {seed}: {:?}", e.stride);
        checked += 1;
    }
    assert!(checked >= 1, "no optimized gains in {}", dir.display());
}

/// On a 1 kHz board (`ControllerTiming::Sampled`) Table XIV's gains and the
/// thesis' Table XVII trial 1 make the ankle outrun its drive within 5 ms
/// (the velocity feedback `K4 = 550` on an apparent ankle inertia of 0.022 kg
/// m^2 is a pole near 2.5e4 1/s, far beyond the hold's 2 / T = 2000 1/s); the
/// same Table XIV candidates with the fast gains capped for the rate walk the
/// stride through swing and every stance state in order.
#[test]
fn table_xiv_cannot_run_at_1_khz_and_its_capped_gains_can() {
    use controllers::physics::{ControllerTiming, LimitQuantity};
    use controllers::switched::{TABLE_XIV_CANDIDATES, TABLE_XVII, capped_for_sampling};
    let s = stride();
    let mut setup = s.setup.clone();
    setup.physics = studies::chapter5::PhysicsChoice::Limited
        .physics(&s)
        .unwrap()
        .with_timing(ControllerTiming::Sampled { rate_hz: 1000.0 });
    let t0 = setup.reference.time_s()[0];
    let thesis = SwitchedGains::new(TABLE_XV_HIP, TABLE_XVII[0]).unwrap();
    for gains in TABLE_XIV_CANDIDATES
        .iter()
        .map(|c| SwitchedGains::repeated(*c, TABLE_XV_HIP).unwrap())
        .chain([thesis])
    {
        let run = setup.simulate(&gains).unwrap();
        match run.failure {
            Some(StrideFailure::LimitExceeded(v)) => {
                assert_eq!((v.joint, v.quantity), (3, LimitQuantity::Speed), "{v:?}");
                assert!(v.t_s - t0 < 5e-3, "{v:?}");
            }
            other => panic!("expected the ankle's speed limit, got {other:?}"),
        }
    }
    let inverse = setup.largest_inverse_inertia().unwrap();
    for c in TABLE_XIV_CANDIDATES {
        let row = capped_for_sampling(c, [inverse[2], inverse[3]], 1e-3);
        let run = setup.simulate(&SwitchedGains::repeated(row, TABLE_XV_HIP).unwrap()).unwrap();
        assert!(run.failure.is_none(), "{:?}", run.failure);
        let states: Vec<usize> = run.switches.iter().map(|(_, st)| st.index()).collect();
        assert_eq!(states[..5], [3, 4, 0, 1, 2], "{:?}", run.switches);
    }
}

/// [`SwitchRule::GainBlend`] over 2 ms on the controller the BBO tuned with
/// it (`chapter5_limited_blend2ms_seed1_gains.json`, `reproduce chapter5
/// --gain-blend-us 2000`) and on two tuned with the `r`-continuous rule
/// (seeds 3 and 4; seed 4's late stance -> swing switch moves its knee
/// 113 N m with that rule): the command is continuous at every switch on
/// every joint (the gains at the switch instant are the old ones), every
/// drive stays within its cap, the stride completes and its energy split
/// closes; the blend-tuned controller costs what its BBO found. The
/// comparison over all five optima and two blend lengths is in
/// `docs/chapter5.md`.
#[test]
fn a_gain_blend_makes_every_switch_of_the_optimized_controllers_continuous() {
    use studies::chapter5::PhysicsChoice;
    let s = stride();
    let physics = PhysicsChoice::Limited.physics(&s).unwrap().with_knee_energy_split();
    for name in [
        "chapter5_limited_blend2ms_seed1_gains.json",
        "chapter5_limited_seed3_gains.json",
        "chapter5_limited_seed4_gains.json",
    ] {
        let gains = gains_file(name);
        let mut setup = s.setup.clone();
        setup.physics =
            LoopPhysics { switching: SwitchRule::GainBlend { duration_us: 2_000 }, ..physics };
        let run = setup.simulate(&gains).unwrap();
        assert!(run.failure.is_none(), "{name}: {:?}", run.failure);
        assert!(run.switch_log.len() >= 5, "{name}: {} switches", run.switch_log.len());
        for r in &run.switch_log {
            for j in 0..4 {
                let jump = (r.u_after[j] - r.u_before[j]).abs();
                assert!(jump <= 1e-9, "{name}: joint {j} jumps {jump} at {} s", r.t_s);
            }
        }
        for j in 0..4 {
            assert!(run.peak_limit_use[j] <= 1.0 + 1e-9, "{name}: joint {j}");
        }
        let e = run.knee_energy.as_ref().unwrap();
        assert!(e.stride.residual_j.abs() < 1e-6, "{name}: {:?}", e.stride);
        if name.contains("blend") {
            let text = std::fs::read_to_string(
                std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name),
            )
            .unwrap();
            let json: serde_json::Value = serde_json::from_str(&text).unwrap();
            let stored = json["cost"].as_f64().unwrap();
            // The split's extra states change the step sequence slightly.
            assert!(
                (run.cost.cost - stored).abs() < 2e-3,
                "{} vs the BBO's {stored}",
                run.cost.cost
            );
        }
    }
}
