//! Why thesis Table V trial 2 (lead 2 mm/rev, printed 0.060 C) is infeasible
//! in our generalized-friction model, on the thesis' CC stride
//! (`REGEN_LEG_DATA_DIR` required, skipped on a fresh clone). See
//! `docs/chapter3.md`, "Table V trial 2".
//!
//! The finding is kinematic, not a matter of friction: the reference motor
//! speed `theta_m' = phi_k' / (G l)` (3.7) is the same in all three models,
//! and with trial 2's printed `a = 0.091 m` and `l = 2 mm/rev` the
//! transmission `G l` is 3.6 times smaller than in the other four trials
//! (which all have `G l = 1.33e-2 .. 1.35e-2` at t = 0, `lead / a = 82-83
//! (mm/rev)/m`). The back-EMF `alpha theta_m'` alone is then twice the
//! capacitor voltage `q_C0 / C` at t = 0 (and 4 times it at 0.77 s), so no
//! choice of `eta` and no handling of t = 0 brings `|u|` to 1.
//!
//! The hand formulas below use only the reference sample (gait-data's
//! splines) and the printed equations: `b` by the law of cosines (c = 0),
//! `G = b / (a d |sin(theta2)|)` (3.6), `dG/dphi` by a central difference of
//! that `G`, (3.7) differentiated for the motor acceleration, and (C.9) with
//! (3.21). They were cross-checked by an independent script
//! (`examples/table_v_hand_check.py`: SciPy's not-a-knot spline, same
//! formulas), which prints u(0) = 2.1112, back-EMF / V_C = 2.0001 and
//! G l = 3.7500e-3 for trial 2.

mod common;

use actuator::model::Actuator;
use actuator::params::DesignParams;
use actuator::reference::KneeSample;
use actuator::simulate::simulate_stride;
use actuator::{ActuatorError, Infeasibility};
use gait_data::data_dirs::shared_data_dir_or_skip;
use std::f64::consts::PI;

/// Table I (alpha N m/A, R ohm, J_m kg m^2, m kg), restated here so the hand
/// formulas do not read the code under test.
const ALPHA: f64 = 0.054;
const R: f64 = 0.0821;
const J_M: f64 = 1.29e-4;
const M_NUT: f64 = 2.1;

/// Hand-derived inversion terms at one reference sample.
struct Hand {
    /// Transmission `G l` (rad per rad of motor).
    g_l: f64,
    /// Back-EMF over the capacitor voltage, `alpha theta_m' C / q_C0`.
    emf_over_vc: f64,
    /// `u = w / q_C0`, (C.9) with (3.21), for a given `eta`.
    u_for_eta: [f64; 3],
    /// The same with `eta` from the sign of the power through the screw.
    u: f64,
}

fn hand(d: &DesignParams, s: &KneeSample) -> Hand {
    let l = d.lead_mm_per_rev * 1e-3 / (2.0 * PI);
    let (a, dd) = (d.link_a_m, d.link_d_m);
    let g_of = |phi: f64| {
        let theta2 = PI - d.phi_l_rad - phi;
        let b = (a * a + dd * dd - 2.0 * a * dd * theta2.cos()).sqrt();
        b / (a * dd * theta2.sin().abs())
    };
    let phi = s.knee_angle_rad;
    let g = g_of(phi);
    let h = 1e-6;
    let dg = (g_of(phi + h) - g_of(phi - h)) / (2.0 * h);
    let dphi = s.knee_velocity_rad_per_s;
    let omega = dphi / (g * l);
    let accel = (s.knee_acceleration_rad_per_s2 - dphi * dphi * dg / g) / (g * l);
    let force = g * (s.knee_moment_nm - d.spring_stiffness_nm_per_rad * phi);
    let u_of = |eta: f64| {
        let j = J_M + M_NUT * eta * l * l;
        d.capacitance_f / ALPHA * R * (j * accel - eta * l * force + ALPHA * ALPHA / R * omega)
            / d.initial_charge_c
    };
    let back = (force - M_NUT * l * accel) * omega >= 0.0;
    Hand {
        g_l: g * l,
        emf_over_vc: ALPHA * omega * d.capacitance_f / d.initial_charge_c,
        u_for_eta: [u_of(0.9), u_of(1.0), u_of(1.0 / 0.9)],
        u: u_of(if back { 0.9 } else { 1.0 / 0.9 }),
    }
}

fn trial(n: usize) -> DesignParams {
    DesignParams::table_v_trial(n).unwrap()
}

/// u at t = 0 for trial 2: the hand value (2.1112, also from the independent
/// script), the code's inversion, and the first infeasibility of the stride
/// simulation agree; every `eta` (0.9, the thesis' initial 1, 1/0.9) gives
/// |u| > 2.1, because the back-EMF alone is 2.000 V_C.
#[test]
fn trial_2_converter_ratio_at_t0_matches_the_hand_derivation() {
    let Some(dir) = shared_data_dir_or_skip("trial_2_converter_ratio_at_t0") else {
        return;
    };
    let r = common::cc_reference(&dir, 16);
    let d = trial(2);
    let s0 = r.at_step(0);
    let hd = hand(&d, s0);
    assert!((hd.u - 2.1112).abs() < 1e-3, "hand u(0) = {}", hd.u);
    assert!((hd.emf_over_vc - 2.0001).abs() < 1e-3, "back-EMF / V_C = {}", hd.emf_over_vc);
    for u in hd.u_for_eta {
        assert!(u > 2.1, "u(0) = {u} for some eta");
    }
    // The code's (C.9) at the same sample: 1e-6 relative (the hand dG/dphi is
    // a central difference, error ~1e-10 relative).
    let act = Actuator::generalized(d).unwrap();
    let code_u = act.inversion_terms(s0).unwrap().u_times_charge_c / d.initial_charge_c;
    eprintln!(
        "trial 2 at t = 0: hand u {:.6}, code u {code_u:.6}, back-EMF / V_C {:.5}, u at eta 0.9 / 1 / 1/0.9 {:?}",
        hd.u, hd.emf_over_vc, hd.u_for_eta
    );
    assert!((code_u - hd.u).abs() < 1e-6 * hd.u, "code {code_u} vs hand {}", hd.u);
    // The simulation stops at t = 0 with that |u|.
    match simulate_stride(&act, &r) {
        Err(ActuatorError::Infeasible(Infeasibility::ConverterRatioOutOfRange {
            time_s,
            u_abs,
        })) => {
            assert!(time_s.abs() < 1e-12, "first violation at {time_s} s");
            assert!((u_abs - hd.u).abs() < 1e-6 * hd.u, "simulated |u| {u_abs} vs hand {}", hd.u);
        }
        other => panic!("trial 2 should violate |u| <= 1 at t = 0, got {other:?}"),
    }
}

/// The transmission `G l` at t = 0 (hand formula): 1.33e-2 .. 1.35e-2 for
/// trials 1, 3, 4, 5 (printed leads 5, 5, 5.08, 3 mm/rev with a = 0.061,
/// 0.061, 0.062, 0.036 m), 3.750e-3 for trial 2; so trial 2's motor runs
/// 3.6 times faster for the same knee motion.
#[test]
fn trial_2_transmission_is_off_the_other_trials_by_a_factor_3_6() {
    let Some(dir) = shared_data_dir_or_skip("trial_2_transmission") else {
        return;
    };
    let r = common::cc_reference(&dir, 16);
    let s0 = r.at_step(0);
    for n in [1, 3, 4, 5] {
        let g_l = hand(&trial(n), s0).g_l;
        eprintln!("trial {n}: G l at t = 0 = {g_l:.5e}");
        assert!((1.33e-2..=1.35e-2).contains(&g_l), "trial {n}: G l = {g_l}");
        assert!(hand(&trial(n), s0).u.abs() < 0.62, "trial {n} at t = 0");
    }
    let g_l2 = hand(&trial(2), s0).g_l;
    eprintln!("trial 2: G l at t = 0 = {g_l2:.5e}");
    assert!((g_l2 - 3.750e-3).abs() < 1e-6, "trial 2: G l = {g_l2}");
    assert!(1.33e-2 / g_l2 > 3.5);
}

/// The friction loss of the generalized model does not depend on the lead,
/// `C` or `q_C0`: with exact tracking the power through the screw is
/// `e6 l theta_m' = (M_k - K phi_k) phi_k' - m b' b''`, a function of `K` and
/// the geometry only. So it can be compared with the thesis for trial 2 at a
/// diagnostic `q_C0` four times larger (`V_C` x 4, |u| < 1; outside Table III,
/// for this check only). The printed trials 1, 3, 4, 5 reproduce their
/// printed friction (9.67, 9.66, 9.66, 9.53 J) to 0.012 J; trial 2's printed
/// geometry gives 9.528 J against 9.58 J printed, 0.05 J off, at leads 2 and
/// 6.35 alike (to 1e-4 J).
#[test]
fn friction_loss_is_lead_independent_and_flags_trial_2_geometry() {
    let Some(dir) = shared_data_dir_or_skip("friction_loss_flags_trial_2") else {
        return;
    };
    let r = common::cc_reference(&dir, 16);
    let friction = |d: DesignParams| {
        let diagnostic = DesignParams { initial_charge_c: 4.0 * d.initial_charge_c, ..d };
        simulate_stride(&Actuator::generalized(diagnostic).unwrap(), &r)
            .unwrap()
            .summary
            .friction_loss_j
    };
    for (n, printed) in [(1, 9.67), (3, 9.66), (4, 9.66), (5, 9.53)] {
        let f = friction(trial(n));
        eprintln!("trial {n}: friction loss {f:.4} J (thesis {printed} J)");
        assert!((f - printed).abs() < 0.012, "trial {n}: friction {f} J, thesis {printed} J");
    }
    let f2 = friction(trial(2));
    let f2_lead = friction(DesignParams { lead_mm_per_rev: 6.35, ..trial(2) });
    eprintln!(
        "trial 2: friction loss {f2:.4} J at lead 2, {f2_lead:.4} J at lead 6.35 (thesis 9.58 J)"
    );
    assert!((f2 - f2_lead).abs() < 1e-4, "lead 2: {f2} J, lead 6.35: {f2_lead} J");
    assert!((f2 - 9.528).abs() < 2e-3, "trial 2 friction {f2} J");
    assert!(9.58 - f2 > 0.04, "trial 2 friction {f2} J vs thesis 9.58 J");
}

/// The printed outputs of trial 2 (0.060 C, 1.92 J, 9.58 J) are reachable at
/// lead 2 mm/rev with the printed C, K, d, q_C0: with `a = 0.0235 m` and
/// `phi_l = 1.22 rad` (the best feasible point of a grid search over those two,
/// `examples/table_v_hand_check.py`; `a` scaled like the other trials' `lead /
/// a = 82`) the design is feasible and charges 0.0601 C. A demonstration that
/// the row's geometry, not the model, is what fails; not a reconstruction of
/// the thesis' design.
#[test]
fn trial_2_outputs_are_reachable_at_lead_2_with_a_smaller_link_a() {
    let Some(dir) = shared_data_dir_or_skip("trial_2_outputs_reachable") else {
        return;
    };
    let r = common::cc_reference(&dir, 16);
    let d = DesignParams { link_a_m: 0.0235, phi_l_rad: 1.22, ..trial(2) };
    let s = simulate_stride(&Actuator::generalized(d).unwrap(), &r).unwrap().summary;
    eprintln!(
        "trial 2 with a = 0.0235 m, phi_l = 1.22 rad: {:.5} C, {:.4} J, friction {:.4} J, max |u| {:.4}",
        s.charge_gain_c, s.capacitor_energy_gain_j, s.friction_loss_j, s.max_abs_converter_ratio
    );
    assert!(s.max_abs_converter_ratio <= 1.0);
    assert!((s.charge_gain_c - 0.060).abs() < 0.02 * 0.060, "{} C", s.charge_gain_c);
    assert!(
        (s.capacitor_energy_gain_j - 1.92).abs() < 0.02 * 1.92,
        "{} J",
        s.capacitor_energy_gain_j
    );
    assert!((s.friction_loss_j - 9.58).abs() < 0.01, "{} J", s.friction_loss_j);
}
