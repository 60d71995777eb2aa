//! Unit tests of the stride simulation: the thesis' delayed efficiency and its tracking error.

use std::cell::Cell;

use ode::{OdeSystem, Rk4};

use super::*;
use crate::model::Friction;
use crate::model::{Actuator, ActuatorState};
use crate::params::DesignParams;
use crate::reference::{KneeSample, StrideReference};

/// The plant driven by our inverted `u`, but with the thesis' eta logic
/// (§3.3.3): `eta = 1` on the first `delay` steps, then on step `n` the
/// branch the plant itself chose at node `n - delay` (a switch applied
/// `delay` samples late), no step splitting.
struct DelayedEta<'a> {
    sys: &'a StrideSystem<'a>,
    lossless: &'a Actuator,
    held: Cell<Option<bool>>,
}

impl OdeSystem for DelayedEta<'_> {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let grid = self.sys.reference.grid_index(t);
        let (u, rate) = self.sys.control(t, grid, y[3]).expect("feasible inversion");
        let m_k = self.sys.reference.at(t).knee_moment_nm;
        let state = ActuatorState {
            knee_angle_rad: y[0],
            motor_speed_rad_per_s: y[1],
            capacitor_charge_c: y[2],
        };
        let e = match self.held.get() {
            None => self.lossless.evaluate_on_branch(&state, m_k, u, Some(true), None),
            held => self.sys.actuator.evaluate_on_branch(&state, m_k, u, held, None),
        }
        .expect("feasible geometry");
        dydt[0] = e.knee_velocity_rad_per_s;
        dydt[1] = e.motor_acceleration_rad_per_s2;
        dydt[2] = e.capacitor_current_a;
        dydt[3] = rate;
    }
}

/// Charge gain (C) and tracking error (3.24) (rad) with the delayed eta.
fn delayed_eta_run(act: &Actuator, r: &StrideReference, delay: usize) -> (f64, f64) {
    let lossless =
        Actuator::new(*act.fixed(), *act.design(), Friction::Generalized { efficiency: 1.0 })
            .unwrap();
    let sys = StrideSystem::new(act, r, Outputs::ChargeOnly).unwrap();
    let p = DelayedEta { sys: &sys, lossless: &lossless, held: Cell::new(None) };
    let y0 = sys.initial_state().unwrap();
    let mut y = y0.clone();
    let mut stepper = Rk4::new(4);
    let mut own_branch = Vec::with_capacity(r.steps());
    let mut sum_sq = 0.0;
    for n in 0..r.steps() {
        let t = r.time_of_step(n);
        let (_, e, _) = sys.evaluate(t, &y).unwrap();
        own_branch.push((e.eta - crate::model::GENERALIZED_SCREW_EFFICIENCY).abs() < 1e-12);
        p.held.set(n.checked_sub(delay).map(|k| own_branch[k]));
        stepper.step(&p, t, &mut y, r.step_s()).unwrap();
        if (n + 1) % r.substeps() == 0 {
            sum_sq += (y[0] - r.at_step(n + 1).knee_angle_rad).powi(2);
        }
    }
    (y[2] - y0[2], sum_sq.sqrt())
}

/// Departure 6 of docs/chapter3.md, quantified: with the thesis' eta
/// logic (start at eta = 1, switch one or two samples late at h =
/// 1/960 s) the open-loop plant leaves the reference by 7.6e-4 and
/// 1.3e-3 rad (3.24), the order of the thesis' 1.1e-3 rad (ours, exact:
/// 3e-8 rad), and the charge gain of Table V trial 1 rises by 4 % and 8 %
/// above the exact 0.05517 C (0.05736 and 0.05943 C): a bias of the size
/// of Table V's whole 0.055-0.060 C spread. Bounds: about a factor 1.5
/// around the measured values (the thesis' step is not known).
#[test]
fn thesis_delayed_eta_explains_its_tracking_error() {
    let Some(dir) = gait_data::data_dirs::shared_data_dir_or_skip(
        "thesis_delayed_eta_explains_its_tracking_error",
    ) else {
        return;
    };
    let cc = gait_data::readers::orthotrak::read_cc_knee_stride(&dir).unwrap();
    let (t, a, m) = (cc.time_s, cc.knee_angle_rad, cc.knee_moment_nm);
    let angle = gait_data::spline::SplineDerivatives::fit(&t, &a).unwrap();
    let moment = gait_data::spline::spline(&t, &m).unwrap();
    let r = StrideReference::from_fn(t[0], t[t.len() - 1], t.len() - 1, 16, |s| KneeSample {
        knee_angle_rad: angle.position.evaluate(s),
        knee_velocity_rad_per_s: angle.velocity.evaluate(s),
        knee_acceleration_rad_per_s2: angle.acceleration.evaluate(s),
        knee_moment_nm: moment.evaluate(s),
    })
    .unwrap();
    let act = Actuator::generalized(DesignParams::table_v_trial(1).unwrap()).unwrap();
    let exact = simulate_stride(&act, &r).unwrap().summary;
    assert!(exact.tracking_rms_rad < 1e-7, "{}", exact.tracking_rms_rad);
    let (gain1, track1) = delayed_eta_run(&act, &r, 1);
    let (gain2, track2) = delayed_eta_run(&act, &r, 2);
    eprintln!(
        "exact {:.5} C / {:.1e} rad; one sample late {gain1:.5} C / {track1:.2e} rad; two {gain2:.5} C / {track2:.2e} rad",
        exact.charge_gain_c, exact.tracking_rms_rad
    );
    assert!((5e-4..1.1e-3).contains(&track1), "{track1}");
    assert!((0.9e-3..2e-3).contains(&track2), "{track2}");
    let rise = |g: f64| g / exact.charge_gain_c - 1.0;
    assert!((0.025..0.06).contains(&rise(gain1)), "{}", rise(gain1));
    assert!((0.05..0.12).contains(&rise(gain2)), "{}", rise(gain2));
}
