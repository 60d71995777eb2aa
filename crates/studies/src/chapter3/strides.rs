//! Chapter III on several heel-strike strides of one trial (`reproduce
//! chapter3 --strides LIST`): each stride read with the record around it
//! ([`crate::trial::load_strides`]), its knee stride by inverse dynamics
//! ([`crate::knee_stride::knee_stride_from_trial`]), and the study of
//! [`super::run`] on it. The per-stride outputs go into one CSV per kind,
//! written stride by stride while the run goes on, so that memory holds one
//! stride's simulations whatever the number of strides:
//!
//! | file | one row per |
//! |---|---|
//! | `knee_strides.csv` | stride and sample: the input (time from the stride's start, knee angle, knee moment) |
//! | `simulation_totals.csv` | stride and simulation: charge gain, energies, losses, peak force, tracking error |
//! | `simulations.csv` | stride, simulation and RK4 step: the time series of `<name>.csv` of a one-stride run |
//! | `bbo_histories.csv` | stride, BBO run and generation: the history of `<name>_history.csv` |
//!
//! A simulation is named as its file of a one-stride run (`basic_table_iv`,
//! `bbo_generalized_trial3_polished`, ...); a thesis design infeasible on
//! a stride has no rows (and a `design_infeasible` note in that stride's
//! summary). `summary.json` holds each stride's Chapter III summary.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use super::files::{history_table, simulation_table};
use super::{Config, Report, StrideSource, run_on_stride};
use crate::knee_stride::knee_stride_from_trial;
use crate::report::{CsvRows, CsvTable, LinePlot};
use crate::trial::{TrialSpec, load_strides};
use crate::{Diagnostic, StudyError};

/// A Chapter III run on several strides of a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct StridesConfig {
    /// The trial.
    pub trial: TrialSpec,
    /// Its heel-strike strides to run on (from 1).
    pub strides: Vec<usize>,
    /// Shrink each stride's BBO to 40 x 20 and its polishes to 100
    /// evaluations ([`Config::quick`]).
    pub quick: bool,
    /// Seed of the first BBO trial of each model, on every stride.
    pub seed: u64,
}

/// One stride of a [`StridesSummary`].
#[derive(Debug, Clone, Serialize)]
pub struct StrideOut {
    /// Its number among the record's heel-strike strides (from 1).
    pub stride: usize,
    /// Time of its first and closing heel strike (s).
    pub start_s: f64,
    /// Time of its closing heel strike (s).
    pub end_s: f64,
    /// Charge gain of each simulation (C), by name (those of
    /// `simulation_totals.csv`).
    #[serde(rename = "charge_gain_C")]
    pub charge_gain_c: BTreeMap<String, f64>,
    /// The stride's Chapter III summary (as `summary.json` of a one-stride
    /// run).
    pub summary: super::Summary,
}

/// `summary.json` of a run on several strides.
#[derive(Debug, Clone, Serialize)]
pub struct StridesSummary {
    /// The trial file.
    pub input: String,
    /// Frames of the whole record.
    pub record_frames: usize,
    /// Heel-strike strides of the whole record.
    pub record_heel_strike_strides: usize,
    /// Each stride run, in the record's order.
    pub strides: Vec<StrideOut>,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
    /// What reading the trial found (each stride's own findings are in its
    /// summary).
    pub diagnostics: Vec<Diagnostic>,
}

/// A run on several strides: its summary (the CSVs are written during
/// [`run_strides`]).
#[derive(Debug, Clone)]
pub struct StridesReport {
    /// `summary.json`.
    pub summary: StridesSummary,
}

/// The CSV files of [`run_strides`], open while it runs.
struct StrideFiles {
    knee: CsvRows,
    totals: CsvRows,
    simulations: CsvRows,
    histories: CsvRows,
}

/// Columns of `simulation_totals.csv` after the labels.
const TOTALS: [&str; 9] = [
    "charge_gain_C",
    "capacitor_energy_gain_J",
    "human_energy_J",
    "armature_loss_J",
    "friction_loss_J",
    "peak_axial_force_N",
    "tracking_rms_rad",
    "min_screw_efficiency",
    "max_abs_converter_ratio",
];

impl StrideFiles {
    fn create(dir: &Path, first: &Report) -> Result<Self, StudyError> {
        let none = |what: &str| StudyError::Trial {
            path: PathBuf::from(&first.stride.source),
            reason: format!("the run reports no {what}"),
        };
        let (_, sim) = first.simulations().into_iter().next().ok_or_else(|| none("simulation"))?;
        let (_, run) = first.histories().into_iter().next().ok_or_else(|| none("BBO history"))?;
        let labels = ["stride", "simulation"];
        Ok(Self {
            knee: CsvRows::create(
                &dir.join("knee_strides.csv"),
                &["stride"],
                &["time_s", "knee_angle_rad", "knee_moment_nm"],
            )?,
            totals: CsvRows::create(&dir.join("simulation_totals.csv"), &labels, &TOTALS)?,
            simulations: CsvRows::create_like(
                &dir.join("simulations.csv"),
                &labels,
                &simulation_table(sim)?,
            )?,
            histories: CsvRows::create_like(
                &dir.join("bbo_histories.csv"),
                &["stride", "run"],
                &history_table(run)?,
            )?,
        })
    }

    /// Appends one stride's rows to every file.
    fn append(&mut self, number: usize, report: &Report) -> Result<(), StudyError> {
        let k = number.to_string();
        let s = &report.stride;
        self.knee.append(
            &[&k],
            &CsvTable::new()
                .column("time_s", &s.time_s)?
                .column("knee_angle_rad", &s.knee_angle_rad)?
                .column("knee_moment_nm", &s.knee_moment_nm)?,
        )?;
        for (name, sim) in report.simulations() {
            let t = &sim.summary;
            let values = [
                t.charge_gain_c,
                t.capacitor_energy_gain_j,
                t.human_energy_j,
                t.armature_loss_j,
                t.friction_loss_j,
                t.peak_axial_force_n,
                t.tracking_rms_rad,
                t.min_screw_efficiency,
                t.max_abs_converter_ratio,
            ];
            let mut row = CsvTable::new();
            for (h, v) in TOTALS.iter().zip(values) {
                row = row.column(h, &[v])?;
            }
            self.totals.append(&[&k, &name], &row)?;
            self.simulations.append(&[&k, &name], &simulation_table(sim)?)?;
        }
        for (name, run) in report.histories() {
            self.histories.append(&[&k, &name], &history_table(run)?)?;
        }
        Ok(())
    }

    fn finish(self) -> Result<(), StudyError> {
        self.knee.finish()?;
        self.totals.finish()?;
        self.simulations.finish()?;
        self.histories.finish()?;
        Ok(())
    }
}

/// Runs Chapter III on each stride of `config` (module docs), appending
/// each stride's outputs to the CSVs in `dir` as soon as it is done;
/// progress on stderr. [`StridesReport::write`] then writes the summary.
///
/// # Errors
/// Those of [`crate::trial::load_strides`] (a `--strides` error for a
/// stride the record does not have or leaves out),
/// [`crate::knee_stride::knee_stride_from_trial`] and [`super::run`], and
/// [`crate::report::ReportError`] naming a file.
pub fn run_strides(config: &StridesConfig, dir: &Path) -> Result<StridesReport, StudyError> {
    let wall = Instant::now();
    let selected = load_strides(&config.trial, &config.strides)?;
    let mut diagnostics: Vec<Diagnostic> = Vec::new();
    for part in &selected.windows {
        for d in &part.diagnostics {
            if !diagnostics.contains(d) {
                diagnostics.push(d.clone());
            }
        }
    }
    crate::diagnostic::print_all("chapter3", &diagnostics);
    let study = Config {
        stride: StrideSource::Trial { trial: config.trial.clone(), stride: None },
        quick: config.quick,
        seed: config.seed,
    };
    let mut files: Option<StrideFiles> = None;
    let mut out = Vec::with_capacity(selected.strides.len());
    for (i, s) in selected.strides.iter().enumerate() {
        eprintln!(
            "chapter3: stride {} ({} of {}), {:.3}-{:.3} s",
            s.number,
            i + 1,
            selected.strides.len(),
            s.record_stride.start.time_s,
            s.record_stride.end.time_s
        );
        let part = &selected.windows[s.window];
        let (knee, found) = knee_stride_from_trial(part, Some(s.number))?;
        // The trial's findings are reported once, for the whole run.
        let found = found.into_iter().filter(|d| !diagnostics.contains(d)).collect();
        let report = run_on_stride(knee, found, &study, Instant::now())?;
        let files = match &mut files {
            Some(f) => f,
            None => files.insert(StrideFiles::create(dir, &report)?),
        };
        files.append(s.number, &report)?;
        out.push(StrideOut {
            stride: s.number,
            start_s: s.record_stride.start.time_s,
            end_s: s.record_stride.end.time_s,
            charge_gain_c: report
                .simulations()
                .into_iter()
                .map(|(name, sim)| (name, sim.summary.charge_gain_c))
                .collect(),
            summary: report.summary,
        });
    }
    if let Some(f) = files {
        f.finish()?;
    }
    let record_heel_strike_strides =
        gait_data::events::strides(&selected.events, gait_data::events::StrideBoundary::HeelStrike)
            .len();
    let path = config.trial.resolved_path();
    let summary = StridesSummary {
        input: path.canonicalize().unwrap_or(path).display().to_string(),
        record_frames: selected.record_frames,
        record_heel_strike_strides,
        strides: out,
        wall_time_s: wall.elapsed().as_secs_f64(),
        diagnostics,
    };
    Ok(StridesReport { summary })
}

/// The simulations `table.txt` and the figure show per stride: name, the
/// table's column title, the figure's legend.
const SHOWN: [(&str, &str, &str); 5] = [
    ("basic_table_iv", "basic IV", "basic, Table IV"),
    ("complex_table_iv", "complex IV", "complex, Table IV"),
    ("generalized_table_v_trial1", "gen. V-1", "generalized, Table V trial 1"),
    ("bbo_basic_best", "BBO basic", "BBO basic optimum, polished"),
    ("complex_at_bbo_basic", "cx@BBO", "complex at the BBO basic optimum (before its polish)"),
];

impl StridesReport {
    /// The charge gain of the thesis designs and the basic BBO optimum per
    /// stride, one line each.
    pub fn table(&self, dir: &Path) -> String {
        use std::fmt::Write as _;
        let mut o = format!(
            "Chapter III on {} heel-strike strides of {}: charge gain per stride (C; `-` infeasible)\n  basic IV, complex IV: Table IV; gen. V-1: generalized, Table V trial 1; BBO basic: the basic model's polished BBO optimum; cx@BBO: the complex model at that optimum before its polish\n",
            self.summary.strides.len(),
            self.summary.input
        );
        let _ = write!(o, "{:>7} {:>8} {:>8}", "stride", "start s", "dur s");
        for (_, title, _) in SHOWN {
            let _ = write!(o, " | {title:>10}");
        }
        o.push('\n');
        for s in &self.summary.strides {
            let _ = write!(o, "{:>7} {:>8.3} {:>8.3}", s.stride, s.start_s, s.end_s - s.start_s);
            for (name, _, _) in SHOWN {
                match s.charge_gain_c.get(name) {
                    Some(q) => {
                        let _ = write!(o, " | {q:>10.4}");
                    }
                    None => {
                        let _ = write!(o, " | {:>10}", "-");
                    }
                }
            }
            o.push('\n');
        }
        let _ = writeln!(
            o,
            "per-stride outputs: knee_strides.csv, simulation_totals.csv, simulations.csv, bbo_histories.csv; wrote {} ({:.1} s)",
            dir.display(),
            self.summary.wall_time_s
        );
        o
    }

    /// Writes `summary.json`, `table.txt`, the charge gain per stride
    /// (`charge_gain_per_stride.svg`) and `index.html` into `dir` (where
    /// [`run_strides`] wrote the CSVs).
    ///
    /// # Errors
    /// [`crate::report::ReportError`] naming the file.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        let mut plot = LinePlot::new(
            "Charge gain per stride",
            "heel-strike stride (record's number)",
            "charge gain (C)",
        );
        for (name, _, label) in SHOWN {
            let (x, y): (Vec<f64>, Vec<f64>) = self
                .summary
                .strides
                .iter()
                .filter_map(|s| s.charge_gain_c.get(name).map(|q| (s.stride as f64, *q)))
                .unzip();
            if !x.is_empty() {
                plot = plot.series(label, &x, &y);
            }
        }
        plot.write(&dir.join("charge_gain_per_stride.svg"))?;
        crate::report::write_summary_json(&dir.join("summary.json"), &self.summary)?;
        crate::report::write_atomic(
            &dir.join("table.txt"),
            self.table(&crate::report::final_dir(dir)).as_bytes(),
        )?;
        crate::report::write_index_html(dir, "Chapter III on several strides")?;
        Ok(())
    }
}
