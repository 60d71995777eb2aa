//! Computed-torque tracking of the **bundled reference trajectories**: the
//! CSU walking trial shipped in `fixtures/` taken through `gait-data`'s
//! thesis pipeline (subject dimensions from the walking trial, 2-D marker IK
//! by Levenberg–Marquardt, §2.2.3 alignment to the robot frame, §2.2.4
//! decimation by 3 and not-a-knot spline), with the robot's link lengths and
//! foot set to the subject's (thesis §5.1).
//!
//! The reference `q_d(t)` is the §2.2.4 spline itself (fitted to the kept
//! samples, evaluated with its first and second derivatives at any `t`), so
//! `q_d''` is continuous and piecewise linear. With `u` from the model's
//! inverse dynamics along `q_d` (no contact), the exact solution is `q_d`;
//! the simulated error is RK4's global error (the jumps of `q_d'''` at the
//! 30 ms knots could lower its order; measured: the error still drops ~20x
//! per halving). Checked over a 1.2 s window (more than one stride of the
//! trial): error below 1e-7 (m, rad) at 1 ms and shrinking by more than 8x
//! when the step halves; the closed-loop computed-torque variant stays below
//! 1e-8.

use gait_data::alignment::{AlignmentOptions, ReferenceTrajectories, align};
use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
use gait_data::foot::RobotLeg;
use gait_data::ik::{IkMethod, InitialGuess, MarkerModel, WalkingDirection, solve_trial};
use gait_data::readers::csu::read_csu_trial;
use gait_data::resample::THESIS_DECIMATION_FACTOR;
use gait_data::spline::{PiecewisePolynomial, spline};
use gait_data::subject::{LegMarkers, SubjectDimensions};
use hiprobot_dynamics::ground::NoContact;
use hiprobot_dynamics::simulate::{ControlFn, ControlInput, Simulation, SimulationConfig};
use hiprobot_dynamics::{FootGeometry, HipRobotParams, LinkLengths, RobotModel, SlideFriction};
use nalgebra::Vector4;

/// The reference as splines: `[q_j, q_j', q_j'']` per joint.
struct Reference {
    splines: Vec<[PiecewisePolynomial; 3]>,
    t_start: f64,
}

impl Reference {
    fn at(&self, t: f64) -> (Vector4<f64>, Vector4<f64>, Vector4<f64>) {
        let e = |j: usize, d: usize| self.splines[j][d].evaluate(t);
        (
            Vector4::new(e(0, 0), e(1, 0), e(2, 0), e(3, 0)),
            Vector4::new(e(0, 1), e(1, 1), e(2, 1), e(3, 1)),
            Vector4::new(e(0, 2), e(1, 2), e(2, 2), e(3, 2)),
        )
    }
}

fn bundled() -> (HipRobotParams, Reference) {
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG)
        .unwrap_or_else(|e| panic!("{e}"));
    let (markers, _) =
        LegMarkers::from_trial_complete_frames(&trial, "R").unwrap_or_else(|e| panic!("{e}"));
    let dims =
        SubjectDimensions::from_walking(&markers).unwrap_or_else(|e| panic!("{e}")).dimensions;
    let direction = WalkingDirection::detect(&markers);
    let model = MarkerModel::new(&dims, direction).unwrap_or_else(|e| panic!("{e}"));
    let ik = solve_trial(
        &model,
        &markers,
        &IkMethod::levenberg_marquardt(),
        InitialGuess::ThesisStanding,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let aligned =
        align(&ik, direction, AlignmentOptions::lab_origin()).unwrap_or_else(|e| panic!("{e}"));
    let reference = ReferenceTrajectories::from_aligned(&aligned, THESIS_DECIMATION_FACTOR)
        .unwrap_or_else(|e| panic!("{e}"));
    let splines = reference
        .joints
        .iter()
        .map(|sig| {
            let x: Vec<f64> = sig.site_indices.iter().map(|&i| sig.time_s[i]).collect();
            // The spline interpolates the kept samples: its value there is the
            // aligned IK sample itself.
            let y: Vec<f64> = sig.site_indices.iter().map(|&i| sig.position[i]).collect();
            let p = spline(&x, &y).unwrap_or_else(|e| panic!("{e}"));
            let v = p.derivative();
            let a = v.derivative();
            // The spline is the one gait-data evaluated: same values at the samples.
            for (k, &t) in sig.time_s.iter().enumerate().step_by(7) {
                assert!((p.evaluate(t) - sig.position[k]).abs() < 1e-9);
                assert!(
                    (a.evaluate(t) - sig.acceleration[k]).abs()
                        < 1e-6 * (1.0 + sig.acceleration[k].abs())
                );
            }
            [p, v, a]
        })
        .collect();
    let leg = RobotLeg::from_dimensions(&dims).unwrap_or_else(|e| panic!("{e}"));
    let params = HipRobotParams::table_x(
        LinkLengths {
            thigh_m: leg.thigh_length_m,
            shank_m: leg.shank_length_m,
            foot_m: dims.foot_length_m,
        },
        FootGeometry {
            heel_distance_m: leg.foot.heel_distance_m,
            toe_distance_m: leg.foot.toe_distance_m,
            sole_height_m: leg.foot.sole_height_m,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    (params, Reference { splines, t_start: reference.time_s[0] })
}

fn max_error(params: HipRobotParams, r: &Reference, step_s: f64, closed_loop: bool) -> f64 {
    let m = RobotModel::new(params, SlideFriction::smoothed_default())
        .unwrap_or_else(|e| panic!("{e}"));
    let t0 = r.t_start + 1.0;
    let ctl = ControlFn(|i: &ControlInput<'_>| {
        let (q, qd, qdd) = r.at(i.t);
        if closed_loop {
            let a = qdd + (qd - i.qd) * 40.0 + (q - i.q) * 400.0;
            m.inverse_dynamics(i.q, i.qd, &a, &Vector4::zeros())
        } else {
            m.inverse_dynamics(&q, &qd, &qdd, &Vector4::zeros())
        }
    });
    let mut sim = Simulation::new(m, NoContact, ctl);
    let (q0, qd0, _) = r.at(t0);
    let cfg = SimulationConfig { step_s, duration_s: 1.2, record_every: 1 };
    let rec = sim.run(t0, &q0, &qd0, &cfg).unwrap_or_else(|e| panic!("{e}"));
    rec.samples.iter().map(|s| (Vector4::from(s.q) - r.at(s.t).0).amax()).fold(0.0, f64::max)
}

#[test]
fn bundled_reference_is_reproduced_to_integration_accuracy() {
    let (params, r) = bundled();
    eprintln!(
        "subject: l2 {:.4} m, l3 {:.4} m, l4 {:.4} m, aH {:.4}, aT {:.4}, ah {:.4} m",
        params.lengths.thigh_m,
        params.lengths.shank_m,
        params.lengths.foot_m,
        params.foot.heel_distance_m,
        params.foot.toe_distance_m,
        params.foot.sole_height_m
    );
    let e2 = max_error(params, &r, 2e-3, false);
    let e1 = max_error(params, &r, 1e-3, false);
    let ec = max_error(params, &r, 1e-3, true);
    eprintln!(
        "bundled reference, open loop: {e2:e} (2 ms), {e1:e} (1 ms), ratio {:.1}; closed loop {ec:e}",
        e2 / e1
    );
    assert!(e1 < 1e-7, "open-loop error {e1:e}");
    assert!(e2 / e1 > 8.0, "convergence ratio {}", e2 / e1);
    assert!(ec < 1e-8, "closed-loop error {ec:e}");
}
