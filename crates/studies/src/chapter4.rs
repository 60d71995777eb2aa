//! Chapter IV: the heel/toe contact model fitted by PSO to the measured
//! vertical GRF of every stride of a trial (thesis §4.2-§4.3, Table IX,
//! Figures 30-38; `docs/chapter4.md`).
//!
//! [`run`] fits, [`Report::write`] writes `table_ix.csv` / `.md`,
//! `summary.json` (the serialization of [`Report::summary`]), every fit's
//! time series and convergence in one CSV per kind (`fit_curves.csv`,
//! `fit_convergence.csv`), SVG figures per fit under `fits/` (the first
//! [`MAX_FIT_FIGURES`]), and `index.html` pages. [`Config::strides`] fits
//! only the strides asked for, reading only the record around them.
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
//! [`Severity::Excluded`](crate::Severity::Excluded) diagnostic; the others are fitted.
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
use serde::{Deserialize, Serialize};

use crate::events::{EVENT_LEVEL_N, grf_events};
use crate::report::{CsvRows, write_atomic, write_index_html};
use crate::trial::TrialSpec;
use crate::{Diagnostic, StudyError};

mod datasets;
mod fit;
mod summary;

use datasets::{StrideSpec, load_datasets, missing_sample};
use fit::{FitCurves, contact_diagnostics, fit_stride, pso_settings_out};

pub use datasets::is_treadmill;
pub use summary::{
    DatasetOut, EventOut, FitOut, ParamsOut, PolishedOut, PsoOut, SpuriousOut, Summary, VariantOut,
};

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
    /// Heel-strike strides of [`Config::trial`] to fit (from 1, the
    /// record's numbers; `--strides`); `None` fits every stride. Only the
    /// record around them is read ([`crate::trial::load_strides`]); each
    /// part goes through the IK pipeline on its own, so the subject
    /// dimensions are those of the parts read. Each selected stride is
    /// fitted as its HS-HS window and as the TO-TO window that starts at its
    /// toe off.
    pub strides: Option<Vec<usize>>,
}

impl Default for Config {
    fn default() -> Self {
        Self { trial: None, seeds: DEFAULT_SEEDS, printed_threshold_range: false, strides: None }
    }
}

/// Most fits whose SVG figures are drawn (under `fits/`), in the order of
/// the fits: every fit's time series is in `fit_curves.csv` and
/// `fit_convergence.csv` whatever their number.
pub const MAX_FIT_FIGURES: usize = 50;

/// A Chapter IV run: the summary and the time series behind each fit's files.
#[derive(Debug, Clone)]
pub struct Report {
    /// Serialized as `summary.json`.
    pub summary: Summary,
    curves: Vec<FitCurves>,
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
    if config.strides.is_some() && config.trial.is_none() {
        return Err(StudyError::Option {
            option: "--strides",
            reason:
                "selects strides of a trial (--input FILE); the thesis' datasets are fitted whole"
                    .into(),
        });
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
            frames: ds.numbers.frames,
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
            let first = match window {
                "TO-TO" => ds.numbers.first_toe_off,
                _ => ds.numbers.first_heel_strike,
            };
            for (k, pair) in events.windows(2).enumerate() {
                let s = StrideSpec { window, stride: first + k, start: pair[0], end: pair[1] };
                if !ds.numbers.wanted(&s) {
                    continue;
                }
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
    if fits.len() > MAX_FIT_FIGURES {
        diagnostics.push(Diagnostic::new(
            crate::Severity::Note,
            "fit_figures_limited",
            format!(
                "{} fits: the SVG figures under fits/ are drawn for the first {MAX_FIT_FIGURES}; fit_curves.csv and fit_convergence.csv hold every fit (--strides fits chosen strides only)",
                fits.len()
            ),
        ));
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
    /// `summary.json`, every fit's time series in `fit_curves.csv` and its
    /// PSO convergence in `fit_convergence.csv` (one row per sample or
    /// generation, led by the fit's id, dataset, window and stride), the
    /// SVG figures of the first [`MAX_FIT_FIGURES`] fits under `fits/`
    /// (emptied first, so that no stale figure of an earlier run is left
    /// beside this run's), and `index.html` in both folders.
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
        let labels = ["fit", "dataset", "window", "stride"];
        let mut files: Option<(CsvRows, CsvRows)> = None;
        for (k, c) in self.curves.iter().enumerate() {
            let (curves, convergence) = (c.table()?, c.convergence_table()?);
            let (curves_csv, convergence_csv) = match &mut files {
                Some(f) => f,
                None => files.insert((
                    CsvRows::create_like(&dir.join("fit_curves.csv"), &labels, &curves)?,
                    CsvRows::create_like(&dir.join("fit_convergence.csv"), &labels, &convergence)?,
                )),
            };
            let stride = c.stride.to_string();
            let lead = [c.id.as_str(), c.dataset.as_str(), c.window, stride.as_str()];
            curves_csv.append(&lead, &curves)?;
            convergence_csv.append(&lead, &convergence)?;
            if k < MAX_FIT_FIGURES {
                c.write_figures(&fits_dir)?;
            }
        }
        if let Some((a, b)) = files {
            a.finish()?;
            b.finish()?;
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
