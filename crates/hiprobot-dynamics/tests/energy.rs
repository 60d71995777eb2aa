//! Energy conservation and energy balance of the simulated hip robot.
//!
//! Physics: with slide friction, hip damping and contact off and `u = 0`,
//! the Lagrangian system conserves `E = q'^T M q' / 2 + V(q)` exactly, so any
//! drift is integration error (RK4 at a fine step: ~1e-12 relative) or a
//! modelling error. A wrong Coriolis matrix (for instance the printed C(1,3)
//! with its extra `Theta6`/`Theta8` term) breaks `M' - 2C` skew symmetry:
//! substituted into the model, it makes the first test drift by 2.8e-2 and
//! the second by 1.5e-4 (measured), far above the 1e-8 tolerance.
//!
//! With everything on (Karnopp or tanh slide friction, hip damping, a spring
//! ground, a PD controller), the balance
//! `E(t) - E(0) = sum W_u + W_contact - D_slide - D_hip` must close to
//! integration accuracy.

use std::f64::consts::FRAC_PI_2;

use hiprobot_dynamics::ground::{NoContact, PenaltyGround};
use hiprobot_dynamics::simulate::{
    ControlFn, ControlInput, Simulation, SimulationConfig, ZeroTorque,
};
use hiprobot_dynamics::{HipRobotParams, RobotModel, SlideFriction};
use nalgebra::Vector4;

fn model(params: HipRobotParams, friction: SlideFriction) -> RobotModel {
    RobotModel::new(params, friction).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn energy_is_conserved_without_gravity_friction_damping_or_contact() {
    // Gravity off too: E is purely kinetic, no cancellation hides a drift.
    let m = model(
        HipRobotParams::table_x_example().conservative(false),
        SlideFriction::smoothed_default(),
    );
    let mut sim = Simulation::new(m, NoContact, ZeroTorque);
    let q0 = Vector4::new(0.9, -1.2, -0.6, 1.9);
    let qd0 = Vector4::new(0.3, 4.0, -6.0, 8.0);
    let cfg = SimulationConfig { step_s: 1e-4, duration_s: 2.0, record_every: 100 };
    let rec = sim.run(0.0, &q0, &qd0, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let e0 = rec.samples[0].mechanical_energy_j();
    assert!(e0 > 1.0, "non-trivial initial energy: {e0} J");
    let worst =
        rec.samples.iter().map(|s| ((s.mechanical_energy_j() - e0) / e0).abs()).fold(0.0, f64::max);
    eprintln!("no gravity: E0 = {e0:.3} J, max relative drift over 2 s = {worst:e}");
    assert!(worst < 1e-8, "relative energy drift {worst:e}");
    // The motion is not trivial: the knee turned through more than a radian.
    let q3_span = rec.samples.iter().map(|s| s.q[2]).fold(f64::NEG_INFINITY, f64::max)
        - rec.samples.iter().map(|s| s.q[2]).fold(f64::INFINITY, f64::min);
    assert!(q3_span > 1.0, "knee span {q3_span} rad");
}

#[test]
fn energy_is_conserved_with_gravity_and_the_centre_of_mass_falls_freely() {
    // Released in the air with the leg swinging: no vertical external force
    // except gravity (the hip pin only pushes horizontally), so the vertical
    // centre of mass follows z(t) = z0 + vz0 t + g_z t^2 / 2 exactly, and E is
    // conserved. Energy tolerance relative to the largest kinetic energy
    // reached (the potential's datum is arbitrary).
    let params = HipRobotParams::table_x_example().conservative(true);
    let m = model(params, SlideFriction::smoothed_default());
    let th = *m.theta();
    let z_moment = |q: &[f64; 4]| {
        th.get(1) * q[0]
            + th.get(2) * q[1].sin()
            + th.get(4) * (q[1] + q[2]).sin()
            + th.get(3) * (q[1] + q[2] + q[3]).sin()
    };
    let mut sim = Simulation::new(m, NoContact, ZeroTorque);
    let q0 = Vector4::new(1.0, -FRAC_PI_2 + 0.6, -0.8, FRAC_PI_2);
    let qd0 = Vector4::new(0.0, -2.0, 3.0, -1.0);
    let cfg = SimulationConfig { step_s: 1e-4, duration_s: 2.0, record_every: 100 };
    let rec = sim.run(0.0, &q0, &qd0, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let s0 = &rec.samples[0];
    let e0 = s0.mechanical_energy_j();
    let t_max = rec.samples.iter().map(|s| s.kinetic_energy_j).fold(0.0, f64::max);
    let worst = rec
        .samples
        .iter()
        .map(|s| (s.mechanical_energy_j() - e0).abs() / t_max)
        .fold(0.0, f64::max);
    eprintln!("gravity: T_max = {t_max:.1} J, max drift / T_max over 2 s = {worst:e}");
    assert!(worst < 1e-8, "relative energy drift {worst:e} (T_max = {t_max} J)");
    // Falls toward the treadmill: the slide ends far below its start.
    let last = rec.samples.last().unwrap_or_else(|| panic!("no samples"));
    assert!(last.q[0] < q0[0] - 15.0, "q1 = {} m", last.q[0]);
    // Vertical momentum of the centre of mass at t = 0 is M(1,:) q'.
    let mass = th.get(1);
    let vz0 = (m_row1(&th, &q0) * qd0)[0] / mass;
    let z0 = z_moment(&s0.q) / mass;
    for s in &rec.samples {
        let z = z_moment(&s.q) / mass;
        let expected = z0 + vz0 * s.t - 0.5 * 9.81 * s.t * s.t;
        assert!((z - expected).abs() < 1e-8, "t = {}: z_cm {z} vs {expected}", s.t);
    }
}

fn m_row1(th: &hiprobot_dynamics::Theta, q: &Vector4<f64>) -> nalgebra::RowVector4<f64> {
    hiprobot_dynamics::dynamics::mass_matrix(th, q).row(0).into_owned()
}

#[test]
fn energy_balance_closes_with_friction_damping_contact_and_control() {
    // A PD controller holding a flexed posture while the leg is dropped on a
    // spring floor: every energy path is active.
    for friction in
        [SlideFriction::Karnopp { stick_velocity_m_per_s: 1e-3 }, SlideFriction::smoothed_default()]
    {
        let params = HipRobotParams::table_x_example();
        let m = model(params, friction);
        let hold = Vector4::new(0.0, -FRAC_PI_2 + 0.3, -0.6, FRAC_PI_2 + 0.3);
        let pd = ControlFn(move |i: &ControlInput<'_>| {
            let mut u = Vector4::zeros();
            for k in 1..4 {
                u[k] = -800.0 * (i.q[k] - hold[k]) - 20.0 * i.qd[k];
            }
            // Push the slide up with a constant force below the weight.
            u[0] = 300.0;
            u
        });
        let q0 = Vector4::new(1.0, hold[1], hold[2], hold[3]);
        let floor_z = hiprobot_dynamics::kinematics::heel_position(&params, &q0).y - 0.02;
        let ground = PenaltyGround::stiff_floor(floor_z);
        let mut sim = Simulation::new(m, ground, pd);
        let cfg = SimulationConfig { step_s: 2e-4, duration_s: 1.0, record_every: 50 };
        let rec = sim
            .run(0.0, &q0, &Vector4::new(0.0, 1.0, -1.0, 0.5), &cfg)
            .unwrap_or_else(|e| panic!("{e}"));
        let last = rec.samples.last().unwrap_or_else(|| panic!("no samples"));
        // Gross energy flow, to make the residual relative.
        let gross = last.actuator_work_j.iter().map(|w| w.abs()).sum::<f64>()
            + last.contact_work_j.abs()
            + last.slide_friction_loss_j
            + last.hip_damping_loss_j;
        assert!(last.slide_friction_loss_j > 1.0 && last.hip_damping_loss_j > 0.1);
        assert!(last.contact_work_j < -1.0, "the damped floor absorbs energy");
        assert!(rec.samples.iter().any(|s| s.heel_contact || s.toe_contact));
        let residual = rec.energy_balance_residual_j();
        eprintln!("{friction:?}: balance residual {residual:e} J of gross flow {gross:.3} J");
        assert!(
            residual.abs() < 1e-6 * gross,
            "{friction:?}: residual {residual:e} J of gross {gross} J"
        );
    }
}

#[test]
fn absorbed_work_is_the_negative_part_of_joint_power() {
    // A knee-only damper u3 = -b q3' (pure absorption: u3 q3' = -b q3'^2 <= 0)
    // on a leg released swinging: absorbed = -net at the knee, both > 0; the other
    // joints are unactuated and absorb nothing.
    let m = model(HipRobotParams::table_x_example(), SlideFriction::smoothed_default());
    let damper = ControlFn(|i: &ControlInput<'_>| Vector4::new(0.0, 0.0, -5.0 * i.qd[2], 0.0));
    let mut sim = Simulation::new(m, NoContact, damper);
    let q0 = Vector4::new(1.0, -1.2, -0.9, 1.7);
    let cfg = SimulationConfig { step_s: 1e-3, duration_s: 0.5, record_every: 10 };
    let qd0 = Vector4::new(0.0, 2.0, -3.0, 1.0);
    let rec = sim.run(0.0, &q0, &qd0, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let last = rec.samples.last().unwrap_or_else(|| panic!("no samples"));
    assert!(last.absorbed_work_j[2] > 0.1, "{:?}", last.absorbed_work_j);
    approx::assert_relative_eq!(
        last.absorbed_work_j[2],
        -last.actuator_work_j[2],
        max_relative = 1e-12
    );
    for k in [0, 1, 3] {
        approx::assert_relative_eq!(last.absorbed_work_j[k], 0.0);
    }
    // The state history holds every recorded state.
    assert_eq!(rec.state_history.len(), rec.samples.len() * rec.layout.dim());
    let y = rec.state(rec.samples.len() - 1).unwrap_or_else(|| panic!("no state"));
    approx::assert_relative_eq!(y[2], last.q[2]);
}
