//! Co-design, first half (`docs/system.md`): the BBO of Chapter III (Table
//! III space, cost (3.23), Table II settings) over the actuator design on
//! the closed-loop knee (the ideal-source loop's knee angle and torque)
//! instead of the human reference, compared with the thesis' Chapter III
//! design (Table V trial 1, generalized friction; also the BBO's one seeded
//! candidate) on both strides, and the optimum put back into the loop.

use actuator::design::{DesignProblem, design_from_values, values_from_design};
use actuator::model::{Actuator, Friction, GENERALIZED_SCREW_EFFICIENCY};
use actuator::params::DesignParams;
use actuator::reference::StrideReference;
use actuator::simulate::charge_gain;
use controllers::knee_drive::{DriveLedger, KneeActuatorDrive};
use controllers::stride::{StrideRun, StrideSetup};
use controllers::switched::SwitchedGains;
use evo_opt::{Bbo, BboSettings, MultiStartOptions};
use serde_json::{Value, json};

use super::{Config, DriveModel};
use crate::StudyError;
use crate::chapter5::TrialStride;
use crate::knee_stride::KneeStride;
use crate::report::not_computed;

/// Spline substeps of the co-design strides (as Chapter III's BBO grid).
const SUBSTEPS: usize = 8;

/// The knee stride of `time_s`, flexion `phi` and moment `moment`.
fn knee_reference(
    source: &str,
    time_s: &[f64],
    phi: Vec<f64>,
    moment: Vec<f64>,
) -> Result<StrideReference, StudyError> {
    let t0 = time_s[0];
    KneeStride {
        source: source.into(),
        comparable_with_thesis: false,
        time_s: time_s.iter().map(|t| t - t0).collect(),
        knee_angle_rad: phi,
        knee_moment_nm: moment,
    }
    .reference(SUBSTEPS)
}

/// The charge gain (C) of `design` on `reference`, or why not.
fn gain(friction: Friction, design: DesignParams, reference: &StrideReference) -> Value {
    let fixed = actuator::params::FixedParams::table_i();
    match Actuator::new(fixed, design, friction).and_then(|a| charge_gain(&a, reference)) {
        Ok(g) if g.is_finite() => json!(g),
        Ok(_) => json!(not_computed("infeasible on this stride")),
        Err(e) => json!(not_computed(&format!("infeasible on this stride: {e}"))),
    }
}

/// The co-design study: see the module doc.
///
/// # Errors
/// Building the strides' references, the BBO settings, the loop's set-up.
pub(super) fn co_design(
    stride: &TrialStride,
    setup: &StrideSetup,
    gains: &SwitchedGains,
    ideal: &StrideRun,
    config: &Config,
) -> Result<Value, StudyError> {
    if ideal.failure.is_some() || ideal.q[2].is_empty() {
        return Ok(json!(not_computed("the ideal-source loop failed on this stride")));
    }
    let t = &ideal.time_s;
    let closed = knee_reference(
        "closed-loop knee",
        t,
        ideal.q[2]
            .iter()
            .map(|&q| controllers::knee_drive::convention::knee_flexion_of_robot_rad(q))
            .collect(),
        ideal.u[2]
            .iter()
            .map(|&u| controllers::knee_drive::convention::knee_moment_of_robot_torque_nm(u))
            .collect(),
    )?;
    let human = knee_reference(
        "human knee",
        setup.reference.time_s(),
        stride.knee_flexion_rad.clone(),
        stride.knee_moment_nm.clone(),
    )?;
    let friction = match config.model {
        DriveModel::Basic => Friction::None,
        DriveModel::Complex | DriveModel::Generalized => {
            Friction::Generalized { efficiency: GENERALIZED_SCREW_EFFICIENCY }
        }
    };
    let settings = if config.quick {
        BboSettings { population_size: 40, generations: 20, ..BboSettings::thesis_actuator() }
    } else {
        BboSettings::thesis_actuator()
    };
    let problem = DesignProblem::new(closed.clone(), friction)?;
    // The thesis' design is one of the initial candidates: with the elites
    // kept, the optimum is at least as good on the closed-loop knee.
    let thesis = DesignParams::table_v_trial(1).unwrap_or_else(DesignParams::table_iv);
    let options = MultiStartOptions {
        initial_candidates: vec![values_from_design(&thesis)],
        ..MultiStartOptions::with_seeds(vec![1])
    };
    let runs = evo_opt::multi_start(&Bbo::new(settings.clone())?, &problem, &options)?;
    let best = runs.best();
    let optimum = design_from_values(&best.result.best_values);
    let in_loop = if best.result.best_cost.is_finite() {
        let actuator = Actuator::new(actuator::params::FixedParams::table_i(), optimum, friction)?;
        let mut drive = KneeActuatorDrive::new(actuator, setup.plant);
        drive.u_max = config.u_max;
        match setup.simulate_with_knee_drive(gains, &drive) {
            Ok((run, samples)) if run.failure.is_none() && samples.len() >= 2 => {
                let l = DriveLedger::between(&samples[0], &samples[samples.len() - 1]);
                json!({
                    "knee_regenerated_J": l.knee_regenerated_j,
                    "knee_armature_loss_J": l.knee_armature_j,
                    "knee_friction_loss_J": l.knee_friction_j,
                    "q3_rms_rad": run.cost.q3_rms_rad,
                    "max_abs_u": samples.iter().map(|s| s.modulus_u.abs()).fold(0.0, f64::max),
                })
            }
            Ok((run, _)) => json!(not_computed(&format!(
                "the loop with the optimum failed: {}",
                run.failure.map_or("no samples".into(), |f| f.to_string())
            ))),
            Err(e) => json!(not_computed(&format!("the loop with the optimum: {e}"))),
        }
    } else {
        json!(not_computed("the BBO found no feasible design on the closed-loop knee"))
    };
    Ok(json!({
        "model": if friction == Friction::None { "basic" } else { "generalized" },
        "bbo": { "population": settings.population_size, "generations": settings.generations, "seed": 1 },
        "optimum": format!("{optimum:?}"),
        "optimum_charge_gain_C": { "closed_loop_knee": gain(friction, optimum, &closed), "human_knee": gain(friction, optimum, &human) },
        "table_v_trial_1_charge_gain_C": { "closed_loop_knee": gain(friction, thesis, &closed), "human_knee": gain(friction, thesis, &human) },
        "optimum_in_the_loop": in_loop,
    }))
}
