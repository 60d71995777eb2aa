//! The typed `summary.json` of a Chapter III run: one type per run of the
//! study (thesis Tables IV and V, the BBO trials) and the thesis' values
//! they are compared with, built from the run by [`summarize`].

use actuator::ActuatorError;
use actuator::design::values_from_design;
use actuator::params::DesignParams;
use actuator::simulate::{StrideSimulation, StrideSummary};
use serde::Serialize;

use super::{PolishedTrial, Runs, thesis};
use crate::Diagnostic;
use crate::knee_stride::KneeStride;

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

/// The BBO's settings (Table II, or shrunk by [`Config::quick`](super::Config::quick)).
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

/// The typed `summary.json` of a run.
pub(super) fn summarize(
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
