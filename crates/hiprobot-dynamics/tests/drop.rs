//! A passive leg dropped onto a stiff spring floor comes to rest above it.
//!
//! "Passive": no energy source. The slide is unactuated (`u1 = 0`, Table X
//! friction, tanh-smoothed) and the hip, knee and ankle are held by passive
//! spring–dampers about a fixed flexed posture (a spring with a constant
//! rest angle stores and returns energy, the damper dissipates). Dropped with
//! the sole 3 cm above a 50 kN/m Hunt–Crossley floor, the robot must land,
//! bounce, and settle with:
//! - all velocities below 1e-3 (m/s, rad/s);
//! - the floor carrying the whole weight, `sum F_vert = Theta1 g` within 1 %
//!   (the tanh friction carries no load at rest);
//! - both heel and toe in contact, penetration positive and below 1 cm
//!   (static deflection `W / (2 k) ~ 5 mm`);
//! - the hip (slide) and ankle above the floor.

use std::f64::consts::FRAC_PI_2;

use hiprobot_dynamics::ground::PenaltyGround;
use hiprobot_dynamics::kinematics::{ankle_position, heel_position, toe_position};
use hiprobot_dynamics::simulate::{ControlFn, ControlInput, Simulation, SimulationConfig};
use hiprobot_dynamics::{HipRobotParams, RobotModel, SlideFriction};
use nalgebra::Vector4;

#[test]
fn passive_leg_dropped_on_a_spring_floor_comes_to_rest_above_it() {
    let params = HipRobotParams::table_x_example();
    let model = RobotModel::new(params, SlideFriction::smoothed_default())
        .unwrap_or_else(|e| panic!("{e}"));
    // Level foot: q2 + q3 + q4 = 0.
    let hold = Vector4::new(0.0, -FRAC_PI_2 + 0.2, -0.4, FRAC_PI_2 + 0.2);
    let passive = ControlFn(move |i: &ControlInput<'_>| {
        let mut u = Vector4::zeros();
        for k in 1..4 {
            u[k] = -1500.0 * (i.q[k] - hold[k]) - 30.0 * i.qd[k];
        }
        u
    });
    let q0 = Vector4::new(1.0, hold[1], hold[2], hold[3]);
    let floor_z = heel_position(&params, &q0).y.min(toe_position(&params, &q0).y) - 0.03;
    let floor = PenaltyGround::stiff_floor(floor_z);
    let mut sim = Simulation::new(model, floor, passive);
    let cfg = SimulationConfig { step_s: 5e-4, duration_s: 3.0, record_every: 20 };
    let rec = sim.run(0.0, &q0, &Vector4::zeros(), &cfg).unwrap_or_else(|e| panic!("{e}"));
    let last = rec.samples.last().unwrap_or_else(|| panic!("no samples"));

    eprintln!(
        "rest: q = {:?}, heel F = {:?}, toe F = {:?}, floor {floor_z:.4} m, heel z {:.4}, toe z {:.4}",
        last.q, last.forces.heel, last.forces.toe, last.foot.heel.z_m, last.foot.toe.z_m
    );
    let speed = last.qd.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    assert!(speed < 1e-3, "still moving: q' = {:?}", last.qd);
    let weight = model_weight(&params);
    let support = last.forces.total_vertical_n();
    assert!((support - weight).abs() < 0.01 * weight, "floor carries {support} N of {weight} N");
    assert!(last.heel_contact && last.toe_contact);
    for (name, z) in [("heel", last.foot.heel.z_m), ("toe", last.foot.toe.z_m)] {
        let penetration = floor_z - z;
        assert!(penetration > 0.0 && penetration < 0.01, "{name} penetration {penetration} m");
    }
    let q_end = Vector4::from(last.q);
    assert!(last.q[0] > floor_z && ankle_position(&params, &q_end).y > floor_z);
    // It did fall: the slide went down by roughly the 3 cm gap.
    assert!(last.q[0] < q0[0] - 0.02, "q1 = {}", last.q[0]);
    // The landing was not gentle: a peak force above the weight.
    let peak = rec.samples.iter().map(|s| s.forces.total_vertical_n()).fold(0.0, f64::max);
    assert!(peak > 1.2 * weight, "peak {peak} N");
}

fn model_weight(p: &HipRobotParams) -> f64 {
    p.total_mass_kg() * -p.gravity_z_m_per_s2
}
