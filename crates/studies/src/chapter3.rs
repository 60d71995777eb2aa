//! Chapter III: the regenerative crank-slider knee actuator, simulated at the
//! thesis' parameters and designed by BBO (thesis Ch. III), on any knee stride.
//!
//! The input stride ([`StrideSource`]): a user's CSV
//! ([`crate::knee_stride::read_user_csv`]), the knee stride of a trial's
//! inverse dynamics ([`crate::knee_stride::knee_stride_from_trial`]: any
//! reader, first complete heel-strike stride by default), the thesis' own
//! Cleveland Clinic stride (the only input the thesis' numbers can be
//! compared with), or [`StrideSource::Auto`]: the CC stride when the shared
//! data folder is set (`REGEN_LEG_DATA_DIR`), otherwise the first heel-strike
//! stride of the bundled CSU trial. Every source reaches the actuator
//! through one bridge, [`crate::knee_stride::KneeStride::reference`].
//!
//! Runs: the basic model at Table IV; the complex-friction model at Table IV
//! with the preload 10 % of the basic model's peak axial force (3.25); the
//! generalized model at Table V trial 1; five seeded BBO trials of the basic
//! model (Table II settings, seeds N..N+4) and the complex model at the best
//! of them; five seeded BBO trials of the generalized model; five of the
//! complex model with its screw sized per candidate (not in the thesis,
//! [`DesignProblem::complex_sized`]). The fifteen trials run in parallel
//! across trials (one per core; each trial is bit-identical whatever the
//! scheduling). [`Config::quick`] shrinks the BBO to 40 x 20 and the polishes
//! to 100 evaluations (a smoke test).
//!
//! What the run finds doubtful is in [`Summary::diagnostics`] and on
//! stderr: a design that loses charge over the stride (charge gain <= 0,
//! `design_loses_charge`), a thesis design infeasible on this stride
//! (`design_infeasible`), strides of an input trial left out for a marker
//! gap. A stride too short for the study is an error
//! ([`crate::knee_stride::KneeStrideError::TooShort`]).
//!
//! # Example
//! ```no_run
//! use studies::chapter3::{Config, run};
//! let report = run(&Config { quick: true, ..Config::bundled() })?;
//! println!("Table IV charge gain {:?} C", report.summary.basic_table_iv.charge_gain_c);
//! report.write(std::path::Path::new("out/chapter3"))?;
//! # Ok::<(), studies::StudyError>(())
//! ```

use std::path::{Path, PathBuf};
use std::time::Instant;

use actuator::ActuatorError;
use actuator::design::{DesignProblem, Polished, values_from_design};
use actuator::model::{Actuator, Friction, GENERALIZED_SCREW_EFFICIENCY};
use actuator::params::{ComplexFrictionParams, DesignParams};
use actuator::reference::StrideReference;
use actuator::simulate::{StrideSimulation, StrideSummary, simulate_stride};
use evo_opt::{Bbo, BboSettings, MultiStartOptions, OptimizationResult, ProgressLog};
use gait_data::data_dirs::shared_data_dir_checked;
use gait_data::readers::orthotrak::read_cc_knee_stride;
use serde::{Deserialize, Serialize};

use crate::knee_stride::{KneeStride, knee_stride_from_trial, read_user_csv};
use crate::report::{CsvTable, Figure, LinePlot};
use crate::trial::{TrialSpec, load};
use crate::{Diagnostic, Severity, StudyError};

/// RK4 steps per data interval for the reported simulations (h = 1.04 ms at 60 Hz).
pub const REPORT_SUBSTEPS: usize = 16;
/// RK4 steps per data interval inside the BBO (h = 2.08 ms at 60 Hz): the
/// charge gain differs from the h/8 value by ~1e-6 C (see docs/chapter3.md);
/// every optimum is re-simulated at [`REPORT_SUBSTEPS`].
pub const BBO_SUBSTEPS: usize = 8;
/// Nelder-Mead polish budget per BBO optimum (evaluations; not in the thesis).
pub const POLISH_EVALUATIONS: usize = 4000;
/// The polish budget of [`Config::quick`] (a smoke test).
pub const QUICK_POLISH_EVALUATIONS: usize = 100;
/// Seeded BBO trials per model.
pub const TRIALS: u64 = 5;

/// Table V trial 1 (a constant row of the table).
const TABLE_V_TRIAL_1: DesignParams = match DesignParams::table_v_trial(1) {
    Some(d) => d,
    None => panic!("Table V has a trial 1"),
};

/// Where Chapter III's knee stride comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum StrideSource {
    /// The thesis' CC stride when `REGEN_LEG_DATA_DIR` is set, otherwise the
    /// first heel-strike stride of the bundled CSU trial.
    Auto,
    /// The thesis' CC stride from the shared data folder.
    ThesisCc,
    /// A user's CSV ([`crate::knee_stride::read_user_csv`]).
    Csv {
        /// The file.
        path: PathBuf,
    },
    /// One heel-strike stride of a trial, by inverse dynamics.
    Trial {
        /// The trial.
        trial: TrialSpec,
        /// Which heel-strike stride (from 1); `None`: the first complete one.
        stride: Option<usize>,
    },
}

/// A Chapter III run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// The knee stride.
    pub stride: StrideSource,
    /// Shrink the BBO to 40 x 20 and the polishes to 100 evaluations.
    pub quick: bool,
    /// Seed of the first BBO trial of each model (the others: seed + 1..4).
    pub seed: u64,
}

impl Default for Config {
    /// `reproduce chapter3` without options: [`StrideSource::Auto`], full
    /// BBO, seed 1.
    fn default() -> Self {
        Self { stride: StrideSource::Auto, quick: false, seed: 1 }
    }
}

impl Config {
    /// The first heel-strike stride of the bundled CSU trial, full BBO, seed 1.
    pub fn bundled() -> Self {
        Self {
            stride: StrideSource::Trial { trial: TrialSpec::bundled(), stride: None },
            ..Self::default()
        }
    }
}

/// The knee stride of `source` and the diagnostics of reading it (strides
/// left out for a marker gap).
///
/// # Errors
/// Those of the source's reader; [`StudyError::Option`] for
/// [`StrideSource::ThesisCc`] without `REGEN_LEG_DATA_DIR`.
pub fn load_stride(source: &StrideSource) -> Result<(KneeStride, Vec<Diagnostic>), StudyError> {
    let cc = |dir: &Path| -> Result<KneeStride, StudyError> {
        let s = read_cc_knee_stride(dir)?;
        let what = format!("thesis CC stride {} ({} kg)", s.source.display(), s.body_mass_kg);
        Ok(KneeStride::from_gait_data(s, what, true))
    };
    match source {
        StrideSource::Csv { path } => Ok((read_user_csv(path)?, Vec::new())),
        StrideSource::ThesisCc => {
            let dir = shared_data_dir_checked()?.ok_or(StudyError::Option {
                option: "stride",
                reason: "the thesis' CC stride needs REGEN_LEG_DATA_DIR".into(),
            })?;
            Ok((cc(&dir)?, Vec::new()))
        }
        StrideSource::Trial { trial, stride } => knee_stride_from_trial(&load(trial)?, *stride),
        StrideSource::Auto => match shared_data_dir_checked()? {
            Some(dir) => Ok((cc(&dir)?, Vec::new())),
            None => knee_stride_from_trial(&load(&TrialSpec::bundled())?, None),
        },
    }
}

/// A design as `summary.json` names its values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DesignSummary {
    /// Capacitance (F).
    #[serde(rename = "capacitance_F")]
    pub capacitance_f: f64,
    /// Spring stiffness (N m/rad).
    #[serde(rename = "spring_stiffness_Nm_per_rad")]
    pub spring_stiffness_nm_per_rad: f64,
    /// Crank length a (m).
    pub link_a_m: f64,
    /// Link length d (m).
    pub link_d_m: f64,
    /// Mounting angle γ (rad).
    pub gamma_rad: f64,
    /// Angle φ_L (rad).
    pub phi_l_rad: f64,
    /// Screw lead (mm/rev).
    pub lead_mm_per_rev: f64,
    /// Initial capacitor charge (C).
    #[serde(rename = "initial_charge_C")]
    pub initial_charge_c: f64,
}

impl From<&DesignParams> for DesignSummary {
    fn from(d: &DesignParams) -> Self {
        Self {
            capacitance_f: d.capacitance_f,
            spring_stiffness_nm_per_rad: d.spring_stiffness_nm_per_rad,
            link_a_m: d.link_a_m,
            link_d_m: d.link_d_m,
            gamma_rad: d.gamma_rad,
            phi_l_rad: d.phi_l_rad,
            lead_mm_per_rev: d.lead_mm_per_rev,
            initial_charge_c: d.initial_charge_c,
        }
    }
}

/// A simulation's totals, or why the design is infeasible on this stride.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum SimulationOutcome {
    /// The stride totals.
    Simulated(StrideSummary),
    /// The simulation's error, for a person.
    Infeasible {
        /// The error message.
        infeasible: String,
    },
}

impl SimulationOutcome {
    fn of(s: &Result<StrideSimulation, ActuatorError>) -> Self {
        match s {
            Ok(s) => Self::Simulated(s.summary),
            Err(e) => Self::Infeasible { infeasible: e.to_string() },
        }
    }
}

/// `{min, max}` over trials (C).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Spread {
    fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let (min, max) = values
            .into_iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), g| (a.min(g), b.max(g)));
        Self { min, max }
    }
}

/// The BBO's settings (Table II, or shrunk by [`Config::quick`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BboSettingsSummary {
    /// Population size.
    pub population_size: usize,
    /// Generations.
    pub generations: usize,
    /// Elites kept per generation.
    pub elites: usize,
    /// Mutation probability.
    pub mutation_probability: f64,
}

/// The basic model at Table IV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BasicTableIv {
    /// Charge gain (C); `None` when infeasible.
    #[serde(rename = "charge_gain_C")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub charge_gain_c: Option<f64>,
    /// Capacitor energy gain (J).
    #[serde(rename = "energy_gain_J")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub energy_gain_j: Option<f64>,
    /// Net human input (J).
    #[serde(rename = "human_energy_J")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub human_energy_j: Option<f64>,
    /// Peak axial force (3.25) (N).
    #[serde(rename = "peak_axial_force_N")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub peak_axial_force_n: Option<f64>,
    /// Tracking RMS (3.24) (rad).
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub tracking_rms_rad: Option<f64>,
    /// Preload of the complex model, 10 % of the peak axial force (N).
    #[serde(rename = "preload_N")]
    pub preload_n: f64,
    /// The stride totals.
    pub summary: SimulationOutcome,
}

/// The complex-friction model at Table IV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComplexTableIv {
    /// Charge gain (C).
    #[serde(rename = "charge_gain_C")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub charge_gain_c: Option<f64>,
    /// Capacitor energy gain (J).
    #[serde(rename = "energy_gain_J")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub energy_gain_j: Option<f64>,
    /// Lowest cumulative screw efficiency.
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub min_screw_efficiency: Option<f64>,
    /// Friction loss (J).
    #[serde(rename = "friction_loss_J")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub friction_loss_j: Option<f64>,
    /// Armature loss (J).
    #[serde(rename = "armature_loss_J")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub armature_loss_j: Option<f64>,
    /// Preload (N).
    #[serde(rename = "preload_N")]
    pub preload_n: f64,
    /// The stride totals.
    pub summary: SimulationOutcome,
}

/// The generalized-friction model at Table V trial 1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeneralizedTableV1 {
    /// Charge gain (C).
    #[serde(rename = "charge_gain_C")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub charge_gain_c: Option<f64>,
    /// Capacitor energy gain (J).
    #[serde(rename = "energy_gain_J")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub energy_gain_j: Option<f64>,
    /// Friction loss (J).
    #[serde(rename = "friction_loss_J")]
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub friction_loss_j: Option<f64>,
    /// Tracking RMS (3.24) (rad).
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub tracking_rms_rad: Option<f64>,
    /// The stride totals.
    pub summary: SimulationOutcome,
}

/// One basic-model BBO trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BasicTrialSummary {
    /// Seed.
    pub seed: u64,
    /// Charge gain at the report step (C).
    #[serde(rename = "charge_gain_C")]
    pub charge_gain_c: f64,
    /// Capacitor energy gain (J).
    #[serde(rename = "energy_gain_J")]
    pub energy_gain_j: f64,
    /// Screw lead (mm/rev).
    pub lead_mm_per_rev: f64,
    /// Largest |u| of the converter.
    pub max_abs_converter_ratio: f64,
    /// The BBO's best cost (C).
    #[serde(rename = "bbo_best_cost_C")]
    pub bbo_best_cost_c: f64,
    /// Cost evaluations.
    pub evaluations: usize,
    /// Infeasible evaluations.
    pub infeasible_evaluations: usize,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// The design.
    pub design: DesignSummary,
}

/// The complex model at the basic BBO optimum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComplexAtOptimum {
    /// Preload (N).
    #[serde(rename = "preload_N")]
    pub preload_n: f64,
    /// Peak axial force of the basic optimum (N).
    #[serde(rename = "peak_axial_force_N")]
    pub peak_axial_force_n: f64,
    /// Which design.
    pub design: &'static str,
    /// The stride totals.
    pub summary: SimulationOutcome,
}

/// The basic model's BBO.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BboBasic {
    /// Charge gain of the best trial's optimum (C).
    #[serde(rename = "best_charge_gain_C")]
    pub best_charge_gain_c: f64,
    /// After the polish (C).
    #[serde(rename = "polished_charge_gain_C")]
    pub polished_charge_gain_c: f64,
    /// Polish evaluations.
    pub polish_evaluations: usize,
    /// Seed of the best trial.
    pub seed: u64,
    /// Its BBO best cost (C).
    #[serde(rename = "bbo_best_cost_C")]
    pub bbo_best_cost_c: f64,
    /// Its cost evaluations.
    pub evaluations: usize,
    /// Its infeasible evaluations.
    pub infeasible_evaluations: usize,
    /// Its wall time (s).
    pub wall_time_s: f64,
    /// All trials.
    pub trials: Vec<BasicTrialSummary>,
    /// Spread of their charge gains.
    #[serde(rename = "spread_C")]
    pub spread_c: Spread,
    /// The polished design.
    pub design: DesignSummary,
    /// Its values in the problem's order.
    pub design_values: Vec<f64>,
    /// Its stride totals.
    pub summary: StrideSummary,
    /// The complex model at the BBO optimum.
    pub complex_at_optimum: ComplexAtOptimum,
}

/// The polished design of a BBO trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolishedSummary {
    /// Charge gain (C).
    #[serde(rename = "charge_gain_C")]
    pub charge_gain_c: f64,
    /// Capacitor energy gain (J).
    #[serde(rename = "energy_gain_J")]
    pub energy_gain_j: f64,
    /// Friction loss (J).
    #[serde(rename = "friction_loss_J")]
    pub friction_loss_j: f64,
    /// Polish evaluations.
    pub evaluations: usize,
    /// The design.
    pub design: DesignSummary,
    /// Its stride totals.
    pub summary: StrideSummary,
}

/// A generalized (or complex) model BBO trial with its polish.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolishedTrialSummary {
    /// Seed.
    pub seed: u64,
    /// Charge gain (C).
    #[serde(rename = "charge_gain_C")]
    pub charge_gain_c: f64,
    /// Capacitor energy gain (J).
    #[serde(rename = "energy_gain_J")]
    pub energy_gain_j: f64,
    /// Friction loss (J).
    #[serde(rename = "friction_loss_J")]
    pub friction_loss_j: f64,
    /// The polished design.
    pub polished: PolishedSummary,
    /// The BBO's best cost (C).
    #[serde(rename = "bbo_best_cost_C")]
    pub bbo_best_cost_c: f64,
    /// Cost evaluations.
    pub evaluations: usize,
    /// Infeasible evaluations.
    pub infeasible_evaluations: usize,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// The design.
    pub design: DesignSummary,
    /// Its stride totals.
    pub summary: StrideSummary,
}

/// A complex-model BBO trial (screw sized per candidate).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComplexTrialSummary {
    /// The trial and its polish.
    #[serde(flatten)]
    pub trial: PolishedTrialSummary,
    /// Armature loss (J).
    #[serde(rename = "armature_loss_J")]
    pub armature_loss_j: f64,
    /// Lowest cumulative screw efficiency.
    pub min_screw_efficiency: f64,
    /// Peak axial force (N).
    #[serde(rename = "peak_axial_force_N")]
    pub peak_axial_force_n: f64,
    /// The screw's preload (N).
    #[serde(rename = "preload_N")]
    pub preload_n: f64,
    /// Screw lead (mm/rev).
    pub lead_mm_per_rev: f64,
}

/// The complex model's BBO (not in the thesis).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BboComplex {
    /// What it is.
    pub note: &'static str,
    /// The trials.
    pub trials: Vec<ComplexTrialSummary>,
}

/// The thesis' printed values beside ours.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThesisValues {
    /// Table IV, basic model.
    pub basic_table_iv: ThesisBasic,
    /// Table IV, complex model.
    pub complex_table_iv: ThesisComplex,
    /// Table V, trials 1-5.
    pub generalized_table_v: Vec<ThesisGeneralized>,
}

/// Table IV, basic model, as printed (§3.3.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThesisBasic {
    /// Charge gain (C).
    #[serde(rename = "charge_gain_C")]
    pub charge_gain_c: f64,
    /// Capacitor energy gain (J).
    #[serde(rename = "energy_gain_J")]
    pub energy_gain_j: f64,
    /// Net human input (J).
    #[serde(rename = "human_energy_J")]
    pub human_energy_j: f64,
    /// Peak axial force (N).
    #[serde(rename = "peak_axial_force_N")]
    pub peak_axial_force_n: f64,
    /// Tracking RMS (rad).
    pub tracking_rms_rad: f64,
}

/// Table IV, complex model, as printed (§3.3.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThesisComplex {
    /// Charge gain (C).
    #[serde(rename = "charge_gain_C")]
    pub charge_gain_c: f64,
    /// Capacitor energy gain (J).
    #[serde(rename = "energy_gain_J")]
    pub energy_gain_j: f64,
    /// Lowest screw efficiency.
    pub min_screw_efficiency: f64,
    /// Preload (N).
    #[serde(rename = "preload_N")]
    pub preload_n: f64,
}

/// One Table V trial, as printed (§3.3.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThesisGeneralized {
    /// Charge gain (C).
    #[serde(rename = "charge_gain_C")]
    pub charge_gain_c: f64,
    /// Capacitor energy gain (J).
    #[serde(rename = "energy_gain_J")]
    pub energy_gain_j: f64,
    /// Friction loss (J).
    #[serde(rename = "friction_loss_J")]
    pub friction_loss_j: f64,
}

/// `summary.json` of Chapter III.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The stride's source.
    pub input: String,
    /// Whether the thesis' numbers apply.
    pub comparable_with_thesis: bool,
    /// RK4 step of the reported simulations (s).
    pub report_step_s: f64,
    /// RK4 step inside the BBO (s).
    pub bbo_step_s: f64,
    /// The BBO's settings.
    pub bbo_settings: BboSettingsSummary,
    /// The basic model at Table IV.
    pub basic_table_iv: BasicTableIv,
    /// The complex model at Table IV.
    pub complex_table_iv: ComplexTableIv,
    /// The generalized model at Table V trial 1.
    pub generalized_table_v_trial1: GeneralizedTableV1,
    /// The basic model's BBO.
    pub bbo_basic: BboBasic,
    /// The generalized model's BBO trials.
    pub bbo_generalized: Vec<PolishedTrialSummary>,
    /// Their charge-gain spread.
    #[serde(rename = "bbo_generalized_spread_C")]
    pub bbo_generalized_spread_c: Spread,
    /// Their charge-gain spread after the polish.
    #[serde(rename = "bbo_generalized_polished_spread_C")]
    pub bbo_generalized_polished_spread_c: Spread,
    /// The complex model's BBO.
    pub bbo_complex: BboComplex,
    /// What the polish is.
    pub polish: &'static str,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
    /// Wall time of the BBO trials (s).
    pub bbo_wall_time_s: f64,
    /// Threads the BBO trials ran on.
    pub bbo_threads: usize,
    /// The thesis' values.
    pub thesis: ThesisValues,
    /// What the run found doubtful or left out.
    pub diagnostics: Vec<Diagnostic>,
}

/// A Chapter III run: its summary, and the simulations and BBO runs that
/// [`Report::write`] turns into files.
#[derive(Debug, Serialize)]
pub struct Report {
    /// `summary.json`.
    pub summary: Summary,
    /// The knee stride the run used.
    #[serde(skip)]
    pub stride: KneeStride,
    #[serde(skip)]
    runs: Runs,
}

/// One seeded BBO trial: the run, its best design, its wall time (s) and,
/// if asked, the Nelder-Mead polish of that design (not in the thesis).
#[derive(Debug)]
struct Trial {
    seed: u64,
    run: OptimizationResult,
    best: DesignParams,
    secs: f64,
    polished: Option<Polished>,
}

/// A polished BBO trial with its simulations at the report step.
#[derive(Debug)]
struct PolishedTrial {
    seed: u64,
    run: OptimizationResult,
    best: DesignParams,
    sim: StrideSimulation,
    secs: f64,
    polished: Polished,
    polished_sim: StrideSimulation,
}

/// Everything [`Report::write`] writes besides the summary.
#[derive(Debug)]
struct Runs {
    basic_iv: Result<StrideSimulation, ActuatorError>,
    complex_iv: Result<StrideSimulation, ActuatorError>,
    gen_v1: Result<StrideSimulation, ActuatorError>,
    settings: BboSettings,
    bbo_secs: f64,
    basic_trials: Vec<(Trial, StrideSimulation)>,
    best_basic: usize,
    basic_best_sim: StrideSimulation,
    basic_best: DesignParams,
    preload_opt: f64,
    complex_opt: Result<StrideSimulation, ActuatorError>,
    gen_trials: Vec<PolishedTrial>,
    complex_trials: Vec<(PolishedTrial, f64)>,
}

/// Thesis values (Tables IV, V; §3.3.1-§3.3.3).
mod thesis {
    pub(super) const BASIC_CHARGE_C: f64 = 0.3932;
    pub(super) const BASIC_ENERGY_J: f64 = 11.94;
    pub(super) const HUMAN_ENERGY_J: f64 = 26.58;
    pub(super) const PEAK_AXIAL_FORCE_N: f64 = 1421.0;
    pub(super) const BASIC_RMS_RAD: f64 = 7.52e-5;
    pub(super) const PRELOAD_N: f64 = 142.1;
    pub(super) const COMPLEX_CHARGE_C: f64 = 0.2620;
    pub(super) const COMPLEX_ENERGY_J: f64 = 7.95;
    pub(super) const COMPLEX_MIN_EFFICIENCY: f64 = 0.97;
    pub(super) const COMPLEX_RMS_RAD: f64 = 7.9578e-5;
    pub(super) const GEN_CHARGE_C: f64 = 0.056;
    pub(super) const GEN_ENERGY_J: f64 = 1.85;
    pub(super) const GEN_FRICTION_J: f64 = 9.67;
    pub(super) const GEN_RMS_RAD: f64 = 1.1e-3;
    /// Table V: (charge C, energy J, friction J) of trials 1-5.
    pub(super) const TABLE_V: [(f64, f64, f64); 5] = [
        (0.056, 1.85, 9.67),
        (0.060, 1.92, 9.58),
        (0.056, 1.85, 9.66),
        (0.055, 1.84, 9.66),
        (0.060, 1.94, 9.53),
    ];
}

fn write_simulation(dir: &Path, name: &str, sim: &StrideSimulation) -> Result<(), StudyError> {
    let r = &sim.record;
    CsvTable::new()
        .column("time_s", &r.time_s)?
        .column("knee_angle_ref_rad", &r.knee_angle_ref_rad)?
        .column("knee_angle_rad", &r.knee_angle_rad)?
        .column("motor_speed_rad_per_s", &r.motor_speed_rad_per_s)?
        .column("capacitor_charge_C", &r.capacitor_charge_c)?
        .column("capacitor_voltage_V", &r.capacitor_voltage_v)?
        .column("capacitor_current_A", &r.capacitor_current_a)?
        .column("converter_ratio_u", &r.converter_ratio)?
        .column("axial_force_N", &r.axial_force_n)?
        .column("screw_force_N", &r.screw_force_n)?
        .column("eta", &r.eta)?
        .column("power_human_W", &r.power_human_w)?
        .column("power_spring_W", &r.power_spring_w)?
        .column("power_nut_W", &r.power_nut_w)?
        .column("power_motor_inertia_W", &r.power_motor_inertia_w)?
        .column("power_armature_W", &r.power_armature_w)?
        .column("power_friction_W", &r.power_friction_w)?
        .column("power_capacitor_W", &r.power_capacitor_w)?
        .column("energy_human_J", &r.energy_human_j)?
        .column("energy_spring_J", &r.energy_spring_j)?
        .column("energy_nut_J", &r.energy_nut_j)?
        .column("energy_motor_inertia_J", &r.energy_motor_inertia_j)?
        .column("energy_armature_J", &r.energy_armature_j)?
        .column("energy_friction_J", &r.energy_friction_j)?
        .column("energy_capacitor_J", &r.energy_capacitor_j)?
        .column("screw_efficiency", &r.screw_efficiency)?
        .write(&dir.join(format!("{name}.csv")))?;
    Ok(())
}

/// Figures like the thesis' per-model set: tracking (17/19/25), electrical
/// (18/20/26), energy (21/27), power (22/28), efficiency (23/29).
fn write_figures(
    dir: &Path,
    name: &str,
    label: &str,
    numbers: [&str; 5],
    sim: &StrideSimulation,
) -> Result<(), StudyError> {
    let r = &sim.record;
    let t = &r.time_s;
    let err: Vec<f64> =
        r.knee_angle_ref_rad.iter().zip(&r.knee_angle_rad).map(|(a, b)| b - a).collect();
    Figure::new(2)
        .panel(
            LinePlot::new(&format!("{label}: tracking"), "time (s)", "knee angle (rad)")
                .dashed_series("reference", t, &r.knee_angle_ref_rad)
                .series("simulated", t, &r.knee_angle_rad),
        )
        .panel(
            LinePlot::new(
                &format!("{label}: tracking error"),
                "time (s)",
                "phi_sim - phi_ref (rad)",
            )
            .series("error", t, &err),
        )
        .write(&dir.join(format!("fig{}_{name}_tracking.svg", numbers[0])))?;
    let dq: Vec<f64> = r.capacitor_charge_c.iter().map(|q| q - r.capacitor_charge_c[0]).collect();
    Figure::new(3)
        .panel(
            LinePlot::new("(a) capacitor charge gained", "time (s)", "q_C - q_C0 (C)")
                .series("charge", t, &dq),
        )
        .panel(LinePlot::new("(b) capacitor voltage", "time (s)", "voltage (V)").series(
            "voltage",
            t,
            &r.capacitor_voltage_v,
        ))
        .panel(LinePlot::new("(c) capacitor current", "time (s)", "current (A)").series(
            "current",
            t,
            &r.capacitor_current_a,
        ))
        .write(&dir.join(format!("fig{}_{name}_electrical.svg", numbers[1])))?;
    // Thesis sign convention for Figures 21/27: a negative change is energy
    // gained by the component; the human's input is plotted as delivered.
    let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<f64>>();
    LinePlot::new(
        &format!("{label}: change in energy per component (negative = gained)"),
        "time (s)",
        "energy (J)",
    )
    .series("human (input)", t, &r.energy_human_j)
    .series("spring", t, &neg(&r.energy_spring_j))
    .series("nut", t, &neg(&r.energy_nut_j))
    .series("motor inertia", t, &neg(&r.energy_motor_inertia_j))
    .series("armature R", t, &neg(&r.energy_armature_j))
    .series("friction", t, &neg(&r.energy_friction_j))
    .series("capacitor", t, &neg(&r.energy_capacitor_j))
    .write(&dir.join(format!("fig{}_{name}_energy.svg", numbers[2])))?;
    LinePlot::new(
        &format!("{label}: power per component (positive = into the bond graph)"),
        "time (s)",
        "power (W)",
    )
    .series("human", t, &r.power_human_w)
    .series("spring", t, &neg(&r.power_spring_w))
    .series("nut", t, &neg(&r.power_nut_w))
    .series("motor inertia", t, &neg(&r.power_motor_inertia_w))
    .series("armature R", t, &neg(&r.power_armature_w))
    .series("friction", t, &neg(&r.power_friction_w))
    .series("capacitor", t, &neg(&r.power_capacitor_w))
    .write(&dir.join(format!("fig{}_{name}_power.svg", numbers[3])))?;
    LinePlot::new(
        &format!("{label}: cumulative ballscrew efficiency"),
        "time (s)",
        "efficiency (-)",
    )
    .series("efficiency", t, &r.screw_efficiency)
    .write(&dir.join(format!("fig{}_{name}_efficiency.svg", numbers[4])))?;
    Ok(())
}

fn write_history(dir: &Path, name: &str, result: &OptimizationResult) -> Result<(), StudyError> {
    let g: Vec<f64> = result.history.iter().map(|h| h.generation as f64).collect();
    let best: Vec<f64> = result.history.iter().map(|h| h.best_cost).collect();
    let mean: Vec<f64> = result.history.iter().map(|h| h.mean_cost).collect();
    let infeasible: Vec<f64> = result.history.iter().map(|h| h.infeasible as f64).collect();
    CsvTable::new()
        .column("generation", &g)?
        .column("best_cost_C", &best)?
        .column("mean_finite_cost_C", &mean)?
        .column("infeasible_count", &infeasible)?
        .write(&dir.join(format!("{name}_history.csv")))?;
    Ok(())
}

/// A BBO trial to run: the problem, the seed, a log label and the problem
/// (at the report step) to polish its optimum on, if any.
struct TrialJob<'a> {
    problem: &'a DesignProblem,
    polish_evaluations: usize,
    seed: u64,
    label: &'static str,
    polish_on: Option<&'a DesignProblem>,
}

/// Runs the jobs' BBO trials: one `evo_opt::multi_start` per problem (the
/// jobs come grouped by problem; each trial a pure function of its seed, so
/// the results do not depend on scheduling), then each optimum polished on
/// its job's report-step problem, the polishes in parallel. Returned in job
/// order; a trial's `secs` is its BBO wall time plus its polish.
fn bbo_trials(jobs: &[TrialJob<'_>], settings: &BboSettings) -> Result<Vec<Trial>, StudyError> {
    let bbo = Bbo::new(settings.clone())?;
    let mut trials = Vec::with_capacity(jobs.len());
    for group in jobs.chunk_by(|a, b| std::ptr::eq(a.problem, b.problem)) {
        let options = MultiStartOptions {
            progress: Some(ProgressLog { label: group[0].label.to_owned(), every: 25 }),
            ..MultiStartOptions::with_seeds(group.iter().map(|j| j.seed).collect())
        };
        let runs = evo_opt::multi_start(&bbo, group[0].problem, &options)?;
        let polished: Vec<Result<(Option<Polished>, f64), StudyError>> =
            std::thread::scope(|scope| {
                let handles: Vec<_> = group
                    .iter()
                    .zip(&runs.trials)
                    .map(|(job, trial)| {
                        scope.spawn(move || {
                            let start = Instant::now();
                            let best =
                                actuator::design::design_from_values(&trial.result.best_values);
                            let polished = match job.polish_on {
                                Some(p) => Some(p.polish(&best, job.polish_evaluations)?),
                                None => None,
                            };
                            Ok((polished, start.elapsed().as_secs_f64()))
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
                    .collect()
            });
        for (trial, polish) in runs.trials.into_iter().zip(polished) {
            let (polished, polish_secs) = polish?;
            trials.push(Trial {
                seed: trial.seed,
                best: actuator::design::design_from_values(&trial.result.best_values),
                secs: trial.result.elapsed_s + polish_secs,
                run: trial.result,
                polished,
            });
        }
    }
    Ok(trials)
}

/// Simulate a BBO optimum at the report step; an optimum on the `|u| <= 1`
/// boundary can be infeasible there by ~1e-6, in which case it is simulated
/// at the BBO step it was found at (and the log says so).
fn resimulate(
    actuator: &Actuator,
    report: &StrideReference,
    bbo: &StrideReference,
) -> Result<StrideSimulation, StudyError> {
    match simulate_stride(actuator, report) {
        Ok(s) => Ok(s),
        Err(e) => {
            eprintln!(
                "chapter3: optimum infeasible at the report step ({e}); simulated at the BBO step"
            );
            Ok(simulate_stride(actuator, bbo)?)
        }
    }
}

fn polished_trial_summary(t: &PolishedTrial) -> PolishedTrialSummary {
    PolishedTrialSummary {
        seed: t.seed,
        charge_gain_c: t.sim.summary.charge_gain_c,
        energy_gain_j: t.sim.summary.capacitor_energy_gain_j,
        friction_loss_j: t.sim.summary.friction_loss_j,
        polished: PolishedSummary {
            charge_gain_c: t.polished_sim.summary.charge_gain_c,
            energy_gain_j: t.polished_sim.summary.capacitor_energy_gain_j,
            friction_loss_j: t.polished_sim.summary.friction_loss_j,
            evaluations: t.polished.evaluations,
            design: (&t.polished.design).into(),
            summary: t.polished_sim.summary,
        },
        bbo_best_cost_c: t.run.best_cost,
        evaluations: t.run.evaluations,
        infeasible_evaluations: t.run.infeasible_evaluations(),
        wall_time_s: t.secs,
        design: (&t.best).into(),
        summary: t.sim.summary,
    }
}

fn row(what: &str, ours: f64, thesis: Option<f64>) -> String {
    match thesis {
        Some(th) => {
            format!("{what:<46} {ours:>12.5} {th:>12.5} {:>+9.2} %", 100.0 * (ours - th) / th.abs())
        }
        None => format!("{what:<46} {ours:>12.5} {:>12} {:>11}", "-", "-"),
    }
}

/// Flags a design that loses charge over the stride.
fn check_charge(name: &str, sim: &StrideSimulation, out: &mut Vec<Diagnostic>) {
    let q = sim.summary.charge_gain_c;
    if q.is_nan() || q <= 0.0 {
        out.push(Diagnostic::new(
            Severity::Warning,
            "design_loses_charge",
            format!(
                "{name}: charge gain {q:.6} C <= 0: the design loses charge over this stride (it drives the knee instead of harvesting)"
            ),
        ));
    }
}

/// Runs Chapter III on the stride of `config` (module docs); progress on
/// stderr.
///
/// # Errors
/// The stride's reader errors, [`crate::knee_stride::KneeStrideError::TooShort`],
/// and the actuator's or optimizer's errors of a BBO optimum.
pub fn run(config: &Config) -> Result<Report, StudyError> {
    let wall = Instant::now();
    let (stride, mut diagnostics) = load_stride(&config.stride)?;
    crate::diagnostic::print_all("chapter3", &diagnostics);
    eprintln!("chapter3: input {}", stride.source);
    let report_ref = stride.reference(REPORT_SUBSTEPS)?;
    let bbo_ref = stride.reference(BBO_SUBSTEPS)?;
    eprintln!(
        "chapter3: {} samples, {:.3} s; report step {:.3} ms, BBO step {:.3} ms",
        stride.time_s.len(),
        report_ref.t_end_s() - report_ref.t_start_s(),
        1e3 * report_ref.step_s(),
        1e3 * bbo_ref.step_s()
    );

    // Thesis parameter sets. On a stride other than the CC one these may be
    // infeasible (|u| > 1): reported, not fatal.
    let basic_iv = simulate_stride(&Actuator::basic(DesignParams::table_iv())?, &report_ref);
    let preload_iv = basic_iv
        .as_ref()
        .map(|s| ComplexFrictionParams::preload_from_peak_axial_force(s.summary.peak_axial_force_n))
        .unwrap_or(thesis::PRELOAD_N);
    let complex_iv =
        simulate_stride(&Actuator::complex(DesignParams::table_iv(), preload_iv)?, &report_ref);
    let gen_v1 = simulate_stride(&Actuator::generalized(TABLE_V_TRIAL_1)?, &report_ref);
    let mut found = Vec::new();
    for (name, sim) in [
        ("basic model at Table IV", &basic_iv),
        ("complex model at Table IV", &complex_iv),
        ("generalized model at Table V trial 1", &gen_v1),
    ] {
        match sim {
            Ok(s) => check_charge(name, s, &mut found),
            Err(e) => found.push(Diagnostic::new(
                Severity::Note,
                "design_infeasible",
                format!("{name}: infeasible on this stride: {e}"),
            )),
        }
    }

    // BBO, Table II.
    let settings = if config.quick {
        BboSettings { population_size: 40, generations: 20, ..BboSettings::thesis_actuator() }
    } else {
        BboSettings::thesis_actuator()
    };
    let polish_evaluations =
        if config.quick { QUICK_POLISH_EVALUATIONS } else { POLISH_EVALUATIONS };
    let basic_problem = DesignProblem::new(bbo_ref.clone(), Friction::None)?;
    let gen_problem = DesignProblem::new(
        bbo_ref.clone(),
        Friction::Generalized { efficiency: GENERALIZED_SCREW_EFFICIENCY },
    )?;
    let gen_polish_problem = DesignProblem::new(
        report_ref.clone(),
        Friction::Generalized { efficiency: GENERALIZED_SCREW_EFFICIENCY },
    )?;
    // The complex model with its screw sized per candidate (not in the
    // thesis, which simulated it only at the basic optimum).
    let complex_problem = DesignProblem::complex_sized(bbo_ref.clone())?;
    let complex_polish_problem = DesignProblem::complex_sized(report_ref.clone())?;
    // Five seeded trials per model, all fifteen run in parallel across trials.
    let bbo_start = Instant::now();
    let seed = config.seed;
    let mut jobs: Vec<TrialJob<'_>> = (0..TRIALS)
        .map(|k| TrialJob {
            problem: &basic_problem,
            seed: seed + k,
            polish_evaluations,
            label: "bbo basic",
            polish_on: None,
        })
        .collect();
    jobs.extend((0..TRIALS).map(|k| TrialJob {
        problem: &gen_problem,
        seed: seed + k,
        polish_evaluations,
        label: "bbo generalized",
        polish_on: Some(&gen_polish_problem),
    }));
    jobs.extend((0..TRIALS).map(|k| TrialJob {
        problem: &complex_problem,
        seed: seed + k,
        polish_evaluations,
        label: "bbo complex",
        polish_on: Some(&complex_polish_problem),
    }));
    let mut trials = bbo_trials(&jobs, &settings)?;
    let bbo_secs = bbo_start.elapsed().as_secs_f64();
    let complex_runs = trials.split_off(2 * TRIALS as usize);
    let gen_runs = trials.split_off(TRIALS as usize);
    let basic_runs = trials;

    // Basic model: every trial re-simulated at the report step; the best of
    // the five is the reported optimum (polished, complex model at it).
    let mut basic_trials = Vec::new();
    for trial in basic_runs {
        let sim = resimulate(&Actuator::basic(trial.best)?, &report_ref, &bbo_ref)?;
        check_charge(&format!("BBO basic optimum, seed {}", trial.seed), &sim, &mut found);
        basic_trials.push((trial, sim));
    }
    let best_basic = (0..basic_trials.len())
        .max_by(|&a, &b| {
            basic_trials[a]
                .1
                .summary
                .charge_gain_c
                .total_cmp(&basic_trials[b].1.summary.charge_gain_c)
        })
        .unwrap_or(0);
    let (basic_trial, basic_bbo_sim) = &basic_trials[best_basic];
    let basic_bbo_design = basic_trial.best;
    // The polish works at the report step, so that its boundary optimum
    // (|u| = 1 to within 1e-7) stays feasible where it is reported.
    let basic_polish = DesignProblem::new(report_ref.clone(), Friction::None)?
        .polish(&basic_bbo_design, polish_evaluations)?;
    let basic_best = basic_polish.design;
    let basic_best_sim = simulate_stride(&Actuator::basic(basic_best)?, &report_ref)?;
    check_charge("BBO basic optimum, polished", &basic_best_sim, &mut found);
    // The complex model at the BBO optimum (before the polish, which puts
    // |u| on its bound so that any added friction makes it infeasible).
    let preload_opt = ComplexFrictionParams::preload_from_peak_axial_force(
        basic_bbo_sim.summary.peak_axial_force_n,
    );
    let complex_opt =
        simulate_stride(&Actuator::complex(basic_bbo_design, preload_opt)?, &report_ref);
    if let Ok(s) = &complex_opt {
        check_charge("complex model at the BBO basic optimum", s, &mut found);
    }

    let mut gen_trials = Vec::new();
    for trial in gen_runs {
        let Trial { seed, run, best, secs, polished } = trial;
        // Each generalized job polishes in its thread; the same polish here otherwise.
        let polished = match polished {
            Some(p) => p,
            None => gen_polish_problem.polish(&best, polish_evaluations)?,
        };
        let sim = resimulate(&Actuator::generalized(best)?, &report_ref, &bbo_ref)?;
        let polished_sim = simulate_stride(&Actuator::generalized(polished.design)?, &report_ref)?;
        check_charge(&format!("BBO generalized optimum, seed {seed}"), &sim, &mut found);
        check_charge(
            &format!("BBO generalized optimum, seed {seed}, polished"),
            &polished_sim,
            &mut found,
        );
        gen_trials.push(PolishedTrial { seed, run, best, sim, secs, polished, polished_sim });
    }

    // Complex model, screw sized per candidate: each optimum re-simulated at
    // the report step with the screw sized for it there.
    let mut complex_trials = Vec::new();
    for (trial_index, trial) in complex_runs.into_iter().enumerate() {
        let Trial { seed, run, best, secs, polished } = trial;
        let polished = match polished {
            Some(p) => p,
            None => complex_polish_problem.polish(&best, polish_evaluations)?,
        };
        let name = format!("bbo_complex_trial{}", trial_index + 1);
        let act = complex_polish_problem.actuator(best)?;
        let preload_n = match act.friction() {
            Friction::Complex(p) => p.preload_n,
            _ => f64::NAN,
        };
        let sim = match simulate_stride(&act, &report_ref) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("chapter3: {name}: infeasible at the report step ({e}); BBO step");
                simulate_stride(&complex_problem.actuator(best)?, &bbo_ref)?
            }
        };
        let polished_sim =
            simulate_stride(&complex_polish_problem.actuator(polished.design)?, &report_ref)?;
        check_charge(&format!("BBO complex optimum, seed {seed}"), &sim, &mut found);
        check_charge(
            &format!("BBO complex optimum, seed {seed}, polished"),
            &polished_sim,
            &mut found,
        );
        complex_trials.push((
            PolishedTrial { seed, run, best, sim, secs, polished, polished_sim },
            preload_n,
        ));
    }
    crate::diagnostic::print_all("chapter3", &found);
    diagnostics.extend(found);

    let runs = Runs {
        basic_iv,
        complex_iv,
        gen_v1,
        settings,
        bbo_secs,
        basic_trials,
        best_basic,
        basic_best_sim,
        basic_best,
        preload_opt,
        complex_opt,
        gen_trials,
        complex_trials,
    };
    let summary = summarize(
        &stride,
        &runs,
        [report_ref.step_s(), bbo_ref.step_s()],
        preload_iv,
        basic_polish.evaluations,
        wall.elapsed().as_secs_f64(),
        diagnostics,
    );
    Ok(Report { summary, stride, runs })
}

/// The typed `summary.json` of a run.
fn summarize(
    stride: &KneeStride,
    runs: &Runs,
    [report_step_s, bbo_step_s]: [f64; 2],
    preload_iv: f64,
    polish_evaluations: usize,
    wall_time_s: f64,
    diagnostics: Vec<Diagnostic>,
) -> Summary {
    let pick = |s: &Result<StrideSimulation, ActuatorError>, f: fn(&StrideSummary) -> f64| {
        s.as_ref().ok().map(|s| f(&s.summary))
    };
    let (basic_iv, complex_iv, gen_v1) = (&runs.basic_iv, &runs.complex_iv, &runs.gen_v1);
    let (basic_trial, basic_bbo_sim) = &runs.basic_trials[runs.best_basic];
    let settings = &runs.settings;
    Summary {
        input: stride.source.clone(),
        comparable_with_thesis: stride.comparable_with_thesis,
        report_step_s,
        bbo_step_s,
        bbo_settings: BboSettingsSummary {
            population_size: settings.population_size,
            generations: settings.generations,
            elites: settings.elites,
            mutation_probability: settings.mutation_probability,
        },
        basic_table_iv: BasicTableIv {
            charge_gain_c: pick(basic_iv, |s| s.charge_gain_c),
            energy_gain_j: pick(basic_iv, |s| s.capacitor_energy_gain_j),
            human_energy_j: pick(basic_iv, |s| s.human_energy_j),
            peak_axial_force_n: pick(basic_iv, |s| s.peak_axial_force_n),
            tracking_rms_rad: pick(basic_iv, |s| s.tracking_rms_rad),
            preload_n: preload_iv,
            summary: SimulationOutcome::of(basic_iv),
        },
        complex_table_iv: ComplexTableIv {
            charge_gain_c: pick(complex_iv, |s| s.charge_gain_c),
            energy_gain_j: pick(complex_iv, |s| s.capacitor_energy_gain_j),
            min_screw_efficiency: pick(complex_iv, |s| s.min_screw_efficiency),
            friction_loss_j: pick(complex_iv, |s| s.friction_loss_j),
            armature_loss_j: pick(complex_iv, |s| s.armature_loss_j),
            preload_n: preload_iv,
            summary: SimulationOutcome::of(complex_iv),
        },
        generalized_table_v_trial1: GeneralizedTableV1 {
            charge_gain_c: pick(gen_v1, |s| s.charge_gain_c),
            energy_gain_j: pick(gen_v1, |s| s.capacitor_energy_gain_j),
            friction_loss_j: pick(gen_v1, |s| s.friction_loss_j),
            tracking_rms_rad: pick(gen_v1, |s| s.tracking_rms_rad),
            summary: SimulationOutcome::of(gen_v1),
        },
        bbo_basic: BboBasic {
            best_charge_gain_c: basic_bbo_sim.summary.charge_gain_c,
            polished_charge_gain_c: runs.basic_best_sim.summary.charge_gain_c,
            polish_evaluations,
            seed: basic_trial.seed,
            bbo_best_cost_c: basic_trial.run.best_cost,
            evaluations: basic_trial.run.evaluations,
            infeasible_evaluations: basic_trial.run.infeasible_evaluations(),
            wall_time_s: basic_trial.secs,
            trials: runs
                .basic_trials
                .iter()
                .map(|(t, sim)| BasicTrialSummary {
                    seed: t.seed,
                    charge_gain_c: sim.summary.charge_gain_c,
                    energy_gain_j: sim.summary.capacitor_energy_gain_j,
                    lead_mm_per_rev: t.best.lead_mm_per_rev,
                    max_abs_converter_ratio: sim.summary.max_abs_converter_ratio,
                    bbo_best_cost_c: t.run.best_cost,
                    evaluations: t.run.evaluations,
                    infeasible_evaluations: t.run.infeasible_evaluations(),
                    wall_time_s: t.secs,
                    design: (&t.best).into(),
                })
                .collect(),
            spread_c: Spread::of(runs.basic_trials.iter().map(|t| t.1.summary.charge_gain_c)),
            design: (&runs.basic_best).into(),
            design_values: values_from_design(&runs.basic_best),
            summary: runs.basic_best_sim.summary,
            complex_at_optimum: ComplexAtOptimum {
                preload_n: runs.preload_opt,
                peak_axial_force_n: basic_bbo_sim.summary.peak_axial_force_n,
                design: "the BBO optimum before the polish",
                summary: SimulationOutcome::of(&runs.complex_opt),
            },
        },
        bbo_generalized: runs.gen_trials.iter().map(polished_trial_summary).collect(),
        bbo_generalized_spread_c: Spread::of(
            runs.gen_trials.iter().map(|t| t.sim.summary.charge_gain_c),
        ),
        bbo_generalized_polished_spread_c: Spread::of(
            runs.gen_trials.iter().map(|t| t.polished_sim.summary.charge_gain_c),
        ),
        bbo_complex: BboComplex {
            note: "not in the thesis: the complex-friction model designed by BBO with the Nook screw of §3.3.2 sized per candidate (preload 10 % of its peak axial force (3.25) on the reference)",
            trials: runs
                .complex_trials
                .iter()
                .map(|(t, preload_n)| ComplexTrialSummary {
                    trial: polished_trial_summary(t),
                    armature_loss_j: t.sim.summary.armature_loss_j,
                    min_screw_efficiency: t.sim.summary.min_screw_efficiency,
                    peak_axial_force_n: t.sim.summary.peak_axial_force_n,
                    preload_n: *preload_n,
                    lead_mm_per_rev: t.best.lead_mm_per_rev,
                })
                .collect(),
        },
        polish: "Nelder-Mead (fminsearch) from each BBO optimum over the continuous variables, lead fixed, not in the thesis",
        wall_time_s,
        bbo_wall_time_s: runs.bbo_secs,
        bbo_threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        thesis: ThesisValues {
            basic_table_iv: ThesisBasic {
                charge_gain_c: thesis::BASIC_CHARGE_C,
                energy_gain_j: thesis::BASIC_ENERGY_J,
                human_energy_j: thesis::HUMAN_ENERGY_J,
                peak_axial_force_n: thesis::PEAK_AXIAL_FORCE_N,
                tracking_rms_rad: thesis::BASIC_RMS_RAD,
            },
            complex_table_iv: ThesisComplex {
                charge_gain_c: thesis::COMPLEX_CHARGE_C,
                energy_gain_j: thesis::COMPLEX_ENERGY_J,
                min_screw_efficiency: thesis::COMPLEX_MIN_EFFICIENCY,
                preload_n: thesis::PRELOAD_N,
            },
            generalized_table_v: thesis::TABLE_V
                .iter()
                .map(|&(charge_gain_c, energy_gain_j, friction_loss_j)| ThesisGeneralized {
                    charge_gain_c,
                    energy_gain_j,
                    friction_loss_j,
                })
                .collect(),
        },
        diagnostics,
    }
}

impl Report {
    /// Writes every file of the run into `dir`: one CSV per simulation and
    /// per BBO history, SVG figures shaped like thesis Figures 16-29,
    /// `summary.json`, `table.txt` ([`Report::table`]) and `index.html`.
    /// Returns the path of `index.html`.
    ///
    /// # Errors
    /// [`crate::report::ReportError`] naming the file.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, StudyError> {
        let r = &self.runs;
        for (name, sim, numbers) in [
            ("basic_table_iv", &r.basic_iv, ["17", "18", "21b", "22b", "23b"]),
            ("complex_table_iv", &r.complex_iv, ["19", "20", "21", "22", "23"]),
            ("generalized_table_v_trial1", &r.gen_v1, ["25", "26", "27", "28", "29"]),
        ] {
            if let Ok(s) = sim {
                write_simulation(dir, name, s)?;
                write_figures(dir, name, name, numbers, s)?;
            }
        }
        let mut basic_convergence = LinePlot::new(
            "Figure 16: BBO basic model, best cost per generation",
            "generation",
            "cost -(q_final - q_initial) (C)",
        );
        for (k, (trial, _)) in r.basic_trials.iter().enumerate() {
            write_history(dir, &format!("bbo_basic_trial{}", k + 1), &trial.run)?;
            let (g, c) = convergence(&trial.run);
            basic_convergence = basic_convergence.series(&format!("seed {}", trial.seed), &g, &c);
        }
        basic_convergence.write(&dir.join("fig16_bbo_basic_convergence.svg"))?;
        write_history(dir, "bbo_basic", &r.basic_trials[r.best_basic].0.run)?;
        write_simulation(dir, "bbo_basic_best", &r.basic_best_sim)?;
        write_figures(
            dir,
            "bbo_basic_best",
            "BBO basic optimum",
            ["17o", "18o", "21o", "22o", "23o"],
            &r.basic_best_sim,
        )?;
        if let Ok(s) = &r.complex_opt {
            write_simulation(dir, "complex_at_bbo_basic", s)?;
            write_figures(
                dir,
                "complex_at_bbo_basic",
                "complex at BBO basic optimum",
                ["19o", "20o", "21o2", "22o2", "23o2"],
                s,
            )?;
        }
        let mut gen_convergence = LinePlot::new(
            "Figure 24: BBO generalized friction, best cost per generation",
            "generation",
            "cost -(q_final - q_initial) (C)",
        );
        for (k, t) in r.gen_trials.iter().enumerate() {
            let name = format!("bbo_generalized_trial{}", k + 1);
            write_history(dir, &name, &t.run)?;
            write_simulation(dir, &format!("{name}_polished"), &t.polished_sim)?;
            write_simulation(dir, &name, &t.sim)?;
            if k == 0 {
                write_figures(
                    dir,
                    &name,
                    "BBO generalized trial 1",
                    ["25o", "26o", "27o", "28o", "29o"],
                    &t.sim,
                )?;
            }
            let (g, c) = convergence(&t.run);
            gen_convergence = gen_convergence.series(&format!("seed {}", t.seed), &g, &c);
        }
        gen_convergence.write(&dir.join("fig24_bbo_generalized_convergence.svg"))?;
        let mut complex_convergence = LinePlot::new(
            "BBO complex friction (screw sized per candidate), best cost per generation",
            "generation",
            "cost -(q_final - q_initial) (C)",
        );
        for (k, (t, _)) in r.complex_trials.iter().enumerate() {
            let name = format!("bbo_complex_trial{}", k + 1);
            write_history(dir, &name, &t.run)?;
            write_simulation(dir, &name, &t.sim)?;
            write_simulation(dir, &format!("{name}_polished"), &t.polished_sim)?;
            let (g, c) = convergence(&t.run);
            complex_convergence = complex_convergence.series(&format!("seed {}", t.seed), &g, &c);
        }
        complex_convergence.write(&dir.join("bbo_complex_convergence.svg"))?;
        crate::report::write_summary_json(&dir.join("summary.json"), &self.summary)?;
        crate::report::write_atomic(
            &dir.join("table.txt"),
            self.table(&crate::report::final_dir(dir)).as_bytes(),
        )?;
        Ok(crate::report::write_index_html(dir, "Chapter III: the regenerative knee actuator")?)
    }

    /// The table of the run beside the thesis' values (what `reproduce
    /// chapter3` prints and writes to `table.txt`), naming `dir` as where
    /// the outputs are.
    pub fn table(&self, dir: &Path) -> String {
        let r = &self.runs;
        let comparable = self.summary.comparable_with_thesis;
        let th = |v: f64| comparable.then_some(v);
        let (_, basic_bbo_sim) = &r.basic_trials[r.best_basic];
        let basic_seed = self.summary.bbo_basic.seed;
        let (bmin, bmax) =
            (self.summary.bbo_basic.spread_c.min, self.summary.bbo_basic.spread_c.max);
        let (gmin, gmax) =
            (self.summary.bbo_generalized_spread_c.min, self.summary.bbo_generalized_spread_c.max);
        let (pmin, pmax) = (
            self.summary.bbo_generalized_polished_spread_c.min,
            self.summary.bbo_generalized_polished_spread_c.max,
        );
        let mut out = String::new();
        let push = |out: &mut String, s: String| {
            out.push_str(&s);
            out.push('\n');
        };
        push(&mut out, format!("Chapter III reproduction — input: {}", self.summary.input));
        if !comparable {
            push(&mut out, "NOTE: not the thesis' CC stride; thesis columns omitted.".into());
        }
        push(
            &mut out,
            format!("{:<46} {:>12} {:>12} {:>11}", "quantity", "ours", "thesis", "diff"),
        );
        let s =
            |r: &Result<StrideSimulation, actuator::ActuatorError>,
             f: fn(&StrideSimulation) -> f64| { r.as_ref().map(f).unwrap_or(f64::NAN) };
        push(&mut out, "-- Table IV, basic model".into());
        push(
            &mut out,
            row(
                "charge gain (C)",
                s(&r.basic_iv, |x| x.summary.charge_gain_c),
                th(thesis::BASIC_CHARGE_C),
            ),
        );
        push(
            &mut out,
            row(
                "capacitor energy gain (J)",
                s(&r.basic_iv, |x| x.summary.capacitor_energy_gain_j),
                th(thesis::BASIC_ENERGY_J),
            ),
        );
        push(
            &mut out,
            row(
                "net human input (J)",
                s(&r.basic_iv, |x| x.summary.human_energy_j),
                th(thesis::HUMAN_ENERGY_J),
            ),
        );
        push(
            &mut out,
            row(
                "peak axial force (3.25) (N)",
                s(&r.basic_iv, |x| x.summary.peak_axial_force_n),
                th(thesis::PEAK_AXIAL_FORCE_N),
            ),
        );
        push(
            &mut out,
            row(
                "tracking RMS (3.24) (rad)",
                s(&r.basic_iv, |x| x.summary.tracking_rms_rad),
                th(thesis::BASIC_RMS_RAD),
            ),
        );
        push(
            &mut out,
            row("armature loss (J)", s(&r.basic_iv, |x| x.summary.armature_loss_j), None),
        );
        push(
            &mut out,
            row("energy residual (J)", s(&r.basic_iv, |x| x.summary.energy_residual_j), None),
        );
        push(&mut out, "-- Table IV, complex friction model".into());
        push(
            &mut out,
            row(
                "preload F_P = 10 % peak (N)",
                self.summary.basic_table_iv.preload_n,
                th(thesis::PRELOAD_N),
            ),
        );
        push(
            &mut out,
            row(
                "charge gain (C)",
                s(&r.complex_iv, |x| x.summary.charge_gain_c),
                th(thesis::COMPLEX_CHARGE_C),
            ),
        );
        push(
            &mut out,
            row(
                "capacitor energy gain (J)",
                s(&r.complex_iv, |x| x.summary.capacitor_energy_gain_j),
                th(thesis::COMPLEX_ENERGY_J),
            ),
        );
        push(
            &mut out,
            row(
                "lowest screw efficiency",
                s(&r.complex_iv, |x| x.summary.min_screw_efficiency),
                th(thesis::COMPLEX_MIN_EFFICIENCY),
            ),
        );
        push(
            &mut out,
            row("friction loss (J)", s(&r.complex_iv, |x| x.summary.friction_loss_j), None),
        );
        push(
            &mut out,
            row("armature loss (J)", s(&r.complex_iv, |x| x.summary.armature_loss_j), None),
        );
        push(
            &mut out,
            row(
                "tracking RMS (3.24) (rad)",
                s(&r.complex_iv, |x| x.summary.tracking_rms_rad),
                th(thesis::COMPLEX_RMS_RAD),
            ),
        );
        push(
            &mut out,
            row("energy residual (J)", s(&r.complex_iv, |x| x.summary.energy_residual_j), None),
        );
        push(&mut out, "-- Table V trial 1, generalized friction model".into());
        push(
            &mut out,
            row(
                "charge gain (C)",
                s(&r.gen_v1, |x| x.summary.charge_gain_c),
                th(thesis::GEN_CHARGE_C),
            ),
        );
        push(
            &mut out,
            row(
                "capacitor energy gain (J)",
                s(&r.gen_v1, |x| x.summary.capacitor_energy_gain_j),
                th(thesis::GEN_ENERGY_J),
            ),
        );
        push(
            &mut out,
            row(
                "friction loss (J)",
                s(&r.gen_v1, |x| x.summary.friction_loss_j),
                th(thesis::GEN_FRICTION_J),
            ),
        );
        push(
            &mut out,
            row("imbalance - friction (J)", s(&r.gen_v1, |x| x.summary.energy_residual_j), None),
        );
        push(
            &mut out,
            row(
                "tracking RMS (3.24) (rad)",
                s(&r.gen_v1, |x| x.summary.tracking_rms_rad),
                th(thesis::GEN_RMS_RAD),
            ),
        );
        push(
            &mut out,
            format!(
                "-- BBO basic model, five trials ({} x {}; all ten trials {:.1} s wall)",
                r.settings.population_size, r.settings.generations, r.bbo_secs
            ),
        );
        for (k, (t, sim)) in r.basic_trials.iter().enumerate() {
            push(
                &mut out,
                format!(
                    "trial {} (seed {}, {:.1} s, {} of {} candidates infeasible): lead {} mm/rev, charge gain {:.5} C, max |u| {:.6}",
                    k + 1,
                    t.seed,
                    t.secs,
                    t.run.infeasible_evaluations(),
                    t.run.evaluations,
                    t.best.lead_mm_per_rev,
                    sim.summary.charge_gain_c,
                    sim.summary.max_abs_converter_ratio
                ),
            );
        }
        push(
            &mut out,
            format!(
                "five-trial charge gain spread: {bmin:.5} .. {bmax:.5} C; best: seed {basic_seed}"
            ),
        );
        push(
            &mut out,
            row(
                "best charge gain, BBO (C)",
                basic_bbo_sim.summary.charge_gain_c,
                th(thesis::BASIC_CHARGE_C),
            ),
        );
        push(
            &mut out,
            row(
                "best charge gain, BBO + polish (C)",
                r.basic_best_sim.summary.charge_gain_c,
                th(thesis::BASIC_CHARGE_C),
            ),
        );
        push(&mut out, format!("   design {:?}", values_from_design(&r.basic_best)));
        push(&mut out, row("complex at optimum: preload (N)", r.preload_opt, None));
        push(
            &mut out,
            row(
                "complex at optimum: charge gain (C)",
                s(&r.complex_opt, |x| x.summary.charge_gain_c),
                None,
            ),
        );
        push(
            &mut out,
            format!(
                "-- BBO generalized model, five trials ({} x {})",
                r.settings.population_size, r.settings.generations
            ),
        );
        for (k, PolishedTrial { seed, run, best, sim, secs, polished_sim, .. }) in
            r.gen_trials.iter().enumerate()
        {
            let (tq, te, tf) = thesis::TABLE_V[k];
            push(
                &mut out,
                format!(
                    "trial {} (seed {seed}, {secs:.1} s, {} of {} candidates infeasible): lead {} mm/rev",
                    k + 1,
                    run.infeasible_evaluations(),
                    run.evaluations,
                    best.lead_mm_per_rev
                ),
            );
            push(&mut out, row("   charge gain (C)", sim.summary.charge_gain_c, th(tq)));
            push(
                &mut out,
                row("   capacitor energy gain (J)", sim.summary.capacitor_energy_gain_j, th(te)),
            );
            push(&mut out, row("   friction loss (J)", sim.summary.friction_loss_j, th(tf)));
            push(
                &mut out,
                row("   after polish: charge gain (C)", polished_sim.summary.charge_gain_c, th(tq)),
            );
        }
        push(
            &mut out,
            format!(
                "five-trial charge gain spread: {gmin:.5} .. {gmax:.5} C (thesis 0.055 .. 0.060 C)"
            ),
        );
        push(&mut out, format!("after Nelder-Mead polish:      {pmin:.5} .. {pmax:.5} C"));
        push(
            &mut out,
            format!(
                "-- BBO complex friction model, screw sized per candidate (not in the thesis), five trials ({} x {})",
                r.settings.population_size, r.settings.generations
            ),
        );
        for (k, (PolishedTrial { seed, run, best, sim, secs, polished_sim, .. }, preload_n)) in
            r.complex_trials.iter().enumerate()
        {
            push(
                &mut out,
                format!(
                    "trial {} (seed {seed}, {secs:.1} s, {} of {} candidates infeasible): lead {} mm/rev, preload {preload_n:.1} N, charge gain {:.5} C ({:.5} C polished), friction {:.3} J, armature {:.3} J, lowest screw efficiency {:.4}",
                    k + 1,
                    run.infeasible_evaluations(),
                    run.evaluations,
                    best.lead_mm_per_rev,
                    sim.summary.charge_gain_c,
                    polished_sim.summary.charge_gain_c,
                    sim.summary.friction_loss_j,
                    sim.summary.armature_loss_j,
                    sim.summary.min_screw_efficiency,
                ),
            );
        }
        push(
            &mut out,
            format!(
                "complex at the BBO basic optimum: {}",
                match &r.complex_opt {
                    Ok(_) => "feasible".to_string(),
                    Err(e) => e.to_string(),
                }
            ),
        );
        for d in &self.summary.diagnostics {
            push(&mut out, d.to_string());
        }
        push(
            &mut out,
            format!("wall time: {:.1} s; outputs in {}", self.summary.wall_time_s, dir.display()),
        );
        out
    }
}

/// Generation numbers and best costs of a run's history.
fn convergence(run: &OptimizationResult) -> (Vec<f64>, Vec<f64>) {
    (
        run.history.iter().map(|h| h.generation as f64).collect(),
        run.history.iter().map(|h| h.best_cost).collect(),
    )
}
