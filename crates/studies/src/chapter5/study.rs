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

use std::path::{Path, PathBuf};
use std::time::Instant;

use controllers::hip::{Integration, Method, Tolerances};
use controllers::physics::LoopPhysics;
use controllers::stride::{GainProblem, StrideSetup};
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
use evo_opt::{Bbo, BboSettings};
use hiprobot_dynamics::RobotModel;
use serde::{Deserialize, Serialize};

use super::{StrideOptions, TrialStride};
use crate::StudyError;
use crate::report::{CsvTable, write_atomic, write_index_html, write_summary_json_marking};
use crate::trial::TrialSpec;

mod checkpoints;
mod checks;
mod figures;
mod integration_check;
mod runs;
mod summary;
mod tables;

use checkpoints::read_gains;
use figures::{Plot, convergence};
use integration_check::check_integration;
use runs::{BboTrials, baselines, bbo_trials};
use tables::tables;

pub use checks::once_per_stride;
pub use summary::{
    BaselineOut, ControllerOut, CostTerms, DataOut, FsmCheck, IntegrationRow, LoopPhysicsOut,
    RobustnessOut, Summary, ThesisOut, TrialOut,
};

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
    /// Runs the controller sampled at this rate (Hz), its command held
    /// between samples (`controllers::physics::ControllerTiming::Sampled`),
    /// integrated at `Tolerances::sampled`; `None`: in continuous time, as
    /// in the thesis.
    pub controller_rate_hz: Option<f64>,
    /// Switch with a gain blend of this many microseconds
    /// (`controllers::physics::SwitchRule::GainBlend`) instead of the
    /// physics' own rule; `None`: the physics' rule.
    pub gain_blend_us: Option<u32>,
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
        Ok(self.physics_and_knee_drive(stride)?.0)
    }

    /// [`Self::physics`] and the knee drive it limits the knee with (`None`
    /// unless [`PhysicsChoice::Limited`]).
    ///
    /// # Errors
    /// As [`super::knee_drive()`].
    pub fn physics_and_knee_drive(
        self,
        stride: &TrialStride,
    ) -> Result<(LoopPhysics, Option<super::KneeDrive>), StudyError> {
        Ok(match self {
            Self::AsBuilt => (LoopPhysics::as_built(), None),
            Self::Chapter5 => (LoopPhysics::chapter5(), None),
            Self::Limited => {
                let drive = stride_knee_drive(stride)?;
                (LoopPhysics::chapter5().with_limits(super::drive_limits(&drive)), Some(drive))
            }
        })
    }
}

/// The BBO's initial candidates (one state's gains, repeated over the
/// states): Table XIV's two, or for a sampled controller the same with the
/// gains its rate cannot hold capped
/// ([`controllers::switched::capped_for_sampling`]; at 1 kHz Table XIV's
/// knee and ankle feedback gains are unstable).
///
/// # Errors
/// A singular nominal mass matrix along the reference.
pub fn bbo_seed_rows(setup: &StrideSetup) -> Result<Vec<[f64; 10]>, StudyError> {
    let Some(period_s) = setup.physics.timing.period_s() else {
        return Ok(TABLE_XIV_CANDIDATES.to_vec());
    };
    let inverse = setup.largest_inverse_inertia()?;
    Ok(TABLE_XIV_CANDIDATES
        .iter()
        .map(|c| controllers::switched::capped_for_sampling(*c, [inverse[2], inverse[3]], period_s))
        .collect())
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
            controller_rate_hz: None,
            gain_blend_us: None,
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
        if let Some(rate) = self.controller_rate_hz
            && !(rate.is_finite()
                && rate > 0.0
                && rate <= controllers::physics::MAX_CONTROLLER_RATE_HZ)
        {
            return bad("--controller-rate", format!("{rate} Hz must be finite, > 0 and <= 1e6"));
        }
        if self.controller_rate_hz.is_some() && self.fixed_substeps.is_some() {
            return bad(
                "--fixed-steps",
                "a sampled controller (--controller-rate) needs error-controlled integration"
                    .into(),
            );
        }
        if self.fixed_substeps == Some(0) {
            return bad("--fixed-steps", "must be >= 1".into());
        }
        if self.jacobian_every == Some(0) {
            return bad("--jacobian-every", "must be >= 1".into());
        }
        Ok(())
    }

    /// The integration setting the options name: ROS34PW2 at
    /// `Tolerances::chapter5` (or `Tolerances::sampled` with
    /// `--controller-rate`) times `--tolerance-scale`, unless another method
    /// or fixed steps are asked for.
    pub fn integration(&self) -> Integration {
        match self.fixed_substeps {
            Some(substeps) => {
                Integration::Fixed { substeps, jacobian_every: self.jacobian_every.unwrap_or(1) }
            }
            None => {
                let base = match (self.method, self.controller_rate_hz) {
                    (Method::Ros34pw2, Some(_)) => Tolerances::sampled(),
                    (Method::Ros34pw2, None) => Tolerances::chapter5(),
                    (Method::Ros2, _) => Tolerances::ros2(),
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
    let (r, loaded) = super::trial_stride(&config.trial, &config.stride)?;
    if let Some(w) = &loaded.window {
        eprintln!(
            "chapter5: read frames {}..{} of {} around stride {} (--stride)",
            w.first_frame,
            w.first_frame + loaded.trial.len(),
            w.record_frames,
            r.stride
        );
    }
    run_on_stride(config, r, &loaded.path, &loaded.side_label)
}

/// The study on a stride already built (by [`super::trial_stride`] or by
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
    let (mut physics, knee_drive) = config.physics.physics_and_knee_drive(&r)?;
    if let Some(duration_us) = config.gain_blend_us {
        physics.switching = controllers::physics::SwitchRule::GainBlend { duration_us };
        physics.validate()?;
        eprintln!("chapter5: gains blended over {duration_us} us after each switch");
    }
    r.setup.physics = match config.controller_rate_hz {
        Some(rate_hz) => {
            eprintln!("chapter5: controller sampled at {rate_hz} Hz, command held between samples");
            physics.with_timing(controllers::physics::ControllerTiming::Sampled { rate_hz })
        }
        None => physics,
    };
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
    let seed_rows = bbo_seed_rows(setup)?;
    let (baselines, stuck) = baselines(setup, &seed_rows, &extra_gains)?;
    diagnostics.extend(stuck);
    let problem = GainProblem::new(setup)?;
    let settings = BboSettings {
        population_size: config.population,
        generations: config.generations,
        ..BboSettings::thesis_controller()
    };
    let bbo = Bbo::new(settings.clone())?;
    let seeds: Vec<Vec<f64>> = seed_rows
        .iter()
        .map(|c| SwitchedGains::repeated(*c, TABLE_XV_HIP).map(|g| g.to_vector()))
        .collect::<Result<_, _>>()?;
    let BboTrials { trials, mut best_runs, mut histories } = if config.evaluate_only {
        BboTrials::default()
    } else {
        bbo_trials(config, setup, path, &bbo, &problem, &seeds, &mut diagnostics)?
    };
    let (tables_md, table_xvi) = tables(setup, &trials, &baselines, r.heel_offset_m)?;
    let plot_run = trials
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.terms.cost.total_cmp(&b.1.terms.cost))
        .map(|(k, _)| k);
    let knee_energy = plot_run.and_then(|k| trials[k].physics.knee_energy_split_j.clone());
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
    let source = data_source(config, &r, path, side);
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
            knee_drive,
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

/// The summary's name of the stride: the bundled trial's, or the trial
/// `path` (leg markers `side`) with the stride's number and times.
fn data_source(config: &Config, r: &TrialStride, path: &Path, side: &str) -> String {
    if config.is_bundled_first_stride() {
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
    }
}

/// What a Chapter V summary writes where it has no number: under
/// `/controller` a drive without that limit (an infinite cap, no envelope)
/// is `"none (unlimited)"`; elsewhere the cost terms, energies and peaks of
/// a stride that failed (`+inf` is the thesis' penalty; the run's `failure`
/// says why) are `"not computed: ..."`.
pub fn summary_text_for_null(pointer: &str) -> String {
    if pointer.starts_with("/controller/") {
        "none (unlimited)".into()
    } else {
        crate::report::not_computed(
            "the closed-loop stride failed or diverged (its `failure` says why); its cost is +inf",
        )
    }
}

impl Report {
    /// Writes every output under `dir` (created), then `index.html`.
    /// `summary.json` holds no `null` ([`summary_text_for_null`]), and a
    /// run's optional fields (its failure, knee energy split, knee drive)
    /// are left out when absent.
    ///
    /// # Errors
    /// [`StudyError::Report`] when a file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        std::fs::create_dir_all(dir)
            .map_err(|source| crate::report::ReportError::Io { path: dir.to_owned(), source })?;
        let Some(summary) = &self.summary else {
            write_atomic(&dir.join("integration_check.md"), self.tables_md.as_bytes())?;
            write_summary_json_marking(
                &dir.join("integration_check.json"),
                &self.integration_check,
                &summary_text_for_null,
            )?;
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
        write_summary_json_marking(&dir.join("summary.json"), summary, &summary_text_for_null)?;
        write_index_html(dir, "Chapter V: switched robust control of the hip robot")?;
        Ok(())
    }
}
