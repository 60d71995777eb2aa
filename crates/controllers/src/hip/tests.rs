//! The hip robot under the switched controller, in the air (no contact):
//! with exact parameters the closed loop must follow a smooth reference to
//! integration accuracy (passivity: r -> 0 and T_IC = 0), with ±10 %
//! masses and inertias it must stay close (robust term).
use hiprobot_dynamics::ground::NoContact;
use hiprobot_dynamics::simulate::{Simulation, SimulationConfig};
use hiprobot_dynamics::{HipRobotParams, SlideFriction};

use super::*;
use crate::robust::RobustTerm;
use crate::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
use hiprobot_dynamics::RobotModel;
use nalgebra::{DMatrix, Vector4};

use crate::fsm::{GaitState, TransitionTable};
use crate::plant::Plant;
use crate::reference::SampledReference;
use crate::robust::RobustControlLaw;

use crate::stride::demo_trajectory as analytic;

fn reference() -> SampledReference {
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    SampledReference::from_fn(times, analytic).unwrap()
}

fn model(scale: f64) -> RobotModel {
    let p = HipRobotParams::table_x_example().with_mass_scale(scale);
    RobotModel::new(p, SlideFriction::smoothed_default()).unwrap()
}

/// The switched controller with Table XIV candidate 2's gains in every
/// state, from swing flexion at t = 0.
fn controller(
    nominal: RobotModel,
    robust: RobustTerm,
    r: &SampledReference,
) -> SwitchedController<'_> {
    let law = RobustControlLaw::new(4, 2, nominal.theta().0.to_vec(), robust).unwrap();
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
    SwitchedController::new(
        law,
        nominal,
        gains.gain_sets(),
        r,
        HipSensing::robot_frame(),
        TransitionTable::table_xi(),
        GaitState::SwingFlexion,
        0.0,
    )
    .unwrap()
}

/// Max |q_j - q_d,j| over the run, per joint (ROS2 at `step_s`).
fn run(truth: RobotModel, nominal: RobotModel, robust: RobustTerm, step_s: f64) -> [f64; 4] {
    let r = reference();
    let mut c = controller(nominal, robust, &r);
    let a0 = analytic(0.0);
    let steps = (1.0 / step_s).round() as usize;
    let settings = LoopSettings {
        record_interval_s: step_s,
        records: steps,
        integration: Integration::Fixed { substeps: 1, jacobian_every: 1 },
        stop_on_ankle_jump_rad: None,
    };
    let (rec, _) = simulate_closed_loop(
        &truth,
        &NoContact,
        &mut c,
        0.0,
        &Vector4::from(a0[0]),
        &Vector4::from(a0[1]),
        &settings,
    )
    .unwrap();
    let mut worst = [0.0f64; 4];
    for s in &rec {
        let a = analytic(s.t_s);
        for j in 0..4 {
            worst[j] = worst[j].max((s.q[j] - a[0][j]).abs());
        }
    }
    worst
}

#[test]
fn rk4_diverges_where_ros2_is_stable() {
    // Why the crate has its own stiff integrator: the same closed loop with
    // the hiprobot-dynamics RK4 loop blows up at h = 1 ms.
    let r = reference();
    let nominal = model(1.0);
    let c = controller(nominal, RobustTerm::off(), &r);
    let a0 = analytic(0.0);
    let mut sim = Simulation::new(nominal, NoContact, c);
    let cfg = SimulationConfig { step_s: 1e-3, duration_s: 0.2, record_every: 1 };
    let res = sim.run(0.0, &Vector4::from(a0[0]), &Vector4::from(a0[1]), &cfg);
    assert!(matches!(res, Err(hiprobot_dynamics::DynamicsError::Integration(_))));
    let ros2 = run(nominal, nominal, RobustTerm::off(), 1e-3);
    assert!(ros2.iter().all(|e| *e < 1e-4), "{ros2:?}");
}

#[test]
fn ros2_fallback_is_ros2_at_ten_times_the_tolerances() {
    let t = Tolerances::chapter5();
    let f = t.ros2_fallback().unwrap();
    assert_eq!(f.method, Method::Ros2);
    assert_eq!(f.jacobian_every, Tolerances::ros2().jacobian_every);
    assert!((f.knee_energy_j - 10.0 * t.knee_energy_j).abs() < 1e-18);
    assert!((f.position - Tolerances::ros2().scaled(0.1).position).abs() < 1e-18);
    assert_eq!(f.switch_location_s, t.switch_location_s);
    assert_eq!(f.max_step_s.to_bits(), t.max_step_s.to_bits());
    assert_eq!(Tolerances::ros2().ros2_fallback(), None);
}

#[test]
fn tolerances_without_the_method_field_read_as_ros2() {
    let t = Tolerances::ros2().with_method(Method::Ros34pw2);
    let json = serde_json::to_value(t).unwrap();
    assert_eq!(serde_json::from_value::<Tolerances>(json.clone()).unwrap(), t);
    let mut without = json;
    without.as_object_mut().unwrap().remove("method");
    let read: Tolerances = serde_json::from_value(without).unwrap();
    assert_eq!(read, Tolerances::ros2());
    assert_eq!(read.method, Method::Ros2);
}

#[test]
fn plant_impl_regressor_matches_dynamics() {
    let m = model(1.0);
    let (mut mm, mut cm, mut y) =
        (DMatrix::zeros(4, 4), DMatrix::zeros(4, 4), DMatrix::zeros(4, 12));
    let (mut g, mut r) = ([0.0; 4], [0.0; 4]);
    for k in 0..10 {
        let f = k as f64;
        let q = [0.9 + 0.01 * f, -1.4 + 0.1 * f, -0.6 + 0.07 * f, 1.5 - 0.05 * f];
        let qd = [0.1 * f.sin(), 1.0 - 0.2 * f, 0.5 * f.cos(), -0.3 + 0.1 * f];
        let v = [qd[1], qd[0], -qd[3], qd[2]];
        let a = [1.0 - f, 0.5 * f, 2.0, -1.0];
        m.mass_matrix(&q, &mut mm);
        m.coriolis_matrix(&q, &qd, &mut cm);
        m.gravity(&q, &mut g);
        m.losses(&qd, &mut r);
        Plant::regressor(&m, &q, &qd, &v, &a, &mut y);
        for i in 0..4 {
            let direct: f64 =
                (0..4).map(|j| mm[(i, j)] * a[j] + cm[(i, j)] * v[j]).sum::<f64>() + g[i] + r[i];
            let via: f64 = (0..12).map(|p| y[(i, p)] * m.parameters()[p]).sum();
            approx::assert_relative_eq!(via, direct, max_relative = 1e-10, epsilon = 1e-9);
        }
    }
}

#[test]
fn exact_model_in_the_air_tracks_to_integration_accuracy() {
    // Started on the reference with z on the manifold and T_IC = 0, the
    // closed loop stays on r = 0: errors are integration errors only, so
    // they are small at 1 ms and shrink like h^2 (ROS2 is second order).
    let robust = RobustTerm::relative_to(model(1.0).parameters(), 0.1).unwrap();
    let coarse = run(model(1.0), model(1.0), robust.clone(), 1e-3);
    let fine = run(model(1.0), model(1.0), robust, 2.5e-4);
    for j in 0..4 {
        assert!(coarse[j] < 5e-5, "joint {j}: max error {} at 1 ms", coarse[j]);
        assert!(
            fine[j] < coarse[j] / 8.0,
            "joint {j}: {} -> {} not second order",
            coarse[j],
            fine[j]
        );
    }
}

#[test]
fn perturbed_masses_stay_close_with_the_robust_term() {
    // ±10 % on every mass and inertia; ρ = 10 % of |Θ0| covers it. The
    // errors must stay small (below 0.5 mrad / 0.5 mm) and the robust term
    // must cut the worst one at least fivefold (measured: 2.1e-3 -> 1.1e-4).
    // The Lyapunov argument bounds |r| as a whole, not each joint, so the
    // worst joint is compared (the slide, which carries the 52 kg).
    let worst = |e: &[f64; 4]| e.iter().copied().fold(0.0, f64::max);
    for scale in [0.9, 1.1] {
        let nominal = model(1.0);
        // The printed scalar form (5.19) with ρ = |ρ_k| and a narrow
        // deadzone ε = 1 (the default per-parameter form trades some of
        // this tracking for knee-energy fidelity; see the robust docs).
        let rho = RobustTerm::relative_to(nominal.parameters(), 0.1).unwrap().rho();
        let robust = RobustTerm::new(rho, 1.0).unwrap();
        let with = run(model(scale), nominal, robust, 1e-3);
        let without = run(model(scale), nominal, RobustTerm::off(), 1e-3);
        assert!(worst(&with) < 5e-4, "scale {scale}: {with:?}");
        assert!(
            worst(&with) < 0.2 * worst(&without),
            "scale {scale}: with {with:?} without {without:?}"
        );
    }
}
