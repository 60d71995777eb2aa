//! Global sensitivity of the Chapter III charge gain to the design variables
//! of Table III, for the basic and generalized-friction models (the thesis'
//! future work, §6: "the capacitance may not affect energy regeneration").
//!
//! # What is computed, per model
//! 1. A full BBO (Table II settings by default, [`Config::bbo`]) of the
//!    Table III problem (3.23) with [`evo_opt::multi_start`] over
//!    [`Config::seeds`]: the reference optimum `x*`.
//! 2. Sobol indices of **feasibility** over the whole Table III box (cost
//!    `1` for an infeasible design, `0` otherwise): uniform samples of
//!    Table III are almost all infeasible, so the charge gain itself has no
//!    usable global variance there; what the box decides is feasibility.
//! 3. Morris and Sobol indices of the **charge gain** (C) in a local box
//!    around `x*`: each continuous variable `x*_i +- w (upper_i - lower_i)`
//!    (clipped to Table III, `w` = [`Config::local_half_width`]), the lead
//!    over `x*`'s lead and its two neighbours in the list, in two
//!    coordinates: Table III's own (`C`, `q_C0`), and `C` with the initial
//!    capacitor voltage `V0 = q_C0 / C` (`V0 * (1 +- w)`) instead of `q_C0`.
//!    Infeasible samples are dropped by [`evo_opt::sensitivity`]'s rules and
//!    counted.
//! 4. The capacitance question: the gain at `x*` with `C` scaled by
//!    0.5 ... 2, once with `q_C0` held (so `V0` changes) and once with `V0`
//!    held.
//! 5. A reduced BBO: variables whose local Morris `mu*` (voltage
//!    coordinates) is below [`Config::freeze_fraction`] of the largest are
//!    frozen at Table IV's value, the rest searched over Table III by the
//!    same BBO and seeds (equal budget), compared with the full BBO.
//!
//! The stride: the thesis' CC stride (`ccf-orthotrak/orthotrak_sub1_fast_walk.csv`
//! under [`Config::data_dir`]) or, without shared data, the first heel-strike
//! stride of the bundled CSU trial (knee moment from 2-D inverse dynamics);
//! the report says which.

use std::path::{Path, PathBuf};

use actuator::design::{
    DesignProblem, VARIABLE_NAMES, design_from_values, table_iii_space, values_from_design,
};
use actuator::model::{Friction, GENERALIZED_SCREW_EFFICIENCY};
use actuator::params::{DesignParams, LEADS_MM_PER_REV};
use actuator::reference::StrideReference;
use evo_opt::{
    Bbo, BboSettings, FnProblem, MorrisResult, MorrisSettings, MultiStartOptions, Problem,
    SearchSpace, SobolResult, SobolSettings, Variable, morris, multi_start, sobol,
};
use gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG;
use serde::Serialize;

use crate::StudyError;
use crate::report::{CsvTable, write_index_html};
use crate::report_heatmap::{Bar, BarChart};

/// A knee stride (time, angle flexion positive, internal moment extensor
/// positive) and where it came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KneeStrideData {
    /// File and how the stride was built.
    pub source: String,
    /// Sample times (s), from 0.
    pub time_s: Vec<f64>,
    /// Knee angle (rad).
    pub knee_angle_rad: Vec<f64>,
    /// Knee moment (N m).
    pub knee_moment_nm: Vec<f64>,
}

impl KneeStrideData {
    /// The [`StrideReference`] of the stride: cubic splines of the angle (and
    /// their two derivatives) and of the moment, on the RK4 grid of
    /// `substeps` steps per data interval: [`crate::knee_stride::KneeStride::reference`].
    ///
    /// # Errors
    /// [`StudyError::GaitData`] for a stride the splines refuse,
    /// [`StudyError::Actuator`] for an invalid grid.
    pub fn reference(&self, substeps: usize) -> Result<StrideReference, StudyError> {
        crate::knee_stride::KneeStride {
            source: self.source.clone(),
            comparable_with_thesis: false,
            time_s: self.time_s.clone(),
            knee_angle_rad: self.knee_angle_rad.clone(),
            knee_moment_nm: self.knee_moment_nm.clone(),
        }
        .reference(substeps)
    }

    /// An Orthotrak stride file with its body mass from the summary.
    ///
    /// # Errors
    /// [`StudyError::GaitData`] from the reader.
    pub fn orthotrak(stride_path: &Path, summary_path: &Path) -> Result<Self, StudyError> {
        let s =
            gait_data::readers::orthotrak::read_orthotrak_knee_stride(stride_path, summary_path)?;
        let t0 = s.time_s[0];
        Ok(Self {
            source: format!("{} ({} kg)", s.source.display(), s.body_mass_kg),
            time_s: s.time_s.iter().map(|t| t - t0).collect(),
            knee_angle_rad: s.knee_angle_rad,
            knee_moment_nm: s.knee_moment_nm,
        })
    }

    /// The first heel-strike stride of the bundled CSU trial, knee moment
    /// from `gait-data`'s 2-D inverse dynamics at
    /// [`gait_data::inverse_dynamics::LEG2D_CUTOFF_HZ`] and
    /// [`gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG`].
    ///
    /// # Errors
    /// [`StudyError::GaitData`] from the readers; [`StudyError::Trial`] if
    /// the trial has no force plate or no complete stride.
    pub fn bundled_csu() -> Result<Self, StudyError> {
        use gait_data::events::{EventConfig, StrideBoundary, detect_events, strides};
        use gait_data::inverse_dynamics::{
            InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d,
        };
        let path = gait_data::data_dirs::bundled_csu_trial();
        let trial = gait_data::readers::read_trial2d(&path, BUNDLED_CSU_BODY_MASS_KG)?;
        let id =
            inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ))?;
        let bad = |reason: &str| StudyError::Trial { path: path.clone(), reason: reason.into() };
        let fp = trial.force_plate.as_ref().ok_or_else(|| bad("no force plate"))?;
        let events = detect_events(&path, &trial.time_s, &fp.fy_n, &EventConfig::default_50n())?;
        let stride = *strides(&events, StrideBoundary::HeelStrike)
            .first()
            .ok_or_else(|| bad("no complete heel-strike stride"))?;
        let range = stride.start.index..(stride.end.index + 1).min(id.time_s.len());
        let t0 = id.time_s[range.start];
        Ok(Self {
            source: format!(
                "bundled CSU trial {} (first heel-strike stride; knee moment from 2-D inverse dynamics at {LEG2D_CUTOFF_HZ} Hz, {BUNDLED_CSU_BODY_MASS_KG} kg); not the thesis' stride",
                path.display()
            ),
            time_s: id.time_s[range.clone()].iter().map(|t| t - t0).collect(),
            knee_angle_rad: id.knee.angle_rad[range.clone()].to_vec(),
            // Flexion positive in inverse_dynamics_2d: the extensor moment is negative.
            knee_moment_nm: id.knee.moment_nm_per_kg[range]
                .iter()
                .map(|m| -m * BUNDLED_CSU_BODY_MASS_KG)
                .collect(),
        })
    }
}

/// Which Chapter III model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ActuatorModel {
    /// Basic model (Figure 13), ideal screw.
    Basic,
    /// Generalized friction (Appendix E), screw efficiency 0.9.
    Generalized,
}

impl ActuatorModel {
    /// The model's friction.
    #[must_use]
    pub fn friction(self) -> Friction {
        match self {
            Self::Basic => Friction::None,
            Self::Generalized => Friction::Generalized { efficiency: GENERALIZED_SCREW_EFFICIENCY },
        }
    }

    /// Short name for files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Basic => "basic",
            Self::Generalized => "generalized",
        }
    }
}

/// Settings of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// Shared data folder (`REGEN_LEG_DATA_DIR`); `None`: the bundled CSU
    /// stride (left out of `summary.json`, whose `stride_source` names the
    /// stride).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub data_dir: Option<PathBuf>,
    /// RK4 steps per data interval (8, as the Chapter III BBO).
    pub substeps: usize,
    /// Models to analyse.
    pub models: Vec<ActuatorModel>,
    /// BBO settings of the full and the reduced runs (budget
    /// `population_size * generations` evaluations per seed).
    pub bbo: BboSettings,
    /// Seeds of the BBO runs.
    pub seeds: Vec<u64>,
    /// Sobol settings (feasibility over Table III and local gain).
    pub sobol: SobolSettings,
    /// Morris settings (local gain).
    pub morris: MorrisSettings,
    /// Seed of the sampling.
    pub sampling_seed: u64,
    /// Local box half width, as a fraction of each Table III range.
    pub local_half_width: f64,
    /// A variable is frozen in the reduced BBO if its local `mu*` is below
    /// this fraction of the largest `mu*`.
    pub freeze_fraction: f64,
}

impl Default for Config {
    /// The shared data folder of `REGEN_LEG_DATA_DIR` if set and a folder
    /// ([`gait_data::data_dirs::shared_data_dir_checked`]; `reproduce
    /// sensitivity` refuses a variable naming no folder); both models; Table II
    /// BBO, seeds 1-3; Sobol `N = 4096`, 500
    /// bootstrap resamples, 95 %; Morris `r = 100`, `p = 4`; `w = 0.05`;
    /// freeze below 1 % of the largest `mu*`.
    fn default() -> Self {
        Self {
            data_dir: gait_data::data_dirs::shared_data_dir_checked().ok().flatten(),
            substeps: 8,
            models: vec![ActuatorModel::Basic, ActuatorModel::Generalized],
            bbo: BboSettings::thesis_actuator(),
            seeds: vec![1, 2, 3],
            sobol: SobolSettings {
                base_samples: 4096,
                bootstrap_resamples: 500,
                confidence_level: 0.95,
                parallel: true,
            },
            morris: MorrisSettings { trajectories: 100, levels: 4, parallel: true },
            sampling_seed: 1,
            local_half_width: 0.05,
            freeze_fraction: 0.01,
        }
    }
}

/// A BBO multi-start summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BboSummary {
    /// Names of the searched variables.
    pub variables: Vec<String>,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// Charge gain (C) of each seed's best design.
    pub gains_c: Vec<f64>,
    /// Cost evaluations per seed.
    pub evaluations_per_seed: usize,
    /// The best design (Table III order, problem units).
    pub best_design: Vec<f64>,
}

/// One row of the capacitance sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CapacitanceRow {
    /// Factor applied to `C` of `x*`.
    pub scale: f64,
    /// Gain (C) with `q_C0` held; `None` if infeasible.
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub gain_q0_held_c: Option<f64>,
    /// Gain (C) with `V0 = q_C0 / C` held; `None` if infeasible.
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub gain_v0_held_c: Option<f64>,
    /// Energy stored over the stride with `q_C0` held,
    /// `((q_C0 + dq)^2 - q_C0^2) / (2 C)` (J).
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub energy_q0_held_j: Option<f64>,
    /// The same with `V0` held (J).
    #[serde(serialize_with = "crate::report::none_if_infeasible")]
    pub energy_v0_held_j: Option<f64>,
}

/// Energy added to a capacitor `capacitance_f` charged from `q0_c` by `dq_c`.
fn stored_energy_j(capacitance_f: f64, q0_c: f64, dq_c: f64) -> f64 {
    ((q0_c + dq_c).powi(2) - q0_c * q0_c) / (2.0 * capacitance_f)
}

/// Results of one model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelReport {
    /// Which model.
    pub model: ActuatorModel,
    /// The full BBO.
    pub full_bbo: BboSummary,
    /// Sobol indices of infeasibility over Table III.
    pub feasibility_sobol: SobolResult,
    /// The local box `(name, lower, upper)` in voltage coordinates.
    pub local_box_voltage: Vec<(String, f64, f64)>,
    /// Local Morris of the gain, voltage coordinates.
    pub local_morris_voltage: MorrisResult,
    /// Local Morris of the gain, Table III coordinates.
    pub local_morris_charge: MorrisResult,
    /// Local Sobol of the gain, voltage coordinates.
    pub local_sobol_voltage: SobolResult,
    /// Local Sobol of the gain, Table III coordinates.
    pub local_sobol_charge: SobolResult,
    /// Capacitance sweep at `x*`.
    pub capacitance: Vec<CapacitanceRow>,
    /// Variables frozen in the reduced BBO and their (Table IV) values.
    pub frozen: Vec<(String, f64)>,
    /// The reduced BBO (same settings and seeds).
    pub reduced_bbo: BboSummary,
}

/// The study's report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Where the stride came from.
    pub stride_source: String,
    /// The settings.
    pub config: Config,
    /// One entry per model.
    pub models: Vec<ModelReport>,
}

fn option(option: &'static str, reason: &str) -> StudyError {
    StudyError::Option { option, reason: reason.into() }
}

/// The stride of [`Config::data_dir`].
fn load_stride(data_dir: Option<&Path>) -> Result<KneeStrideData, StudyError> {
    match data_dir {
        Some(dir) => {
            let d = dir.join("ccf-orthotrak");
            KneeStrideData::orthotrak(
                &d.join("orthotrak_sub1_fast_walk.csv"),
                &d.join("orthotrak_trials_summary.csv"),
            )
            .map(|mut s| {
                s.source = format!("thesis CC stride {}", s.source);
                s
            })
        }
        None => KneeStrideData::bundled_csu(),
    }
}

fn summarize(
    problem: &impl Problem,
    result: &evo_opt::MultiStartResult,
    to_full: impl Fn(&[f64]) -> Vec<f64>,
    bbo: &BboSettings,
) -> BboSummary {
    BboSummary {
        variables: problem.space().variables().iter().map(|v| v.name().to_owned()).collect(),
        seeds: result.trials.iter().map(|t| t.seed).collect(),
        gains_c: result.trials.iter().map(|t| -t.best_cost()).collect(),
        evaluations_per_seed: bbo.population_size * bbo.generations,
        best_design: to_full(result.best().best_values()),
    }
}

fn gain(problem: &DesignProblem, values: &[f64]) -> Option<f64> {
    let c = problem.design_cost(&design_from_values(values));
    c.is_finite().then_some(-c)
}

/// The local box around `best` (module docs, step 3); `voltage` replaces
/// `q_C0` by `V0`.
fn local_space(best: &[f64], w: f64, voltage: bool) -> Result<SearchSpace, StudyError> {
    let table = table_iii_space()?;
    let mut vars = Vec::with_capacity(8);
    for (i, v) in table.variables().iter().enumerate() {
        match v {
            Variable::Continuous { .. } if i == 7 && voltage => {
                let v0 = best[7] / best[0];
                vars.push(Variable::continuous(
                    "initial_voltage_v",
                    v0 * (1.0 - w),
                    v0 * (1.0 + w),
                ));
            }
            Variable::Continuous { name, lower, upper } => {
                let h = w * (upper - lower);
                vars.push(Variable::continuous(
                    name.clone(),
                    (best[i] - h).max(*lower),
                    (best[i] + h).min(*upper),
                ));
            }
            _ => {
                let k = LEADS_MM_PER_REV
                    .iter()
                    .position(|l| l.total_cmp(&best[i]).is_eq())
                    .unwrap_or(0);
                let lo = k.saturating_sub(1);
                let hi = (k + 2).min(LEADS_MM_PER_REV.len());
                vars.push(Variable::discrete(v.name(), LEADS_MM_PER_REV[lo..hi].to_vec()));
            }
        }
    }
    Ok(SearchSpace::new(vars)?)
}

/// Runs the study.
///
/// # Errors
/// [`StudyError::Option`] for an empty model or seed list or a half width
/// outside `(0, 0.5]`; reading the stride; [`StudyError::Optimizer`] from
/// the BBO or the sampling.
pub fn run(config: &Config) -> Result<Report, StudyError> {
    if config.models.is_empty() {
        return Err(option("models", "no model to analyse"));
    }
    if config.seeds.is_empty() {
        return Err(option("seeds", "no BBO seed"));
    }
    if !(config.local_half_width > 0.0 && config.local_half_width <= 0.5) {
        return Err(option("local_half_width", "must be in (0, 0.5]"));
    }
    let stride = load_stride(config.data_dir.as_deref())?;
    let reference = stride.reference(config.substeps)?;
    let bbo = Bbo::new(config.bbo.clone())?;
    let mut models = Vec::new();
    for &model in &config.models {
        let problem = DesignProblem::new(reference.clone(), model.friction())?;
        let full =
            multi_start(&bbo, &problem, &MultiStartOptions::with_seeds(config.seeds.clone()))?;
        let full_bbo = summarize(&problem, &full, <[f64]>::to_vec, &config.bbo);
        let best = full_bbo.best_design.clone();

        let feasibility = FnProblem::new(table_iii_space()?, |x: &[f64]| {
            if problem.design_cost(&design_from_values(x)).is_finite() { 0.0 } else { 1.0 }
        });
        let feasibility_sobol = sobol(&feasibility, &config.sobol, config.sampling_seed)?;

        let w = config.local_half_width;
        let gain_problem = |voltage: bool| -> Result<_, StudyError> {
            let space = local_space(&best, w, voltage)?;
            let p = &problem;
            Ok(FnProblem::new(space, move |x: &[f64]| {
                let mut v = x.to_vec();
                if voltage {
                    v[7] = x[7] * x[0];
                }
                // Gain = -cost; infeasible stays +inf (dropped).
                let c = p.design_cost(&design_from_values(&v));
                if c.is_finite() { -c } else { f64::INFINITY }
            }))
        };
        let (pv, pq) = (gain_problem(true)?, gain_problem(false)?);
        let local_morris_voltage = morris(&pv, &config.morris, config.sampling_seed)?;
        let local_morris_charge = morris(&pq, &config.morris, config.sampling_seed)?;
        let local_sobol_voltage = sobol(&pv, &config.sobol, config.sampling_seed)?;
        let local_sobol_charge = sobol(&pq, &config.sobol, config.sampling_seed)?;
        let local_box_voltage = pv
            .space()
            .variables()
            .iter()
            .map(|v| match v {
                Variable::Continuous { name, lower, upper } => (name.clone(), *lower, *upper),
                Variable::Discrete { name, values } => {
                    (name.clone(), values[0], values[values.len() - 1])
                }
                _ => (v.name().to_owned(), f64::NAN, f64::NAN),
            })
            .collect();

        let capacitance = [0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0]
            .iter()
            .map(|&scale| {
                let mut q_held = best.clone();
                q_held[0] = best[0] * scale;
                let mut v_held = q_held.clone();
                v_held[7] = best[7] * scale;
                let (gq, gv) = (gain(&problem, &q_held), gain(&problem, &v_held));
                CapacitanceRow {
                    scale,
                    gain_q0_held_c: gq,
                    gain_v0_held_c: gv,
                    energy_q0_held_j: gq.map(|dq| stored_energy_j(q_held[0], q_held[7], dq)),
                    energy_v0_held_j: gv.map(|dq| stored_energy_j(v_held[0], v_held[7], dq)),
                }
            })
            .collect();

        // Reduced BBO: freeze by the local Morris mu* (voltage coordinates).
        let max_mu = local_morris_voltage
            .indices
            .iter()
            .map(|i| i.mu_star)
            .filter(|m| m.is_finite())
            .fold(0.0, f64::max);
        let table_iv = values_from_design(&DesignParams::table_iv());
        let frozen_idx: Vec<usize> = (0..7)
            .filter(|&i| local_morris_voltage.indices[i].mu_star < config.freeze_fraction * max_mu)
            .collect();
        let frozen =
            frozen_idx.iter().map(|&i| (VARIABLE_NAMES[i].to_owned(), table_iv[i])).collect();
        let table = table_iii_space()?;
        let free: Vec<usize> = (0..8).filter(|i| !frozen_idx.contains(i)).collect();
        let expand = |x: &[f64]| -> Vec<f64> {
            let mut v = table_iv.clone();
            for (k, &i) in free.iter().enumerate() {
                v[i] = x[k];
            }
            v
        };
        let reduced_space =
            SearchSpace::new(free.iter().map(|&i| table.variables()[i].clone()).collect())?;
        let reduced = FnProblem::new(reduced_space, |x: &[f64]| {
            problem.design_cost(&design_from_values(&expand(x)))
        });
        let red =
            multi_start(&bbo, &reduced, &MultiStartOptions::with_seeds(config.seeds.clone()))?;
        let reduced_bbo = summarize(&reduced, &red, expand, &config.bbo);

        models.push(ModelReport {
            model,
            full_bbo,
            feasibility_sobol,
            local_box_voltage,
            local_morris_voltage,
            local_morris_charge,
            local_sobol_voltage,
            local_sobol_charge,
            capacitance,
            frozen,
            reduced_bbo,
        });
    }
    Ok(Report { stride_source: stride.source, config: config.clone(), models })
}

fn sobol_chart(title: &str, r: &SobolResult) -> BarChart {
    BarChart {
        title: format!(
            "{title} (N = {}, {} rows used, {} % bootstrap CI, {} resamples)",
            r.settings.base_samples,
            r.used_rows,
            (r.settings.confidence_level * 100.0).round(),
            r.settings.bootstrap_resamples
        ),
        y_label: "Sobol index".into(),
        series: vec!["first order S_i".into(), "total S_Ti".into()],
        groups: r
            .indices
            .iter()
            .map(|i| {
                vec![
                    Bar {
                        label: i.name.clone(),
                        value: i.first_order,
                        interval: Some(i.first_order_ci),
                    },
                    Bar { label: i.name.clone(), value: i.total, interval: Some(i.total_ci) },
                ]
            })
            .collect(),
    }
}

fn sobol_csv(r: &SobolResult) -> Result<CsvTable, StudyError> {
    let col =
        |f: &dyn Fn(&evo_opt::SobolIndex) -> f64| r.indices.iter().map(f).collect::<Vec<f64>>();
    Ok(CsvTable::new()
        .column("variable", &(0..r.indices.len()).map(|i| i as f64).collect::<Vec<_>>())?
        .column("first_order", &col(&|i| i.first_order))?
        .column("first_order_ci_low", &col(&|i| i.first_order_ci[0]))?
        .column("first_order_ci_high", &col(&|i| i.first_order_ci[1]))?
        .column("total", &col(&|i| i.total))?
        .column("total_ci_low", &col(&|i| i.total_ci[0]))?
        .column("total_ci_high", &col(&|i| i.total_ci[1]))?)
}

fn morris_chart(title: &str, r: &MorrisResult) -> BarChart {
    BarChart {
        title: format!("{title} (r = {}, p = {})", r.settings.trajectories, r.settings.levels),
        y_label: "C per normalised range".into(),
        series: vec!["mu*".into(), "sigma".into()],
        groups: r
            .indices
            .iter()
            .map(|i| {
                vec![
                    Bar { label: i.name.clone(), value: i.mu_star, interval: None },
                    Bar { label: i.name.clone(), value: i.sigma, interval: None },
                ]
            })
            .collect(),
    }
}

impl Report {
    /// Writes `summary.json`, one CSV per Sobol analysis (rows in variable
    /// order, as named in the JSON), bar charts of every index set, and
    /// `index.html`, into `dir` (created).
    ///
    /// # Errors
    /// [`StudyError::Report`] naming the file.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        std::fs::create_dir_all(dir)
            .map_err(|source| crate::report::ReportError::Io { path: dir.to_owned(), source })?;
        crate::report::write_summary_json(&dir.join("summary.json"), self)?;
        for m in &self.models {
            let n = m.model.name();
            for (tag, title, r) in [
                ("feasibility", "infeasibility over Table III", &m.feasibility_sobol),
                (
                    "local_voltage",
                    "charge gain near x*, (C, V0) coordinates",
                    &m.local_sobol_voltage,
                ),
                (
                    "local_charge",
                    "charge gain near x*, (C, q_C0) coordinates",
                    &m.local_sobol_charge,
                ),
            ] {
                sobol_csv(r)?.write(&dir.join(format!("{n}_sobol_{tag}.csv")))?;
                sobol_chart(&format!("{n}: {title}"), r)
                    .write(&dir.join(format!("{n}_sobol_{tag}.svg")))?;
            }
            morris_chart(
                &format!("{n}: Morris, charge gain near x*, (C, V0)"),
                &m.local_morris_voltage,
            )
            .write(&dir.join(format!("{n}_morris_local_voltage.svg")))?;
            morris_chart(
                &format!("{n}: Morris, charge gain near x*, (C, q_C0)"),
                &m.local_morris_charge,
            )
            .write(&dir.join(format!("{n}_morris_local_charge.svg")))?;
        }
        write_index_html(dir, "Chapter III sensitivity of the charge gain")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small configuration on the bundled stride (fast enough for a test).
    fn small() -> Config {
        Config {
            data_dir: None,
            models: vec![ActuatorModel::Basic],
            bbo: BboSettings {
                population_size: 20,
                generations: 5,
                ..BboSettings::thesis_actuator()
            },
            seeds: vec![1, 2],
            sobol: SobolSettings {
                base_samples: 64,
                bootstrap_resamples: 20,
                ..SobolSettings::default()
            },
            morris: MorrisSettings { trajectories: 10, ..MorrisSettings::default() },
            ..Config::default()
        }
    }

    #[test]
    fn small_run_is_consistent_and_writes_its_report() {
        let report = run(&small()).unwrap();
        assert!(report.stride_source.contains("bundled CSU"), "{}", report.stride_source);
        let m = &report.models[0];
        let reference = load_stride(None).unwrap().reference(8).unwrap();
        let problem = DesignProblem::new(reference, Friction::None).unwrap();
        // The sweep at scale 1 is x* itself, whichever variable is held.
        let best = &m.full_bbo.best_design;
        let at_one = m.capacitance.iter().find(|c| (c.scale - 1.0).abs() < 1e-12).unwrap();
        let direct = gain(&problem, best);
        assert_eq!(at_one.gain_q0_held_c, direct);
        assert_eq!(at_one.gain_v0_held_c, direct);
        // Energy by hand: Table IV's check, 6726 C on 221.54 F gaining
        // 0.3932 C stores 11.94 J.
        assert!((stored_energy_j(221.54, 6726.0, 0.3932) - 11.94).abs() < 0.01);
        // The best full-BBO gain is the largest seed gain and is x*'s gain.
        let top = m.full_bbo.gains_c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(direct.map(f64::to_bits), Some(top.to_bits()));
        // Frozen variables hold Table IV's values in the reduced optimum.
        let iv = values_from_design(&DesignParams::table_iv());
        for (name, value) in &m.frozen {
            let i = VARIABLE_NAMES.iter().position(|n| n == name).unwrap();
            assert_eq!(m.reduced_bbo.best_design[i].to_bits(), value.to_bits());
            assert_eq!(value.to_bits(), iv[i].to_bits());
        }
        assert_eq!(m.reduced_bbo.variables.len() + m.frozen.len(), 8);
        // Sample counts: N (k + 2) and r (k + 1).
        assert_eq!(m.feasibility_sobol.evaluations, 64 * 10);
        assert_eq!(m.local_morris_voltage.evaluations, 10 * 9);
        let dir =
            std::env::temp_dir().join(format!("regen-leg-sensitivity-{}", std::process::id()));
        report.write(&dir).unwrap();
        for f in [
            "summary.json",
            "basic_sobol_feasibility.svg",
            "basic_sobol_local_voltage.csv",
            "index.html",
        ] {
            assert!(dir.join(f).is_file(), "{f} missing");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_options_are_named() {
        let e = run(&Config { seeds: vec![], ..small() }).unwrap_err();
        assert!(matches!(e, StudyError::Option { option: "seeds", .. }), "{e}");
        let e = run(&Config { local_half_width: 0.0, ..small() }).unwrap_err();
        assert!(matches!(e, StudyError::Option { option: "local_half_width", .. }), "{e}");
    }
}
