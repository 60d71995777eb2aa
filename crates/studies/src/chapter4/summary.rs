//! The typed `summary.json` of a Chapter IV run: per fit its parameters,
//! events, polish and variants (thesis Table IX), per dataset what was
//! fitted, and the PSO settings.

use contact::model::NovelParams;
use serde::Serialize;

use crate::Diagnostic;

/// The novel model's parameters as `summary.json` names them.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ParamsOut {
    /// Contact threshold height (m).
    pub threshold_m: f64,
    /// Heel stiffness (N/m, negative per Table VIII).
    #[serde(rename = "k_heel_N_per_m")]
    pub k_heel_n_per_m: f64,
    /// Toe stiffness (N/m).
    #[serde(rename = "k_toe_N_per_m")]
    pub k_toe_n_per_m: f64,
    /// Heel damping (s^2/m^2).
    pub b_heel: f64,
    /// Toe damping (s^2/m^2).
    pub b_toe: f64,
}

impl From<&NovelParams> for ParamsOut {
    fn from(p: &NovelParams) -> Self {
        Self {
            threshold_m: p.threshold_m,
            k_heel_n_per_m: p.k_heel_n_per_m,
            k_toe_n_per_m: p.k_toe_n_per_m,
            b_heel: p.b_heel,
            b_toe: p.b_toe,
        }
    }
}

/// `serialize_with` of an event's modelled values: `None` when no modelled
/// event lies within [`EVENT_MATCH_S`](super::EVENT_MATCH_S) of the measured one.
fn none_if_unmatched<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(x) => s.serialize_f64(*x),
        None => s.serialize_str(&crate::report::not_computed(
            "no modelled event within the match window of the measured one",
        )),
    }
}

/// `serialize_with` of the heel-peak ratio: `None` when the initial
/// model's peak heel force is below 1 N.
fn none_if_no_initial_heel_force<S: serde::Serializer>(
    v: &Option<f64>,
    s: S,
) -> Result<S::Ok, S::Error> {
    match v {
        Some(x) => s.serialize_f64(*x),
        None => s.serialize_str(&crate::report::not_computed(
            "the initial model's peak heel force is below 1 N",
        )),
    }
}

/// A measured event and the modelled one matched to it.
#[derive(Debug, Clone, Serialize)]
pub struct EventOut {
    /// `heel_strike` or `toe_off`.
    pub kind: &'static str,
    /// Measured time (s).
    pub measured_s: f64,
    /// Modelled time (s), if one lies within [`EVENT_MATCH_S`](super::EVENT_MATCH_S)
    /// (`"not computed: ..."` in `summary.json` otherwise).
    #[serde(serialize_with = "none_if_unmatched")]
    pub model_s: Option<f64>,
    /// Model - measured (ms).
    #[serde(serialize_with = "none_if_unmatched")]
    pub offset_ms: Option<f64>,
    /// Model - measured (samples).
    #[serde(serialize_with = "none_if_unmatched")]
    pub offset_samples: Option<f64>,
}

/// A modelled event that matches no measured one.
#[derive(Debug, Clone, Serialize)]
pub struct SpuriousOut {
    /// `contact_onset` or `contact_release`.
    pub kind: &'static str,
    /// Its time (s).
    pub model_s: f64,
}

/// The PSO result refined by Nelder-Mead (not in the thesis).
#[derive(Debug, Clone, Serialize)]
pub struct PolishedOut {
    /// RMS error (4.10) (N).
    #[serde(rename = "cost_N")]
    pub cost_n: f64,
    /// The same in % of body weight.
    pub cost_percent_body_weight: f64,
    /// Above [`FLAG_FRACTION_OF_BODY_WEIGHT`](super::FLAG_FRACTION_OF_BODY_WEIGHT).
    pub flagged_above_15_percent_bw: bool,
    /// Parameters.
    pub params: ParamsOut,
    /// Polished cost from each seed's PSO result (N): distinct values are
    /// distinct local minima.
    pub seed_costs_n: Vec<f64>,
    /// Event timing.
    pub events: Vec<EventOut>,
    /// Modelled events without a measured one.
    pub spurious_model_events: Vec<SpuriousOut>,
}

/// The initial model (no damping), thesis §4.2.
#[derive(Debug, Clone, Serialize)]
pub struct VariantOut {
    /// Best PSO cost (N).
    #[serde(rename = "cost_N")]
    pub cost_n: f64,
    /// Its parameters.
    pub params: ParamsOut,
    /// The seed that found it.
    pub best_seed: u64,
    /// Each seed's PSO cost (N).
    pub seed_costs_n: Vec<f64>,
    /// Best polished cost (N).
    #[serde(rename = "polished_cost_N")]
    pub polished_cost_n: f64,
    /// Its parameters.
    pub polished_params: ParamsOut,
}

/// One fitted stride.
#[derive(Debug, Clone, Serialize)]
pub struct FitOut {
    /// Dataset name.
    pub dataset: String,
    /// Stride number within the window kind (1-based).
    pub stride: usize,
    /// `TO-TO` or `HS-HS`.
    pub window: &'static str,
    /// Time of the stride's first sample (s).
    pub start_s: f64,
    /// Time of its last sample (s).
    pub end_s: f64,
    /// Samples in the cost window (both event samples included).
    pub samples: usize,
    /// Best of the seeded Table VII PSO runs (the thesis' method) (N).
    #[serde(rename = "cost_N")]
    pub cost_n: f64,
    /// The same in % of body weight.
    pub cost_percent_body_weight: f64,
    /// Above [`FLAG_FRACTION_OF_BODY_WEIGHT`](super::FLAG_FRACTION_OF_BODY_WEIGHT).
    pub flagged_above_15_percent_bw: bool,
    /// Parameters.
    pub params: ParamsOut,
    /// The seed that found them.
    pub best_seed: u64,
    /// Each seed's PSO cost (N).
    pub seed_costs_n: Vec<f64>,
    /// PSO result refined by Nelder-Mead (not in the thesis).
    pub polished: PolishedOut,
    /// Contact threshold search range (m).
    pub threshold_range_m: [f64; 2],
    /// The initial model's fit.
    pub initial_model: VariantOut,
    /// Peak heel force, novel over initial model (`"not computed: ..."` in
    /// `summary.json` when the initial model's peak is below 1 N).
    #[serde(serialize_with = "none_if_no_initial_heel_force")]
    pub heel_peak_ratio_novel_over_initial: Option<f64>,
    /// RMS of the horizontal GRF error of the PSO fit (N).
    #[serde(rename = "horizontal_rms_N")]
    pub horizontal_rms_n: f64,
    /// Event timing of the PSO fit.
    pub events: Vec<EventOut>,
    /// Modelled events without a measured one.
    pub spurious_model_events: Vec<SpuriousOut>,
    /// Where heel and toe come from.
    pub kinematics: String,
    /// Belt surface velocity of the friction model (m/s; 0 overground).
    pub belt_surface_velocity_m_per_s: f64,
}

/// One dataset (a trial reduced to heel, toe and GRF).
#[derive(Debug, Clone, Serialize)]
pub struct DatasetOut {
    /// The record's frames read for it (`--strides`: a part of the
    /// record); absent for a whole record.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<[usize; 2]>,
    /// Name.
    pub name: String,
    /// File(s).
    pub source: String,
    /// Where heel and toe come from.
    pub kinematics: String,
    /// Samples.
    pub samples: usize,
    /// Mean sample rate (Hz).
    pub sample_rate_hz: f64,
    /// Body mass (kg).
    pub body_mass_kg: f64,
    /// Body weight (N).
    pub body_weight_n: f64,
    /// Walking on a treadmill.
    pub treadmill: bool,
    /// Belt surface velocity (m/s; 0 overground).
    pub belt_surface_velocity_m_per_s: f64,
    /// Heel strikes (s).
    pub heel_strikes_s: Vec<f64>,
    /// Toe offs (s).
    pub toe_offs_s: Vec<f64>,
}

/// The Table VII settings, as `summary.json` lists them.
#[derive(Debug, Clone, Serialize)]
pub struct PsoOut {
    /// Swarm size.
    pub population_size: usize,
    /// Generations.
    pub generations: usize,
    /// Elites.
    pub elites: usize,
    /// Neighbourhood size.
    pub neighborhood_size: usize,
    /// Personal, neighbourhood, global acceleration maxima.
    pub phi: [f64; 3],
    /// Velocity limit factor.
    pub alpha: f64,
    /// Constriction factor.
    pub kappa: f64,
}

/// Where the fits of a whole-record run in blocks are
/// ([`super::run_into`]): one JSON object per line, each a [`FitOut`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitsFile {
    /// The file, beside `summary.json`.
    pub file: &'static str,
    /// Fits in it.
    pub fits: usize,
    /// Median RMS cost of the PSO fits (N).
    pub median_cost_n: f64,
    /// Median RMS cost after the Nelder-Mead polish (N).
    pub median_polished_cost_n: f64,
    /// Fits flagged above [`super::FLAG_FRACTION_OF_BODY_WEIGHT`].
    pub flagged: usize,
}

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Every fit (empty when they are in [`Summary::fits_file`]).
    pub fits: Vec<FitOut>,
    /// The fits of a whole-record run in blocks, written one per line
    /// beside `summary.json` as they are fitted instead of held in
    /// [`Summary::fits`]; left out of `summary.json` otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fits_file: Option<FitsFile>,
    /// Every dataset.
    pub datasets: Vec<DatasetOut>,
    /// Data sets not fitted and why.
    pub skipped: Vec<String>,
    /// PSO settings.
    pub pso: PsoOut,
    /// Seeds per fit.
    pub seeds_per_fit: u64,
    /// Event level (N).
    pub event_level_n: f64,
    /// Flag level (fraction of body weight).
    pub flag_fraction_of_body_weight: f64,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
    /// What the run found doubtful or left out.
    pub diagnostics: Vec<Diagnostic>,
}
