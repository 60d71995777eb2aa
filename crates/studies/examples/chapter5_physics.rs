//! What the Chapter V closed loop does physically, on the bundled stride:
//! the as-built loop against the bumpless switching rules, the `T_IC`
//! variants and the drive limits (`controllers::physics`), for the seed-1
//! optimum of `crates/studies/tests/data/chapter5_seed1_gains.json` and the
//! Table XIV / XVII gains: cost terms, knee energy and its split, peak
//! torques, torque jumps at switches and toe-off times
//! (`docs/chapter5.md`, "Physics of the closed loop").
//!
//! ```text
//! cargo run --release -p studies --example chapter5_physics
//! ```

use std::error::Error;

use actuator::geometry::CrankSlider;
use actuator::params::DesignParams;
use controllers::physics::{ActuatorLimits, AntiWindup, JointLimit, LoopPhysics, SwitchRule};
use controllers::stride::{StrideRun, StrideSetup};
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, TABLE_XVII};
use gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG;
use studies::chapter5::knee_drive::{RE65_MAX_SPEED_RAD_PER_S, RE65_PEAK_POWER_W};
use studies::chapter5::{FRICTION_SMOOTHING_M_PER_S, bundled_stride};
use studies::events::EVENT_LEVEL_N;

/// The knee drive of the Chapter III design (thesis Table IV linkage and
/// lead, Table I motor): the ballscrew is sized (3.25) to the peak axial
/// force `max |G (M_k - K phi_k)|` over the stride's human knee moment; the
/// knee torque it can carry at angle `phi_k` is that force over `G(phi_k)`,
/// taken here at its minimum over the stride's knee angles (the parallel
/// spring's help is not counted). Speed: `phi' = G l theta_m'` at the motor's
/// limit, at the smallest `G` of the stride.
fn knee_limit(
    knee_angle_rad: &[f64],
    knee_moment_ext_nm: &[f64],
    sample_dt_s: f64,
) -> Result<JointLimit, Box<dyn Error>> {
    let d = DesignParams::table_iv();
    let cs = CrankSlider {
        a_m: d.link_a_m,
        c_m: 0.0,
        d_m: d.link_d_m,
        gamma_rad: d.gamma_rad,
        phi_l_rad: d.phi_l_rad,
    };
    let mut peak_axial = 0.0f64;
    let (mut g_min, mut g_max) = (f64::INFINITY, 0.0f64);
    for (&phi, &m) in knee_angle_rad.iter().zip(knee_moment_ext_nm) {
        let g =
            cs.modulus(phi).map_err(|e| format!("crank-slider at {phi} rad: {e:?}"))?.g_rad_per_m;
        peak_axial = peak_axial.max((g * (m - d.spring_stiffness_nm_per_rad * phi)).abs());
        g_min = g_min.min(g);
        g_max = g_max.max(g);
    }
    println!(
        "knee drive (Table IV linkage, lead {} mm/rev, Table I RE 65): peak axial force {:.0} N, G {:.1}-{:.1} rad/m",
        d.lead_mm_per_rev, peak_axial, g_min, g_max
    );
    // The unit chain of (3.20), phi' = G l theta_m': the motor's speed limit
    // through the lead (m/rad) and G (rad/m) at each knee angle, against the
    // human knee speed at that angle (central differences of the angle).
    let l = d.lead_m_per_rad();
    println!(
        "unit chain: {:.0} rpm = {:.1} rad/s; lead {} mm/rev = {:.4e} m/rad; screw speed {:.3} m/s; knee {:.2}-{:.2} rad/s over the stride's G",
        RE65_MAX_SPEED_RAD_PER_S * 60.0 / (2.0 * std::f64::consts::PI),
        RE65_MAX_SPEED_RAD_PER_S,
        d.lead_mm_per_rev,
        l,
        l * RE65_MAX_SPEED_RAD_PER_S,
        g_min * l * RE65_MAX_SPEED_RAD_PER_S,
        g_max * l * RE65_MAX_SPEED_RAD_PER_S
    );
    let mut worst_ratio = 0.0f64;
    let mut at = (0.0, 0.0, 0.0);
    for k in 1..knee_angle_rad.len().saturating_sub(1) {
        let speed = (knee_angle_rad[k + 1] - knee_angle_rad[k - 1]).abs() / (2.0 * sample_dt_s);
        let g = cs.modulus(knee_angle_rad[k]).map_err(|e| format!("{e:?}"))?.g_rad_per_m;
        let limit = g * l * RE65_MAX_SPEED_RAD_PER_S;
        if speed / limit > worst_ratio {
            worst_ratio = speed / limit;
            at = (knee_angle_rad[k], speed, limit);
        }
    }
    println!(
        "human knee speed against the angle-dependent limit G(phi) l w_max: worst {:.2} of the limit ({:.2} rad/s at phi {:.3} rad, limit there {:.2} rad/s)",
        worst_ratio, at.1, at.0, at.2
    );
    Ok(JointLimit::constant(
        peak_axial / g_max,
        g_min * d.lead_m_per_rad() * RE65_MAX_SPEED_RAD_PER_S,
        RE65_PEAK_POWER_W,
    ))
}

fn report(name: &str, setup: &StrideSetup, run: &StrideRun) {
    let c = run.cost;
    let toe = run.toe_off_times(&setup.grf_reference_n, EVENT_LEVEL_N);
    let jumps = run.switch_log.iter().fold([0.0f64; 4], |mut m, r| {
        let j = r.torque_jump();
        for i in 0..4 {
            m[i] = m[i].max(j[i]);
        }
        m
    });
    println!("\n## {name}");
    match &run.failure {
        Some(f) => println!("FAILED: {f}"),
        None => println!(
            "cost {:.4} (q3 {:.6} rad, q4 {:.6} rad, E3 cost {:.3} J, GRF {:.2} N); ΔE3 {:.3} J; steps {} ({} rejected)",
            c.cost,
            c.q3_rms_rad,
            c.q4_rms_rad,
            c.e3_cost_j,
            c.grf_rms_n,
            c.delta_e3_j,
            run.stats.accepted_steps,
            run.stats.rejected_steps
        ),
    }
    let p = run.peak_torque_nm;
    if setup.physics.limits.is_some() {
        println!("peak share of each drive's torque cap: {:?}", run.peak_limit_use);
    }
    println!(
        "peak |u|: slide {:.0} N, hip {:.1} N m, knee {:.1} N m, ankle {:.1} N m",
        p[0], p[1], p[2], p[3]
    );
    println!(
        "largest torque jump at a switch: slide {:.0} N, hip {:.1}, knee {:.1}, ankle {:.1} N m",
        jumps[0], jumps[1], jumps[2], jumps[3]
    );
    for r in &run.switch_log {
        let j = r.torque_jump();
        println!(
            "  switch {:.4} s {} -> {}: jump slide {:.0} N, hip {:.1}, knee {:.1}, ankle {:.1} N m",
            r.t_s,
            r.from.name(),
            r.to.name(),
            j[0],
            j[1],
            j[2],
            j[3]
        );
    }
    if let Some(e) = &run.knee_energy {
        let line = |label: &str, s: &controllers::physics::KneeEnergySplit| {
            println!(
                "  {label:<16} total {:7.3} J = reference {:7.3} + deviation {:7.3} + vertical {:7.3} + friction {:7.3} + transient {:7.3} (residual {:.1e})",
                s.total_j,
                s.reference_tracking_j,
                s.inertia_gravity_deviation_j,
                s.vertical_ground_j,
                s.horizontal_friction_j,
                s.switching_transient_j,
                s.residual_j
            );
        };
        line("stride", &e.stride);
        for (k, s) in e.per_state.iter().enumerate() {
            line(controllers::fsm::GaitState::ALL[k].name(), s);
        }
    }
    println!(
        "toe off ({EVENT_LEVEL_N} N): simulated {:?} s, measured {:?} s; FSM {:?}",
        toe.simulated_s,
        toe.measured_s,
        run.switches.iter().map(|(t, s)| (format!("{t:.3}"), s.index())).collect::<Vec<_>>()
    );
}

fn main() -> Result<(), Box<dyn Error>> {
    let stride = bundled_stride(true, FRICTION_SMOOTHING_M_PER_S)?;
    let human_j = stride.setup.reference_energy_j;
    let robot = stride.setup.reference_energy_robot();
    println!(
        "reference knee energy: human inverse dynamics {:.3} J; robot inverse dynamics along the reference {:.3} J without ground force, {:.3} J with the contact model's force",
        human_j, robot.without_ground_j, robot.with_contact_model_j
    );
    // Contact timing: the model replayed on the reference kinematics.
    let replay = stride.setup.reference_contact_vertical_n();
    let t = stride.setup.reference.time_s();
    let n = t.len();
    for k in n.saturating_sub(8)..n {
        println!(
            "  t {:.3} s: measured GRF {:6.1} N, contact model on the reference kinematics {:6.1} N",
            t[k], stride.setup.grf_reference_n[k], replay[k]
        );
    }

    // The knee drive from the Chapter III actuator, on this stride's human knee.
    let id = {
        use gait_data::inverse_dynamics::{
            InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d,
        };
        let bundled = gait_data::data_dirs::bundled_csu_trial();
        let mut trial =
            gait_data::readers::csu::read_csu_trial(&bundled, BUNDLED_CSU_BODY_MASS_KG)?;
        gait_data::gaps::fill_trial_gaps(
            &mut trial,
            &[],
            &gait_data::gaps::GapPolicy::default_for_markers(),
        )?;
        inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ))?
    };
    let (t0, t1) = stride.stride_s;
    let idx: Vec<usize> = (0..id.time_s.len())
        .filter(|&k| id.time_s[k] >= t0 - 1e-9 && id.time_s[k] <= t1 + 1e-9)
        .collect();
    let phi: Vec<f64> = idx.iter().map(|&k| id.knee.angle_rad[k]).collect();
    let m_ext: Vec<f64> =
        idx.iter().map(|&k| -id.knee.moment_nm_per_kg[k] * BUNDLED_CSU_BODY_MASS_KG).collect();
    let dt_id = (id.time_s[idx[idx.len() - 1]] - id.time_s[idx[0]]) / (idx.len() - 1) as f64;
    let knee = knee_limit(&phi, &m_ext, dt_id)?;
    let limits = ActuatorLimits::rig_with_knee(knee);
    println!("limits, constant knee caps (peak torque, speed, power): {:?}", limits.joints);
    // The same drive with its caps along the stroke (the study's
    // `--physics limited`).
    let drive = studies::chapter5::study::stride_knee_drive(&stride)?;
    let envelope = drive.limit.envelope.ok_or("the knee drive has an envelope")?;
    println!(
        "knee drive envelope: peak axial force {:.0} N (rated {:.0} N), G {:.2}-{:.2} rad/m, q3 {:.3}..{:.3} rad, drive torque cap {:.1}-{:.1} N m, speed cap {:.2}-{:.2} rad/s, spring {:.2} N m/rad, human knee speed share {:.3}",
        drive.peak_axial_force_n,
        drive.rated_axial_force_n,
        drive.modulus_range_rad_per_m.0,
        drive.modulus_range_rad_per_m.1,
        envelope.angle_min_rad,
        envelope.angle_max_rad,
        envelope.drive_torque_cap_nm.iter().copied().fold(f64::INFINITY, f64::min),
        envelope.max_drive_torque_nm(),
        envelope.speed_cap_rad_per_s.iter().copied().fold(f64::INFINITY, f64::min),
        envelope.speed_cap_rad_per_s.iter().copied().fold(0.0, f64::max),
        envelope.spring_stiffness_nm_per_rad,
        drive.human_speed_share
    );
    let drives = studies::chapter5::drive_limits(&drive);
    // What the reference itself needs (robot inverse dynamics with the contact
    // model's force is not computed per joint here: the reference velocities).
    let ref_speed: Vec<f64> = (0..4)
        .map(|j| stride.setup.reference.velocities(j).iter().fold(0.0, |m: f64, v| m.max(v.abs())))
        .collect();
    println!("reference peak |q'|: {ref_speed:?}");

    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/chapter5_seed1_gains.json"),
    )?;
    let json: serde_json::Value = serde_json::from_str(&text)?;
    let gains: Vec<f64> = serde_json::from_value(json["gains"].clone())?;
    let seed1 = SwitchedGains::from_vector(&gains, TABLE_XV_HIP)?;

    let mut no_knee_speed = limits;
    no_knee_speed.joints[2].peak_speed = f64::INFINITY;
    let mut no_speed = limits;
    for j in &mut no_speed.joints {
        j.peak_speed = f64::INFINITY;
    }
    let mut no_knee_torque = limits;
    no_knee_torque.joints[2].peak_torque = f64::INFINITY;
    let mut no_knee = limits;
    no_knee.joints[2] = JointLimit::UNLIMITED;
    let as_built = LoopPhysics::as_built();
    let printed = LoopPhysics::chapter5();
    let variants: Vec<(&str, LoopPhysics)> = vec![
        ("as built (z unchanged, T on all joints)", as_built),
        (
            "z/I continuous, T on all joints",
            LoopPhysics { switching: SwitchRule::ZOverInertia, ..as_built },
        ),
        (
            "r continuous, T on all joints",
            LoopPhysics { switching: SwitchRule::ContinuousR, ..as_built },
        ),
        ("z unchanged, T_IC as printed", LoopPhysics { switching: SwitchRule::AsBuilt, ..printed }),
        (
            "z/I continuous, T_IC as printed",
            LoopPhysics { switching: SwitchRule::ZOverInertia, ..printed },
        ),
        ("default: r continuous, T_IC as printed", printed),
        ("as built + limits", as_built.with_limits(limits)),
        (
            "r continuous, T on all joints + limits",
            LoopPhysics { switching: SwitchRule::ContinuousR, ..as_built }.with_limits(limits),
        ),
        (
            "default + limits, no anti-windup",
            printed.with_limits(limits).with_anti_windup(AntiWindup::None),
        ),
        ("default + limits (saturate + anti-windup)", printed.with_limits(limits)),
        ("default + drive envelope (the study's `limited`)", printed.with_limits(drives)),
        ("default + limits, knee speed unlimited", printed.with_limits(no_knee_speed)),
        ("as built + limits, knee speed unlimited", as_built.with_limits(no_knee_speed)),
        ("default + limits, no speed limits", printed.with_limits(no_speed)),
        ("default + limits, knee torque unlimited", printed.with_limits(no_knee_torque)),
        ("default + limits, knee unlimited", printed.with_limits(no_knee)),
    ];
    println!("\n# Seed-1 optimum");
    for (name, physics) in &variants {
        let mut setup = stride.setup.clone();
        setup.physics = physics.with_knee_energy_split();
        let start = std::time::Instant::now();
        let run = setup.simulate(&seed1)?;
        report(name, &setup, &run);
        println!("wall {:.1} ms", start.elapsed().as_secs_f64() * 1e3);
    }

    println!("\n# E3 target = robot inverse dynamics (seed 1)");
    for target in [
        controllers::stride::E3Target::RobotWithoutGround,
        controllers::stride::E3Target::RobotWithContactModel,
    ] {
        for (name, physics) in [("default", printed), ("as built", as_built)] {
            let mut setup = stride.setup.clone().with_e3_target(target, human_j);
            setup.physics = physics;
            let run = setup.simulate(&seed1)?;
            println!(
                "{target:?}, {name}: target {:.3} J, cost {:.4}, E3 cost {:.3} J",
                setup.reference_energy_j, run.cost.cost, run.cost.e3_cost_j
            );
        }
    }

    println!(
        "\n# Baselines (as built | default | default + constant limits (saturate + anti-windup) | default + drive envelope): cost / ΔE3 (J) / peak knee, ankle (N m) / largest knee jump (N m)"
    );
    let mut baselines: Vec<(String, SwitchedGains)> = Vec::new();
    for (k, c) in TABLE_XIV_CANDIDATES.iter().enumerate() {
        baselines.push((
            format!("Table XIV candidate {}", k + 1),
            SwitchedGains::repeated(*c, TABLE_XV_HIP)?,
        ));
    }
    for (k, g) in TABLE_XVII.iter().enumerate() {
        baselines
            .push((format!("Table XVII trial {}", k + 1), SwitchedGains::new(TABLE_XV_HIP, *g)?));
    }
    for (name, g) in &baselines {
        let mut cells = Vec::new();
        for physics in [as_built, printed, printed.with_limits(limits), printed.with_limits(drives)]
        {
            let mut setup = stride.setup.clone();
            setup.physics = physics;
            let run = setup.simulate(g)?;
            let jump = run.switch_log.iter().map(|r| r.torque_jump()[2]).fold(0.0, f64::max);
            cells.push(match &run.failure {
                Some(f) => format!("failed: {f}"),
                None => format!(
                    "{:.4} / {:.2} / {:.0}, {:.0} / {:.0}",
                    run.cost.cost,
                    run.cost.delta_e3_j,
                    run.peak_torque_nm[2],
                    run.peak_torque_nm[3],
                    jump
                ),
            });
        }
        println!("| {name} | {} |", cells.join(" | "));
    }
    switch_rules_on_the_limited_optima(&stride)
}

/// The five optima of the default loop (tuned with `SwitchRule::ContinuousR`)
/// with that rule and with 2 and 5 ms gain blends: cost or failure, and the
/// largest command jump at a switch per joint.
fn switch_rules_on_the_limited_optima(
    stride: &studies::chapter5::BundledStride,
) -> Result<(), Box<dyn Error>> {
    let physics =
        studies::chapter5::PhysicsChoice::Limited.physics(stride)?.with_knee_energy_split();
    println!(
        "\n| seed | rule | cost or failure | largest jump at a switch (N; N m) |\n|---|---|---|---|"
    );
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for seed in 1..=5 {
        let text =
            std::fs::read_to_string(dir.join(format!("chapter5_limited_seed{seed}_gains.json")))?;
        let json: serde_json::Value = serde_json::from_str(&text)?;
        let gains: Vec<f64> = serde_json::from_value(json["gains"].clone())?;
        let gains = SwitchedGains::from_vector(&gains, TABLE_XV_HIP)?;
        for rule in [
            SwitchRule::ContinuousR,
            SwitchRule::GainBlend { duration_us: 2_000 },
            SwitchRule::GainBlend { duration_us: 5_000 },
        ] {
            let mut setup = stride.setup.clone();
            setup.physics = LoopPhysics { switching: rule, ..physics };
            let run = setup.simulate(&gains)?;
            let mut jump = [0.0f64; 4];
            for r in &run.switch_log {
                for (j, m) in jump.iter_mut().enumerate() {
                    *m = m.max((r.u_after[j] - r.u_before[j]).abs());
                }
            }
            let outcome = match &run.failure {
                Some(f) => format!("failed: {f}"),
                None => format!("{:.4}", run.cost.cost),
            };
            println!("| {seed} | {rule:?} | {outcome} | {jump:.0?} |");
        }
    }
    Ok(())
}
