//! Thesis Tables IV and V on the thesis' own Cleveland Clinic stride
//! (READING-NOTES; `REGEN_LEG_DATA_DIR` required, skipped on a fresh clone).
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

/// A design the BBO found before the tracking guard existed (seed 3 of the
/// generalized trials): `theta2` near pi makes `G` and `dG/dphi` large, the
/// open-loop plant is unstable (the knee leaves the reference at ~0.35 s
/// whatever the step, h = 4.2 ms .. 0.26 ms) and the simulated "gain" was
/// +51.7 C at the BBO step and -10.2 C at h/2. The cost must reject it.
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
/// reports at 16. Basic model: the charge gain agrees to 1e-5 C (RK4 is
/// fourth order on the knot-aligned grid; measured 2.6e-6 C). Generalized
/// model: the eta switch falls inside steps, so convergence is only first
/// order there; measured 1.8e-4 C (0.3 %), bound 5e-4 C. Either is far
/// below the spread between BBO trials.
#[test]
fn bbo_step_charge_gain_matches_report_step() {
    let Some(dir) = shared_data_dir_or_skip("bbo_step_charge_gain_matches_report_step") else {
        return;
    };
    let (coarse, fine) = (common::cc_reference(&dir, 8), common::cc_reference(&dir, 16));
    for (act, tol) in [
        (Actuator::basic(DesignParams::table_iv()).unwrap(), 1e-5),
        (Actuator::generalized(DesignParams::table_v_trial(1).unwrap()).unwrap(), 5e-4),
    ] {
        let a = actuator::simulate::charge_gain(&act, &coarse).unwrap();
        let b = actuator::simulate::charge_gain(&act, &fine).unwrap();
        eprintln!("{:?}: h = 2.08 ms {a:.9} C, h = 1.04 ms {b:.9} C", act.kind());
        assert!((a - b).abs() < tol, "{:?}: {a} vs {b}", act.kind());
    }
}
