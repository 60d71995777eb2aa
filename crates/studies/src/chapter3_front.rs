//! The Chapter III design trade-off as a Pareto front: NSGA-II over the
//! Table III design space of the crank-slider actuator (thesis §3.3.1), for
//! the basic and the generalized-friction models, with three objectives:
//!
//! 1. the charge gain over the stride, `q_C(T) - q_C(0)` (C), maximised: the
//!    thesis' BBO cost (3.23) with its sign turned;
//! 2. the peak ballscrew axial force (3.25), `max |G (M_k - K phi_k)|` over
//!    the simulated stride (N), minimised: the load the screw and its bearing
//!    are sized for (the thesis selects the screw from it, §3.3.2);
//! 3. the largest converter ratio `max |u|` over the stride, minimised, i.e.
//!    the **u margin** `1 - max |u|` maximised.
//!
//! # Why the u margin and not the tracking error
//! The control is the exact inversion of the plant (§3.2, Appendix C), so
//! the open-loop plant follows the reference to the integration error (about
//! `1e-7` rad; [`actuator::simulate::TRACKING_GUARD_RAD`] rejects a design
//! whose error exceeds `1e-3` rad). Minimising that error would rank the RK4
//! step's error on each design, not a property of the design. The u margin is
//! a design property: the charge optimum of (3.23) lies on `|u| = 1` (the
//! lowest initial voltage that still drives the stride, `docs/chapter3.md`),
//! so it has no reserve for a stride with larger moments or speeds, and a
//! design with margin gives up charge for it. The front says how much.
//!
//! # Evaluation and infeasible designs
//! Each candidate is simulated once by [`actuator::simulate::simulate_stride`]
//! on the Chapter III BBO grid ([`crate::chapter3::BBO_SUBSTEPS`] RK4 steps per
//! data interval); the three objectives are its summary's `charge_gain_c`,
//! `peak_axial_force_n` and `max_abs_converter_ratio`. A design the thesis
//! calls infeasible (b or G not real, `u` not real or `|u| > 1`, a parameter on
//! a range bound, a diverging simulation, or lost tracking as the design
//! problem's cost path rejects it) gets `+inf` objectives, the thesis' `+inf`
//! penalty, which `evo_opt::nsga2` treats as infeasible with the worst
//! violation. A design that *loses* charge (gain < 0) is no harvester: it is
//! infeasible with violation `-gain` (C), so that the search is led back to
//! positive gains.
//!
//! # The front reported
//! NSGA-II keeps no archive; the study does: every feasible design the run
//! evaluates is kept, and the front is the non-dominated set of all of them
//! (sorted, so the result does not depend on the evaluation order or thread
//! count). The NSGA-II final population's first front is reported beside it
//! (its size and hypervolume).
//!
//! Two runs per model, same settings and seed: one on the three objectives,
//! one on charge and force alone (`|u| <= 1` still a constraint), whose
//! population spreads along the charge-force trade-off instead of over a
//! surface. The **charge-force front** is the non-dominated set, in charge
//! and force, of the designs of both runs.
//!
//! # What is placed on the front
//! The thesis' own BBO optima (Table IV for the basic model, the five Table V
//! trials for the generalized one) and the Chapter III study's BBO optima
//! (Table II settings, seeds 1-5, the same runs as `reproduce chapter3`:
//! [`evo_opt::multi_start`] of [`DesignProblem`] at the BBO step), each
//! evaluated on the same three objectives; for each, how many front points
//! it dominates (3-D and in the charge-force plane) and whether a front
//! point dominates it.
//!
//! # Read off the front
//! - The hypervolume of the front (minimised objectives `(-q, F, max|u|)`)
//!   with respect to [`Config::reference_point`], in C N.
//! - The knee of the charge-force trade-off: on the 2-D front in that plane,
//!   both objectives scaled by their range over it, the point farthest from
//!   the chord joining its two ends (Das 1999, "On characterizing the knee of
//!   the Pareto curve based on normal-boundary intersection").
//! - What a u margin costs: the three-objective front's largest charge at a
//!   margin of at least 0.01, 0.05, 0.1, 0.2, 0.5 ([`MARGINS`]).
//! - "How much charge does a lighter screw cost": `q*(F)`, the largest charge
//!   gain of a design whose peak force is at most `F`, among the charge-force
//!   front and the placed designs (which beat the front in places), at
//!   `F_ref` and at `(1 - f) F_ref` ([`Config::lighter_screw_fraction`],
//!   20 %), for `F_ref` the force of the front's largest-charge design and of
//!   each placed design.
//!
//! # Example
//! ```no_run
//! use studies::chapter3_front::{Config, run};
//! let report = run(&Config::default())?;
//! for m in &report.models {
//!     let f = &m.three_objectives;
//!     println!("{}: {} front designs, hypervolume {} C N", m.model.name(), f.front_size, f.hypervolume_c_n);
//! }
//! report.write(std::path::Path::new("target/reproduce/chapter3-front"))?;
//! # Ok::<(), studies::StudyError>(())
//! ```

use std::path::Path;
use std::sync::Mutex;

use actuator::design::{DesignProblem, VARIABLE_NAMES, values_from_design};
use actuator::params::DesignParams;
use actuator::simulate::{TRACKING_GUARD_RAD, simulate_stride};
use evo_opt::{
    Bbo, BboSettings, Evaluation, FrontRecord, MultiObjectiveOptions, MultiObjectiveProblem,
    MultiStartOptions, Nsga2, Nsga2Settings, SearchSpace, hypervolume, multi_start,
};
use serde::Serialize;

use crate::chapter3::{BBO_SUBSTEPS, StrideSource, load_stride};
use crate::report::{
    CsvTable, Marker, ScatterFigure, ScatterPlot, ScatterSeries, write_index_html,
    write_summary_json,
};
use crate::sensitivity::ActuatorModel;
use crate::{Diagnostic, Severity, StudyError};

mod front;
mod model;
mod output;

use front::{
    by_increasing_force, distinct_designs, dominates, knee, lighter_screw, non_dominated_front,
};

/// NSGA-II population of [`Config::default`].
pub const POPULATION: usize = 200;
/// NSGA-II generations of [`Config::default`]: `200 x (200 + 1) = 40,200`
/// evaluations per model.
pub const GENERATIONS: usize = 200;
/// Peak axial force of the hypervolume reference point (N): 3.5 times the
/// thesis' Table IV force (1421 N). Designs above it add nothing to the
/// hypervolume; on the CC stride they gain at most 1.7 % more charge than
/// the best design below it (`docs/front3.md`).
pub const REFERENCE_FORCE_N: f64 = 5000.0;

/// Settings of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// The knee stride ([`StrideSource::Auto`]: the thesis' CC stride with
    /// `REGEN_LEG_DATA_DIR`, otherwise the bundled CSU stride, with a note);
    /// reported as [`Report::stride_source`].
    #[serde(skip)]
    pub stride: StrideSource,
    /// The models.
    pub models: Vec<ActuatorModel>,
    /// RK4 steps per data interval of every evaluation.
    pub substeps: usize,
    /// NSGA-II settings; the run sets `reference_point` to
    /// [`Config::reference_point`] (the history then carries the hypervolume
    /// of each generation's front).
    pub nsga2: Nsga2Settings,
    /// Seed of the NSGA-II run (the same for every model).
    pub seed: u64,
    /// Settings of the Chapter III BBO runs placed on the front.
    pub bbo: BboSettings,
    /// Their seeds (empty: none placed).
    pub bbo_seeds: Vec<u64>,
    /// Hypervolume reference point in the minimised objectives
    /// `(-charge gain (C), peak axial force (N), max |u|)`.
    pub reference_point: [f64; 3],
    /// How much lighter the screw force of the lighter-screw question is
    /// (fraction of the reference force, in `(0, 1)`).
    pub lighter_screw_fraction: f64,
    /// Evaluate in parallel (the results do not depend on it).
    pub parallel: bool,
}

impl Default for Config {
    /// [`StrideSource::Auto`]; both models; the BBO step; NSGA-II of Deb et
    /// al. (2002) with [`POPULATION`] x [`GENERATIONS`], seed 1; the Table II
    /// BBO with seeds 1-5; reference point `(0 C, 5000 N, 1)`; 20 % lighter.
    fn default() -> Self {
        Self {
            stride: StrideSource::Auto,
            models: vec![ActuatorModel::Basic, ActuatorModel::Generalized],
            substeps: BBO_SUBSTEPS,
            nsga2: Nsga2Settings::deb2002(POPULATION, GENERATIONS),
            seed: 1,
            bbo: BboSettings::thesis_actuator(),
            bbo_seeds: vec![1, 2, 3, 4, 5],
            reference_point: [0.0, REFERENCE_FORCE_N, 1.0],
            lighter_screw_fraction: 0.2,
            parallel: true,
        }
    }
}

/// The three objectives of one design (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Objectives {
    /// `q_C(T) - q_C(0)` (C).
    pub charge_gain_c: f64,
    /// Peak `|G (M_k - K phi_k)|` over the stride (N).
    pub peak_axial_force_n: f64,
    /// Largest `|u|` over the stride (-).
    pub max_abs_converter_ratio: f64,
}

impl Objectives {
    /// `1 - max |u|`.
    #[must_use]
    pub fn u_margin(&self) -> f64 {
        1.0 - self.max_abs_converter_ratio
    }

    /// The minimised vector `(-charge gain, peak force, max |u|)`.
    #[must_use]
    pub fn minimized(&self) -> [f64; 3] {
        [-self.charge_gain_c, self.peak_axial_force_n, self.max_abs_converter_ratio]
    }
}

/// The objectives of a design (Table III order, problem units) for
/// `problem`'s model on its reference stride: one
/// [`actuator::simulate::simulate_stride`], `None` if the design is
/// infeasible (module docs; a design that loses charge is not `None`).
#[must_use]
pub fn evaluate_design(problem: &DesignProblem, values: &[f64]) -> Option<Objectives> {
    let actuator = problem.actuator(actuator::design::design_from_values(values)).ok()?;
    let s = simulate_stride(&actuator, problem.reference()).ok()?.summary;
    let finite = s.charge_gain_c.is_finite()
        && s.peak_axial_force_n.is_finite()
        && s.max_abs_converter_ratio.is_finite();
    (finite && s.max_tracking_error_rad <= TRACKING_GUARD_RAD).then_some(Objectives {
        charge_gain_c: s.charge_gain_c,
        peak_axial_force_n: s.peak_axial_force_n,
        max_abs_converter_ratio: s.max_abs_converter_ratio,
    })
}

/// A design on the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrontPoint {
    /// The design, Table III order ([`VARIABLE_NAMES`]), problem units.
    pub design: Vec<f64>,
    /// Its objectives.
    pub objectives: Objectives,
}

/// A design placed on the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlacedDesign {
    /// What it is (`thesis Table IV`, `chapter 3 BBO seed 1`, ...).
    pub name: String,
    /// The design, Table III order, problem units.
    pub design: Vec<f64>,
    /// How it lies against the front.
    pub placement: Placement,
}

/// Where a placed design lies against the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Placement {
    /// Feasible on this stride.
    Feasible {
        /// Its objectives.
        objectives: Objectives,
        /// Front points it dominates in the three objectives.
        dominates_front_points: usize,
        /// Front points it dominates in the charge-force plane.
        dominates_front_points_charge_force: usize,
        /// Whether a front point dominates it (three objectives).
        dominated_by_front: bool,
        /// Whether a front point dominates it in the charge-force plane.
        dominated_by_front_charge_force: bool,
    },
    /// Infeasible on this stride (the thesis' `+inf`), or it loses charge.
    Infeasible {
        /// Why.
        reason: String,
    },
}

/// The answer to "how much charge does a lighter screw cost" at one
/// reference force.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LighterScrew {
    /// Where the reference force comes from.
    pub reference: String,
    /// The reference peak axial force `F_ref` (N).
    pub reference_force_n: f64,
    /// `q*(F_ref)`: the largest charge gain of a known design (the
    /// charge-force front and the placed designs) with peak force
    /// `<= F_ref` (C).
    pub charge_at_reference_c: f64,
    /// The lighter force `(1 - f) F_ref` (N).
    pub lighter_force_n: f64,
    /// `q*((1 - f) F_ref)` (C); 0 if no front design is that light.
    pub charge_at_lighter_c: f64,
    /// `q*(F_ref) - q*((1 - f) F_ref)` (C).
    pub charge_cost_c: f64,
    /// The cost as a fraction of `q*(F_ref)`.
    pub charge_cost_fraction: f64,
    /// The front design that gives `q*((1 - f) F_ref)`, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lighter_design: Option<FrontPoint>,
}

/// One NSGA-II run's front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunFront {
    /// Objectives searched: 3 (charge, force, max |u|) or 2 (charge, force).
    pub objectives: usize,
    /// NSGA-II evaluations.
    pub evaluations: usize,
    /// Of them, infeasible (the thesis' `+inf`, or charge lost).
    pub infeasible_evaluations: usize,
    /// Distinct feasible designs evaluated (the archive the front is taken from).
    pub feasible_designs: usize,
    /// The front: the feasible designs evaluated that no other one dominates
    /// in the searched objectives; by decreasing charge gain (3 objectives)
    /// or increasing force (2). In `{model}_front.csv` /
    /// `{model}_charge_force_front.csv`.
    #[serde(skip)]
    pub front: Vec<FrontPoint>,
    /// Designs on the front.
    pub front_size: usize,
    /// Its hypervolume w.r.t. [`Config::reference_point`] (its first two
    /// coordinates for 2 objectives) (C N).
    pub hypervolume_c_n: f64,
    /// Size of the NSGA-II final population's first front.
    pub final_population_front_size: usize,
    /// Its hypervolume (C N).
    pub final_population_hypervolume_c_n: f64,
    /// One record per NSGA-II generation (in `{model}_history*.csv`).
    #[serde(skip)]
    pub history: Vec<FrontRecord>,
}

/// The best charge gain of the three-objective front at a given u margin.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginCost {
    /// The u margin asked for, `1 - max |u| >= margin`.
    pub margin: f64,
    /// The front design of largest charge gain with that margin.
    pub design: FrontPoint,
    /// Its charge gain over the front's largest (-).
    pub charge_fraction: f64,
}

/// The u margins of [`ModelFront::margin_cost`].
pub const MARGINS: [f64; 5] = [0.01, 0.05, 0.1, 0.2, 0.5];

/// The fronts of one model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelFront {
    /// Which model.
    pub model: ActuatorModel,
    /// The three-objective front.
    pub three_objectives: RunFront,
    /// Its design of largest charge gain.
    pub max_charge: FrontPoint,
    /// Its design of smallest peak force.
    pub min_force: FrontPoint,
    /// Its design of largest u margin.
    pub max_u_margin: FrontPoint,
    /// What a u margin costs: at each of [`MARGINS`], the front's best charge.
    pub margin_cost: Vec<MarginCost>,
    /// A second, two-objective run on charge and force (no u-margin
    /// objective; `|u| <= 1` stays a constraint).
    pub charge_force: RunFront,
    /// The charge-force front: the designs of both runs that no design of
    /// either run dominates in charge and force, by increasing force (in
    /// `{model}_charge_force_front.csv`).
    #[serde(skip)]
    pub charge_force_front: Vec<FrontPoint>,
    /// Designs on it.
    pub charge_force_front_size: usize,
    /// Its hypervolume (area) w.r.t. the first two coordinates of
    /// [`Config::reference_point`] (C N).
    pub charge_force_hypervolume_c_n: f64,
    /// The knee of the charge-force front (module docs).
    pub knee: FrontPoint,
    /// The knee's distance from the chord, in range-scaled units (0 for a
    /// straight front).
    pub knee_distance: f64,
    /// Cost evaluations of the Chapter III BBO runs placed on the fronts.
    pub bbo_evaluations: usize,
    /// Thesis and Chapter III BBO designs placed on the fronts.
    pub placed: Vec<PlacedDesign>,
    /// The lighter-screw answers, read off the charge-force front completed
    /// by the feasible placed designs (the best charge-force trade-off the
    /// study knows).
    pub lighter_screw: Vec<LighterScrew>,
}

/// The study's report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Where the stride came from.
    pub stride_source: String,
    /// Whether the thesis' printed numbers apply (the CC stride only).
    pub comparable_with_thesis: bool,
    /// The settings.
    pub config: Config,
    /// One entry per model.
    pub models: Vec<ModelFront>,
    /// What the run found doubtful (the stride source, infeasible thesis
    /// designs).
    pub diagnostics: Vec<Diagnostic>,
}

fn option(option: &'static str, reason: &str) -> StudyError {
    StudyError::Option { option, reason: reason.into() }
}

/// The NSGA-II problem: [`evaluate_design`], its first `objectives`
/// minimised objectives, every feasible design kept.
struct FrontProblem<'a> {
    design: &'a DesignProblem,
    objectives: usize,
    archive: Mutex<Vec<FrontPoint>>,
}

impl MultiObjectiveProblem for FrontProblem<'_> {
    type Error = std::convert::Infallible;

    fn space(&self) -> &SearchSpace {
        evo_opt::Problem::space(self.design)
    }

    fn objective_count(&self) -> usize {
        self.objectives
    }

    fn evaluate(&self, values: &[f64]) -> Result<Evaluation, Self::Error> {
        let Some(o) = evaluate_design(self.design, values) else {
            return Ok(Evaluation::feasible(vec![f64::INFINITY; self.objectives]));
        };
        if o.charge_gain_c >= 0.0 {
            let point = FrontPoint { design: values.to_vec(), objectives: o };
            self.archive.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push(point);
        }
        let minimized = o.minimized()[..self.objectives].to_vec();
        Ok(Evaluation::with_constraints(minimized, &[-o.charge_gain_c]))
    }

    fn tag(&self) -> String {
        format!("chapter3-front {} {}", self.objectives, evo_opt::Problem::tag(self.design))
    }
}

fn place(
    problem: &DesignProblem,
    front: &[FrontPoint],
    charge_force: &[FrontPoint],
    name: String,
    values: Vec<f64>,
) -> PlacedDesign {
    let placement = match evaluate_design(problem, &values) {
        None => Placement::Infeasible {
            reason: "infeasible on this stride (the thesis' +inf: |u| > 1, b or G not real, or a diverging simulation)".into(),
        },
        Some(o) if o.charge_gain_c < 0.0 => Placement::Infeasible {
            reason: format!("loses charge over this stride ({:.6} C)", o.charge_gain_c),
        },
        Some(o) => {
            let m = o.minimized();
            let count = |set: &[FrontPoint], k| {
                set.iter().filter(|p| dominates(&m, &p.objectives.minimized(), k)).count()
            };
            let dominated =
                |set: &[FrontPoint], k| set.iter().any(|p| dominates(&p.objectives.minimized(), &m, k));
            Placement::Feasible {
                objectives: o,
                dominates_front_points: count(front, 3),
                dominates_front_points_charge_force: count(charge_force, 2),
                dominated_by_front: dominated(front, 3),
                dominated_by_front_charge_force: dominated(charge_force, 2),
            }
        }
    };
    PlacedDesign { name, design: values, placement }
}

/// The thesis' own BBO optima of a model: Table IV (basic), Table V
/// trials 1-5 (generalized).
fn thesis_designs(model: ActuatorModel) -> Vec<(String, DesignParams)> {
    match model {
        ActuatorModel::Basic => vec![("thesis Table IV".into(), DesignParams::table_iv())],
        ActuatorModel::Generalized => (1..=5)
            .filter_map(|k| {
                DesignParams::table_v_trial(k).map(|d| (format!("thesis Table V trial {k}"), d))
            })
            .collect(),
    }
}

/// One NSGA-II run on the first `objectives` objectives, its front taken
/// from every feasible design it evaluated.
fn run_front(
    config: &Config,
    design: &DesignProblem,
    objectives: usize,
) -> Result<RunFront, StudyError> {
    let reference = &config.reference_point[..objectives];
    let nsga2 = Nsga2::new(Nsga2Settings {
        reference_point: Some(reference.to_vec()),
        ..config.nsga2.clone()
    })?;
    let problem = FrontProblem { design, objectives, archive: Mutex::new(Vec::new()) };
    let options = MultiObjectiveOptions {
        parallel: config.parallel,
        ..MultiObjectiveOptions::seeded(config.seed)
    };
    let result = nsga2.minimize(&problem, options)?;
    let archive = problem.archive.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    let feasible_designs = distinct_designs(&archive);
    let mut front = non_dominated_front(archive, objectives);
    if objectives == 2 {
        front = by_increasing_force(front);
    }
    let minimized: Vec<Vec<f64>> =
        front.iter().map(|p| p.objectives.minimized()[..objectives].to_vec()).collect();
    Ok(RunFront {
        objectives,
        evaluations: result.evaluations,
        infeasible_evaluations: result.infeasible_evaluations(),
        feasible_designs,
        front_size: front.len(),
        hypervolume_c_n: hypervolume(&minimized, reference)?,
        final_population_front_size: result.front.len(),
        final_population_hypervolume_c_n: hypervolume(&result.front_objectives(), reference)?,
        history: result.history,
        front,
    })
}

/// Runs the study (module docs); progress on stderr.
///
/// # Errors
/// [`StudyError::Option`] for no model, a lighter-screw fraction outside
/// `(0, 1)`, a reference point that is not finite, or a run that finds no
/// feasible design gaining charge; the stride's reader errors;
/// [`StudyError::Optimizer`] for bad NSGA-II or BBO settings.
pub fn run(config: &Config) -> Result<Report, StudyError> {
    if config.models.is_empty() {
        return Err(option("models", "no model to analyse"));
    }
    if !(config.lighter_screw_fraction > 0.0 && config.lighter_screw_fraction < 1.0) {
        return Err(option("lighter_screw_fraction", "must be in (0, 1)"));
    }
    if config.reference_point.iter().any(|x| !x.is_finite()) {
        return Err(option("reference_point", "must be finite"));
    }
    let (stride, mut diagnostics) = load_stride(&config.stride)?;
    if !stride.comparable_with_thesis {
        diagnostics.push(Diagnostic::new(
            Severity::Note,
            "not_thesis_stride",
            "not the thesis' CC stride (set REGEN_LEG_DATA_DIR for it): the thesis' designs may be infeasible here",
        ));
    }
    let reference = stride.reference(config.substeps)?;
    let bbo = Bbo::new(config.bbo.clone())?;
    let mut models = Vec::new();
    for &model in &config.models {
        models.push(model::analyse(config, &reference, &bbo, model, &mut diagnostics)?);
    }
    crate::diagnostic::print_all("chapter3-front", &diagnostics);
    // The report names the settings used: the mutation probability (`None`
    // is 1 / n) and the reference point.
    let mut config = config.clone();
    config.nsga2.reference_point = Some(config.reference_point.to_vec());
    config.nsga2.mutation_probability.get_or_insert(1.0 / VARIABLE_NAMES.len() as f64);
    Ok(Report {
        stride_source: stride.source,
        comparable_with_thesis: stride.comparable_with_thesis,
        config,
        models,
        diagnostics,
    })
}

#[cfg(test)]
mod tests;
