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
    DatasetOut, EventOut, FitOut, FitsFile, ParamsOut, PolishedOut, PsoOut, SpuriousOut, Summary,
    VariantOut,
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
    /// Heel-strike strides per block when [`run_into`] reads a long
    /// record whole ([`WHOLE_RECORD_BLOCK_STRIDES`] by default): memory
    /// grows with it, the results do not depend on it but through the
    /// parts' IK (their subject dimensions and segment lengths).
    pub whole_record_block_strides: usize,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            trial: None,
            seeds: DEFAULT_SEEDS,
            printed_threshold_range: false,
            strides: None,
            whole_record_block_strides: WHOLE_RECORD_BLOCK_STRIDES,
        }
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

/// Heel-strike strides fitted per block when [`run_into`] runs on the
/// whole record of a long trial: a CSU or `.trc` record with more
/// heel-strike strides than this is read and fitted block by block
/// ([`crate::trial::load_stride_block`]), each block's fits written before
/// the next block is read, so that memory stays that of one block (about
/// 12,000 frames at 100 Hz) whatever the record's length.
pub const WHOLE_RECORD_BLOCK_STRIDES: usize = 100;

/// Runs Chapter IV, holding every fit's time series for [`Report::write`].
///
/// # Errors
/// [`StudyError`] from reading the data or fitting; [`StudyError::Trial`]
/// when no stride is left to fit.
pub fn run(config: &Config) -> Result<Report, StudyError> {
    let mut curves = Vec::new();
    let at_once = Blocks { record: None, strides: vec![None] };
    let summary = fit_all(config, at_once, &mut |fit, c, fits| {
        fits.push(fit);
        curves.push(c);
        Ok(())
    })?;
    Ok(Report { summary, curves })
}

/// Runs Chapter IV and writes every output under `dir` as it goes (the
/// files of [`Report::write`]): each fit's time series is appended to the
/// CSVs when it is fitted, and the whole record of a long trial is read and
/// fitted in blocks of [`Config::whole_record_block_strides`] heel-strike
/// strides, so memory is bounded whatever the trial's length. On a record
/// of up to that many strides, or with [`Config::strides`], the
/// files are those of [`run`] then [`Report::write`]. In blocks, each
/// block's part of the record (the block's strides with
/// [`crate::trial::STRIDE_WINDOW_MARGIN_S`] on each side) goes through the
/// IK pipeline on its own, as with [`Config::strides`]; a stride left out
/// for a marker gap is a diagnostic, and a toe-off to toe-off window is
/// fitted when it starts inside one of the record's heel-strike strides.
///
/// # Errors
/// As [`run`]; [`StudyError::Report`] when a file cannot be written.
pub fn run_into(config: &Config, dir: &Path) -> Result<Summary, StudyError> {
    let mut files = CurveFiles::create(dir)?;
    let blocks = blocks(config)?;
    let mut stream = if blocks.strides.len() > 1 { Some(FitLines::create(dir)?) } else { None };
    let mut summary = fit_all(config, blocks, &mut |fit, c, fits| {
        files.add(&c)?;
        match &mut stream {
            Some(lines) => lines.add(&fit),
            None => {
                fits.push(fit);
                Ok(())
            }
        }
    })?;
    files.finish()?;
    match stream {
        Some(lines) => {
            summary.fits_file = Some(lines.finish()?);
            crate::report::write_summary_json(&dir.join("summary.json"), &summary)?;
            write_index_html(dir, "Chapter IV: contact model fits (Table IX)")?;
        }
        None => write_tables(dir, &summary)?,
    }
    Ok(summary)
}

/// Where [`fit_all`] sends each fit: its summary (to keep in the summary's
/// list, the third argument, or to write elsewhere) and its time series.
type FitSink<'a> = dyn FnMut(FitOut, FitCurves, &mut Vec<FitOut>) -> Result<(), StudyError> + 'a;

/// The fits of a run in blocks, written as they come: `fits.jsonl` (one
/// [`FitOut`] per line), `table_ix.csv` and `table_ix.md`, each renamed
/// into place when complete.
struct FitLines {
    files: [crate::report::StreamedFile; 3],
    costs: Vec<(f64, f64)>,
    flagged: usize,
}

/// The file of [`FitsFile`].
const FITS_JSONL: &str = "fits.jsonl";

impl FitLines {
    fn create(dir: &Path) -> Result<Self, StudyError> {
        let open = |name: &str| crate::report::StreamedFile::create(&dir.join(name));
        let mut lines = Self {
            files: [open(FITS_JSONL)?, open("table_ix.csv")?, open("table_ix.md")?],
            costs: Vec::new(),
            flagged: 0,
        };
        let (md, csv) = table_ix(&[]);
        lines.files[1].write_str(&csv)?;
        lines.files[2].write_str(&md)?;
        Ok(lines)
    }

    fn add(&mut self, fit: &FitOut) -> Result<(), StudyError> {
        let line = serde_json::to_string(fit).map_err(|e| StudyError::Trial {
            path: self.files[0].path().to_owned(),
            reason: format!("a fit does not serialize: {e}"),
        })?;
        self.files[0].write_str(&format!("{line}\n"))?;
        let (md, csv) = table_ix(std::slice::from_ref(fit));
        let rows = |text: &str, header_lines: usize| -> String {
            text.lines().skip(header_lines).flat_map(|l| [l, "\n"]).collect()
        };
        self.files[1].write_str(&rows(&csv, 1))?;
        self.files[2].write_str(&rows(&md, 2))?;
        self.costs.push((fit.cost_n, fit.polished.cost_n));
        self.flagged += usize::from(fit.flagged_above_15_percent_bw);
        Ok(())
    }

    fn finish(self) -> Result<FitsFile, StudyError> {
        for file in self.files {
            file.finish()?;
        }
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            let n = v.len();
            if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
        };
        Ok(FitsFile {
            file: FITS_JSONL,
            fits: self.costs.len(),
            median_cost_n: median(self.costs.iter().map(|c| c.0).collect()),
            median_polished_cost_n: median(self.costs.iter().map(|c| c.1).collect()),
            flagged: self.flagged,
        })
    }
}

/// The blocks of [`run_into`] ([`Blocks`]).
fn blocks(config: &Config) -> Result<Blocks, StudyError> {
    if config.whole_record_block_strides == 0 {
        return Err(StudyError::Option {
            option: "whole_record_block_strides",
            reason: "must be at least 1".into(),
        });
    }
    let at_once = Blocks { record: None, strides: vec![None] };
    let (Some(spec), None) = (&config.trial, &config.strides) else { return Ok(at_once) };
    let Some(record) = crate::trial::scan_record(spec)? else { return Ok(at_once) };
    let n =
        gait_data::events::strides(&record.events, gait_data::events::StrideBoundary::HeelStrike)
            .len();
    if n <= config.whole_record_block_strides {
        return Ok(at_once);
    }
    let all: Vec<usize> = (1..=n).collect();
    let strides = all.chunks(config.whole_record_block_strides).map(|c| Some(c.to_vec())).collect();
    Ok(Blocks { record: Some(record), strides })
}

/// The blocks of heel-strike strides a run reads one after the other, and
/// the record scanned once for all of them.
struct Blocks {
    record: Option<crate::trial::ScannedRecord>,
    /// `[None]`: one reading of what [`Config`] asks for.
    strides: Vec<Option<Vec<usize>>>,
}

/// The fits of [`run`] / [`run_into`]: every dataset's strides fitted in
/// order, block after block ([`blocks`]; `[None]` reads what `config`
/// asks for at once), each fit handed to `sink`.
fn fit_all(config: &Config, blocks: Blocks, sink: &mut FitSink<'_>) -> Result<Summary, StudyError> {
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
    let mut diagnostics: Vec<Diagnostic> = Vec::new();
    let mut all_skipped = Vec::new();
    let mut fits = Vec::new();
    let mut fitted = 0;
    let mut dataset_out = Vec::new();
    let mut source = None;
    let count = blocks.strides.len();
    for (b, block) in blocks.strides.iter().enumerate() {
        if let Some(numbers) = block {
            eprintln!(
                "chapter4: block {}/{}: heel-strike strides {}-{}",
                b + 1,
                count,
                numbers[0],
                numbers[numbers.len() - 1]
            );
        }
        let in_record = blocks.record.as_ref().zip(block.as_deref());
        let (datasets, skipped, left_out) = load_datasets(config, in_record)?;
        for s in &skipped {
            eprintln!("chapter4: skipped {s}");
        }
        all_skipped.extend(skipped);
        diagnostics
            .extend(datasets.first().map(|d| d.trial_diagnostics.clone()).unwrap_or_default());
        diagnostics.extend(left_out);
        source = source.or_else(|| datasets.first().map(|d| d.source.clone()));
        fit_datasets(
            &datasets,
            config,
            sink,
            &mut fits,
            &mut fitted,
            &mut dataset_out,
            &mut diagnostics,
        )?;
    }
    if fitted > MAX_FIT_FIGURES {
        diagnostics.push(Diagnostic::new(
            crate::Severity::Note,
            "fit_figures_limited",
            format!(
                "{} fits: the SVG figures under fits/ are drawn for the first {MAX_FIT_FIGURES}; fit_curves.csv and fit_convergence.csv hold every fit (--strides fits chosen strides only)",
                fitted
            ),
        ));
    }
    if fitted == 0 {
        return Err(StudyError::Trial {
            path: source.map(Into::into).unwrap_or_default(),
            reason: "no complete stride (two toe-offs or two heel strikes without a missing sample) in any dataset".into(),
        });
    }
    Ok(Summary {
        fits,
        fits_file: None,
        datasets: dataset_out,
        skipped: all_skipped,
        pso: pso_settings_out(),
        seeds_per_fit: config.seeds,
        event_level_n: EVENT_LEVEL_N,
        flag_fraction_of_body_weight: FLAG_FRACTION_OF_BODY_WEIGHT,
        wall_time_s: started.elapsed().as_secs_f64(),
        diagnostics,
    })
}

/// Fits every wanted stride of `datasets` (TO-TO then HS-HS windows, in the
/// record's order), each fit's summary pushed to `fits` and its time series
/// handed to `sink`.
fn fit_datasets(
    datasets: &[datasets::Dataset],
    config: &Config,
    sink: &mut FitSink<'_>,
    fits: &mut Vec<FitOut>,
    fitted: &mut usize,
    dataset_out: &mut Vec<DatasetOut>,
    diagnostics: &mut Vec<Diagnostic>,
) -> Result<(), StudyError> {
    let filter = DerivativeFilter::thesis();
    for ds in datasets {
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
                *fitted += 1;
                sink(fit, c, fits)?;
            }
        }
    }
    Ok(())
}

/// The per-fit files of a run: `fit_curves.csv` and `fit_convergence.csv`
/// (one row per sample or generation, led by the fit's id, dataset, window
/// and stride), and the SVG figures of the first [`MAX_FIT_FIGURES`] fits
/// under `fits/` (emptied first, so that no stale figure of an earlier run
/// is left beside this run's).
struct CurveFiles {
    dir: std::path::PathBuf,
    fits_dir: std::path::PathBuf,
    files: Option<(CsvRows, CsvRows)>,
    written: usize,
}

impl CurveFiles {
    fn create(dir: &Path) -> Result<Self, StudyError> {
        let fits_dir = dir.join("fits");
        let io = |source| crate::report::ReportError::Io { path: fits_dir.clone(), source };
        if fits_dir.is_dir() {
            std::fs::remove_dir_all(&fits_dir).map_err(io)?;
        }
        std::fs::create_dir_all(&fits_dir).map_err(io)?;
        Ok(Self { dir: dir.to_owned(), fits_dir, files: None, written: 0 })
    }

    fn add(&mut self, c: &FitCurves) -> Result<(), StudyError> {
        let labels = ["fit", "dataset", "window", "stride"];
        let (curves, convergence) = (c.table()?, c.convergence_table()?);
        let (curves_csv, convergence_csv) = match &mut self.files {
            Some(f) => f,
            None => self.files.insert((
                CsvRows::create_like(&self.dir.join("fit_curves.csv"), &labels, &curves)?,
                CsvRows::create_like(&self.dir.join("fit_convergence.csv"), &labels, &convergence)?,
            )),
        };
        let stride = c.stride.to_string();
        let lead = [c.id.as_str(), c.dataset.as_str(), c.window, stride.as_str()];
        curves_csv.append(&lead, &curves)?;
        convergence_csv.append(&lead, &convergence)?;
        if self.written < MAX_FIT_FIGURES {
            c.write_figures(&self.fits_dir)?;
        }
        self.written += 1;
        Ok(())
    }

    fn finish(self) -> Result<(), StudyError> {
        if let Some((a, b)) = self.files {
            a.finish()?;
            b.finish()?;
        }
        write_index_html(&self.fits_dir, "Chapter IV: contact model fits, per stride")?;
        Ok(())
    }
}

/// `table_ix.csv` / `.md`, `summary.json` and the top `index.html`.
fn write_tables(dir: &Path, summary: &Summary) -> Result<(), StudyError> {
    let (table, csv) = table_ix(&summary.fits);
    write_atomic(&dir.join("table_ix.csv"), csv.as_bytes())?;
    write_atomic(&dir.join("table_ix.md"), table.as_bytes())?;
    crate::report::write_summary_json(&dir.join("summary.json"), summary)?;
    write_index_html(dir, "Chapter IV: contact model fits (Table IX)")?;
    Ok(())
}

impl Summary {
    /// Table IX-shaped markdown and CSV: one row per fit and method (the
    /// thesis' PSO, and PSO + Nelder-Mead polish), with the initial model's
    /// cost beside.
    pub fn table_ix(&self) -> (String, String) {
        table_ix(&self.fits)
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
        self.fits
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
}

impl Report {
    /// [`Summary::table_ix`].
    pub fn table_ix(&self) -> (String, String) {
        self.summary.table_ix()
    }

    /// [`Summary::event_lines`].
    pub fn event_lines(&self) -> Vec<String> {
        self.summary.event_lines()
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
        let mut files = CurveFiles::create(dir)?;
        for c in &self.curves {
            files.add(c)?;
        }
        files.finish()?;
        write_tables(dir, &self.summary)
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
