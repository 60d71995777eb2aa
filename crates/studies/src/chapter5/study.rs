//! The Chapter V study (thesis §5.4-§5.6, Tables XII-XVII, Figures 40-45):
//! the 50 gains of the switched robust tracking/impedance controller tuned
//! by BBO on a trial's stride ([`super::stride_from_trial`]), with the
//! Table XIV seeds and the thesis' Table XVII gains as baselines, a
//! robustness check (plant masses and inertias x 0.9 / 1.1) and an
//! integration check of each optimum.
//!
//! [`run`] returns a [`Report`]; [`Report::write`] writes `summary.json`
//! (the serialization of [`Report::summary`]), `tables.md`,
//! `table_xvi.csv` / `table_xvii.csv` (when BBO ran), the figures and
//! `best_run.csv`, then `index.html`. Each BBO trial checkpoints to
//! [`Config::checkpoint_dir`] and resumes from there; progress goes to
//! stderr.
//!
//! A closed loop whose FSM never leaves swing is a failure: its `failure`
//! says so and a `fsm_stuck_in_swing` diagnostic is reported.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use controllers::cost::StrideCost;
use controllers::fsm::DEFAULT_MIN_DWELL_S;
use controllers::hip::{Integration, Method, Tolerances};
use controllers::physics::{KneeEnergyReport, LoopPhysics, RobotReferenceEnergy};
use controllers::stride::{GainProblem, StrideRun, StrideSetup};
use controllers::switched::{
    STATE_GAIN_NAMES, SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, TABLE_XVII,
};
use evo_opt::{
    Bbo, BboSettings, GenerationRecord, MultiStartOptions, ProgressLog, TrialCheckpoints,
};
use hiprobot_dynamics::RobotModel;
use serde::{Deserialize, Serialize};

use super::{StrideOptions, TrialStride, stride_from_trial};
use crate::report::{CsvTable, Figure, LinePlot, write_atomic, write_index_html, write_json};
use crate::trial::TrialSpec;
use crate::{Diagnostic, Severity, StudyError};

/// Fixed ROS2 steps per 10 ms reference sample of the integration check's
/// fixed-step rows (0.25 ms). Fixed steps do not control the error, and BBO
/// exploits that error; the default is therefore error-controlled
/// (`Integration::chapter5`).
const FIXED_SUBSTEPS: usize = 40;

/// Source description of the bundled trial's first stride in `summary.json`.
const BUNDLED_SOURCE: &str =
    "bundled CSU trial (gaitanalysistoolkit 0.2.0), right leg, first toe-off to toe-off stride";

/// What a Chapter V run does. `Default` is the thesis' run on the bundled
/// trial: 5 BBO trials of 50 x 200, ROS34PW2 error-controlled integration,
/// heel leveled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Config {
    /// The trial.
    pub trial: TrialSpec,
    /// Which stride and how its contact is built.
    pub stride: StrideOptions,
    /// BBO trials (seeds `first_seed..first_seed + trials`).
    pub trials: usize,
    /// BBO generations.
    pub generations: usize,
    /// BBO population.
    pub population: usize,
    /// Seed of the first trial.
    pub first_seed: u64,
    /// Only the baselines and `gains_files`, no BBO.
    pub evaluate_only: bool,
    /// `Some(n)`: fixed ROS2 steps, n per reference sample, instead of
    /// error control.
    pub fixed_substeps: Option<usize>,
    /// Jacobian reuse (steps); default 1 for fixed steps, the tolerances'
    /// own for adaptive.
    pub jacobian_every: Option<usize>,
    /// Multiplies every adaptive tolerance.
    pub tolerance_scale: f64,
    /// The adaptive setting: ROS34PW2 (`Tolerances::chapter5`) or ROS2
    /// (`Tolerances::ros2`).
    pub method: Method,
    /// Overrides the adaptive largest step (s).
    pub max_step_s: Option<f64>,
    /// Locate FSM switches to within this time (s).
    pub switch_location_s: Option<f64>,
    /// Overrides the (scaled) knee-work absolute tolerance (J).
    pub knee_tolerance_j: Option<f64>,
    /// Run the integration study instead (`integration_check.md` / `.json`).
    pub check_integration: bool,
    /// Extra gain vectors (JSON arrays of 50, or objects with `gains`) to
    /// evaluate.
    pub gains_files: Vec<PathBuf>,
    /// Scales the plant's masses and inertias (controller Θ0 nominal).
    pub mass_scale: Option<f64>,
    /// Where BBO checkpoints are kept (and resumed from); `None`: none.
    pub checkpoint_dir: Option<PathBuf>,
    /// A `summary.json` of an earlier run whose trials' gains the
    /// integration check also simulates.
    pub previous_summary: Option<PathBuf>,
    /// The closed loop's physics: the thesis' T_IC with bumpless switching
    /// and every drive's limits (default), the same without limits, or the
    /// as-built loop (see [`PhysicsChoice`]).
    pub physics: PhysicsChoice,
}

/// Which `controllers::physics::LoopPhysics` a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PhysicsChoice {
    /// `LoopPhysics::as_built`: the ground force fed forward on all four
    /// joints, the compensator state carried across switches, no limits
    /// (the loop of `docs/chapter5.md`'s as-built BBO trials).
    AsBuilt,
    /// `LoopPhysics::chapter5`: T_IC as printed (knee and ankle rows),
    /// r continuous across switches, anti-windup.
    Chapter5,
    /// `LoopPhysics::chapter5` with every drive's limits, saturating
    /// ([`super::drive_limits`]: the hip-robot rig's slide and hip, the
    /// Chapter III knee drive sized to the stride, the ankle drive): the
    /// default, a loop a prosthesis on a hip-robot rig could run.
    #[default]
    Limited,
}

impl PhysicsChoice {
    /// The loop physics of this choice on `stride` (whose human knee sizes
    /// the knee drive of [`PhysicsChoice::Limited`]).
    ///
    /// # Errors
    /// As [`super::knee_drive()`].
    pub fn physics(self, stride: &TrialStride) -> Result<LoopPhysics, StudyError> {
        Ok(match self {
            Self::AsBuilt => LoopPhysics::as_built(),
            Self::Chapter5 => LoopPhysics::chapter5(),
            Self::Limited => LoopPhysics::chapter5()
                .with_limits(super::drive_limits(&stride_knee_drive(stride)?)),
        })
    }
}

/// The Table IV knee drive sized to `stride`'s human knee.
///
/// # Errors
/// As [`super::knee_drive()`].
pub fn stride_knee_drive(stride: &TrialStride) -> Result<super::KneeDrive, StudyError> {
    let t = stride.setup.reference.time_s();
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1).max(1) as f64;
    super::knee_drive(
        &actuator::params::DesignParams::table_iv(),
        &stride.knee_flexion_rad,
        &stride.knee_moment_nm,
        dt,
    )
}

impl Default for Config {
    fn default() -> Self {
        Self {
            trial: TrialSpec::bundled(),
            stride: StrideOptions::default(),
            trials: 5,
            generations: 200,
            population: 50,
            first_seed: 1,
            evaluate_only: false,
            fixed_substeps: None,
            jacobian_every: None,
            tolerance_scale: 1.0,
            method: Method::Ros34pw2,
            max_step_s: None,
            switch_location_s: None,
            knee_tolerance_j: None,
            check_integration: false,
            gains_files: Vec::new(),
            mass_scale: None,
            checkpoint_dir: None,
            previous_summary: None,
            physics: PhysicsChoice::Limited,
        }
    }
}

impl Config {
    /// Checks the options.
    ///
    /// # Errors
    /// [`StudyError::Option`] naming the option out of range.
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad = |option: &'static str, reason: String| Err(StudyError::Option { option, reason });
        if self.trials == 0 {
            return bad("--trials", "must be at least 1".into());
        }
        if self.generations == 0 {
            return bad("--generations", "must be at least 1".into());
        }
        if self.population < 3 {
            return bad("--population", format!("{} is below 3", self.population));
        }
        if self.stride.stride == 0 {
            return bad("--stride", "strides are numbered from 1".into());
        }
        if !(self.tolerance_scale.is_finite() && self.tolerance_scale > 0.0) {
            return bad(
                "--tolerance-scale",
                format!("{} must be finite and > 0", self.tolerance_scale),
            );
        }
        for (option, value) in [
            ("--max-step", self.max_step_s),
            ("--switch-location", self.switch_location_s),
            ("--knee-tolerance", self.knee_tolerance_j),
            ("--mass-scale", self.mass_scale),
        ] {
            if let Some(h) = value
                && !(h.is_finite() && h > 0.0)
            {
                return bad(option, format!("{h} must be finite and > 0"));
            }
        }
        if self.fixed_substeps == Some(0) {
            return bad("--fixed-steps", "must be >= 1".into());
        }
        if self.jacobian_every == Some(0) {
            return bad("--jacobian-every", "must be >= 1".into());
        }
        Ok(())
    }

    /// The integration setting the options name.
    pub fn integration(&self) -> Integration {
        match self.fixed_substeps {
            Some(substeps) => {
                Integration::Fixed { substeps, jacobian_every: self.jacobian_every.unwrap_or(1) }
            }
            None => {
                let base = match self.method {
                    Method::Ros34pw2 => Tolerances::chapter5(),
                    Method::Ros2 => Tolerances::ros2(),
                };
                let tol = base.scaled(self.tolerance_scale);
                Integration::Adaptive(Tolerances {
                    jacobian_every: self.jacobian_every.unwrap_or(tol.jacobian_every),
                    max_step_s: self.max_step_s.unwrap_or(tol.max_step_s),
                    switch_location_s: self.switch_location_s.or(tol.switch_location_s),
                    knee_energy_j: self.knee_tolerance_j.unwrap_or(tol.knee_energy_j),
                    ..tol
                })
            }
        }
    }

    /// Whether this is the bundled trial's first stride (the thesis' run).
    fn is_bundled_first_stride(&self) -> bool {
        self.trial.path.is_none() && self.stride.stride == 1
    }
}

/// The (5.21) terms of one simulated stride as `summary.json` names them;
/// one definition for the trials, baselines, robustness and fine-step rows.
#[derive(Debug, Serialize, Clone, Copy)]
pub struct CostTerms {
    /// Knee tracking RMS (rad).
    pub q3_rms_rad: f64,
    /// Ankle tracking RMS (rad).
    pub q4_rms_rad: f64,
    /// Knee-energy term (J).
    #[serde(rename = "e3_cost_J")]
    pub e3_cost_j: f64,
    /// GRF RMS error (N).
    #[serde(rename = "grf_rms_N")]
    pub grf_rms_n: f64,
    /// Cost (5.21).
    pub cost: f64,
    /// Energy absorbed at the knee (J).
    #[serde(rename = "delta_e3_J")]
    pub delta_e3_j: f64,
    /// The simulation diverged.
    pub diverged: bool,
}

impl From<StrideCost> for CostTerms {
    fn from(c: StrideCost) -> Self {
        Self {
            q3_rms_rad: c.q3_rms_rad,
            q4_rms_rad: c.q4_rms_rad,
            e3_cost_j: c.e3_cost_j,
            grf_rms_n: c.grf_rms_n,
            cost: c.cost,
            delta_e3_j: c.delta_e3_j,
            diverged: c.diverged,
        }
    }
}

/// One BBO trial.
#[derive(Debug, Clone, Serialize)]
pub struct TrialOut {
    /// Its seed.
    pub seed: u64,
    /// Cost terms of the optimum.
    #[serde(flatten)]
    pub terms: CostTerms,
    /// ΔE3 minus the reference knee energy (J).
    #[serde(rename = "delta_e3_minus_reference_J")]
    pub delta_e3_minus_reference_j: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Cost evaluations.
    pub evaluations: usize,
    /// Infeasible evaluations.
    pub infeasible_evaluations: usize,
    /// The 50 optimized gains (state-major, Table XIII order).
    pub gains: Vec<f64>,
    /// The FSM of the optimized run.
    pub fsm: FsmCheck,
    /// Cost with plant masses and inertias scaled.
    pub robustness: Vec<RobustnessOut>,
    /// The same gains re-simulated more finely (adaptive: tolerances / 10;
    /// fixed steps: a quarter of the step): the integration sensitivity of
    /// each term.
    pub fine_step: RobustnessOut,
    /// Peak commanded torque (force) per joint: slide (N), hip, knee, ankle (N m).
    #[serde(rename = "peak_torque_Nm")]
    pub peak_torque_nm: [f64; 4],
    /// Per joint, the largest share of its drive's torque cap the command
    /// used (1 = at the cap; 0 without drive limits).
    pub peak_limit_use: [f64; 4],
    /// Per joint, the largest torque jump at an FSM switch (the deviation
    /// from the pre-switch command within the 5 ms after it; N, N m).
    #[serde(rename = "largest_switch_jump_Nm")]
    pub largest_switch_jump_nm: [f64; 4],
    /// Where the absorbed knee energy comes from, per stride and FSM state (J).
    #[serde(rename = "knee_energy_split_J")]
    pub knee_energy_split_j: Option<KneeEnergyReport>,
}

/// The FSM over one simulated stride.
#[derive(Debug, Serialize, Clone)]
pub struct FsmCheck {
    /// States entered, in order (thesis numbers).
    pub sequence: Vec<usize>,
    /// Simulated time (s) at which each state of `sequence` was entered.
    pub entered_at_s: Vec<f64>,
    /// Every state visited exactly once, in ring order from the first
    /// ([`once_per_stride`]); a final return to the first state, the next
    /// cycle's start at the stride's closing toe off, is allowed.
    pub once_in_order: bool,
    /// The sequence ends with that return to the first state.
    pub closes_cycle: bool,
    /// Shortest dwell (s) among completed states.
    pub min_dwell_s: f64,
    /// No dwell shorter than the table's minimum.
    pub no_chattering: bool,
}

impl FsmCheck {
    /// The FSM never entered a stance state (thesis states 0-2): the foot
    /// never took the ground, whatever the cost says.
    pub fn stuck_in_swing(&self) -> bool {
        !self.sequence.iter().any(|&s| s <= 2)
    }
}

/// Cost terms on a scaled plant.
#[derive(Debug, Clone, Serialize)]
pub struct RobustnessOut {
    /// Scale of the plant's masses and inertias.
    pub mass_inertia_scale: f64,
    /// Cost terms.
    #[serde(flatten)]
    pub terms: CostTerms,
}

/// A baseline gain set simulated once.
#[derive(Debug, Clone, Serialize)]
pub struct BaselineOut {
    /// Which gains.
    pub name: String,
    /// Cost terms.
    #[serde(flatten)]
    pub terms: CostTerms,
    /// Why the closed loop failed, if it did (an FSM that never leaves
    /// swing is a failure).
    pub failure: Option<String>,
    /// Integrated again with ROS2 after ROS34PW2 failed (`Tolerances::ros2_fallback`).
    pub fell_back_to_ros2: bool,
    /// The FSM.
    pub fsm: FsmCheck,
    /// Peak commanded torque (force) per joint: slide (N), hip, knee, ankle (N m).
    #[serde(rename = "peak_torque_Nm")]
    pub peak_torque_nm: [f64; 4],
    /// Per joint, the largest share of its drive's torque cap the command
    /// used (1 = at the cap; 0 without drive limits).
    pub peak_limit_use: [f64; 4],
    /// Per joint, the largest torque jump at an FSM switch (the deviation
    /// from the pre-switch command within the 5 ms after it; N, N m).
    #[serde(rename = "largest_switch_jump_Nm")]
    pub largest_switch_jump_nm: [f64; 4],
    /// Where the absorbed knee energy comes from, per stride and FSM state (J).
    #[serde(rename = "knee_energy_split_J")]
    pub knee_energy_split_j: Option<KneeEnergyReport>,
}

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Reference knee energy over the stride (J).
    #[serde(rename = "reference_energy_J")]
    pub reference_energy_j: f64,
    /// The robot model's own knee energy along the reference (its inverse
    /// dynamics without ground force and with the contact model's), beside
    /// the human's `reference_energy_J` (J).
    #[serde(rename = "reference_energy_robot_J")]
    pub reference_energy_robot_j: RobotReferenceEnergy,
    /// The BBO trials.
    pub trials: Vec<TrialOut>,
    /// The baselines.
    pub baselines: Vec<BaselineOut>,
    /// The stride.
    pub data: DataOut,
    /// BBO settings.
    pub bbo: BboSettings,
    /// Controller settings.
    pub controller: ControllerOut,
    /// The thesis' Table XVI ranges.
    pub thesis: ThesisOut,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
    /// What the run found doubtful.
    pub diagnostics: Vec<Diagnostic>,
}

/// The stride and its set-up.
#[derive(Debug, Clone, Serialize)]
pub struct DataOut {
    /// Trial, leg and stride.
    pub source: String,
    /// Stride start (s).
    pub stride_start_s: f64,
    /// Stride end (s).
    pub stride_end_s: f64,
    /// Reference samples.
    pub samples: usize,
    /// Body weight (N).
    #[serde(rename = "body_weight_N")]
    pub body_weight_n: f64,
    /// Thigh, shank, foot (m).
    pub link_lengths_m: [f64; 3],
    /// Belt surface velocity (m/s; 0 overground).
    pub belt_surface_velocity_m_per_s: f64,
    /// RMS error of the stride's contact fit (N).
    #[serde(rename = "contact_fit_cost_N")]
    pub contact_fit_cost_n: f64,
    /// The fitted contact model.
    pub contact_params: contact::model::NovelParams,
    /// Thesis §4.4 heel leveling: the heel contact point is this much lower
    /// than the IK heel point, in the contact fit and in the plant (m).
    pub heel_leveling_offset_m: f64,
    /// FSM state of the first sample.
    pub initial_fsm_state: usize,
}

/// Controller settings.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerOut {
    /// Robust term ρ.
    pub rho: f64,
    /// Robust term ε.
    pub epsilon: f64,
    /// Compensator rate (1/s).
    pub compensator_rate_per_s: f64,
    /// FSM minimum dwell (s).
    pub fsm_min_dwell_s: f64,
    /// Table XV hip gains.
    pub hip_gains: controllers::switched::HipGains,
    /// The integrator, in words.
    pub integrator: &'static str,
    /// Its settings.
    pub integration: Integration,
    /// The loop's physics (switch rule, T_IC rows, drive limits).
    pub physics_choice: PhysicsChoice,
    /// Its settings.
    pub physics: LoopPhysics,
    /// The knee drive of [`PhysicsChoice::Limited`] (`None` otherwise).
    pub knee_drive: Option<super::KneeDrive>,
}

/// The thesis' Table XVI ranges.
#[derive(Debug, Clone, Serialize)]
pub struct ThesisOut {
    /// q3 RMS (rad).
    pub q3_rms_rad: [f64; 2],
    /// q4 RMS (rad).
    pub q4_rms_rad: [f64; 2],
    /// GRF RMS (N).
    #[serde(rename = "grf_rms_N")]
    pub grf_rms_n: [f64; 2],
    /// ΔE3 tolerance (J).
    #[serde(rename = "delta_e3_tolerance_J")]
    pub delta_e3_tolerance_j: f64,
    /// AB01's reference knee energy (J).
    #[serde(rename = "reference_energy_J")]
    pub reference_energy_j: f64,
}

/// The integration study's result (`Config::check_integration`).
#[derive(Debug, Clone, Serialize)]
pub struct IntegrationRow {
    /// Which gains.
    pub gains: String,
    /// Which integration setting.
    pub integration: String,
    /// Knee tracking RMS (rad).
    pub q3_rms_rad: f64,
    /// Ankle tracking RMS (rad).
    pub q4_rms_rad: f64,
    /// GRF RMS (N).
    #[serde(rename = "grf_rms_N")]
    pub grf_rms_n: f64,
    /// ΔE3 (J).
    #[serde(rename = "delta_e3_J")]
    pub delta_e3_j: f64,
    /// Cost (5.21).
    pub cost: f64,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand-side calls.
    pub rhs_calls: usize,
    /// Smallest step (s).
    pub min_step_s: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Why it failed, if it did.
    pub failure: Option<String>,
}

/// A Chapter V run.
#[derive(Debug, Clone)]
pub struct Report {
    /// Serialized as `summary.json` (`None` for the integration study).
    pub summary: Option<Summary>,
    /// The integration study's rows (`Config::check_integration`).
    pub integration_check: Vec<IntegrationRow>,
    /// `tables.md` (or `integration_check.md`).
    pub tables_md: String,
    table_xvi: Option<(CsvTable, CsvTable)>,
    plot: Option<Plot>,
}

/// What the figures show: the best run (or the first seed candidate's).
#[derive(Debug, Clone)]
struct Plot {
    setup: StrideSetup,
    knee_power_w: Vec<f64>,
    run: StrideRun,
    /// Generation and the best candidate's cost terms, per generation.
    convergence: Vec<(f64, StrideCost)>,
    /// The plotted run's knee-energy split (`None`: evaluate-only).
    knee_energy: Option<KneeEnergyReport>,
}

/// The knee-energy decomposition of `gains` on `setup`: the same stride run
/// again with the split's accumulators on (they leave the other states'
/// error norm as it is; the step sequence may differ at rounding level).
fn energy_split(
    setup: &StrideSetup,
    gains: &SwitchedGains,
) -> Result<Option<KneeEnergyReport>, StudyError> {
    let mut split = setup.clone();
    split.physics = split.physics.with_knee_energy_split();
    Ok(split.simulate(gains)?.knee_energy)
}

fn baseline(name: &str, run: &StrideRun) -> BaselineOut {
    let c = run.cost;
    let fsm = fsm_check(run);
    let failure = run.failure.as_ref().map(ToString::to_string).or_else(|| {
        fsm.stuck_in_swing().then(|| {
            format!(
                "the FSM never left swing (states entered {:?}): the foot never took the ground",
                fsm.sequence
            )
        })
    });
    BaselineOut {
        name: name.to_owned(),
        terms: c.into(),
        failure,
        fell_back_to_ros2: run.stats.fell_back_to_ros2,
        fsm,
        peak_torque_nm: run.peak_torque_nm,
        peak_limit_use: run.peak_limit_use,
        largest_switch_jump_nm: largest_switch_jump(run),
        knee_energy_split_j: None,
    }
}

/// Per joint, the largest torque jump at any FSM switch of `run`.
fn largest_switch_jump(run: &StrideRun) -> [f64; 4] {
    run.switch_log.iter().fold([0.0; 4], |mut m, r| {
        let jump = r.torque_jump();
        for j in 0..4 {
            m[j] = m[j].max(jump[j]);
        }
        m
    })
}

/// A `fsm_stuck_in_swing` failure diagnostic for a run whose FSM never
/// entered a stance state.
fn stuck_diagnostic(what: &str, fsm: &FsmCheck, cost: f64) -> Option<Diagnostic> {
    fsm.stuck_in_swing().then(|| {
        Diagnostic::new(
            Severity::Warning,
            "fsm_stuck_in_swing",
            format!(
                "{what}: the closed loop's FSM never left swing (states entered {:?}); its cost {cost:.4} does not describe walking",
                fsm.sequence
            ),
        )
    })
}

fn fsm_check(run: &StrideRun) -> FsmCheck {
    let sequence: Vec<usize> = run.switches.iter().map(|(_, s)| s.index()).collect();
    let once_in_order = once_per_stride(&sequence);
    let mut dwell = f64::INFINITY;
    for w in run.switches.windows(2) {
        dwell = dwell.min(w[1].0 - w[0].0);
    }
    FsmCheck {
        closes_cycle: once_in_order && sequence.len() == 6,
        sequence,
        entered_at_s: run.switches.iter().map(|(t, _)| *t).collect(),
        once_in_order,
        min_dwell_s: dwell,
        no_chattering: dwell >= DEFAULT_MIN_DWELL_S - 1e-9,
    }
}

/// The FSM went once around the five-state ring over one stride: the states
/// entered are the ring order from the first one, each once, optionally
/// followed by the first state again. A toe-off to toe-off stride starts
/// and ends with swing flexion, so the closing toe off may fall just inside
/// the last sample (`[3, 4, 0, 1, 2, 3]`) or just after it (`[3, 4, 0, 1, 2]`);
/// both are one cycle. Anything else (a missing state, a repeat, a reversal,
/// more than one return) fails.
pub fn once_per_stride(sequence: &[usize]) -> bool {
    let Some(&first) = sequence.first() else {
        return false;
    };
    (sequence.len() == 5 || sequence.len() == 6)
        && sequence.iter().enumerate().all(|(k, &s)| s == (first + k) % 5)
}

fn scaled_plant(setup: &StrideSetup, scale: f64) -> Result<StrideSetup, StudyError> {
    let p = setup.plant.params().with_mass_scale(scale);
    let mut s = setup.clone();
    s.plant = RobotModel::new(p, setup.plant.friction())?;
    Ok(s)
}

/// Builds the stride of `config` and runs the study (progress on stderr).
///
/// # Errors
/// [`StudyError`] from the options, the trial, the set-up, a simulation,
/// the optimizer or its checkpoint.
pub fn run(config: &Config) -> Result<Report, StudyError> {
    config.validate()?;
    eprintln!("chapter5: loading the trial, IK, inverse dynamics, contact fit ...");
    let loaded = crate::trial::load(&config.trial)?;
    let r = stride_from_trial(&loaded, &config.stride)?;
    run_on_stride(config, r, &loaded.path, &loaded.side_label)
}

/// The study on a stride already built (by [`stride_from_trial`] or by
/// hand); `path` and `side` name the trial in the summary.
///
/// # Errors
/// As [`run`].
pub fn run_on_stride(
    config: &Config,
    mut r: TrialStride,
    path: &Path,
    side: &str,
) -> Result<Report, StudyError> {
    let started = Instant::now();
    config.validate()?;
    r.setup.integration = config.integration();
    r.setup.physics = config.physics.physics(&r)?;
    if let Some(scale) = config.mass_scale {
        eprintln!("chapter5: plant masses and inertias x {scale} (controller Θ0 nominal)");
        r.setup = scaled_plant(&r.setup, scale)?;
    }
    let setup = &r.setup;
    let mut diagnostics = r.diagnostics.clone();
    let extra_gains = config
        .gains_files
        .iter()
        .map(|p| read_gains(p).map(|g| (p.display().to_string(), g)))
        .collect::<Result<Vec<_>, _>>()?;
    if config.check_integration {
        let previous = config.previous_summary.as_deref();
        let (tables_md, rows) = check_integration(previous, setup, &extra_gains)?;
        return Ok(Report {
            summary: None,
            integration_check: rows,
            tables_md,
            table_xvi: None,
            plot: None,
        });
    }
    let initial = setup.classify_first_sample();
    eprintln!(
        "chapter5: stride {:.2}-{:.2} s ({} samples), reference knee energy {:.3} J, contact fit {:.1} N RMS, initial state {}",
        r.stride_s.0,
        r.stride_s.1,
        setup.reference.time_s().len(),
        setup.reference_energy_j,
        r.contact_cost_n,
        initial.name()
    );
    // Baselines: the Table XIV seeds and the thesis' own optimized gains.
    let mut baselines = Vec::new();
    for (k, cand) in TABLE_XIV_CANDIDATES.iter().enumerate() {
        let g = SwitchedGains::repeated(*cand, TABLE_XV_HIP)?;
        let t0 = Instant::now();
        let run = setup.simulate(&g)?;
        eprintln!(
            "chapter5: Table XIV candidate {}: cost {:.4} ({:.3} s)",
            k + 1,
            run.cost.cost,
            t0.elapsed().as_secs_f64()
        );
        let mut b = baseline(&format!("Table XIV candidate {}", k + 1), &run);
        b.knee_energy_split_j = energy_split(setup, &g)?;
        baselines.push(b);
    }
    for (k, trial) in TABLE_XVII.iter().enumerate() {
        let g = SwitchedGains::new(TABLE_XV_HIP, *trial)?;
        let run = setup.simulate(&g)?;
        eprintln!("chapter5: thesis Table XVII trial {} gains: cost {:.4}", k + 1, run.cost.cost);
        let f = fsm_check(&run);
        eprintln!("chapter5:   FSM {:?} entered at {:.3?} s", f.sequence, f.entered_at_s);
        let mut b = baseline(&format!("Table XVII trial {} gains", k + 1), &run);
        b.knee_energy_split_j = energy_split(setup, &g)?;
        baselines.push(b);
    }
    for (name, g) in &extra_gains {
        let t0 = Instant::now();
        let run = setup.simulate(g)?;
        let f = fsm_check(&run);
        eprintln!(
            "chapter5: gains {name}: cost {:.4} (q3 {:.6} q4 {:.6} E3 {:.4} J GRF {:.2} N), FSM {:?} entered at {:.3?} s, {} steps ({:.3} s){}",
            run.cost.cost,
            run.cost.q3_rms_rad,
            run.cost.q4_rms_rad,
            run.cost.e3_cost_j,
            run.cost.grf_rms_n,
            f.sequence,
            f.entered_at_s,
            run.stats.accepted_steps,
            t0.elapsed().as_secs_f64(),
            run.failure.as_ref().map(|f| format!("; failed: {f}")).unwrap_or_default()
        );
        let mut b = baseline(&format!("gains from {name}"), &run);
        b.knee_energy_split_j = energy_split(setup, g)?;
        baselines.push(b);
    }
    for b in &baselines {
        diagnostics.extend(stuck_diagnostic(&b.name, &b.fsm, b.terms.cost));
    }
    let problem = GainProblem::new(setup)?;
    let settings = BboSettings {
        population_size: config.population,
        generations: config.generations,
        ..BboSettings::thesis_controller()
    };
    let bbo = Bbo::new(settings.clone())?;
    let seeds: Vec<Vec<f64>> = TABLE_XIV_CANDIDATES
        .iter()
        .map(|c| SwitchedGains::repeated(*c, TABLE_XV_HIP).map(|g| g.to_vector()))
        .collect::<Result<_, _>>()?;
    let mut trials = Vec::new();
    let mut best_runs = Vec::new();
    let mut histories = Vec::new();
    if !config.evaluate_only {
        // The trials one after another, each population on rayon (one
        // stride costs tens of milliseconds); each trial checkpoints to its
        // own file and resumes from it.
        let options = MultiStartOptions {
            initial_candidates: seeds.clone(),
            parallel_trials: false,
            parallel_population: true,
            checkpoints: config.checkpoint_dir.as_ref().map(|dir| TrialCheckpoints {
                dir: dir.clone(),
                prefix: checkpoint_prefix(config, &setup.integration, path),
                every_generations: 5,
            }),
            progress: Some(ProgressLog { label: "chapter5 trial".into(), every: 10 }),
            ..MultiStartOptions::with_seeds(
                (0..config.trials as u64).map(|k| config.first_seed + k).collect(),
            )
        };
        let runs = evo_opt::multi_start(&bbo, &problem, &options)?;
        for (k, trial) in runs.trials.into_iter().enumerate() {
            let (seed, result) = (trial.seed, trial.result);
            // Over every session of a resumed trial.
            let wall = result.elapsed_s;
            let gains = SwitchedGains::from_vector(&result.best_values, TABLE_XV_HIP)?;
            let run = setup.simulate(&gains)?;
            let c = run.cost;
            let mut robustness = Vec::new();
            for scale in [0.9, 1.1] {
                let rc = scaled_plant(setup, scale)?.cost(&gains)?;
                robustness.push(RobustnessOut { mass_inertia_scale: scale, terms: rc.into() });
            }
            let fc = finer(setup).cost(&gains)?;
            let fine_step = RobustnessOut { mass_inertia_scale: 1.0, terms: fc.into() };
            eprintln!(
                "chapter5: trial {} done: cost {:.4} in {wall:.1} s (finer integration: {:.4}, ΔE3 {:.3} vs {:.3} J)",
                k + 1,
                c.cost,
                fc.cost,
                fc.delta_e3_j,
                c.delta_e3_j
            );
            let fsm = fsm_check(&run);
            diagnostics.extend(stuck_diagnostic(
                &format!("BBO trial {} (seed {seed})", k + 1),
                &fsm,
                c.cost,
            ));
            trials.push(TrialOut {
                seed,
                terms: c.into(),
                delta_e3_minus_reference_j: c.delta_e3_j - setup.reference_energy_j,
                wall_time_s: wall,
                evaluations: result.evaluations,
                infeasible_evaluations: result.infeasible_evaluations(),
                gains: result.best_values.clone(),
                fsm,
                robustness,
                fine_step,
                peak_torque_nm: run.peak_torque_nm,
                peak_limit_use: run.peak_limit_use,
                largest_switch_jump_nm: largest_switch_jump(&run),
                knee_energy_split_j: energy_split(setup, &gains)?,
            });
            histories.push(result.history.clone());
            best_runs.push(run);
        }
    }
    let (tables_md, table_xvi) = tables(setup, &trials, &baselines, r.heel_offset_m)?;
    let plot_run = trials
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.terms.cost.total_cmp(&b.1.terms.cost))
        .map(|(k, _)| k);
    let knee_energy = plot_run.and_then(|k| trials[k].knee_energy_split_j.clone());
    let (run, history) = match plot_run {
        Some(k) => (best_runs.swap_remove(k), histories.swap_remove(k)),
        // Evaluate-only: figures of the first seed candidate.
        None => (
            setup.simulate(&SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP)?)?,
            Vec::new(),
        ),
    };
    let plot = Plot {
        setup: setup.clone(),
        knee_power_w: r.knee_power_w.clone(),
        convergence: convergence(setup, &history)?,
        run,
        knee_energy,
    };
    let source = if config.is_bundled_first_stride() {
        BUNDLED_SOURCE.to_owned()
    } else {
        format!(
            "{} ({}), leg markers {side}, toe-off to toe-off stride {} ({:.2}-{:.2} s)",
            path.display(),
            if r.overground { "overground" } else { "treadmill" },
            r.stride,
            r.stride_s.0,
            r.stride_s.1
        )
    };
    let summary = Summary {
        reference_energy_j: setup.reference_energy_j,
        reference_energy_robot_j: setup.reference_energy_robot(),
        trials,
        baselines,
        data: DataOut {
            source,
            stride_start_s: r.stride_s.0,
            stride_end_s: r.stride_s.1,
            samples: setup.reference.time_s().len(),
            body_weight_n: r.body_weight_n,
            link_lengths_m: r.link_lengths_m,
            belt_surface_velocity_m_per_s: r.belt_surface_velocity_m_per_s,
            contact_fit_cost_n: r.contact_cost_n,
            contact_params: r.contact_params,
            heel_leveling_offset_m: r.heel_offset_m,
            initial_fsm_state: initial.index(),
        },
        bbo: settings,
        controller: ControllerOut {
            rho: setup.robust.rho(),
            epsilon: setup.robust.epsilon(),
            compensator_rate_per_s: controllers::robust::DEFAULT_COMPENSATOR_RATE,
            fsm_min_dwell_s: setup.table.min_dwell_s(),
            hip_gains: TABLE_XV_HIP,
            integrator: "linearly implicit W-method, ROS34PW2 (3rd order, embedded 2nd-order estimate) or ROS2 (2nd order, embedded 1st-order estimate) as `integration.method` says; per-state tolerances incl. the knee work; finite-difference Jacobian reused for `jacobian_every` steps and refreshed after a rejection and at FSM switches; FSM switches located to `switch_location_s` when set",
            integration: setup.integration,
            physics_choice: config.physics,
            physics: setup.physics,
            knee_drive: match config.physics {
                PhysicsChoice::Limited => Some(stride_knee_drive(&r)?),
                _ => None,
            },
        },
        thesis: ThesisOut {
            q3_rms_rad: [0.003954, 0.012917],
            q4_rms_rad: [0.004577, 0.010621],
            grf_rms_n: [51.01, 59.12],
            delta_e3_tolerance_j: 0.05,
            reference_energy_j: 9.565,
        },
        wall_time_s: started.elapsed().as_secs_f64(),
        diagnostics,
    };
    Ok(Report {
        summary: Some(summary),
        integration_check: Vec::new(),
        tables_md,
        table_xvi,
        plot: Some(plot),
    })
}

impl Report {
    /// Writes every output under `dir` (created), then `index.html`.
    ///
    /// # Errors
    /// [`StudyError::Report`] when a file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        std::fs::create_dir_all(dir)
            .map_err(|source| crate::report::ReportError::Io { path: dir.to_owned(), source })?;
        let Some(summary) = &self.summary else {
            write_atomic(&dir.join("integration_check.md"), self.tables_md.as_bytes())?;
            write_json(&dir.join("integration_check.json"), &self.integration_check)?;
            write_index_html(dir, "Chapter V: integration check")?;
            return Ok(());
        };
        if let Some((xvi, xvii)) = &self.table_xvi {
            xvi.write(&dir.join("table_xvi.csv"))?;
            xvii.write(&dir.join("table_xvii.csv"))?;
        }
        write_atomic(&dir.join("tables.md"), self.tables_md.as_bytes())?;
        if let Some(plot) = &self.plot {
            plot.write(dir)?;
        }
        write_json(&dir.join("summary.json"), summary)?;
        write_index_html(dir, "Chapter V: switched robust control of the hip robot")?;
        Ok(())
    }
}

/// The checkpoint file prefix of the BBO trials (`evo_opt` appends
/// `_seed<N>.json`): size, integration and heel leveling, and, for any other trial or stride than the bundled first
/// one, the trial's file name and the stride, so that no run resumes
/// another's checkpoint.
fn checkpoint_prefix(config: &Config, integration: &Integration, path: &Path) -> String {
    let trial = if config.is_bundled_first_stride() {
        String::new()
    } else {
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        format!(
            "_{stem}_{}_stride{}",
            config.trial.side.as_deref().unwrap_or("auto"),
            config.stride.stride
        )
    };
    let physics = match config.physics {
        PhysicsChoice::AsBuilt => "",
        PhysicsChoice::Chapter5 => "_physics-chapter5",
        PhysicsChoice::Limited => "_physics-limited",
    };
    format!(
        "checkpoint_{}x{}_{}{}{physics}{trial}",
        config.population,
        config.generations,
        integration_tag(integration),
        if config.stride.heel_leveling { "_leveled" } else { "" }
    )
}

/// The best candidate's cost terms per generation, re-evaluated (once per
/// distinct candidate).
fn convergence(
    setup: &StrideSetup,
    history: &[GenerationRecord],
) -> Result<Vec<(f64, StrideCost)>, StudyError> {
    let mut out = Vec::with_capacity(history.len());
    let mut last: Option<(Vec<f64>, StrideCost)> = None;
    for h in history {
        let c = match &last {
            Some((v, c)) if *v == h.best_values => *c,
            _ => {
                let c = setup.cost(&SwitchedGains::from_vector(&h.best_values, setup.hip)?)?;
                last = Some((h.best_values.clone(), c));
                c
            }
        };
        out.push((h.generation as f64, c));
    }
    Ok(out)
}

/// `tables.md` (baselines, Table XVI and XVII shapes, robustness,
/// integration and FSM checks) and, when BBO ran, the Table XVI and XVII
/// CSVs.
fn tables(
    setup: &StrideSetup,
    trials: &[TrialOut],
    baselines: &[BaselineOut],
    heel_offset_m: f64,
) -> Result<(String, Option<(CsvTable, CsvTable)>), StudyError> {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Baselines (heel contact point lowered by {:.1} mm, thesis §4.4 leveling; FSM states entered, thesis numbers 0-4):",
        1e3 * heel_offset_m
    );
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "| gains | q3 RMS (rad) | q4 RMS (rad) | E3 cost (J) | GRF RMS (N) | cost | FSM sequence | once in order | min dwell (s) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for b in baselines {
        let _ = writeln!(
            md,
            "| {} | {:.6} | {:.6} | {:.4} | {:.2} | {:.4}{} | {:?} | {} | {:.3} |",
            b.name,
            b.terms.q3_rms_rad,
            b.terms.q4_rms_rad,
            b.terms.e3_cost_j,
            b.terms.grf_rms_n,
            b.terms.cost,
            if b.terms.diverged { " (diverged)" } else { "" },
            b.fsm.sequence,
            b.fsm.once_in_order,
            b.fsm.min_dwell_s
        );
    }
    let _ = writeln!(md);
    let _ =
        writeln!(md, "Table XVI (shape): cost terms and knee energy of the optimized controllers");
    let _ = writeln!(
        md,
        "reference energy absorbed at the knee: {:.4} J (thesis AB01: 9.565 J)",
        setup.reference_energy_j
    );
    let _ = writeln!(md);
    let _ = write!(md, "| measure |");
    for (k, t) in trials.iter().enumerate() {
        let _ = write!(md, " trial {} (seed {}) |", k + 1, t.seed);
    }
    let _ = writeln!(md, " thesis range |");
    let _ = write!(md, "|---|");
    for _ in trials {
        let _ = write!(md, "---|");
    }
    let _ = writeln!(md, "---|");
    type Row = (&'static str, fn(&TrialOut) -> f64, &'static str, &'static str);
    let rows: [Row; 7] = [
        ("q3 cost (rad)", |t| t.terms.q3_rms_rad, "{:.6}", "0.0040-0.0129"),
        ("q4 cost (rad)", |t| t.terms.q4_rms_rad, "{:.6}", "0.0046-0.0106"),
        ("E3 cost (J)", |t| t.terms.e3_cost_j, "{:.4}", "0.0010-0.0491"),
        ("GRF cost (N)", |t| t.terms.grf_rms_n, "{:.2}", "51.01-59.12"),
        ("cost", |t| t.terms.cost, "{:.4}", "0.2708-0.3131"),
        ("ΔE3 (J)", |t| t.terms.delta_e3_j, "{:.4}", "9.5606-9.6141"),
        ("ΔE3 - reference (J)", |t| t.delta_e3_minus_reference_j, "{:+.4}", "within ±0.05"),
    ];
    for (name, f, fmt, thesis) in rows {
        let _ = write!(md, "| {name} |");
        for t in trials {
            let v = f(t);
            let s = match fmt {
                "{:.6}" => format!("{v:.6}"),
                "{:.4}" => format!("{v:.4}"),
                "{:.2}" => format!("{v:.2}"),
                _ => format!("{v:+.4}"),
            };
            let _ = write!(md, " {s} |");
        }
        let _ = writeln!(md, " {thesis} |");
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "Robustness (plant masses and inertias scaled, controller Θ0 nominal): cost at 0.9 / 1.1"
    );
    for (k, t) in trials.iter().enumerate() {
        let c: Vec<String> = t
            .robustness
            .iter()
            .map(|r| {
                format!("{:.4}{}", r.terms.cost, if r.terms.diverged { " (diverged)" } else { "" })
            })
            .collect();
        let _ = writeln!(md, "- trial {}: nominal {:.4}, {}", k + 1, t.terms.cost, c.join(" / "));
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "Integration check: the optimized gains re-simulated more finely (adaptive: tolerances / 10; fixed: step / 4) (cost; ΔE3 J):"
    );
    for (k, t) in trials.iter().enumerate() {
        let _ = writeln!(
            md,
            "- trial {}: {:.4} vs {:.4}; ΔE3 {:.4} vs {:.4}; GRF {:.2} vs {:.2} N",
            k + 1,
            t.fine_step.terms.cost,
            t.terms.cost,
            t.fine_step.terms.delta_e3_j,
            t.terms.delta_e3_j,
            t.fine_step.terms.grf_rms_n,
            t.terms.grf_rms_n
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "FSM on the optimized runs (sequence of states entered; once in order; min dwell):"
    );
    for (k, t) in trials.iter().enumerate() {
        let _ = writeln!(
            md,
            "- trial {}: {:?}, once in order: {}, min dwell {:.3} s",
            k + 1,
            t.fsm.sequence,
            t.fsm.once_in_order,
            t.fsm.min_dwell_s
        );
    }
    // Table XVII: gains per state and trial.
    let _ = writeln!(md);
    let _ = writeln!(md, "Table XVII (shape): optimized gains");
    let _ = writeln!(md);
    let _ = write!(md, "| state | gain |");
    for k in 0..trials.len() {
        let _ = write!(md, " trial {} |", k + 1);
    }
    let _ = writeln!(md);
    let _ = write!(md, "|---|---|");
    for _ in trials {
        let _ = write!(md, "---|");
    }
    let _ = writeln!(md);
    let mut gains_csv = CsvTable::new();
    for s in 0..5 {
        for (g, name) in STATE_GAIN_NAMES.iter().enumerate() {
            let _ = write!(
                md,
                "| {} | {name} |",
                if g == 0 { format!("State {s}") } else { String::new() }
            );
            for t in trials {
                let _ = write!(md, " {:.2} |", t.gains[10 * s + g]);
            }
            let _ = writeln!(md);
        }
    }
    for (k, t) in trials.iter().enumerate() {
        gains_csv = gains_csv.column(
            &format!("trial{}_seed{} (state-major, Table XIII order)", k + 1, t.seed),
            &t.gains,
        )?;
    }
    let mut csv = CsvTable::new();
    let col = |f: fn(&TrialOut) -> f64| trials.iter().map(f).collect::<Vec<f64>>();
    csv = csv
        .column("seed (-)", &col(|t| t.seed as f64))?
        .column("q3_rms (rad)", &col(|t| t.terms.q3_rms_rad))?
        .column("q4_rms (rad)", &col(|t| t.terms.q4_rms_rad))?
        .column("e3_cost (J)", &col(|t| t.terms.e3_cost_j))?
        .column("grf_rms (N)", &col(|t| t.terms.grf_rms_n))?
        .column("cost (-)", &col(|t| t.terms.cost))?
        .column("delta_e3 (J)", &col(|t| t.terms.delta_e3_j))?
        .column("wall_time (s)", &col(|t| t.wall_time_s))?;
    Ok((md, (!trials.is_empty()).then_some((csv, gains_csv))))
}

impl Plot {
    /// Figures 40-46 and `best_run.csv`.
    fn write(&self, out_dir: &Path) -> Result<(), StudyError> {
        let (setup, run) = (&self.setup, &self.run);
        let t = &run.time_s;
        if run.q[0].len() != t.len() {
            eprintln!(
                "chapter5: the plotted run failed ({:?}); no trajectory figures",
                run.failure
            );
            return Ok(());
        }
        // Figure 40: convergence of the best cost and its terms (terms
        // re-evaluated for the best candidate of each generation).
        if !self.convergence.is_empty() {
            let gens: Vec<f64> = self.convergence.iter().map(|(g, _)| *g).collect();
            let terms: Vec<StrideCost> = self.convergence.iter().map(|(_, c)| *c).collect();
            let pick = |f: fn(&StrideCost) -> f64| terms.iter().map(f).collect::<Vec<f64>>();
            Figure::new(2)
                .panel(LinePlot::new("best cost (5.21)", "generation", "cost").series(
                    "cost",
                    &gens,
                    &pick(|c| c.cost),
                ))
                .panel(
                    LinePlot::new("tracking terms", "generation", "RMS (rad)")
                        .series("q3", &gens, &pick(|c| c.q3_rms_rad))
                        .series("q4", &gens, &pick(|c| c.q4_rms_rad)),
                )
                .panel(LinePlot::new("energy term", "generation", "E3 cost (J)").series(
                    "E3",
                    &gens,
                    &pick(|c| c.e3_cost_j),
                ))
                .panel(LinePlot::new("GRF term", "generation", "GRF RMS (N)").series(
                    "GRF",
                    &gens,
                    &pick(|c| c.grf_rms_n),
                ))
                .write(&out_dir.join("fig40_convergence.svg"))?;
        }
        // Figure 41: tracking of all four joints.
        let names = ["q1 hip slide (m)", "q2 hip (rad)", "q3 knee (rad)", "q4 ankle (rad)"];
        let mut fig = Figure::new(2);
        for (j, name) in names.iter().enumerate() {
            fig = fig.panel(
                LinePlot::new(name, "time (s)", name)
                    .series("simulated", t, &run.q[j])
                    .dashed_series("reference", t, setup.reference.positions(j)),
            );
        }
        fig.write(&out_dir.join("fig41_tracking.svg"))?;
        // Figure 42: vertical GRF.
        LinePlot::new("vertical GRF", "time (s)", "force (N)")
            .series("simulated total", t, &run.grf_vertical_n)
            .series("heel", t, &run.heel_vertical_n)
            .series("toe", t, &run.toe_vertical_n)
            .dashed_series("measured", t, &setup.grf_reference_n)
            .write(&out_dir.join("fig42_grf.svg"))?;
        // Figure 43: FSM state.
        let states: Vec<f64> = run.state.iter().map(|&s| s as f64).collect();
        LinePlot::new("gait state (0 early stance .. 4 swing extension)", "time (s)", "state")
            .series("state", t, &states)
            .write(&out_dir.join("fig43_states.svg"))?;
        // Figure 44: control efforts.
        let mut fig = Figure::new(2);
        let unames = ["u1 slide (N)", "u2 hip (N m)", "u3 knee (N m)", "u4 ankle (N m)"];
        for (j, name) in unames.iter().enumerate() {
            fig = fig.panel(LinePlot::new(name, "time (s)", name).series("u", t, &run.u[j]));
        }
        fig.write(&out_dir.join("fig44_torques.svg"))?;
        // Figure 45: ΔE3 over the stride vs the reference.
        let mut e_ref = vec![0.0; t.len()];
        for k in 1..t.len() {
            e_ref[k] = e_ref[k - 1]
                - 0.5 * (self.knee_power_w[k] + self.knee_power_w[k - 1]) * (t[k] - t[k - 1]);
        }
        LinePlot::new("energy absorbed at the knee", "time (s)", "ΔE3 (J)")
            .series("simulated -∫u3 q3' dt", t, &run.knee_absorbed_j)
            .dashed_series("reference -∫P_knee dt", t, &e_ref)
            .write(&out_dir.join("fig45_delta_e3.svg"))?;
        // Figure 46: where the best trial's absorbed knee energy comes from,
        // per FSM state (thesis state numbers on the x axis).
        if let Some(e) = &self.knee_energy {
            let states: Vec<f64> = (0..e.per_state.len()).map(|k| k as f64).collect();
            let part = |f: fn(&controllers::physics::KneeEnergySplit) -> f64| -> Vec<f64> {
                e.per_state.iter().map(f).collect()
            };
            LinePlot::new(
                "knee energy split per state (0 early .. 2 late stance, 3-4 swing)",
                "FSM state",
                "absorbed (J)",
            )
            .series("total", &states, &part(|p| p.total_j))
            .series("reference tracking", &states, &part(|p| p.reference_tracking_j))
            .series("inertia/gravity deviation", &states, &part(|p| p.inertia_gravity_deviation_j))
            .series("vertical ground force", &states, &part(|p| p.vertical_ground_j))
            .series("friction", &states, &part(|p| p.horizontal_friction_j))
            .dashed_series("switching (5 ms windows)", &states, &part(|p| p.switching_transient_j))
            .write(&out_dir.join("fig46_knee_energy_split.svg"))?;
        }
        let mut csv = CsvTable::new()
            .column("time (s)", t)?
            .column("q1 (m)", &run.q[0])?
            .column("q2 (rad)", &run.q[1])?
            .column("q3 (rad)", &run.q[2])?
            .column("q4 (rad)", &run.q[3])?
            .column("q3_ref (rad)", setup.reference.positions(2))?
            .column("q4_ref (rad)", setup.reference.positions(3))?
            .column("u3 (N m)", &run.u[2])?
            .column("u4 (N m)", &run.u[3])?
            .column("grf_sim (N)", &run.grf_vertical_n)?
            .column("grf_ref (N)", &setup.grf_reference_n)?
            .column("delta_e3_sim (J)", &run.knee_absorbed_j)?
            .column("delta_e3_ref (J)", &e_ref)?;
        csv = csv.column("state (-)", &states)?;
        csv.write(&out_dir.join("best_run.csv"))?;
        Ok(())
    }
}

/// A gain vector from a JSON file: an array of 50 numbers, or an object
/// with a `gains` array (a trial of `summary.json`).
fn read_gains(path: &Path) -> Result<SwitchedGains, StudyError> {
    let bad = |reason: String| StudyError::Option {
        option: "--gains",
        reason: format!("{}: {reason}", path.display()),
    };
    let text = gait_data::readers::read_text(path).map_err(|e| bad(e.to_string()))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let array = value.get("gains").unwrap_or(&value);
    let gains: Vec<f64> = array
        .as_array()
        .ok_or_else(|| bad("expected an array of 50 gains".into()))?
        .iter()
        .enumerate()
        .map(|(k, v)| v.as_f64().ok_or_else(|| bad(format!("gain {k} is not a number"))))
        .collect::<Result<_, _>>()?;
    SwitchedGains::from_vector(&gains, TABLE_XV_HIP).map_err(|e| bad(e.to_string()))
}

/// A short name of the integration setting, for checkpoint file names (a
/// checkpoint is never resumed into another setting).
fn integration_tag(integration: &Integration) -> String {
    match integration {
        Integration::Fixed { substeps, .. } => format!("substeps{substeps}"),
        Integration::Adaptive(t) => {
            // Relative to the method's own base setting; ROS2 runs keep the
            // tags of the checkpoints written before ROS34PW2 existed.
            let (reference, method) = match t.method {
                Method::Ros2 => (Tolerances::ros2(), ""),
                Method::Ros34pw2 => (Tolerances::chapter5(), "_ros34pw2"),
            };
            let located = t.switch_location_s.map(|s| format!("_loc{s:.0e}")).unwrap_or_default();
            format!(
                "adaptive_tol{:.0e}{method}{located}",
                t.knee_energy_j / reference.knee_energy_j
            )
        }
    }
}

/// The same setup integrated more finely: adaptive tolerances / 10, or a
/// fixed step / 4.
fn finer(setup: &StrideSetup) -> StrideSetup {
    let mut fine = setup.clone();
    fine.integration = match setup.integration {
        Integration::Fixed { substeps, jacobian_every } => {
            Integration::Fixed { substeps: 4 * substeps, jacobian_every }
        }
        Integration::Adaptive(t) => Integration::Adaptive(t.scaled(0.1)),
    };
    fine
}

/// Integration study: the baselines, the trials of `summary.json` and any
/// `--gains` vectors simulated with fixed steps of 0.25 ms and 1/16 ms and
/// with error control at the run's tolerances x 1, 0.1 and 0.01 and with
/// the other method (ROS2 at `Tolerances::ros2` x 0.01, switches located);
/// writes
/// `integration_check.md` / `.json`.
fn check_integration(
    previous_summary: Option<&Path>,
    setup: &StrideSetup,
    extra: &[(String, SwitchedGains)],
) -> Result<(String, Vec<IntegrationRow>), StudyError> {
    type Row = IntegrationRow;
    let mut sets: Vec<(String, SwitchedGains)> = Vec::new();
    for (k, c) in TABLE_XIV_CANDIDATES.iter().enumerate() {
        sets.push((
            format!("Table XIV candidate {}", k + 1),
            SwitchedGains::repeated(*c, TABLE_XV_HIP)?,
        ));
    }
    for (k, t) in TABLE_XVII.iter().enumerate() {
        sets.push((format!("Table XVII trial {}", k + 1), SwitchedGains::new(TABLE_XV_HIP, *t)?));
    }
    if let Some(path) = previous_summary
        && let Ok(text) = std::fs::read_to_string(path)
    {
        let bad = |reason: String| StudyError::Trial { path: path.to_owned(), reason };
        let summary: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        for t in summary["trials"].as_array().into_iter().flatten() {
            let gains: Vec<f64> = t["gains"]
                .as_array()
                .ok_or_else(|| bad("a trial without gains".into()))?
                .iter()
                .filter_map(serde_json::Value::as_f64)
                .collect();
            let name = format!("summary.json trial seed {}", t["seed"]);
            sets.push((name, SwitchedGains::from_vector(&gains, setup.hip)?));
        }
    }
    sets.extend(extra.iter().cloned());
    // The run's own adaptive settings (--tolerance-scale, --jacobian-every).
    let base = match setup.integration {
        Integration::Adaptive(t) => t,
        Integration::Fixed { .. } => Tolerances::chapter5(),
    };
    let settings: Vec<(String, Integration)> = vec![
        (
            "fixed 0.25 ms".into(),
            Integration::Fixed { substeps: FIXED_SUBSTEPS, jacobian_every: 1 },
        ),
        (
            "fixed 0.0625 ms".into(),
            Integration::Fixed { substeps: 4 * FIXED_SUBSTEPS, jacobian_every: 1 },
        ),
        ("adaptive tol x1".into(), Integration::Adaptive(base)),
        ("adaptive tol x0.1".into(), Integration::Adaptive(base.scaled(0.1))),
        ("adaptive tol x0.01".into(), Integration::Adaptive(base.scaled(0.01))),
        (
            "ROS2 at Tolerances::ros2 x0.01, located (independent)".into(),
            Integration::Adaptive(Tolerances {
                switch_location_s: Some(1e-5),
                ..Tolerances::ros2().scaled(0.01)
            }),
        ),
    ];
    let mut rows = Vec::new();
    let mut md = String::from(
        "| gains | integration | q3 RMS (rad) | q4 RMS (rad) | GRF RMS (N) | ΔE3 (J) | cost | steps (rejected) | RHS calls | min step (s) | time (s) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (name, g) in &sets {
        for (label, integration) in &settings {
            let mut s = setup.clone();
            s.integration = *integration;
            let t0 = Instant::now();
            let run = s.simulate(g)?;
            let wall = t0.elapsed().as_secs_f64();
            let c = run.cost;
            let _ = writeln!(
                md,
                "| {name} | {label} | {:.6} | {:.6} | {:.2} | {:.4} | {:.4} | {} ({}) | {} | {:.2e} | {wall:.3} |",
                c.q3_rms_rad,
                c.q4_rms_rad,
                c.grf_rms_n,
                c.delta_e3_j,
                c.cost,
                run.stats.accepted_steps,
                run.stats.rejected_steps,
                run.stats.rhs_calls,
                run.stats.min_step_s,
            );
            eprintln!(
                "chapter5: {name}, {label}: cost {:.4}, ΔE3 {:.4} J, {} steps ({wall:.2} s){}",
                c.cost,
                c.delta_e3_j,
                run.stats.accepted_steps,
                run.failure.as_ref().map(|f| format!(" FAILED: {f}")).unwrap_or_default()
            );
            rows.push(Row {
                gains: name.clone(),
                integration: label.clone(),
                q3_rms_rad: c.q3_rms_rad,
                q4_rms_rad: c.q4_rms_rad,
                grf_rms_n: c.grf_rms_n,
                delta_e3_j: c.delta_e3_j,
                cost: c.cost,
                accepted_steps: run.stats.accepted_steps,
                rejected_steps: run.stats.rejected_steps,
                rhs_calls: run.stats.rhs_calls,
                min_step_s: run.stats.min_step_s,
                wall_time_s: wall,
                failure: run.failure.as_ref().map(ToString::to_string),
            });
        }
    }
    Ok((md, rows))
}

#[cfg(test)]
mod tests {
    use super::once_per_stride;

    #[test]
    fn one_cycle_with_or_without_the_closing_return() {
        assert!(once_per_stride(&[3, 4, 0, 1, 2]));
        assert!(once_per_stride(&[3, 4, 0, 1, 2, 3]));
        assert!(once_per_stride(&[0, 1, 2, 3, 4]));
        // Stuck in swing (the unleveled CSU run), a skipped state, a second
        // cycle, a reversal, nothing.
        assert!(!once_per_stride(&[3, 4]));
        assert!(!once_per_stride(&[3, 4, 0, 2, 3]));
        assert!(!once_per_stride(&[3, 4, 0, 1, 2, 3, 4]));
        assert!(!once_per_stride(&[3, 4, 3, 4, 0]));
        assert!(!once_per_stride(&[]));
    }
}
