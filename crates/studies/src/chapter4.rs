//! Chapter IV: the heel/toe contact model fitted by PSO to the measured
//! vertical GRF of every stride of a trial (thesis §4.2-§4.3, Table IX,
//! Figures 30-38; `docs/chapter4.md`).
//!
//! [`run`] fits, [`Report::write`] writes `table_ix.csv` / `.md`,
//! `summary.json` (the serialization of [`Report::summary`]), per fit a CSV
//! of time series and SVG figures under `fits/`, and `index.html` pages.
//!
//! With [`Config::trial`] `None` the study runs on the thesis' datasets: the
//! bundled CSU trial and, when `REGEN_LEG_DATA_DIR` names the shared data,
//! Winter's Appendix A trial and OpenSim subject01 (the datasets with heel
//! and toe markers and a force plate for the same foot). With a
//! [`TrialSpec`] it runs on that trial (read by any reader, gap-filled by
//! [`crate::trial::load`]): heel and toe from the IK pipeline and from the
//! measured markers. Each stride is a fit: toe off to toe off as in the
//! thesis, and heel strike to heel strike as a second window; events come
//! from [`crate::events`] (or a trial's own labels, [`crate::events::labelled_events`]).
//! A stride whose samples hold a missing value is left out with an
//! [`Severity::Excluded`] diagnostic; the others are fitted.
//!
//! Heel and toe heights are relative to the walking surface (lab y = 0).
//!
//! ```no_run
//! use studies::chapter4::{Config, run};
//! use studies::trial::TrialSpec;
//! let config = Config { trial: Some(TrialSpec::bundled()), seeds: 2, ..Config::default() };
//! let report = run(&config)?;
//! for fit in &report.summary.fits {
//!     println!("{} {} {}: {:.1} N RMS", fit.dataset, fit.window, fit.stride, fit.cost_n);
//! }
//! report.write(std::path::Path::new("target/my-chapter4"))?;
//! # Ok::<(), studies::StudyError>(())
//! ```

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use contact::filter::DerivativeFilter;
use contact::fit::{
    ContactFitProblem, ModelVariant, ParameterRanges, PolishedFit, PreparedStride, StrideInput,
};
use contact::model::{BeltFriction, NovelModel, NovelParams};
use evo_opt::{MultiStartOptions, OptimizationResult, Pso, PsoSettings};
use gait_data::events::{GaitEvent, GaitEventKind, GaitEvents};
use gait_data::table::Trial2d;
use serde::{Deserialize, Serialize};

use crate::events::{EVENT_LEVEL_N, grf_events, labelled_events};
use crate::report::{CsvTable, Figure, LinePlot, write_atomic, write_index_html};
use crate::trial::TrialSpec;
use crate::{Diagnostic, Severity, StudyError};

/// A modelled event farther than this from the measured one is "not
/// reproduced" (s).
pub const EVENT_MATCH_S: f64 = 0.15;
/// Samples before the stride used only to warm up the derivative filter (s).
pub const FILTER_LEAD_IN_S: f64 = 0.3;
/// A fit above this fraction of body weight (RMS) is flagged.
pub const FLAG_FRACTION_OF_BODY_WEIGHT: f64 = 0.15;
/// Shortest complete marker segment (frames) carried through IK when a
/// trial's gaps are left unfilled: about one stride at 100 Hz.
const MIN_SEGMENT_FRAMES: usize = 100;
/// Default number of seeded PSO runs per stride and model.
pub const DEFAULT_SEEDS: u64 = 10;
/// Standard gravity (m/s^2) for body weight.
const G: f64 = 9.806_65;
/// Body mass of the CSU subject (kg), from the lab's test script.
const CSU_BODY_MASS_KG: f64 = crate::trial::BUNDLED_BODY_MASS_KG;
/// Body mass of OpenSim subject01 (kg), from its scale setup.
const OPENSIM_BODY_MASS_KG: f64 = 72.6;

/// What a Chapter IV run fits and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Config {
    /// The trial; `None` fits the thesis' datasets (bundled trial and the
    /// shared data, see the module docs).
    pub trial: Option<TrialSpec>,
    /// Seeded PSO runs per stride and model (seeds 1..=N; the best is kept).
    pub seeds: u64,
    /// Use Table VIII's printed contact-threshold range (-0.1 to -0.03 m,
    /// in the thesis' unpublished frame) instead of Table VIII's width
    /// placed from 1 cm below the stride's lowest point.
    pub printed_threshold_range: bool,
}

impl Default for Config {
    fn default() -> Self {
        Self { trial: None, seeds: DEFAULT_SEEDS, printed_threshold_range: false }
    }
}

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
/// event lies within [`EVENT_MATCH_S`] of the measured one.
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
    /// Modelled time (s), if one lies within [`EVENT_MATCH_S`]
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
    /// Above [`FLAG_FRACTION_OF_BODY_WEIGHT`].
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
    /// Above [`FLAG_FRACTION_OF_BODY_WEIGHT`].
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

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Every fit.
    pub fits: Vec<FitOut>,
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

/// A Chapter IV run: the summary and the time series behind each fit's files.
#[derive(Debug, Clone)]
pub struct Report {
    /// Serialized as `summary.json`.
    pub summary: Summary,
    curves: Vec<FitCurves>,
}

/// Time series of one fit, for its CSV and figures.
#[derive(Debug, Clone)]
struct FitCurves {
    id: String,
    time_s: Vec<f64>,
    measured: Vec<f64>,
    measured_horizontal: Vec<f64>,
    heel_z: Vec<f64>,
    toe_z: Vec<f64>,
    fit: FitSeries,
    polished: FitSeries,
    initial: FitSeries,
    threshold_m: f64,
    novel_history: Vec<evo_opt::GenerationRecord>,
    initial_history: Vec<evo_opt::GenerationRecord>,
}

/// Runs Chapter IV.
///
/// # Errors
/// [`StudyError`] from reading the data or fitting; [`StudyError::Trial`]
/// when no stride is left to fit.
pub fn run(config: &Config) -> Result<Report, StudyError> {
    let started = Instant::now();
    if config.seeds == 0 {
        return Err(StudyError::Option { option: "--seeds", reason: "must be at least 1".into() });
    }
    let (datasets, skipped) = load_datasets(config)?;
    for s in &skipped {
        eprintln!("chapter4: skipped {s}");
    }
    let mut diagnostics: Vec<Diagnostic> =
        datasets.first().map(|d| d.trial_diagnostics.clone()).unwrap_or_default();
    let filter = DerivativeFilter::thesis();
    let mut fits = Vec::new();
    let mut curves = Vec::new();
    let mut dataset_out = Vec::new();
    for ds in &datasets {
        let events = match &ds.labelled_events {
            Some(e) => e.clone(),
            None => grf_events(Path::new(&ds.source), &ds.time_s, &ds.grf_vertical_n)?,
        };
        let hs = events.heel_strikes();
        let to = events.toe_offs();
        let body_weight_n = ds.body_mass_kg * G;
        eprintln!(
            "chapter4: {}: {} samples, {} heel strikes, {} toe offs, belt surface {:.3} m/s",
            ds.name,
            ds.time_s.len(),
            hs.len(),
            to.len(),
            ds.belt_surface_velocity_m_per_s
        );
        dataset_out.push(DatasetOut {
            name: ds.name.clone(),
            source: ds.source.clone(),
            kinematics: ds.kinematics.clone(),
            samples: ds.time_s.len(),
            sample_rate_hz: (ds.time_s.len() - 1) as f64
                / (ds.time_s[ds.time_s.len() - 1] - ds.time_s[0]),
            body_mass_kg: ds.body_mass_kg,
            body_weight_n,
            treadmill: ds.treadmill,
            belt_surface_velocity_m_per_s: ds.belt_surface_velocity_m_per_s,
            heel_strikes_s: hs.iter().map(|c| c.time_s).collect(),
            toe_offs_s: to.iter().map(|c| c.time_s).collect(),
        });
        for (window, events) in [("TO-TO", &to), ("HS-HS", &hs)] {
            for (k, pair) in events.windows(2).enumerate() {
                let s = StrideSpec { window, stride: k + 1, start: pair[0], end: pair[1] };
                if let Some(d) = missing_sample(ds, &s) {
                    diagnostics.push(d);
                    continue;
                }
                let (fit, c) = fit_stride(ds, &s, filter, config)?;
                diagnostics.extend(contact_diagnostics(&fit, &c));
                fits.push(fit);
                curves.push(c);
            }
        }
    }
    if fits.is_empty() {
        return Err(StudyError::Trial {
            path: datasets.first().map(|d| d.source.clone().into()).unwrap_or_default(),
            reason: "no complete stride (two toe-offs or two heel strikes without a missing sample) in any dataset".into(),
        });
    }
    let summary = Summary {
        fits,
        datasets: dataset_out,
        skipped,
        pso: pso_settings_out(),
        seeds_per_fit: config.seeds,
        event_level_n: EVENT_LEVEL_N,
        flag_fraction_of_body_weight: FLAG_FRACTION_OF_BODY_WEIGHT,
        wall_time_s: started.elapsed().as_secs_f64(),
        diagnostics,
    };
    Ok(Report { summary, curves })
}

impl Report {
    /// Table IX-shaped markdown and CSV: one row per fit and method (the
    /// thesis' PSO, and PSO + Nelder-Mead polish), with the initial model's
    /// cost beside.
    pub fn table_ix(&self) -> (String, String) {
        table_ix(&self.summary.fits)
    }

    /// Event timing of every fit, model - measured, one line each.
    pub fn event_lines(&self) -> Vec<String> {
        let describe = |events: &[EventOut], spurious: &[SpuriousOut]| -> String {
            let mut parts: Vec<String> = events
                .iter()
                .map(|e| match (e.offset_ms, e.offset_samples) {
                    (Some(ms), Some(n)) => format!("{} {ms:+.1} ms ({n:+.2} samples)", e.kind),
                    _ => format!("{} not reproduced", e.kind),
                })
                .collect();
            if !spurious.is_empty() {
                parts.push(format!("{} spurious model crossing(s)", spurious.len()));
            }
            parts.join(", ")
        };
        self.summary
            .fits
            .iter()
            .map(|f| {
                format!(
                    "{} {} {}: PSO: {}; PSO+NM: {}",
                    f.dataset,
                    f.window,
                    f.stride,
                    describe(&f.events, &f.spurious_model_events),
                    describe(&f.polished.events, &f.polished.spurious_model_events)
                )
            })
            .collect()
    }

    /// Writes every output under `dir`: `table_ix.csv` / `.md`,
    /// `summary.json`, `fits/` (emptied first, so that no stale fit of an
    /// earlier run is left beside this run's) with one CSV and SVG figures
    /// per fit, and `index.html` in both folders.
    ///
    /// # Errors
    /// [`StudyError::Report`] when a file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        let io = |source| crate::report::ReportError::Io { path: dir.join("fits"), source };
        let fits_dir = dir.join("fits");
        if fits_dir.is_dir() {
            std::fs::remove_dir_all(&fits_dir).map_err(io)?;
        }
        std::fs::create_dir_all(&fits_dir).map_err(io)?;
        for c in &self.curves {
            c.write(&fits_dir)?;
        }
        let (table, csv) = self.table_ix();
        write_atomic(&dir.join("table_ix.csv"), csv.as_bytes())?;
        write_atomic(&dir.join("table_ix.md"), table.as_bytes())?;
        crate::report::write_summary_json(&dir.join("summary.json"), &self.summary)?;
        write_index_html(&fits_dir, "Chapter IV: contact model fits, per stride")?;
        write_index_html(dir, "Chapter IV: contact model fits (Table IX)")?;
        Ok(())
    }
}

/// One trial reduced to what the contact fit needs.
#[derive(Debug, Clone)]
struct Dataset {
    name: String,
    source: String,
    kinematics: String,
    time_s: Vec<f64>,
    heel_z_m: Vec<f64>,
    toe_z_m: Vec<f64>,
    heel_vx: Vec<f64>,
    toe_vx: Vec<f64>,
    grf_vertical_n: Vec<f64>,
    grf_horizontal_n: Vec<f64>,
    body_mass_kg: f64,
    belt_surface_velocity_m_per_s: f64,
    treadmill: bool,
    /// Events labelled in the file (Winter's TOR/HCR), used instead of the
    /// GRF events when the force plate saw only one stance.
    labelled_events: Option<GaitEvents>,
    /// Unfilled marker gaps behind missing samples: (marker, frames, why).
    gaps: Vec<(String, std::ops::Range<usize>, String)>,
    /// What reading the trial reported (substitute markers), for the report.
    trial_diagnostics: Vec<Diagnostic>,
}

/// Which stride of a dataset.
struct StrideSpec {
    window: &'static str,
    stride: usize,
    start: GaitEvent,
    end: GaitEvent,
}

/// Sample ranges of a stride: `(lead-in start .. tail end, cost window
/// relative to it, first and last stride sample)`. The stride runs from the
/// sample at its first event to the sample at the next one, both included;
/// the filter starts [`FILTER_LEAD_IN_S`] earlier, and a tail of
/// [`EVENT_MATCH_S`] after it lets the event matcher see a late modelled
/// event; both are cut short by a missing sample.
fn stride_ranges(
    ds: &Dataset,
    s: &StrideSpec,
) -> (std::ops::Range<usize>, std::ops::Range<usize>, usize, usize) {
    let (i0, i1) = (s.start.index, s.end.index.min(ds.time_s.len() - 1));
    let mut lead = index_at(&ds.time_s, ds.time_s[i0] - FILTER_LEAD_IN_S);
    let mut tail = index_at(&ds.time_s, ds.time_s[i1] + EVENT_MATCH_S).max(i1);
    // Lead-in and tail stop short of a missing sample (an unfilled gap).
    let complete = |k: usize| {
        [
            &ds.heel_z_m,
            &ds.toe_z_m,
            &ds.heel_vx,
            &ds.toe_vx,
            &ds.grf_vertical_n,
            &ds.grf_horizontal_n,
        ]
        .iter()
        .all(|v| v[k].is_finite())
    };
    if let Some(k) = (lead..i0).rev().find(|&k| !complete(k)) {
        lead = k + 1;
    }
    if let Some(k) = (i1 + 1..=tail).find(|&k| !complete(k)) {
        tail = k - 1;
    }
    (lead..tail + 1, (i0 - lead)..(i1 + 1 - lead), i0, i1)
}

/// The diagnostic leaving the stride out, if a series it needs has a
/// missing (non-finite) sample in its range.
fn missing_sample(ds: &Dataset, s: &StrideSpec) -> Option<Diagnostic> {
    let (_, _, i0, i1) = stride_ranges(ds, s);
    let r = i0..i1 + 1;
    let series = [
        ("heel height", &ds.heel_z_m),
        ("toe height", &ds.toe_z_m),
        ("heel velocity", &ds.heel_vx),
        ("toe velocity", &ds.toe_vx),
        ("vertical GRF", &ds.grf_vertical_n),
        ("horizontal GRF", &ds.grf_horizontal_n),
    ];
    series.iter().find_map(|(what, v)| {
        let k = r.clone().find(|&k| !v[k].is_finite())?;
        let t = &ds.time_s;
        let gaps: Vec<String> = ds
            .gaps
            .iter()
            .map(|(marker, f, why)| {
                format!(
                    "marker {marker} missing for {} frames ({:.3}-{:.3} s): {why}",
                    f.len(),
                    t[f.start],
                    t[f.end - 1]
                )
            })
            .collect();
        let grf_unknown = what.contains("GRF") && crate::trial::is_c3d(Path::new(&ds.source));
        let cause = if grf_unknown {
            " (the foot's GRF is not known there: a stance off the force plates, or one shared with the other foot or partly off the plate)".to_owned()
        } else if gaps.is_empty() {
            String::new()
        } else {
            format!(" (unfilled gaps of the trial, IK only on complete segments of at least {MIN_SEGMENT_FRAMES} frames: {})", gaps.join("; "))
        };
        Some(Diagnostic::new(
            Severity::Excluded,
            "stride_excluded_missing_sample",
            format!(
                "{} {} stride {} ({:.2}-{:.2} s) left out: {what} is missing at {:.3} s{cause}",
                ds.name, s.window, s.stride, s.start.time_s, s.end.time_s, t[k]
            ),
        ))
    })
}

/// Flags a fit whose model never reaches the event level over the stride:
/// a contact model that never touches the ground (its threshold below every
/// heel and toe height) explains nothing, whatever its cost.
fn contact_diagnostics(fit: &FitOut, c: &FitCurves) -> Vec<Diagnostic> {
    let peak = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    [("PSO", &c.fit, fit.cost_n), ("PSO+NM", &c.polished, fit.polished.cost_n)]
        .into_iter()
        .filter(|(_, s, _)| peak(&s.total) < EVENT_LEVEL_N)
        .map(|(method, s, cost)| {
            Diagnostic::new(
                Severity::Warning,
                "contact_never_touches",
                format!(
                    "{} {} stride {} ({method}): the fitted model never touches the ground (peak {:.1} N, below the {EVENT_LEVEL_N} N event level; cost {cost:.1} N RMS); threshold range {:.3} to {:.3} m",
                    fit.dataset,
                    fit.window,
                    fit.stride,
                    peak(&s.total),
                    fit.threshold_range_m[0],
                    fit.threshold_range_m[1]
                ),
            )
        })
        .collect()
}

/// Table IX-shaped markdown and CSV.
fn table_ix(fits: &[FitOut]) -> (String, String) {
    let mut md = String::from(
        "| dataset | window | stride | method | threshold (m) | k_heel (N/m) | k_toe (N/m) | b_heel (s^2/m^2) | b_toe (s^2/m^2) | cost (N) | cost (% BW) | initial model cost (N) | flag |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from(
        "dataset,window,stride,method,threshold_m,k_heel_N_per_m,k_toe_N_per_m,b_heel_s2_per_m2,b_toe_s2_per_m2,cost_N,cost_percent_body_weight,initial_model_cost_N,flagged_above_15_percent_bw\n",
    );
    for f in fits {
        let rows = [
            (
                "PSO",
                &f.params,
                f.cost_n,
                f.cost_percent_body_weight,
                f.initial_model.cost_n,
                f.flagged_above_15_percent_bw,
            ),
            (
                "PSO+NM",
                &f.polished.params,
                f.polished.cost_n,
                f.polished.cost_percent_body_weight,
                f.initial_model.polished_cost_n,
                f.polished.flagged_above_15_percent_bw,
            ),
        ];
        for (method, p, cost, pct, initial, flagged) in rows {
            let flag = if flagged { "**> 15 % BW**" } else { "" };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {method} | {:.4} | {:.0} | {:.0} | {:.2} | {:.2} | {cost:.2} | {pct:.1} | {initial:.2} | {flag} |",
                f.dataset,
                f.window,
                f.stride,
                p.threshold_m,
                p.k_heel_n_per_m,
                p.k_toe_n_per_m,
                p.b_heel,
                p.b_toe
            );
            let _ = writeln!(
                csv,
                "{},{},{},{method},{},{},{},{},{},{cost},{pct},{initial},{flagged}",
                f.dataset,
                f.window,
                f.stride,
                p.threshold_m,
                p.k_heel_n_per_m,
                p.k_toe_n_per_m,
                p.b_heel,
                p.b_toe
            );
        }
    }
    (md, csv)
}

/// Index of the first sample at or after `t` (clamped).
fn index_at(time_s: &[f64], t: f64) -> usize {
    time_s.partition_point(|&x| x < t).min(time_s.len() - 1)
}

fn fit_stride(
    ds: &Dataset,
    s: &StrideSpec,
    filter: DerivativeFilter,
    config: &Config,
) -> Result<(FitOut, FitCurves), StudyError> {
    let (r, window_range, i0, i1) = stride_ranges(ds, s);
    let input = StrideInput {
        time_s: &ds.time_s[r.clone()],
        heel_height_m: &ds.heel_z_m[r.clone()],
        toe_height_m: &ds.toe_z_m[r.clone()],
        heel_horizontal_velocity_m_per_s: &ds.heel_vx[r.clone()],
        toe_horizontal_velocity_m_per_s: &ds.toe_vx[r.clone()],
        measured_vertical_grf_n: &ds.grf_vertical_n[r.clone()],
        cost_window: window_range.clone(),
    };
    let prepared = PreparedStride::new(&input, filter)?;
    // Threshold range: Table VIII's width (0.07 m) placed from 1 cm below the
    // lowest point of the stride (our heights are above the walking surface,
    // the thesis' are in an unpublished processed frame).
    let low = window_range
        .clone()
        .map(|i| input.heel_height_m[i].min(input.toe_height_m[i]))
        .fold(f64::INFINITY, f64::min);
    let printed = ParameterRanges::table_viii().threshold_m;
    let threshold_range = if config.printed_threshold_range {
        [printed.lower, printed.upper]
    } else {
        [low - 0.01, low + 0.06]
    };
    let ranges =
        ParameterRanges::table_viii().with_threshold(threshold_range[0], threshold_range[1]);
    let id = format!("{}_{}{}", ds.name, s.window.replace('-', "").to_lowercase(), s.stride);
    eprintln!(
        "chapter4: fitting {id}: {:.2}-{:.2} s, {} samples, {} seeds x 2 models",
        ds.time_s[i0],
        ds.time_s[i1],
        window_range.len(),
        config.seeds
    );
    let novel_problem = ContactFitProblem::new(prepared.clone(), ModelVariant::Novel, ranges)?;
    let initial_problem = ContactFitProblem::new(prepared.clone(), ModelVariant::Initial, ranges)?;
    let novel = best_of_seeds(&novel_problem, config.seeds)?;
    let initial = best_of_seeds(&initial_problem, config.seeds)?;
    let friction = BeltFriction::thesis(ds.belt_surface_velocity_m_per_s)?;
    let novel_params = novel_problem.decode(&novel.best.best_values)?;
    let polished_params = novel_problem.decode(&novel.polished.values)?;
    let initial_params = initial_problem.decode(&initial.best.best_values)?;
    let initial_polished_params = initial_problem.decode(&initial.polished.values)?;
    let series = |p: NovelParams| -> Result<FitSeries, StudyError> {
        let sim = prepared.simulate(&NovelModel::new(p, friction, filter)?);
        let pick = |f: &dyn Fn(&contact::model::ContactForces) -> f64| {
            sim.forces[window_range.clone()].iter().map(f).collect::<Vec<f64>>()
        };
        Ok(FitSeries {
            heel: pick(&|f| f.heel.vertical_n),
            toe: pick(&|f| f.toe.vertical_n),
            total: pick(&|f| f.total_vertical_n()),
            horizontal: pick(&|f| f.total_horizontal_n()),
            total_with_lead_in: sim.forces.iter().map(|f| f.total_vertical_n()).collect(),
            heel_rate: sim.heel_filtered_rate_m_per_s[window_range.clone()].to_vec(),
            toe_rate: sim.toe_filtered_rate_m_per_s[window_range.clone()].to_vec(),
        })
    };
    let fit = series(novel_params)?;
    let pol = series(polished_params)?;
    let ini = series(initial_params)?;

    let t = &input.time_s[window_range.clone()];
    let w = |v: &[f64]| v[window_range.clone()].to_vec();
    let measured = w(input.measured_vertical_grf_n);
    let measured_h = ds.grf_horizontal_n[r.clone()][window_range.clone()].to_vec();
    let horizontal_rms_n = rms_diff(&measured_h, &fit.horizontal);
    let peak = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let heel_peak_ratio = {
        let (a, b) = (peak(&fit.heel), peak(&ini.heel));
        (b > 1.0).then(|| a / b)
    };

    // Event timing: the same detector on measured and modelled total force,
    // over the lead-in and the stride, keeping the events inside the stride
    // (the first event of the window lies between its first sample and the
    // one before).
    let t_first = input.time_s[window_range.start.saturating_sub(1)];
    let t_last = t[t.len() - 1];
    let source = Path::new(&ds.source);
    let events_of = |model: &[f64]| -> Result<(Vec<EventOut>, Vec<SpuriousOut>), StudyError> {
        let (e, s) = event_offsets(source, input.time_s, input.measured_vertical_grf_n, model)?;
        Ok((
            e.into_iter().filter(|e| e.measured_s >= t_first && e.measured_s <= t_last).collect(),
            s.into_iter().filter(|s| s.model_s >= t_first && s.model_s <= t_last).collect(),
        ))
    };
    let (events, spurious) = events_of(&fit.total_with_lead_in)?;
    let (events_polished, spurious_polished) = events_of(&pol.total_with_lead_in)?;

    let body_weight_n = ds.body_mass_kg * G;
    let percent = |c: f64| 100.0 * c / body_weight_n;
    let flagged = |c: f64| c > FLAG_FRACTION_OF_BODY_WEIGHT * body_weight_n;
    let cost_n = novel.best.best_cost;
    let out = FitOut {
        dataset: ds.name.clone(),
        stride: s.stride,
        window: s.window,
        start_s: ds.time_s[i0],
        end_s: ds.time_s[i1],
        samples: window_range.len(),
        cost_n,
        cost_percent_body_weight: percent(cost_n),
        flagged_above_15_percent_bw: flagged(cost_n),
        params: (&novel_params).into(),
        best_seed: novel.best_seed,
        seed_costs_n: novel.seed_costs.clone(),
        polished: PolishedOut {
            cost_n: novel.polished.cost_n,
            cost_percent_body_weight: percent(novel.polished.cost_n),
            flagged_above_15_percent_bw: flagged(novel.polished.cost_n),
            params: (&polished_params).into(),
            seed_costs_n: novel.polished_seed_costs.clone(),
            events: events_polished,
            spurious_model_events: spurious_polished,
        },
        threshold_range_m: threshold_range,
        initial_model: VariantOut {
            cost_n: initial.best.best_cost,
            params: (&initial_params).into(),
            best_seed: initial.best_seed,
            seed_costs_n: initial.seed_costs.clone(),
            polished_cost_n: initial.polished.cost_n,
            polished_params: (&initial_polished_params).into(),
        },
        heel_peak_ratio_novel_over_initial: heel_peak_ratio,
        horizontal_rms_n,
        events,
        spurious_model_events: spurious,
        kinematics: ds.kinematics.clone(),
        belt_surface_velocity_m_per_s: ds.belt_surface_velocity_m_per_s,
    };
    let curves = FitCurves {
        id,
        time_s: t.to_vec(),
        measured,
        measured_horizontal: measured_h,
        heel_z: w(input.heel_height_m),
        toe_z: w(input.toe_height_m),
        fit,
        polished: pol,
        initial: ini,
        threshold_m: novel_params.threshold_m,
        novel_history: novel.best.history.clone(),
        initial_history: initial.best.history.clone(),
    };
    Ok((out, curves))
}

impl FitCurves {
    /// The fit's CSV of time series and its SVG figures (Figs. 31-38).
    fn write(&self, fits_dir: &Path) -> Result<(), StudyError> {
        let (id, t) = (&self.id, &self.time_s);
        let (fit, pol, ini) = (&self.fit, &self.polished, &self.initial);
        CsvTable::new()
            .column("time_s", t)?
            .column("measured_vertical_grf_N", &self.measured)?
            .column("model_heel_vertical_N", &fit.heel)?
            .column("model_toe_vertical_N", &fit.toe)?
            .column("model_total_vertical_N", &fit.total)?
            .column("polished_heel_vertical_N", &pol.heel)?
            .column("polished_toe_vertical_N", &pol.toe)?
            .column("polished_total_vertical_N", &pol.total)?
            .column("initial_model_heel_vertical_N", &ini.heel)?
            .column("initial_model_toe_vertical_N", &ini.toe)?
            .column("initial_model_total_vertical_N", &ini.total)?
            .column("measured_horizontal_grf_N", &self.measured_horizontal)?
            .column("model_total_horizontal_N", &fit.horizontal)?
            .column("heel_height_m", &self.heel_z)?
            .column("toe_height_m", &self.toe_z)?
            .column("heel_filtered_penetration_rate_m_per_s", &fit.heel_rate)?
            .column("toe_filtered_penetration_rate_m_per_s", &fit.toe_rate)?
            .write(&fits_dir.join(format!("{id}.csv")))?;
        let rel_t: Vec<f64> = t.iter().map(|x| x - t[0]).collect();
        let tl = "time from stride start (s)";
        let vertical = |title: &str, s: &FitSeries| {
            LinePlot::new(title, tl, "vertical force (N)")
                .dashed_series("measured", &rel_t, &self.measured)
                .series("model total", &rel_t, &s.total)
                .series("model heel", &rel_t, &s.heel)
                .series("model toe", &rel_t, &s.toe)
        };
        Figure::new(1)
            .panel(vertical(
                &format!("{id}: novel model, PSO (Table VII) fit (cf. Figs. 36-38)"),
                fit,
            ))
            .panel(vertical(&format!("{id}: novel model, PSO + Nelder-Mead polish"), pol))
            .write(&fits_dir.join(format!("{id}_vertical.svg")))?;
        vertical(&format!("{id}: initial model without damping, PSO fit (cf. Fig. 31)"), ini)
            .write(&fits_dir.join(format!("{id}_vertical_initial_model.svg")))?;
        LinePlot::new(&format!("{id}: horizontal GRF (cf. Fig. 32)"), tl, "horizontal force (N)")
            .dashed_series("measured", &rel_t, &self.measured_horizontal)
            .series("model (4.3), PSO fit", &rel_t, &fit.horizontal)
            .write(&fits_dir.join(format!("{id}_horizontal.svg")))?;
        let thr = vec![self.threshold_m; rel_t.len()];
        Figure::new(1)
            .panel(
                LinePlot::new(
                    &format!("{id}: heel and toe heights (cf. Fig. 33)"),
                    tl,
                    "height above surface (m)",
                )
                .series("heel", &rel_t, &self.heel_z)
                .series("toe", &rel_t, &self.toe_z)
                .dashed_series("fitted threshold (PSO)", &rel_t, &thr),
            )
            .panel(
                LinePlot::new("filtered penetration rate, eq. (4.7)", tl, "d(delta)/dt (m/s)")
                    .series("heel", &rel_t, &fit.heel_rate)
                    .series("toe", &rel_t, &fit.toe_rate),
            )
            .write(&fits_dir.join(format!("{id}_trajectories.svg")))?;
        let history = |h: &[evo_opt::GenerationRecord],
                       f: fn(&evo_opt::GenerationRecord) -> f64| {
            h.iter().map(f).collect::<Vec<f64>>()
        };
        let gx = history(&self.novel_history, |g| g.generation as f64);
        let gb = history(&self.novel_history, |g| g.best_cost);
        let gm = history(&self.novel_history, |g| g.mean_cost);
        let gm_clipped: Vec<f64> = gm.iter().zip(&gb).map(|(m, b)| m.min(5.0 * b)).collect();
        let ix = history(&self.initial_history, |g| g.generation as f64);
        let ib = history(&self.initial_history, |g| g.best_cost);
        LinePlot::new(
            &format!("{id}: PSO convergence, best seed (cf. Fig. 34)"),
            "generation",
            "cost (4.10) (N)",
        )
        .series("novel model, best", &gx, &gb)
        .dashed_series("novel model, swarm mean (clipped at 5x best)", &gx, &gm_clipped)
        .series("initial model, best", &ix, &ib)
        .write(&fits_dir.join(format!("{id}_convergence.svg")))?;
        CsvTable::new()
            .column("generation", &gx)?
            .column("novel_best_cost_N", &gb)?
            .column("novel_mean_cost_N", &gm)?
            .column("initial_best_cost_N", &ib)?
            .write(&fits_dir.join(format!("{id}_convergence.csv")))?;
        Ok(())
    }
}

/// Model outputs over the stride window (and the total with lead-in, for
/// event detection).
#[derive(Debug, Clone)]
struct FitSeries {
    heel: Vec<f64>,
    toe: Vec<f64>,
    total: Vec<f64>,
    horizontal: Vec<f64>,
    total_with_lead_in: Vec<f64>,
    heel_rate: Vec<f64>,
    toe_rate: Vec<f64>,
}

fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len().max(1) as f64).sqrt()
}

/// Matches every measured event with the nearest modelled event of the same
/// kind within [`EVENT_MATCH_S`] (both by [`crate::events`]); offsets in ms
/// and in samples (median sample interval). Also returns the modelled
/// events that match no measured one (spurious contact onsets or releases,
/// e.g. a toe that dips below the threshold in swing).
fn event_offsets(
    source: &Path,
    t: &[f64],
    measured: &[f64],
    model: &[f64],
) -> Result<(Vec<EventOut>, Vec<SpuriousOut>), StudyError> {
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let dt = steps.get(steps.len() / 2).copied().unwrap_or(f64::NAN);
    let n = t.len().min(measured.len()).min(model.len());
    let m = grf_events(source, &t[..n], &measured[..n])?.events;
    let s = grf_events(source, &t[..n], &model[..n])?.events;
    let kind = |k: GaitEventKind| match k {
        GaitEventKind::HeelStrike => "heel_strike",
        GaitEventKind::ToeOff => "toe_off",
    };
    let mut used = vec![false; s.len()];
    let events = m
        .iter()
        .map(|c| {
            let nearest = s
                .iter()
                .enumerate()
                .filter(|(_, x)| x.kind == c.kind && (x.time_s - c.time_s).abs() <= EVENT_MATCH_S)
                .min_by(|a, b| {
                    (a.1.time_s - c.time_s).abs().total_cmp(&(b.1.time_s - c.time_s).abs())
                });
            if let Some((j, _)) = nearest {
                used[j] = true;
            }
            let nearest = nearest.map(|(_, x)| x);
            EventOut {
                kind: kind(c.kind),
                measured_s: c.time_s,
                model_s: nearest.map(|x| x.time_s),
                offset_ms: nearest.map(|x| 1e3 * (x.time_s - c.time_s)),
                offset_samples: nearest.map(|x| (x.time_s - c.time_s) / dt),
            }
        })
        .collect();
    let spurious = s
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(x, _)| SpuriousOut {
            kind: match x.kind {
                GaitEventKind::HeelStrike => "contact_onset",
                GaitEventKind::ToeOff => "contact_release",
            },
            model_s: x.time_s,
        })
        .collect();
    Ok((events, spurious))
}

struct SeededBest {
    best: OptimizationResult,
    best_seed: u64,
    seed_costs: Vec<f64>,
    polished: PolishedFit,
    polished_seed_costs: Vec<f64>,
}

/// Seeded PSO runs 1..=seeds (`evo_opt::multi_start`); the best is kept
/// (the thesis' practice), and every seed's result is also polished by
/// Nelder-Mead ([`ContactFitProblem::polish_options`], 5 rounds).
fn best_of_seeds(problem: &ContactFitProblem, seeds: u64) -> Result<SeededBest, StudyError> {
    if seeds == 0 {
        return Err(StudyError::Option { option: "--seeds", reason: "must be at least 1".into() });
    }
    // Sequential evaluation inside a run: one cost is well under a
    // microsecond, far below rayon's task overhead.
    let pso = Pso::new(PsoSettings::thesis_contact())?;
    let options = MultiStartOptions {
        polish: Some(ContactFitProblem::polish_options(5)),
        ..MultiStartOptions::first_seeds(seeds)
    };
    let runs = evo_opt::multi_start(&pso, problem, &options)?;
    let polished_of = |t: &evo_opt::Trial| {
        t.polished.as_ref().map(|p| PolishedFit {
            values: p.values.clone(),
            cost_n: p.cost,
            evaluations: p.evaluations,
        })
    };
    let best_trial = &runs.trials[runs.best_unpolished_index()];
    let polished = polished_of(runs.best())
        .ok_or(StudyError::Option { option: "--seeds", reason: "no polished trial".into() })?;
    Ok(SeededBest {
        best: best_trial.result.clone(),
        best_seed: best_trial.seed,
        seed_costs: runs.trials.iter().map(|t| t.result.best_cost).collect(),
        polished,
        polished_seed_costs: runs
            .trials
            .iter()
            .map(|t| t.polished.as_ref().map_or(f64::INFINITY, |p| p.cost))
            .collect(),
    })
}

fn pso_settings_out() -> PsoOut {
    let s = PsoSettings::thesis_contact();
    PsoOut {
        population_size: s.population_size,
        generations: s.generations,
        elites: s.elites,
        neighborhood_size: s.neighborhood_size,
        phi: [s.phi_personal_max, s.phi_neighborhood_max, s.phi_global_max],
        alpha: s.alpha,
        kappa: s.kappa(),
    }
}

// ---------------------------------------------------------------------------
// Data loading.

/// Whether a trial file is a treadmill trial: CSU and OpenSim files are;
/// Winter's Appendix A and C3D lab trials are overground.
pub fn is_treadmill(path: &Path) -> bool {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    !(name.starts_with("winter_A1") || ext == "c3d")
}

fn load_datasets(config: &Config) -> Result<(Vec<Dataset>, Vec<String>), StudyError> {
    let mut skipped = Vec::new();
    if let Some(spec) = &config.trial {
        let loaded = crate::trial::load(spec)?;
        let name = loaded
            .path
            .file_stem()
            .map_or_else(|| "input".to_owned(), |s| s.to_string_lossy().into_owned());
        let treadmill = is_treadmill(&loaded.path);
        let heel_toe = (loaded.leg_markers[3].as_str(), loaded.leg_markers[4].as_str());
        let mut markers =
            dataset_from_trial(&format!("{name}-markers"), &loaded.trial, treadmill, heel_toe)?;
        markers.labelled_events = match &loaded.c3d {
            // A C3D leg: plate events on the plates, the file's or the
            // markers' events off them; strides whose GRF is unknown
            // anywhere (a stance off the plates) are left out as holding a
            // missing sample, so the fits are on clean plate stances.
            Some(c3d) => Some(c3d.events.clone()),
            None => labelled_events(&loaded.trial)?,
        };
        markers.trial_diagnostics = loaded.diagnostics.clone();
        let ik = if loaded.is_complete() {
            with_ik_kinematics(&markers, &name, &crate::pipeline::robot_reference_of(&loaded)?)?
        } else {
            // Unfilled marker gaps: the pipeline on each complete segment.
            let (series, longest) =
                crate::pipeline::segmented_foot_kinematics(&loaded, MIN_SEGMENT_FRAMES)?;
            let [hz, tz, hvx, tvx] = series;
            let reference = crate::pipeline::RobotReference {
                heel_z_m: hz,
                toe_z_m: tz,
                heel_vx_m_per_s: hvx,
                toe_vx_m_per_s: tvx,
                reference: gait_data::alignment::ReferenceTrajectories {
                    time_s: markers.time_s.clone(),
                    ..longest.reference.clone()
                },
                ..longest
            };
            let mut ik = with_ik_kinematics(&markers, &name, &reference)?;
            ik.gaps = loaded
                .gaps
                .unfilled
                .iter()
                .map(|u| (u.gap.column.clone(), u.frames(), u.reason.to_string()))
                .collect();
            ik.kinematics.push_str(
                "; unfilled marker gaps: IK on each complete marker segment separately (IK RMS of the longest)",
            );
            ik
        };
        return Ok((vec![ik, markers], skipped));
    }
    let spec = TrialSpec::bundled();
    let bundled = spec.resolved_path();
    let csu_raw = gait_data::readers::csu::read_csu_trial(&bundled, CSU_BODY_MASS_KG)?;
    let csu_markers = dataset_from_trial("csu-bundled-markers", &csu_raw, true, ("RHEE", "RMT5"))?;
    let mut csu = csu_raw;
    gait_data::gaps::fill_trial_gaps(
        &mut csu,
        &[],
        &gait_data::gaps::GapPolicy::default_for_markers(),
    )?;
    let csu_ik = with_ik_kinematics(
        &csu_markers,
        "csu-bundled",
        &crate::pipeline::robot_reference(&csu, "R")?,
    )?;
    let csu_leveled = leveled_heel(&csu_ik, "csu-bundled-leveled");
    let mut datasets = vec![csu_ik, csu_leveled, csu_markers];
    match gait_data::data_dirs::shared_data_dir_checked()? {
        None => skipped.push(format!(
            "shared data: {} is not set, only the bundled trial is fitted",
            gait_data::data_dirs::SHARED_DATA_ENV
        )),
        Some(dir) => {
            let shared_csu = dir.join("csu-leg2d").join("rawdata.txt");
            if std::fs::read(&shared_csu).ok() == std::fs::read(&bundled).ok() {
                skipped
                    .push(format!("{}: byte-identical to the bundled trial", shared_csu.display()));
            } else {
                let t = gait_data::readers::csu::read_csu_trial(&shared_csu, CSU_BODY_MASS_KG)?;
                datasets.push(dataset_from_trial(
                    "csu-shared-markers",
                    &t,
                    true,
                    ("RHEE", "RMT5"),
                )?);
            }
            let w = dir.join("winter");
            let winter = gait_data::readers::winter::read_winter_trial(
                &w.join("winter_A1_raw_marker_coordinates_cm.csv"),
                &w.join("winter_A5_reaction_forces_moments.csv"),
            )?;
            let mut wm =
                dataset_from_trial("winter-appendix-a-markers", &winter, false, ("heel", "mt5"))?;
            // One force plate: the second right stance (from HCR 97) is not
            // recorded, so strides come from Winter's own event labels.
            wm.labelled_events = labelled_events(&winter)?;
            let names = ["gtro_hip", "lek_knee", "lm_ankle", "heel", "mt5"].map(String::from);
            let winter_ik = with_ik_kinematics(
                &wm,
                "winter-appendix-a",
                &crate::pipeline::robot_reference_named(&winter, &names)?,
            )?;
            let winter_leveled = leveled_heel(&winter_ik, "winter-appendix-a-leveled");
            datasets.extend([winter_ik, winter_leveled, wm]);
            datasets.push(load_opensim(&dir.join("opensim-subject01"))?);
            skipped.push(
                "opensim-subject01 IK path: the walking trial has no trochanter, knee or ankle markers; heel/toe markers used directly"
                    .into(),
            );
            skipped.push("ccf-orthotrak: no heel or MT5 markers".into());
            skipped.push("csu-leg2d/example_vertical_grf.csv: no markers".into());
        }
    }
    Ok((datasets, skipped))
}

/// Heel and toe from the thesis pipeline ([`crate::pipeline`]): subject
/// dimensions from the walking trial, 2-D IK, §2.2.3 alignment with the lab
/// origin as datum, §2.2.4 resampling, then the hip-robot foot kinematics
/// (2.19)-(2.22) and `v = J q'`.
fn with_ik_kinematics(
    base: &Dataset,
    name: &str,
    robot: &crate::pipeline::RobotReference,
) -> Result<Dataset, StudyError> {
    let crate::pipeline::RobotReference {
        ik,
        reference,
        heel_z_m: hz,
        toe_z_m: tz,
        heel_vx_m_per_s: hvx,
        toe_vx_m_per_s: tvx,
        ..
    } = robot;
    if reference.time_s.len() != base.time_s.len() {
        return Err(StudyError::Trial {
            path: base.source.clone().into(),
            reason: format!(
                "the IK reference has {} samples, the force plate {}",
                reference.time_s.len(),
                base.time_s.len()
            ),
        });
    }
    let body_weight = base.body_mass_kg * G;
    let belt = if base.treadmill {
        crate::pipeline::belt_surface_velocity(
            hz,
            tz,
            hvx,
            tvx,
            &base.grf_vertical_n,
            0.5 * body_weight,
        )
    } else {
        0.0
    };
    let [_, _, _, rms_heel, rms_toe] = ik.rms_per_marker_m;
    Ok(Dataset {
        name: name.to_owned(),
        kinematics: format!(
            "heel/toe of the triangular foot (2.19)-(2.22) from the aligned reference q (IK RMS {:.1} mm; heel {:.1} mm, toe {:.1} mm), heights above the walking surface",
            1e3 * ik.rms_m,
            1e3 * rms_heel,
            1e3 * rms_toe
        ),
        heel_z_m: hz.clone(),
        toe_z_m: tz.clone(),
        heel_vx: hvx.clone(),
        toe_vx: tvx.clone(),
        belt_surface_velocity_m_per_s: belt,
        time_s: reference.time_s.clone(),
        ..base.clone()
    })
}

/// OpenSim subject01: markers at 60 Hz, right-foot GRF at 600 Hz linearly
/// interpolated to the marker times. Toe marker: R.Toe.Lat (lateral toe,
/// the closest to the thesis' fifth metatarsal head).
fn load_opensim(dir: &Path) -> Result<Dataset, StudyError> {
    let trc = gait_data::readers::trc::read_trc(&dir.join("subject01_walk1.trc"))?;
    let mut trial = gait_data::readers::trc::trc_to_trial2d(&trc, OPENSIM_BODY_MASS_KG)?;
    let mot = gait_data::readers::mot::read_mot(&dir.join("subject01_walk1_grf.mot"))?;
    let plate = gait_data::readers::mot::grf_to_force_plate2d(&mot, "")?;
    let grf_t = mot.table.time_s();
    let interp =
        |v: &[f64]| trial.time_s.iter().map(|&t| interpolate(grf_t, v, t)).collect::<Vec<f64>>();
    trial.force_plate = Some(gait_data::table::ForcePlate2d {
        fx_n: interp(&plate.fx_n),
        fy_n: interp(&plate.fy_n),
        mz_nm: interp(&plate.mz_nm),
    });
    let mut ds =
        dataset_from_trial("opensim-subject01-markers", &trial, true, ("R.Heel", "R.Toe.Lat"))?;
    ds.source = format!(
        "{} + {} (right foot, 600 Hz interpolated to 60 Hz)",
        dir.join("subject01_walk1.trc").display(),
        "subject01_walk1_grf.mot"
    );
    Ok(ds)
}

fn interpolate(t: &[f64], v: &[f64], x: f64) -> f64 {
    let i = t.partition_point(|&s| s < x);
    if i == 0 {
        return v[0];
    }
    if i >= t.len() {
        return v[t.len() - 1];
    }
    let f = (x - t[i - 1]) / (t[i] - t[i - 1]);
    v[i - 1] + f * (v[i] - v[i - 1])
}

/// A dataset of measured heel and toe markers (named heel, toe). A
/// missing sample stays NaN: the strides that hold one are left out.
fn dataset_from_trial(
    name: &str,
    trial: &Trial2d,
    treadmill: bool,
    (heel_name, toe_name): (&str, &str),
) -> Result<Dataset, StudyError> {
    let heel = trial.marker(heel_name)?;
    let toe = trial.marker(toe_name)?;
    let plate = trial.force_plate()?;
    let t = &trial.time_s;
    let heel_vx = central_difference(t, &heel.x_m);
    let toe_vx = central_difference(t, &toe.x_m);
    let body_weight = trial.body_mass_kg * G;
    let belt = if treadmill {
        crate::pipeline::belt_surface_velocity(
            &heel.y_m,
            &toe.y_m,
            &heel_vx,
            &toe_vx,
            &plate.fy_n,
            0.5 * body_weight,
        )
    } else {
        0.0
    };
    Ok(Dataset {
        name: name.to_owned(),
        source: trial.source.display().to_string(),
        kinematics: format!(
            "measured markers {heel_name} (heel) and {toe_name} (toe), height above lab y = 0"
        ),
        time_s: t.clone(),
        heel_z_m: heel.y_m.clone(),
        toe_z_m: toe.y_m.clone(),
        heel_vx,
        toe_vx,
        grf_vertical_n: plate.fy_n.clone(),
        grf_horizontal_n: plate.fx_n.clone(),
        body_mass_kg: trial.body_mass_kg,
        belt_surface_velocity_m_per_s: belt,
        treadmill,
        labelled_events: None,
        gaps: Vec::new(),
        trial_diagnostics: Vec::new(),
    })
}

/// Thesis §4.4's proposed remedy for non-level marker sets
/// ([`crate::pipeline::heel_leveling_offset`]): the heel shifted down by
/// its median heel-over-toe height in mid-stance.
fn leveled_heel(base: &Dataset, name: &str) -> Dataset {
    let offset = crate::pipeline::heel_leveling_offset(
        &base.heel_z_m,
        &base.toe_z_m,
        &base.grf_vertical_n,
        EVENT_LEVEL_N,
    );
    Dataset {
        name: name.to_owned(),
        kinematics: format!(
            "{}; heel lowered by {:.1} mm to level it with the toe in foot-flat stance (thesis §4.4)",
            base.kinematics,
            1e3 * offset
        ),
        heel_z_m: base.heel_z_m.iter().map(|z| z - offset).collect(),
        ..base.clone()
    }
}

/// Central differences (one-sided at the ends), any sample spacing.
fn central_difference(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            (x[b] - x[a]) / (t[b] - t[a])
        })
        .collect()
}
