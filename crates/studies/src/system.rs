//! The whole prosthesis (`docs/system.md`): the Chapter III regenerative
//! knee actuator inside the Chapter V closed loop
//! ([`controllers::knee_drive`]), the powered ankle on the same
//! supercapacitor, a battery holding the capacitor's voltage limits, many
//! consecutive strides until the capacitor's stride-to-stride change
//! settles, and the upper bound on what the knee can regenerate
//! ([`bound`]), on any trial.
//!
//! Strides: the trial's closed-loop stride (its reference, toe off to toe
//! off) is run again and again; each stride starts where the previous one
//! ended: joint positions and velocities, FSM state and the capacitor's
//! charge ([`Config::continuous_mechanics`]; the compensator `z` and the
//! contact's filter state start afresh, as at any stride's start). The
//! first stride starts at the reference's first sample. The run stops when
//! the capacitor's energy change of a stride differs from the previous
//! stride's by less than [`Config::settle_relative`] of the energy moved.

use actuator::model::Actuator;
use actuator::params::{ComplexFrictionParams, DesignParams, FixedParams};
use controllers::knee_drive::{
    AnkleDrive, DriveLedger, DriveSample, DriveState, KneeActuatorDrive, StorageLimits,
};
use controllers::stride::StrideRun;
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
use serde::Serialize;

use crate::chapter5::{StrideOptions, TrialStride, trial_stride};
use crate::trial::TrialSpec;
use crate::{Diagnostic, Severity, StudyError};

pub mod bound;
mod codesign;
mod output;
pub mod winter;

pub use output::{Summary, THESIS_COMPLEX_SHARE_OF_ANKLE};

pub use bound::{BoundMotor, RegenerationBound, regeneration_bound};

/// Which Chapter III model drives the knee.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum DriveModel {
    /// Basic (3.7)-(3.9), Table IV.
    Basic,
    /// Complex friction (3.12)-(3.14), Table IV, the preload 10 % of the
    /// stride's peak axial force (as Chapter III does).
    Complex,
    /// Generalized friction (3.20)-(3.22), Table IV (the default).
    #[default]
    Generalized,
}

impl DriveModel {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Basic => "basic",
            Self::Complex => "complex",
            Self::Generalized => "generalized",
        }
    }
}

/// The study's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The trial (default: the bundled CSU trial).
    pub trial: TrialSpec,
    /// Which of its strides and how the contact is fitted.
    pub stride: StrideOptions,
    /// The knee actuator's model.
    pub model: DriveModel,
    /// The knee actuator's design (default Table IV).
    pub design: DesignParams,
    /// Which Table XIV candidate (0 or 1) gives the knee and ankle gains.
    pub gains_candidate: usize,
    /// Largest `|u|` of the DC-DC stage (1 in the thesis).
    pub u_max: f64,
    /// Capacitor voltage limits as fractions of the initial voltage
    /// (default 0.5 and 1.5; `docs/system.md`).
    pub voltage_limits_fraction: (f64, f64),
    /// Most strides run.
    pub max_strides: usize,
    /// Settled when a stride's capacitor energy change differs from the
    /// previous one's by less than this share of the energy moved.
    pub settle_relative: f64,
    /// Also report the Chapter III designs on the CC stride (or the bundled
    /// knee stride without the shared data).
    pub chapter3_designs: bool,
    /// Each stride starts where the last ended (joint positions, velocities
    /// and FSM state); `false`: every stride starts the mechanics from the
    /// reference's first sample. The charge is carried over either way.
    pub continuous_mechanics: bool,
    /// Also run the co-design BBO on the closed-loop knee (`docs/system.md`).
    pub co_design: bool,
    /// Fewer strides and a coarser Chapter III grid (a smoke test).
    pub quick: bool,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            trial: TrialSpec::bundled(),
            stride: StrideOptions::default(),
            model: DriveModel::default(),
            design: DesignParams::table_iv(),
            gains_candidate: 1,
            u_max: 1.0,
            voltage_limits_fraction: (0.5, 1.5),
            max_strides: 20,
            settle_relative: 1e-6,
            chapter3_designs: true,
            continuous_mechanics: true,
            co_design: false,
            quick: false,
        }
    }
}

/// Largest speed of the Table I motor (Maxon RE 65) taken for the ankle's
/// gear ratio and the bound (rad/s): [`crate::chapter5::knee_drive::RE65_MAX_SPEED_RAD_PER_S`].
pub const MOTOR_MAX_SPEED_RAD_PER_S: f64 = crate::chapter5::knee_drive::RE65_MAX_SPEED_RAD_PER_S;

/// The factor on the Chapter V loop's tolerances the study integrates with.
pub const TOLERANCE_SCALE: f64 = 0.1;

/// One stride of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StrideEnergy {
    /// Stride number (1-based).
    pub stride: usize,
    /// The stride's energy ledger.
    pub ledger: DriveLedger,
    /// Capacitor voltage at the stride's start and end (V).
    pub voltage_start_v: f64,
    /// At its end (V).
    pub voltage_end_v: f64,
}

/// A Chapter III design on the Chapter III stride, against the bound.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignAgainstBound {
    /// Which design (table and model).
    pub design: String,
    /// Capacitor energy gain over the stride, open loop (J).
    pub regenerated_j: f64,
    /// The share of [`RegenerationBound::with_armature_loss_j`].
    pub fraction_of_bound: f64,
}

/// The study's result.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// `summary.json`.
    pub summary: output::Summary,
    /// Every stride's ledger.
    pub strides: Vec<StrideEnergy>,
    /// The last stride's loop record (the steady state's).
    #[serde(skip)]
    pub last_run: Option<StrideRun>,
    /// The last stride's drive samples.
    #[serde(skip)]
    pub last_samples: Vec<DriveSample>,
    /// The capacitor voltage at every recorded sample of every stride,
    /// `(time from the first stride's start, V)`.
    #[serde(skip)]
    pub voltage_trace: Vec<(f64, f64)>,
}

/// The knee actuator of `model` and `design`; the complex model's preload
/// from the stride's peak axial force `peak_axial_n`.
fn knee_actuator(
    model: DriveModel,
    design: DesignParams,
    peak_axial_n: f64,
) -> Result<Actuator, StudyError> {
    Ok(match model {
        DriveModel::Basic => Actuator::basic(design)?,
        DriveModel::Complex => Actuator::complex(
            design,
            ComplexFrictionParams::preload_from_peak_axial_force(peak_axial_n),
        )?,
        DriveModel::Generalized => Actuator::generalized(design)?,
    })
}

/// The run on the configured trial.
///
/// # Errors
/// Reading the trial, building its stride ([`trial_stride`], which reads
/// only the record around it), the drive's parameters, the Chapter III
/// stride.
pub fn run(config: &Config) -> Result<Report, StudyError> {
    let (stride, _) = trial_stride(&config.trial, &config.stride)?;
    run_on_stride(&stride, config)
}

/// The run on a Chapter V stride of any trial.
///
/// # Errors
/// As [`run`].
pub fn run_on_stride(stride: &TrialStride, config: &Config) -> Result<Report, StudyError> {
    let option =
        |option: &'static str, reason: &str| StudyError::Option { option, reason: reason.into() };
    let candidate = TABLE_XIV_CANDIDATES
        .get(config.gains_candidate)
        .ok_or_else(|| option("gains", "Table XIV has candidates 0 and 1"))?;
    let gains = SwitchedGains::repeated(*candidate, TABLE_XV_HIP)?;
    if config.max_strides == 0 {
        return Err(option("strides", "at least one stride"));
    }
    // The loop at a tenth of its Chapter V tolerances: the energy ledger then
    // closes to about 1e-7 of the energy moved (2.5e-6 at the default).
    let mut tight = stride.setup.clone();
    if let controllers::hip::Integration::Adaptive(tol) = tight.integration {
        tight.integration = controllers::hip::Integration::Adaptive(tol.scaled(TOLERANCE_SCALE));
    }
    let setup = &tight;
    let ideal = setup.simulate(&gains)?;
    let human = crate::chapter5::study::stride_knee_drive(stride)?;
    let actuator = knee_actuator(config.model, config.design, human.peak_axial_force_n)?;
    let mut drive = KneeActuatorDrive::new(actuator, setup.plant);
    drive.u_max = config.u_max;
    let q4 = setup.reference.velocities(3);
    let peak_ankle_speed = q4.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let gear_ratio = MOTOR_MAX_SPEED_RAD_PER_S / peak_ankle_speed.max(1e-9);
    drive.ankle = Some(AnkleDrive::table_i_motor(gear_ratio));
    let v0 = config.design.initial_voltage_v();
    let (lo, hi) = config.voltage_limits_fraction;
    drive.storage =
        Some(StorageLimits { min_voltage_v: lo * v0, max_voltage_v: hi * v0, band_v: 0.01 * v0 });
    let mut diagnostics = Vec::new();
    let mut strides: Vec<StrideEnergy> = Vec::new();
    let mut voltage_trace = Vec::new();
    let (mut last_run, mut last_samples) = (None, Vec::new());
    let mut settled_after = None;
    let max_strides = if config.quick { config.max_strides.min(3) } else { config.max_strides };
    let t = setup.reference.time_s();
    let period = t[t.len() - 1] - t[0];
    let mut start = None;
    for k in 1..=max_strides {
        let (run, driven) = setup.simulate_knee_drive_from(&gains, &drive, start.as_ref())?;
        let samples = driven.samples;
        if config.continuous_mechanics {
            start = driven.end;
        }
        if let Some(why) = &run.failure {
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "system_stride_failed",
                format!("stride {k} with the actuator in the loop failed: {why}"),
            ));
            break;
        }
        let (Some(&first), Some(&last)) = (samples.first(), samples.last()) else {
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "system_no_drive_samples",
                format!("stride {k}: the drive recorded no sample"),
            ));
            break;
        };
        if samples.len() != run.time_s.len() {
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "system_drive_samples_missing",
                format!(
                    "stride {k}: the actuator could not follow the knee at {} of {} samples",
                    run.time_s.len() - samples.len(),
                    run.time_s.len()
                ),
            ));
        }
        for s in &samples {
            voltage_trace.push(((k - 1) as f64 * period + s.t_s - t[0], s.capacitor_voltage_v));
        }
        strides.push(StrideEnergy {
            stride: k,
            ledger: DriveLedger::between(&first, &last),
            voltage_start_v: first.capacitor_voltage_v,
            voltage_end_v: last.capacitor_voltage_v,
        });
        drive.initial_charge_c = last.state(DriveState::Charge);
        last_run = Some(run);
        last_samples = samples;
        if let [.., a, b] = strides.as_slice() {
            let change = (b.ledger.capacitor_change_j - a.ledger.capacitor_change_j).abs();
            if change <= config.settle_relative * b.ledger.moved_j {
                settled_after = Some(k);
                break;
            }
        }
    }
    let chapter3 =
        if config.chapter3_designs { Some(output::chapter3_designs(config.quick)?) } else { None };
    let co_design = if config.co_design {
        codesign::co_design(stride, setup, &gains, &ideal, config)?
    } else {
        serde_json::json!(crate::report::not_computed("not asked for (--co-design)"))
    };
    let mut summary = output::summarize(&output::SummaryInput {
        stride,
        config,
        ideal: &ideal,
        last_run: last_run.as_ref(),
        last_samples: &last_samples,
        strides: &strides,
        settled_after,
        gear_ratio,
        storage: drive.storage,
        chapter3,
        diagnostics,
    });
    summary.co_design = co_design;
    Ok(Report { summary, strides, last_run, last_samples, voltage_trace })
}

/// The Table I motor with [`MOTOR_MAX_SPEED_RAD_PER_S`], for the bound.
pub fn table_i_bound_motor() -> BoundMotor {
    let m = FixedParams::table_i();
    BoundMotor {
        motor_constant_nm_per_a: m.motor_constant_nm_per_a,
        armature_resistance_ohm: m.armature_resistance_ohm,
        max_speed_rad_per_s: MOTOR_MAX_SPEED_RAD_PER_S,
    }
}
