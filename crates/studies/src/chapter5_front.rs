//! The Chapter V controller trade-off as a Pareto front (thesis §5.5): NSGA-II
//! over the 50 switched gains of the Chapter V gain problem
//! ([`controllers::stride::GainProblem`]'s Table XIII space), with the three
//! terms of the thesis' weighted cost (5.21) as separate objectives, all
//! minimised:
//!
//! 1. tracking, `q3 RMS + q4 RMS` (rad);
//! 2. the RMS vertical ground reaction force error (N);
//! 3. the knee energy error `|ΔE3 - E3_ref|` (J).
//!
//! The weighted cost (5.21) is `f1 + f3 / 100 + f2 / 200`, a positive
//! combination of the three, so its minimum over any set of evaluated gains
//! lies on that set's non-dominated front: the front answers at once where
//! every weighted optimum can lie.
//!
//! # What the study computes
//! - The front: every feasible gain vector NSGA-II evaluates is kept (an
//!   archive; NSGA-II itself keeps none), and the front is the non-dominated
//!   set of all of them, sorted, so that it does not depend on the thread
//!   count. Its hypervolume with respect to [`Config::reference_point`].
//! - Placed on it: the two Table XIV seeds (one state's gains repeated), the
//!   thesis' Table XVII gains (five trials), the stored optima of the
//!   Chapter V BBO on the as-built loop (seeds 1 and 5 of its five trials,
//!   the two whose gains the repository keeps), and the optima of the runs
//!   below, each evaluated on the same stride with the same settings.
//! - The floor of the weighted cost: its minimum over the archive, the
//!   front and every placed point; the ideal point (each objective's minimum
//!   over the evaluated set) and its weighted cost, a lower bound of the
//!   weighted cost of every evaluated point; and a weighted BBO run seeded
//!   with the front's best weighted point.
//! - CMA-ES beside BBO on the weighted problem at one stated budget of cost
//!   evaluations, same seeds and initial candidates (the Table XIV seeds).
//! - Morris elementary effects of every term to the gains, grouped per FSM
//!   state and per gain kind, with bootstrap intervals over trajectories.
//!
//! # Failed strides
//! A stride that diverges or fails (the thesis' `+inf` penalty) is
//! infeasible for NSGA-II (objectives `+inf`, violation `+inf`), `+inf` for
//! BBO and CMA-ES, and a dropped elementary effect for Morris; none is a NaN.
//!
//! # Checkpoints
//! Every run checkpoints to [`Config::checkpoint_dir`] and resumes from it.
//! The file names carry a hash of the problem's tag (everything the cost
//! reads: the stride, the loop, the integration, the gain bounds and the
//! program versions, [`front_tag`]) and of the run's settings, so no run
//! resumes another's; `evo_opt` also refuses a checkpoint whose tag differs.
//! The NSGA-II archive is saved beside its checkpoint after each checkpointed
//! generation.
//!
//! # Example
//! ```no_run
//! use studies::chapter5_front::{Config, run};
//! let report = run(&Config::quick())?;
//! println!("{} front points, weighted floor {}", report.summary.front.size,
//!     report.summary.floor.min_weighted_cost_evaluated);
//! report.write(std::path::Path::new("target/reproduce/chapter5-front"))?;
//! # Ok::<(), studies::StudyError>(())
//! ```

use std::path::PathBuf;
use std::sync::Mutex;

use controllers::stride::{GainProblem, StrideSetup};
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, TABLE_XVII};
use evo_opt::{
    BboSettings, CmaesSettings, Evaluation, MorrisSettings, MultiObjectiveProblem, Nsga2Settings,
    Problem, SearchSpace, TagHasher,
};
use serde::Serialize;

use crate::StudyError;
use crate::chapter5::{PhysicsChoice, StrideOptions, TrialStride, trial_stride};
use crate::trial::TrialSpec;

mod compare;
mod front;
mod morris;
mod output;
mod study;

pub use front::{dominates, non_dominated};
pub use morris::{GroupEffect, MorrisOut, TermMorris, VariableEffect};
pub use output::{
    ComparisonOut, ExtremeOut, FloorOut, FrontOut, HistoryRow, PlacedOut, RunOut, Summary,
    TermsOut, WeightedRunOut,
};
pub use study::{Report, run, run_on_stride};

/// The thesis' best weighted cost (Table XVI, trial 5: 0.3131), the
/// threshold of the question "is a cost (5.21) <= 0.313 reachable?".
pub const THESIS_BEST_COST: f64 = 0.313;

/// Half-width of the local Morris box, a fraction of each gain of the
/// lowest weighted cost placed.
pub const LOCAL_BOX_FRACTION: f64 = 0.1;

/// Names of the three objectives, in order.
pub const OBJECTIVE_NAMES: [&str; 3] =
    ["tracking q3+q4 RMS (rad)", "GRF RMS (N)", "|dE3 - ref| (J)"];

/// The terms of (5.21) of one stride.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Terms {
    /// RMS knee tracking error (rad).
    pub q3_rms_rad: f64,
    /// RMS ankle tracking error (rad).
    pub q4_rms_rad: f64,
    /// RMS vertical GRF error (N).
    pub grf_rms_n: f64,
    /// `|ΔE3 - E3_ref|` (J).
    pub e3_cost_j: f64,
    /// `ΔE3`, the knee energy absorbed (J).
    pub delta_e3_j: f64,
    /// The weighted cost (5.21), as `controllers` computes it.
    pub cost: f64,
}

impl Terms {
    /// The terms of a stride's cost, `None` for a failed stride.
    #[must_use]
    pub fn of(c: &controllers::cost::StrideCost) -> Option<Self> {
        let t = Self {
            q3_rms_rad: c.q3_rms_rad,
            q4_rms_rad: c.q4_rms_rad,
            grf_rms_n: c.grf_rms_n,
            e3_cost_j: c.e3_cost_j,
            delta_e3_j: c.delta_e3_j,
            cost: c.cost,
        };
        let finite = [t.q3_rms_rad, t.q4_rms_rad, t.grf_rms_n, t.e3_cost_j, t.cost]
            .iter()
            .all(|v| v.is_finite());
        (finite && !c.diverged).then_some(t)
    }

    /// The minimised objectives `(q3 + q4 RMS, GRF RMS, |ΔE3 - ref|)`.
    #[must_use]
    pub fn objectives(&self) -> [f64; 3] {
        [self.q3_rms_rad + self.q4_rms_rad, self.grf_rms_n, self.e3_cost_j]
    }
}

/// The weighted cost (5.21) of an objective vector:
/// `f1 + f3 / 100 + f2 / 200`.
#[must_use]
pub fn weighted_cost(objectives: &[f64; 3]) -> f64 {
    objectives[0]
        + objectives[2] * controllers::cost::ENERGY_WEIGHT_PER_J
        + objectives[1] * controllers::cost::GRF_WEIGHT_PER_N
}

/// Evaluates one gain vector (50 values, Table XIII order per state) on the
/// stride: its terms, or `None` if the stride fails or diverges, or the
/// vector is not a valid gain set (a gain outside `(0, inf)`).
///
/// # Errors
/// A simulation error that is not a failure of the stride (a broken set-up).
pub fn evaluate_gains(setup: &StrideSetup, gains: &[f64]) -> Result<Option<Terms>, StudyError> {
    match SwitchedGains::from_vector(gains, setup.hip) {
        Ok(g) => Ok(Terms::of(&setup.cost(&g)?)),
        Err(_) => Ok(None),
    }
}

/// One evaluated gain vector.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct FrontPoint {
    /// The 50 gains (Table XIII order per state, states 0-4).
    pub gains: Vec<f64>,
    /// The minimised objectives.
    pub objectives: [f64; 3],
    /// `q3 RMS`, `q4 RMS` (rad), `ΔE3` (J) and the weighted cost (5.21).
    pub detail: [f64; 4],
}

impl FrontPoint {
    /// The point of `gains` with `terms`.
    #[must_use]
    pub fn new(gains: Vec<f64>, t: &Terms) -> Self {
        Self {
            gains,
            objectives: t.objectives(),
            detail: [t.q3_rms_rad, t.q4_rms_rad, t.delta_e3_j, t.cost],
        }
    }

    /// The weighted cost (5.21) stored with the point.
    #[must_use]
    pub fn cost(&self) -> f64 {
        self.detail[3]
    }
}

/// What a run does. [`Config::default`] is the stated full budget,
/// [`Config::quick`] the smoke-test budget of the tests.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// The trial (default: the bundled CSU trial).
    pub trial: TrialSpec,
    /// Which stride and how its contact is built.
    pub stride: StrideOptions,
    /// The closed loop's physics; default [`PhysicsChoice::AsBuilt`], the
    /// loop of the five weighted BBO optima of `docs/chapter5.md` and of the
    /// question this study answers.
    pub physics: PhysicsChoice,
    /// NSGA-II settings (the run sets the reference point).
    pub nsga2: Nsga2Settings,
    /// NSGA-II seed.
    pub seed: u64,
    /// Hypervolume reference point in the objectives (rad, N, J).
    pub reference_point: [f64; 3],
    /// The weighted BBO run seeded with the front's best weighted point
    /// (`generations == 0`: not run).
    pub weighted_bbo: BboSettings,
    /// The BBO of the GRF term alone, seeded with the lowest-GRF front point
    /// and placed gains (`generations == 0`: not run).
    pub grf_bbo: BboSettings,
    /// BBO of the CMA-ES comparison (its budget is
    /// `population (generations + 1)` evaluations, which CMA-ES gets too).
    pub comparison_bbo: BboSettings,
    /// CMA-ES offspring per generation (Hansen's default for 50 variables:
    /// 15); its generations follow from the budget.
    pub cmaes_population: usize,
    /// Seeds of the comparison (each seed runs both; empty: none).
    pub comparison_seeds: Vec<u64>,
    /// Morris settings (`trajectories == 0`: not run).
    pub morris: MorrisSettings,
    /// Also Morris in the box of [`LOCAL_BOX_FRACTION`] around the lowest
    /// placed weighted cost.
    pub local_morris: bool,
    /// Morris sampling seed.
    pub morris_seed: u64,
    /// Bootstrap resamples of the Morris intervals.
    pub bootstrap_resamples: usize,
    /// Where checkpoints are kept and resumed from; `None`: none.
    pub checkpoint_dir: Option<PathBuf>,
    /// Evaluate in parallel (the results do not depend on it).
    pub parallel: bool,
}

impl Default for Config {
    /// The stated full budget: NSGA-II 100 x 100 (10,100 strides, Deb et
    /// al. 2002 settings), a weighted BBO of 50 x 50 from the front's best
    /// point (2,550), a BBO of the GRF term alone of 50 x 50 (2,550),
    /// CMA-ES and BBO at 3,050 evaluations each (BBO 50 x 60, seed 1; CMA-ES
    /// 15 x 203 = 3,045), Morris with r = 12 trajectories on 4 levels over
    /// the Table XIII box and the local box (2 x 612), 1000 bootstrap
    /// resamples.
    fn default() -> Self {
        Self {
            trial: TrialSpec::bundled(),
            stride: StrideOptions::default(),
            physics: PhysicsChoice::AsBuilt,
            nsga2: Nsga2Settings::deb2002(100, 100),
            seed: 1,
            reference_point: [0.05, 100.0, 10.0],
            weighted_bbo: BboSettings { generations: 50, ..BboSettings::thesis_controller() },
            grf_bbo: BboSettings { generations: 50, ..BboSettings::thesis_controller() },
            comparison_bbo: BboSettings { generations: 60, ..BboSettings::thesis_controller() },
            cmaes_population: 15,
            comparison_seeds: vec![1],
            morris: MorrisSettings { trajectories: 12, levels: 4, parallel: true },
            local_morris: true,
            morris_seed: 1,
            bootstrap_resamples: 1000,
            checkpoint_dir: None,
            parallel: true,
        }
    }
}

impl Config {
    /// The smoke-test budget: NSGA-II 12 x 2, weighted and GRF BBO 8 x 1,
    /// CMA-ES and BBO at 8 x 1 = 16 evaluations (seed 1), Morris r = 2
    /// (2 x 102 strides), 200 resamples. Not a result.
    #[must_use]
    pub fn quick() -> Self {
        Self {
            nsga2: Nsga2Settings::deb2002(12, 2),
            weighted_bbo: BboSettings {
                population_size: 8,
                generations: 1,
                ..BboSettings::thesis_controller()
            },
            grf_bbo: BboSettings {
                population_size: 8,
                generations: 1,
                ..BboSettings::thesis_controller()
            },
            comparison_bbo: BboSettings {
                population_size: 8,
                generations: 1,
                ..BboSettings::thesis_controller()
            },
            cmaes_population: 4,
            morris: MorrisSettings { trajectories: 2, levels: 4, parallel: true },
            bootstrap_resamples: 200,
            ..Self::default()
        }
    }

    /// The comparison's budget of cost evaluations.
    #[must_use]
    pub fn comparison_budget(&self) -> usize {
        self.comparison_bbo.population_size * (self.comparison_bbo.generations + 1)
    }

    /// CMA-ES settings at the comparison's budget: `cmaes_population`
    /// offspring and as many generations as fit (`lambda (g + 1) <= budget`,
    /// at least 1).
    #[must_use]
    pub fn comparison_cmaes(&self) -> CmaesSettings {
        let lambda = self.cmaes_population.max(1);
        let generations = (self.comparison_budget() / lambda).saturating_sub(1).max(1);
        CmaesSettings { population_size: lambda, generations, initial_step: 0.3 }
    }

    fn validate(&self) -> Result<(), StudyError> {
        let bad = |option: &'static str, reason: String| Err(StudyError::Option { option, reason });
        if !self.reference_point.iter().all(|r| r.is_finite() && *r > 0.0) {
            return bad(
                "reference_point",
                format!("{:?} must be finite and > 0", self.reference_point),
            );
        }
        if self.cmaes_population < 4 {
            return bad("cmaes_population", format!("{} is below 4", self.cmaes_population));
        }
        if self.stride.stride == 0 {
            return bad("--stride", "strides are numbered from 1".into());
        }
        Ok(())
    }
}

/// Builds the stride of `config` (the trial, its stride, the loop physics)
/// as the Chapter V study does, with `Tolerances::chapter5` integration.
///
/// # Errors
/// As [`crate::chapter5::trial_stride`] (which reads only the record
/// around the stride) and the loop physics.
pub fn build_stride(config: &Config) -> Result<TrialStride, StudyError> {
    let (mut stride, _) = trial_stride(&config.trial, &config.stride)?;
    stride.setup.integration = crate::chapter5::Config::default().integration();
    stride.setup.physics = config.physics.physics(&stride)?;
    Ok(stride)
}

/// The tag of the front problem on `setup`: the Chapter V gain problem's tag
/// (everything the cost reads, with the `controllers` version), this
/// crate's version and the objectives' definition.
///
/// # Errors
/// As [`GainProblem::new`].
pub fn front_tag(setup: &StrideSetup) -> Result<String, StudyError> {
    let problem = GainProblem::new(setup)?;
    Ok(format!(
        "chapter5-front studies {} objectives (q3+q4 RMS, GRF RMS, |dE3-ref|) {}",
        env!("CARGO_PKG_VERSION"),
        problem.tag()
    ))
}

/// A short hex hash of `parts`, for checkpoint file names.
pub(crate) fn short_hash(parts: &[&str]) -> String {
    let mut h = TagHasher::new();
    for p in parts {
        h.write_str(p);
    }
    h.finish_hex().chars().take(16).collect()
}

/// The NSGA-II problem: objectives of [`Terms::objectives`], failed strides
/// infeasible, every feasible evaluation kept in the archive.
pub(crate) struct FrontProblem<'a> {
    pub(crate) setup: &'a StrideSetup,
    pub(crate) space: SearchSpace,
    pub(crate) tag: String,
    pub(crate) archive: Mutex<Vec<FrontPoint>>,
}

impl<'a> FrontProblem<'a> {
    pub(crate) fn new(setup: &'a StrideSetup) -> Result<Self, StudyError> {
        let space = GainProblem::new(setup)?.space().clone();
        Ok(Self { setup, space, tag: front_tag(setup)?, archive: Mutex::new(Vec::new()) })
    }

    pub(crate) fn archive(&self) -> std::sync::MutexGuard<'_, Vec<FrontPoint>> {
        self.archive.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl MultiObjectiveProblem for FrontProblem<'_> {
    type Error = StudyError;

    fn space(&self) -> &SearchSpace {
        &self.space
    }

    fn objective_count(&self) -> usize {
        3
    }

    fn evaluate(&self, values: &[f64]) -> Result<Evaluation, StudyError> {
        match evaluate_gains(self.setup, values)? {
            Some(t) => {
                let point = FrontPoint::new(values.to_vec(), &t);
                let objectives = point.objectives.to_vec();
                self.archive().push(point);
                Ok(Evaluation::feasible(objectives))
            }
            None => Ok(Evaluation {
                objectives: vec![f64::INFINITY; 3],
                constraint_violation: f64::INFINITY,
            }),
        }
    }

    fn tag(&self) -> String {
        self.tag.clone()
    }
}

/// The gains placed on the front: the Table XIV seeds, Table XVII and the
/// stored as-built BBO optima (seeds 1 and 5 of `docs/chapter5.md`).
///
/// # Errors
/// A stored gain file that does not parse (not expected: compiled in).
pub fn placed_gains() -> Result<Vec<(String, Vec<f64>)>, StudyError> {
    let mut out = Vec::new();
    for (k, c) in TABLE_XIV_CANDIDATES.iter().enumerate() {
        out.push((
            format!("Table XIV candidate {}", k + 1),
            SwitchedGains::repeated(*c, TABLE_XV_HIP)?.to_vector(),
        ));
    }
    for (k, t) in TABLE_XVII.iter().enumerate() {
        out.push((
            format!("Table XVII trial {} gains", k + 1),
            SwitchedGains::new(TABLE_XV_HIP, *t)?.to_vector(),
        ));
    }
    for (name, text) in [
        ("as-built BBO seed 1 (50 x 200)", include_str!("../tests/data/chapter5_seed1_gains.json")),
        (
            "as-built BBO seed 5 (50 x 200)",
            include_str!("../tests/data/chapter5_ros34pw2_fails_at_mass_0.9_gains.json"),
        ),
    ] {
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| StudyError::Option {
            option: "placed gains",
            reason: format!("{name}: {e}"),
        })?;
        let gains: Vec<f64> = v["gains"]
            .as_array()
            .map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect())
            .unwrap_or_default();
        if gains.len() != controllers::switched::GAIN_COUNT {
            return Err(StudyError::Option {
                option: "placed gains",
                reason: format!("{name}: {} gains, expected 50", gains.len()),
            });
        }
        out.push((name.to_owned(), gains));
    }
    Ok(out)
}
