//! Thesis Tables IV and V on the thesis' own Cleveland Clinic stride
//! (docs/thesis-reading.md; `REGEN_LEG_DATA_DIR` required, skipped on a fresh clone).
//!
//! Thesis values (§3.3.1-§3.3.3): basic at Table IV: 0.3932 C, 11.94 J,
//! human input 26.58 J, peak axial force 1421 N, tracking RMS (3.24)
//! 7.52e-5 rad; complex at Table IV with F_P = 10 % of the peak: 0.2620 C,
//! 7.95 J, lowest screw efficiency 97 %, friction well below the armature
//! loss; generalized at Table V trial 1: 0.056 C, 1.85 J, friction 9.67 J,
//! RMS 1.1e-3 rad (ours is exact: no eta delay, see the model doc).

mod common;

use actuator::model::Actuator;
use actuator::params::{ComplexFrictionParams, DesignParams};
use actuator::simulate::simulate_stride;
use gait_data::data_dirs::shared_data_dir_or_skip;

/// The three models at the thesis' parameters: basic and complex (preload
/// 142.24 N, 10 % of our peak axial force) at Table IV, generalized at
/// Table V trial 1.
fn thesis_designs() -> [Actuator; 3] {
    [
        Actuator::basic(DesignParams::table_iv()).unwrap(),
        Actuator::complex(DesignParams::table_iv(), 142.24).unwrap(),
        Actuator::generalized(DesignParams::table_v_trial(1).unwrap()).unwrap(),
    ]
}

#[track_caller]
fn within(what: &str, ours: f64, thesis: f64, rel: f64) {
    let e = (ours - thesis).abs() / thesis.abs();
    assert!(e <= rel, "{what}: ours {ours}, thesis {thesis}, rel. error {e:.4} > {rel}");
}

#[test]
fn basic_and_complex_models_reproduce_table_iv() {
    let Some(dir) = shared_data_dir_or_skip("basic_and_complex_models_reproduce_table_iv") else {
        return;
    };
    let r = common::cc_reference(&dir, 16);
    let basic = simulate_stride(&Actuator::basic(DesignParams::table_iv()).unwrap(), &r).unwrap();
    let s = basic.summary;
    within("basic charge gain (C)", s.charge_gain_c, 0.3932, 0.01);
    within("basic capacitor energy (J)", s.capacitor_energy_gain_j, 11.94, 0.01);
    within("net human input (J)", s.human_energy_j, 26.58, 0.01);
    within("peak axial force (N)", s.peak_axial_force_n, 1421.0, 0.01);
    assert!(s.tracking_rms_rad < 7.52e-5, "tracking {}", s.tracking_rms_rad);
    assert!(s.energy_residual_j.abs() < 1e-6 * s.energy_moved_j, "{}", s.energy_residual_j);

    let preload = ComplexFrictionParams::preload_from_peak_axial_force(s.peak_axial_force_n);
    within("preload (N)", preload, 142.1, 0.01);
    let complex =
        simulate_stride(&Actuator::complex(DesignParams::table_iv(), preload).unwrap(), &r)
            .unwrap();
    let c = complex.summary;
    within("complex charge gain (C)", c.charge_gain_c, 0.2620, 0.03);
    within("complex capacitor energy (J)", c.capacitor_energy_gain_j, 7.95, 0.03);
    within("lowest screw efficiency", c.min_screw_efficiency, 0.97, 0.03);
    assert!(c.friction_loss_j < 0.5 * c.armature_loss_j, "{c:?}");
    assert!(c.tracking_rms_rad < 7.96e-5, "tracking {}", c.tracking_rms_rad);
    assert!(c.energy_residual_j.abs() < 1e-6 * c.energy_moved_j, "{}", c.energy_residual_j);
}

#[test]
fn generalized_model_reproduces_table_v_trial_1() {
    let Some(dir) = shared_data_dir_or_skip("generalized_model_reproduces_table_v_trial_1") else {
        return;
    };
    let r = common::cc_reference(&dir, 16);
    let g = simulate_stride(
        &Actuator::generalized(DesignParams::table_v_trial(1).unwrap()).unwrap(),
        &r,
    )
    .unwrap()
    .summary;
    // Table V prints a, d to two digits: 3 % on the charge and energy.
    within("generalized charge gain (C)", g.charge_gain_c, 0.056, 0.03);
    within("generalized capacitor energy (J)", g.capacitor_energy_gain_j, 1.85, 0.03);
    within("generalized friction loss (J)", g.friction_loss_j, 9.67, 0.01);
    assert!((g.imbalance_without_friction_j - g.friction_loss_j).abs() < 1e-3);
    assert!(g.tracking_rms_rad < 1.1e-3, "tracking {}", g.tracking_rms_rad);
    within("TF efficiency", g.min_screw_efficiency, 0.9, 1e-9);
}

/// A design the BBO finds (seed 3 of the generalized trials) when the cost
/// has no tracking guard: `theta2` near pi makes `G` and `dG/dphi` large,
/// the open-loop plant is unstable (the knee leaves the reference at
/// ~0.35 s whatever the step, h = 4.2 ms .. 0.26 ms) and the simulated
/// "gain" is +51.7 C at the BBO step and -10.2 C at h/2. The cost must
/// reject it.
#[test]
fn open_loop_unstable_design_is_rejected() {
    let Some(dir) = shared_data_dir_or_skip("open_loop_unstable_design_is_rejected") else {
        return;
    };
    let d = DesignParams {
        capacitance_f: 115.29758902260102,
        spring_stiffness_nm_per_rad: 33.778477847142476,
        link_a_m: 0.05713522532546011,
        link_d_m: 0.04469200091633176,
        gamma_rad: 0.7264301878093367,
        phi_l_rad: 0.01653840171318345,
        lead_mm_per_rev: 5.0,
        initial_charge_c: 3660.1123086103407,
    };
    let act = Actuator::generalized(d).unwrap();
    for substeps in [8, 16] {
        let r = common::cc_reference(&dir, substeps);
        let res = actuator::simulate::charge_gain(&act, &r);
        assert!(
            matches!(
                res,
                Err(actuator::ActuatorError::Infeasible(
                    actuator::Infeasibility::TrackingLost { .. }
                ))
            ),
            "{res:?}"
        );
        let sim = simulate_stride(&act, &r).unwrap();
        assert!(sim.summary.max_tracking_error_rad > actuator::simulate::TRACKING_GUARD_RAD);
    }
}

/// The BBO evaluates at 8 RK4 steps per data interval (h = 2.08 ms), the
/// reports at 16. With the switch instants located and the steps split there
/// (`simulate` module doc) every model is fourth order: the charge-gain
/// difference between h and h/2 must shrink by at least 10x per halving
/// (RK4: 16x), for substeps 4 -> 8 -> 16 -> 32, and the BBO step must rank
/// as the report step to 2e-5 C. Before the split the generalized model was
/// first order (1.8e-4 C between 2h and h). Energy balance at every step:
/// imbalance = friction loss to 1e-3 J (generalized), residual below 1e-6 of
/// the energy moved (basic, complex), at the report step and at half of it.
#[test]
fn every_model_converges_fourth_order_across_its_switches() {
    let Some(dir) =
        shared_data_dir_or_skip("every_model_converges_fourth_order_across_its_switches")
    else {
        return;
    };
    let refs: Vec<_> = [4, 8, 16, 32].iter().map(|&s| common::cc_reference(&dir, s)).collect();
    for act in thesis_designs() {
        let gains: Vec<f64> =
            refs.iter().map(|r| actuator::simulate::charge_gain(&act, r).unwrap()).collect();
        let diffs: Vec<f64> = gains.windows(2).map(|w| (w[0] - w[1]).abs()).collect();
        eprintln!(
            "{:?}: gains {gains:.10?}, |differences| {:.3e} {:.3e} {:.3e}, ratios {:.1} {:.1}",
            act.kind(),
            diffs[0],
            diffs[1],
            diffs[2],
            diffs[0] / diffs[1],
            diffs[1] / diffs[2]
        );
        // Below ~1e-10 C the differences are rounding, not truncation.
        for k in 0..2 {
            assert!(
                diffs[k + 1] < 1e-10 || diffs[k] / diffs[k + 1] > 10.0,
                "{:?}: differences {diffs:?}",
                act.kind()
            );
        }
        assert!(diffs[1] < 2e-5, "{:?}: BBO step vs report step {}", act.kind(), diffs[1]);
        for r in &refs[2..] {
            let s = simulate_stride(&act, r).unwrap().summary;
            if act.kind() == actuator::model::ModelKind::GeneralizedFriction {
                assert!((s.imbalance_without_friction_j - s.friction_loss_j).abs() < 1e-3);
            } else {
                assert!(s.energy_residual_j.abs() < 1e-6 * s.energy_moved_j, "{s:?}");
            }
        }
    }
}

/// The simulation imposes the reference's branch on each sub-step; the
/// plant's own choice of `eta` (the records) must agree with it at every
/// node of the Table V trial 1 stride (no node lies within the 1e-7 rad
/// tracking error of a switch instant).
#[test]
fn imposed_eta_branch_agrees_with_the_plants_own() {
    let Some(dir) = shared_data_dir_or_skip("imposed_eta_branch_agrees_with_the_plants_own") else {
        return;
    };
    let r = common::cc_reference(&dir, 16);
    let act = Actuator::generalized(DesignParams::table_v_trial(1).unwrap()).unwrap();
    let sim = simulate_stride(&act, &r).unwrap();
    let (mut switches, mut previous) = (0, None);
    for (n, eta) in sim.record.eta.iter().enumerate() {
        let (w, e6) = act.switching_factors(r.at_step(n)).unwrap().unwrap();
        let back = w * e6 >= 0.0;
        let expected = if back { 0.9 } else { 1.0 / 0.9 };
        assert!((eta - expected).abs() < 1e-12, "node {n}: plant eta {eta}, reference {expected}");
        switches += usize::from(previous.is_some_and(|p| p != back));
        previous = Some(back);
    }
    assert!(switches >= 4, "the stride switches eta {switches} times");
}

/// With exact tracking the plant's charge is the inversion's `sqrt(Q)`
/// (Appendix C), so the simulated charge gain must converge to the charge
/// of the inversion's own quadrature (C.8) as the step shrinks, fourth
/// order, for every model; and the ballscrew sizing load computed on the
/// reference before any simulation must be the simulated peak of (3.25).
#[test]
fn simulated_charge_converges_to_the_inversions() {
    let Some(dir) = shared_data_dir_or_skip("simulated_charge_converges_to_the_inversions") else {
        return;
    };
    use actuator::simulate::{charge_gain, inverted_charge_gain, peak_reference_axial_force};
    let refs: Vec<_> = [4, 8, 16, 32].iter().map(|&s| common::cc_reference(&dir, s)).collect();
    for act in thesis_designs() {
        let inverted = inverted_charge_gain(&act, &refs[3]).unwrap();
        // The quadrature itself is converged (Simpson on the split grid).
        let inverted_16 = inverted_charge_gain(&act, &refs[2]).unwrap();
        assert!((inverted - inverted_16).abs() < 1e-8, "{inverted} vs {inverted_16}");
        let errors: Vec<f64> =
            refs.iter().map(|r| (charge_gain(&act, r).unwrap() - inverted).abs()).collect();
        eprintln!(
            "{:?}: inversion {inverted:.10} C, |simulated - inverted| {errors:?}",
            act.kind()
        );
        assert!(errors[2] < 1e-6, "{:?}: {errors:?}", act.kind());
        for k in 0..3 {
            assert!(
                errors[k] > 10.0 * errors[k + 1],
                "{:?}: not fourth order {errors:?}",
                act.kind()
            );
        }
        let peak = peak_reference_axial_force(&act, &refs[2]).unwrap();
        let simulated_peak = simulate_stride(&act, &refs[2]).unwrap().summary.peak_axial_force_n;
        assert!((peak - simulated_peak).abs() < 1e-3, "{peak} vs {simulated_peak}");
    }
}
