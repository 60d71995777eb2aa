//! The novel model (4.6) driven two ways must give the same forces:
//! 1. as in a dynamic simulation — the filter (4.7) is one ODE state per point,
//!    integrated with the workspace's RK4 (1e-4 s steps) from the points'
//!    analytic vertical velocity ([`NovelModel::state_derivative`]);
//! 2. as in the fit — heights sampled at 100 Hz, filtered by the exact
//!    first-order-hold step ([`PreparedStride`]).
//!
//! The difference is the O(h^2) error of linear interpolation between samples
//! (about 0.1 % of the peak force here). A naive backward difference
//! instead of the filter, or a sign error on `delta' = -z'`, changes the
//! valve by tens of percent during heel strike and fails the 1 % tolerance.

use contact::filter::DerivativeFilter;
use contact::fit::{PreparedStride, StrideInput};
use contact::model::{BeltFriction, FilterState, NovelModel, NovelParams, PointKinematics};
use ode::{OdeSystem, Rk4, from_fn};
use std::f64::consts::PI;

/// Heel: a dip of 3 cm (sin^3 profile) over a 1.2 s stride; toe: later, 2 cm.
fn heel(t: f64) -> (f64, f64) {
    let s = (PI * t / 1.2).sin();
    (0.06 - 0.03 * s.powi(3), -0.09 * s * s * (PI * t / 1.2).cos() * PI / 1.2)
}
fn toe(t: f64) -> (f64, f64) {
    let a = PI * (t - 0.15) / 1.1;
    (0.055 - 0.02 * a.sin().powi(2), -0.04 * a.sin() * a.cos() * PI / 1.1)
}

fn kin((z, v): (f64, f64)) -> PointKinematics {
    PointKinematics { x_m: 0.0, z_m: z, vz_m_per_s: v, vx_m_per_s: 0.3 }
}

#[test]
fn dynamic_state_and_sampled_fit_paths_agree() {
    let params = NovelParams {
        threshold_m: 0.05,
        k_heel_n_per_m: -30_000.0,
        k_toe_n_per_m: -60_000.0,
        b_heel: 400.0,
        b_toe: 20.0,
    };
    let model =
        NovelModel::new(params, BeltFriction::thesis(-1.0).unwrap(), DerivativeFilter::thesis())
            .unwrap();

    // Path 1: continuous state, RK4.
    let system = from_fn(2, |t: f64, y: &[f64], dy: &mut [f64]| {
        let state = FilterState { heel_m_per_s: y[0], toe_m_per_s: y[1] };
        let d = model.state_derivative(&state, &kin(heel(t)), &kin(toe(t)));
        dy[0] = d.heel_m_per_s;
        dy[1] = d.toe_m_per_s;
    });
    assert_eq!(system.dim(), 2);
    let s0 = NovelModel::steady_state(&kin(heel(0.0)), &kin(toe(0.0)));
    let mut y = [s0.heel_m_per_s, s0.toe_m_per_s];
    let mut rk4 = Rk4::new(2);
    let n = 121;
    let h = 0.01;
    let mut continuous = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * h;
        let state = FilterState { heel_m_per_s: y[0], toe_m_per_s: y[1] };
        continuous.push(model.forces(&state, &kin(heel(t)), &kin(toe(t))));
        for i in 0..100 {
            rk4.step(&system, t + i as f64 * 1e-4, &mut y, 1e-4).unwrap();
        }
    }

    // Path 2: sampled heights, exact first-order-hold filter.
    let time: Vec<f64> = (0..n).map(|k| k as f64 * h).collect();
    let hz: Vec<f64> = time.iter().map(|&t| heel(t).0).collect();
    let tz: Vec<f64> = time.iter().map(|&t| toe(t).0).collect();
    let vx = vec![0.3; n];
    let zeros = vec![0.0; n];
    let input = StrideInput {
        time_s: &time,
        heel_height_m: &hz,
        toe_height_m: &tz,
        heel_horizontal_velocity_m_per_s: &vx,
        toe_horizontal_velocity_m_per_s: &vx,
        measured_vertical_grf_n: &zeros,
        cost_window: 0..n,
    };
    let sampled = PreparedStride::new(&input, DerivativeFilter::thesis()).unwrap().simulate(&model);

    let peak = continuous.iter().map(|f| f.total_vertical_n()).fold(0.0, f64::max);
    assert!(peak > 500.0, "the test stride must load the foot: peak {peak} N");
    // The valve must act (else the test would not exercise the filter): the
    // heel force falls short of the bare spring by > 50 N somewhere.
    let valve_effect = continuous
        .iter()
        .zip(&hz)
        .map(|(f, z)| 30_000.0 * (0.05 - z).max(0.0) - f.heel.vertical_n)
        .fold(0.0, f64::max);
    assert!(valve_effect > 50.0, "valve inactive: {valve_effect} N");
    let mut max_diff = 0.0_f64;
    for (c, s) in continuous.iter().zip(&sampled.forces) {
        max_diff = max_diff.max((c.heel.vertical_n - s.heel.vertical_n).abs());
        max_diff = max_diff.max((c.toe.vertical_n - s.toe.vertical_n).abs());
    }
    eprintln!(
        "peak {peak:.1} N, valve effect {valve_effect:.1} N, max |continuous - sampled| {max_diff:.3} N"
    );
    assert!(max_diff < 0.01 * peak, "continuous vs sampled: max diff {max_diff} N, peak {peak} N");
}
