//! The first things a user does with a trial, one call each: the robot
//! reference (Ch. II), the charge one actuator design regenerates on the
//! trial's knee stride (Ch. III), the contact model fitted to a stride
//! (Ch. IV), and a closed-loop stride with a set of gains (Ch. V).
//!
//! Each takes a [`TrialSpec`] (any reader, body mass, side, markers, gap
//! limit) and runs the same steps as the chapter studies, so that a call
//! and `reproduce chapterN` give the same numbers.
//!
//! ```no_run
//! use studies::tasks;
//! use studies::trial::TrialSpec;
//! let trial = TrialSpec::file("my_trial.txt", 71.5);
//! let robot = tasks::reference(&trial)?;
//! let design = actuator::model::Actuator::basic(actuator::params::DesignParams::table_iv())?;
//! let charge = tasks::charge_of_design(&trial, None, &design)?;
//! println!("{} samples; charge gain {:.4} C", robot.reference.time_s.len(), charge.simulation.summary.charge_gain_c);
//! # Ok::<(), studies::StudyError>(())
//! ```

use actuator::model::Actuator;
use actuator::simulate::{StrideSimulation, simulate_stride};
use controllers::stride::StrideRun;
use controllers::switched::SwitchedGains;

use crate::chapter5::{StrideOptions, TrialStride, trial_stride};
use crate::knee_stride::{KneeStride, knee_stride_of_trial};
use crate::pipeline::{RobotReference, robot_reference_of};
use crate::trial::{TrialSpec, load};
use crate::{Diagnostic, StudyError};

/// RK4 substeps per stride sample of the Chapter III report simulations.
pub const CHARGE_SUBSTEPS: usize = crate::chapter3::REPORT_SUBSTEPS;

/// Chapter II: the trial's hip-robot reference (q, q', q'' of the four
/// joints) with its IK, the subject's leg and robot, and heel/toe
/// kinematics ([`robot_reference_of`]).
///
/// # Errors
/// The trial's reading errors; a marker gap left unfilled
/// ([`crate::trial::LoadedTrial::require_complete`]); the pipeline's.
pub fn reference(trial: &TrialSpec) -> Result<RobotReference, StudyError> {
    let loaded = load(trial)?;
    loaded.require_complete()?;
    Ok(robot_reference_of(&loaded)?)
}

/// What [`charge_of_design`] gives.
#[derive(Debug, Clone)]
pub struct ChargeOfDesign {
    /// The knee stride (time, knee angle, knee moment) it ran on.
    pub stride: KneeStride,
    /// The open-loop simulation: per-step outputs and totals
    /// (`summary.charge_gain_c`, energies, tracking).
    pub simulation: StrideSimulation,
    /// Strides left out for marker gaps, and other findings.
    pub diagnostics: Vec<Diagnostic>,
}

/// Chapter III: the knee stride of the trial's inverse dynamics (heel
/// strike to heel strike, the first usable one or `stride`, 1-based) and
/// `actuator`'s open-loop simulation on it (u-inversion, energy accounting).
///
/// # Errors
/// As [`knee_stride_of_trial`]; the actuator's infeasibility or
/// integration errors.
pub fn charge_of_design(
    trial: &TrialSpec,
    stride: Option<usize>,
    actuator: &Actuator,
) -> Result<ChargeOfDesign, StudyError> {
    let (stride, mut diagnostics) = knee_stride_of_trial(trial, stride)?;
    let simulation = simulate_stride(actuator, &stride.reference(CHARGE_SUBSTEPS)?)?;
    if simulation.summary.charge_gain_c <= 0.0 {
        diagnostics.push(Diagnostic::new(
            crate::Severity::Warning,
            "design_loses_charge",
            format!(
                "the design loses charge on this stride ({:.5} C)",
                simulation.summary.charge_gain_c
            ),
        ));
    }
    Ok(ChargeOfDesign { stride, simulation, diagnostics })
}

/// Chapter IV/V: the novel contact model fitted to the trial's toe-off to
/// toe-off stride (Table VII PSO, seeds polished by Nelder-Mead, heel
/// leveling per `options`), with everything else of the Chapter V set-up
/// ([`trial_stride`], which reads only the record around the stride):
/// `contact_params`, `contact_cost_n` (RMS
/// vertical-GRF error, N), `heel_offset_m`, `belt_surface_velocity_m_per_s`.
///
/// # Errors
/// As [`trial_stride`].
pub fn contact_fit(trial: &TrialSpec, options: &StrideOptions) -> Result<TrialStride, StudyError> {
    Ok(trial_stride(trial, options)?.0)
}

/// Chapter V: the closed-loop stride of the trial (plant, fitted contact,
/// reference, FSM) run with `gains`: its trajectories, torques, FSM
/// switches, cost (5.21) terms and failure, if any.
///
/// # Errors
/// As [`trial_stride`]; the controller's set-up errors.
pub fn closed_loop_stride(
    trial: &TrialSpec,
    options: &StrideOptions,
    gains: &SwitchedGains,
) -> Result<(TrialStride, StrideRun), StudyError> {
    let (stride, _) = trial_stride(trial, options)?;
    let run = stride.setup.simulate(gains)?;
    Ok((stride, run))
}
