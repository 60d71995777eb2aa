//! The sampled-data controller on the demonstration stride (the robot in
//! the air tracking sinusoids): the held loop tends to the continuous one as
//! the rate grows, the compensator's update is the exact solution of its
//! filter, the sampled search space leaves out what the rate cannot hold, and
//! a sampled controller refuses fixed-step integration.
use super::*;
use evo_opt::{Problem, Variable};

use crate::hip::Integration;
use crate::physics::{ControllerTiming, zoh_step_factor};
use crate::switched::{
    SAMPLED_POLE_STEP, SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, capped_for_sampling,
};

fn sampled(setup: &StrideSetup, rate_hz: f64) -> StrideSetup {
    let mut s = setup.clone();
    s.physics = s.physics.with_timing(ControllerTiming::Sampled { rate_hz });
    s
}

#[test]
fn the_held_loop_tends_to_the_continuous_one_as_the_rate_grows() {
    let setup = demo_setup(None).unwrap();
    let inverse = setup.largest_inverse_inertia().unwrap();
    // Gains a 2 kHz board can hold, so every rate below is stable.
    let row = capped_for_sampling(TABLE_XIV_CANDIDATES[1], [inverse[2], inverse[3]], 5e-4);
    let gains = SwitchedGains::repeated(row, TABLE_XV_HIP).unwrap();
    let continuous = setup.simulate(&gains).unwrap();
    assert!(continuous.failure.is_none(), "{:?}", continuous.failure);
    let mut errors = Vec::new();
    for rate_hz in [2e3, 2e4, 2e5] {
        let run = sampled(&setup, rate_hz).simulate(&gains).unwrap();
        assert!(run.failure.is_none(), "{rate_hz} Hz: {:?}", run.failure);
        let q3 = (0..run.q[2].len())
            .map(|k| (run.q[2][k] - continuous.q[2][k]).abs())
            .fold(0.0, f64::max);
        errors.push(q3);
    }
    // A zero-order hold is first order in the period: ten times the rate,
    // about a tenth of the deviation (at least a fifth asserted).
    assert!(errors[1] < errors[0] / 5.0 && errors[2] < errors[1] / 5.0, "{errors:?}");
    assert!(errors[2] < 1e-5, "{errors:?}");
}

#[test]
fn the_compensator_update_is_the_exact_solution_of_its_filter() {
    // z' = a z + b with b held, integrated by RK4 in 10 000 steps over T,
    // against one update z + φ z'; a T = -50 would make forward Euler
    // (φ = T) grow by |1 + aT| = 49 per step.
    let period_s = 1e-3;
    for a in [-5e4, -3e3, -1.0, 0.0, 20.0] {
        let (z0, b) = (0.3, -7.0);
        let f = |z: f64| a * z + b;
        let h = period_s / 10_000.0;
        let mut z = z0;
        for _ in 0..10_000 {
            let k1 = f(z);
            let k2 = f(z + 0.5 * h * k1);
            let k3 = f(z + 0.5 * h * k2);
            let k4 = f(z + h * k3);
            z += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        let updated = z0 + zoh_step_factor(a, period_s) * f(z0);
        approx::assert_relative_eq!(updated, z, max_relative = 1e-9, epsilon = 1e-12);
    }
}

#[test]
fn the_sampled_search_space_leaves_out_what_the_rate_cannot_hold() {
    let setup = sampled(&demo_setup(None).unwrap(), 1000.0);
    let inverse = setup.largest_inverse_inertia().unwrap();
    let problem = GainProblem::new(&setup).unwrap();
    let space = problem.space();
    let upper = |i: usize| match &space.variables()[i] {
        Variable::Continuous { upper, .. } => *upper,
        other => panic!("{other:?}"),
    };
    // K3 (gain 1) and K4 (gain 6) of every state: 0.5 / (T (M^-1)_jj).
    for s in 0..5 {
        approx::assert_relative_eq!(upper(10 * s + 1), SAMPLED_POLE_STEP / (1e-3 * inverse[2]));
        approx::assert_relative_eq!(upper(10 * s + 6), SAMPLED_POLE_STEP / (1e-3 * inverse[3]));
        approx::assert_relative_eq!(upper(10 * s), SAMPLED_POLE_STEP / 1e-3);
    }
    // The capped Table XIV seeds are feasible; b3 / I3 above its cap is not.
    let row = capped_for_sampling(TABLE_XIV_CANDIDATES[0], [inverse[2], inverse[3]], 1e-3);
    let seed = SwitchedGains::repeated(row, TABLE_XV_HIP).unwrap().to_vector();
    assert!(problem.cost(&seed).unwrap().is_finite());
    let mut too_damped = seed.clone();
    too_damped[3] = 1.01 * SAMPLED_POLE_STEP * too_damped[2] / 1e-3;
    assert!(problem.cost(&too_damped).unwrap().is_infinite());
    // The continuous problem keeps Table XIII's bounds.
    let continuous = demo_setup(None).unwrap();
    let open = GainProblem::new(&continuous).unwrap();
    assert!(
        matches!(&open.space().variables()[1], Variable::Continuous { upper, .. } if (*upper - 4000.0).abs() < 1e-12)
    );
}

#[test]
fn a_sampled_controller_needs_error_controlled_integration() {
    let mut setup = sampled(&demo_setup(None).unwrap(), 1000.0);
    setup.integration = Integration::Fixed { substeps: 4, jacobian_every: 1 };
    let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
    let err = setup.simulate(&gains).unwrap_err();
    assert!(err.to_string().contains("sampled"), "{err}");
}
