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
use actuator::design::{DesignProblem, PolishedDesign};
use actuator::model::{Actuator, Friction, GENERALIZED_SCREW_EFFICIENCY};
use actuator::params::{ComplexFrictionParams, DesignParams};
use actuator::reference::StrideReference;
use actuator::simulate::{StrideSimulation, simulate_stride};
use evo_opt::{Bbo, BboSettings, MultiStartOptions, OptimizationResult, ProgressLog};
use gait_data::data_dirs::shared_data_dir_checked;
use gait_data::readers::orthotrak::read_cc_knee_stride;
use serde::{Deserialize, Serialize};

use crate::knee_stride::{KneeStride, knee_stride_from_trial, knee_stride_of_trial, read_user_csv};
use crate::trial::{TrialSpec, load};
use crate::{Diagnostic, Severity, StudyError};

mod files;
mod strides;
mod summary;
mod table;

use summary::summarize;

pub use strides::{StrideOut, StridesConfig, StridesReport, StridesSummary, run_strides};
pub use summary::{
    BasicTableIv, BasicTrialSummary, BboBasic, BboComplex, BboSettingsSummary, ComplexAtOptimum,
    ComplexTableIv, ComplexTrialSummary, DesignSummary, GeneralizedTableV1, PolishedSummary,
    PolishedTrialSummary, SimulationOutcome, Spread, Summary, ThesisBasic, ThesisComplex,
    ThesisGeneralized, ThesisValues,
};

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
        StrideSource::Trial { trial, stride } => knee_stride_of_trial(trial, *stride),
        StrideSource::Auto => match shared_data_dir_checked()? {
            Some(dir) => Ok((cc(&dir)?, Vec::new())),
            None => knee_stride_from_trial(&load(&TrialSpec::bundled())?, None),
        },
    }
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
    polished: Option<PolishedDesign>,
}

/// A polished BBO trial with its simulations at the report step.
#[derive(Debug)]
struct PolishedTrial {
    seed: u64,
    run: OptimizationResult,
    best: DesignParams,
    sim: StrideSimulation,
    secs: f64,
    polished: PolishedDesign,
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
        let polished: Vec<Result<(Option<PolishedDesign>, f64), StudyError>> =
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
    let (stride, diagnostics) = load_stride(&config.stride)?;
    run_on_stride(stride, diagnostics, config, wall)
}

/// [`run`] on a knee stride already read (`config.stride` is not read),
/// with the diagnostics of reading it; `wall` is when the run started.
///
/// # Errors
/// As [`run`], but the stride's reader errors.
pub fn run_on_stride(
    stride: KneeStride,
    mut diagnostics: Vec<Diagnostic>,
    config: &Config,
    wall: Instant,
) -> Result<Report, StudyError> {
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

    let mut found = Vec::new();
    let ThesisSets { basic_iv, complex_iv, gen_v1, preload_iv } =
        thesis_sets(&report_ref, &mut found)?;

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
    let (basic_trials, best_basic) = basic_trials(basic_runs, [&report_ref, &bbo_ref], &mut found)?;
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

    let gen_trials = generalized_trials(
        gen_runs,
        &gen_polish_problem,
        [&report_ref, &bbo_ref],
        polish_evaluations,
        &mut found,
    )?;
    let complex_trials = complex_trials(
        complex_runs,
        [&complex_problem, &complex_polish_problem],
        [&report_ref, &bbo_ref],
        polish_evaluations,
        &mut found,
    )?;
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

/// The thesis' parameter sets on the stride: the basic and complex models
/// at Table IV (the complex one preloaded from the basic run's peak axial
/// force) and the generalized model at Table V trial 1, and that preload
/// (N).
struct ThesisSets {
    basic_iv: Result<StrideSimulation, ActuatorError>,
    complex_iv: Result<StrideSimulation, ActuatorError>,
    gen_v1: Result<StrideSimulation, ActuatorError>,
    preload_iv: f64,
}

/// [`ThesisSets`] simulated at the report step. On a stride other than the
/// CC one these may be infeasible (|u| > 1): reported in `found`, not fatal.
fn thesis_sets(
    report_ref: &StrideReference,
    found: &mut Vec<Diagnostic>,
) -> Result<ThesisSets, StudyError> {
    let basic_iv = simulate_stride(&Actuator::basic(DesignParams::table_iv())?, report_ref);
    let preload_iv = basic_iv
        .as_ref()
        .map(|s| ComplexFrictionParams::preload_from_peak_axial_force(s.summary.peak_axial_force_n))
        .unwrap_or(thesis::PRELOAD_N);
    let complex_iv =
        simulate_stride(&Actuator::complex(DesignParams::table_iv(), preload_iv)?, report_ref);
    let gen_v1 = simulate_stride(&Actuator::generalized(TABLE_V_TRIAL_1)?, report_ref);
    for (name, sim) in [
        ("basic model at Table IV", &basic_iv),
        ("complex model at Table IV", &complex_iv),
        ("generalized model at Table V trial 1", &gen_v1),
    ] {
        match sim {
            Ok(s) => check_charge(name, s, found),
            Err(e) => found.push(Diagnostic::new(
                Severity::Note,
                "design_infeasible",
                format!("{name}: infeasible on this stride: {e}"),
            )),
        }
    }
    Ok(ThesisSets { basic_iv, complex_iv, gen_v1, preload_iv })
}

/// The basic model's BBO trials, each optimum re-simulated at the report
/// step (`[report_ref, bbo_ref]`: the stride at the report and the BBO
/// step), and the index of the one of largest charge gain.
fn basic_trials(
    basic_runs: Vec<Trial>,
    [report_ref, bbo_ref]: [&StrideReference; 2],
    found: &mut Vec<Diagnostic>,
) -> Result<(Vec<(Trial, StrideSimulation)>, usize), StudyError> {
    let mut basic_trials = Vec::new();
    for trial in basic_runs {
        let sim = resimulate(&Actuator::basic(trial.best)?, report_ref, bbo_ref)?;
        check_charge(&format!("BBO basic optimum, seed {}", trial.seed), &sim, found);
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
    Ok((basic_trials, best_basic))
}

/// The generalized model's BBO trials, each optimum polished (in its
/// thread, or here) and both re-simulated; `[report_ref, bbo_ref]` are the
/// stride at the report and the BBO step.
fn generalized_trials(
    gen_runs: Vec<Trial>,
    gen_polish_problem: &DesignProblem,
    [report_ref, bbo_ref]: [&StrideReference; 2],
    polish_evaluations: usize,
    found: &mut Vec<Diagnostic>,
) -> Result<Vec<PolishedTrial>, StudyError> {
    let mut gen_trials = Vec::new();
    for trial in gen_runs {
        let Trial { seed, run, best, secs, polished } = trial;
        // Each generalized job polishes in its thread; the same polish here otherwise.
        let polished = match polished {
            Some(p) => p,
            None => gen_polish_problem.polish(&best, polish_evaluations)?,
        };
        let sim = resimulate(&Actuator::generalized(best)?, report_ref, bbo_ref)?;
        let polished_sim = simulate_stride(&Actuator::generalized(polished.design)?, report_ref)?;
        check_charge(&format!("BBO generalized optimum, seed {seed}"), &sim, found);
        check_charge(
            &format!("BBO generalized optimum, seed {seed}, polished"),
            &polished_sim,
            found,
        );
        gen_trials.push(PolishedTrial { seed, run, best, sim, secs, polished, polished_sim });
    }
    Ok(gen_trials)
}

/// The complex model's BBO trials (screw sized per candidate): each optimum
/// polished and re-simulated at the report step with the screw sized for it
/// there (at the BBO step where infeasible at the report step); with the
/// preload of each (N). `[complex_problem, complex_polish_problem]` are the
/// problem at the BBO and the report step.
fn complex_trials(
    complex_runs: Vec<Trial>,
    [complex_problem, complex_polish_problem]: [&DesignProblem; 2],
    [report_ref, bbo_ref]: [&StrideReference; 2],
    polish_evaluations: usize,
    found: &mut Vec<Diagnostic>,
) -> Result<Vec<(PolishedTrial, f64)>, StudyError> {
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
        let sim = match simulate_stride(&act, report_ref) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("chapter3: {name}: infeasible at the report step ({e}); BBO step");
                simulate_stride(&complex_problem.actuator(best)?, bbo_ref)?
            }
        };
        let polished_sim =
            simulate_stride(&complex_polish_problem.actuator(polished.design)?, report_ref)?;
        check_charge(&format!("BBO complex optimum, seed {seed}"), &sim, found);
        check_charge(&format!("BBO complex optimum, seed {seed}, polished"), &polished_sim, found);
        complex_trials.push((
            PolishedTrial { seed, run, best, sim, secs, polished, polished_sim },
            preload_n,
        ));
    }
    Ok(complex_trials)
}
