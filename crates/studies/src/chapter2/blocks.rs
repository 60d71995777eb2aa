//! Chapter II on the whole record of a long trial, block by block
//! ([`run_into`]): each block of heel-strike strides is read with the
//! record around it, processed and written before the next is read, so
//! memory stays that of one block whatever the record's length.

use std::path::Path;

use gait_data::subject::DimensionSpread;

use super::summary::BlockOut;
use gait_data::events::{Stride, StrideBoundary, strides};
use gait_data::subject::MARKER_NAMES;

use super::{Config, Report, SolverRun, Summary, run, run_selection, selected_strides_reaching};
use crate::report::{CsvRows, CsvTable, final_dir, write_json};
use crate::trial::{ScannedRecord, scan_record};
use crate::{Diagnostic, Severity, StudyError};

/// Heel-strike strides per block when [`run_into`] runs on the whole record
/// of a CSU or `.trc` trial with more strides than this (about 12,000
/// frames at 100 Hz).
pub const WHOLE_RECORD_BLOCK_STRIDES: usize = 100;

/// What [`run_into`] wrote: the summary, and what its text table shows.
#[derive(Debug, Clone)]
pub struct Written {
    /// `summary.json`.
    pub summary: Summary,
    /// The IK solvers' runs (the first block's, in blocks).
    pub solvers: [SolverRun; 3],
    /// Spread of each subject dimension (the first block's, in blocks).
    pub spread: [DimensionSpread; 6],
}

impl Written {
    /// The text table of [`Report::table`], naming `dir` as where the
    /// outputs are.
    pub fn table(&self, dir: &Path) -> String {
        super::files::table_text(&self.summary, &self.solvers, &self.spread, dir)
    }
}

/// Runs Chapter II and writes its files under `dir` (those of
/// [`Report::write`]). A whole-record run on a CSU or `.trc` record with
/// more than `block_strides` heel-strike strides (a long treadmill trial)
/// runs block by block: each block of `block_strides` strides is read with
/// the record around it ([`ScannedRecord::load_stride_block`]) and processed as a
/// `--strides` run of those strides ([`Config::strides`]), its rows
/// appended to the CSV files. What differs from one run at once: each
/// block has its own subject dimensions and IK (listed per block in
/// `summary.json`'s `blocks`; `dimensions` and the text table's spread
/// are the first block's), the figures and `subject.json` / `ik.json`
/// detail show the first block, the gap counts add the parts read (a gap
/// in the overlap of two parts counts twice), and a toe-off stride that
/// spans two blocks is not counted. Any other run is [`run`] then
/// [`Report::write`].
///
/// # Errors
/// As [`run`]; [`StudyError::Option`] for `block_strides` 0;
/// [`StudyError::Report`] when a file cannot be written.
pub fn run_into(config: &Config, dir: &Path, block_strides: usize) -> Result<Written, StudyError> {
    if block_strides == 0 {
        return Err(StudyError::Option {
            option: "block_strides",
            reason: "must be at least 1".into(),
        });
    }
    let scanned = match &config.strides {
        None => scan_record(&config.trial)?,
        Some(_) => None,
    };
    let count_of = |r: &ScannedRecord| strides(&r.events, StrideBoundary::HeelStrike).len();
    let Some((scanned, n)) =
        scanned.map(|r| (count_of(&r), r)).filter(|&(n, _)| n > block_strides).map(|(n, r)| (r, n))
    else {
        let report = run(config)?;
        report.write(dir)?;
        let Report { summary, solvers, spread, .. } = report;
        return Ok(Written { summary, solvers, spread });
    };
    eprintln!(
        "chapter2: reading {} in blocks of {block_strides} of its {n} heel-strike strides",
        config.trial.resolved_path().display()
    );
    let all: Vec<usize> = (1..=n).collect();
    let mut out = BlockFiles::default();
    let mut combined: Option<(Summary, [SolverRun; 3], [DimensionSpread; 6])> = None;
    let mut totals = Totals::default();
    let mut left_out_total = Vec::new();
    let count = all.len().div_ceil(block_strides);
    for (b, numbers) in all.chunks(block_strides).enumerate() {
        let (first, last) = (numbers[0], numbers[numbers.len() - 1]);
        eprintln!("chapter2: block {}/{count}: heel-strike strides {first}-{last}", b + 1);
        // The block with one neighbour stride on each side, so that the
        // filters' and splines' edges fall on strides another block reports.
        let read: Vec<usize> = (first.saturating_sub(1).max(1)..=(last + 1).min(n)).collect();
        let (selected, left_out) = scanned.load_stride_block(&config.trial, &read)?;
        let own =
            |d: &Diagnostic| numbers.iter().any(|k| d.message.contains(&format!("stride {k} (")));
        left_out_total.extend(left_out.iter().filter(|d| own(d)).cloned());
        let selection_events = selected.events.clone();
        let record_strides = strides(&selection_events, StrideBoundary::HeelStrike);
        let from_s =
            if b == 0 { f64::NEG_INFINITY } else { record_strides[first - 1].start.time_s };
        let to_s = if last == n { f64::INFINITY } else { record_strides[last].start.time_s };
        let keep: Vec<Stride> = numbers.iter().map(|&k| record_strides[k - 1]).collect();
        if !selected.strides.iter().any(|s| keep.contains(&s.record_stride)) {
            continue;
        }
        let mut selection = selected_strides_reaching(selected, [b == 0, last == n])?;
        selection.used.retain(|s| keep.contains(s));
        selection.diagnostics.retain(|d| d.code != "stride_excluded_gap" || own(d));
        let inside = |t: f64| from_s <= t && t < to_s;
        // Toe-off strides free of unfilled gaps, each counted by the block
        // its start falls in.
        let toe_off_strides = strides(&selection_events, StrideBoundary::ToeOff)
            .into_iter()
            .filter(|s| {
                inside(s.start.time_s)
                    && selection
                        .ranges
                        .iter()
                        .any(|r| r.start <= s.samples().start && s.samples().end <= r.end)
            })
            .count();
        let block_config = Config { strides: Some(numbers.to_vec()), ..config.clone() };
        let mut report = run_selection(&block_config, selection, combined.is_none())?;
        report.summary.strides_toe_off_to_toe_off = toe_off_strides;
        let f = &report.files;
        let reference = f.reference.rows_where("time_s", inside);
        let residuals = f.residuals.rows_where("time_s", inside);
        let kinetics = f.kinetics.as_ref().map(|(csv, _)| csv.rows_where("time_s", inside));
        out.append(dir, &reference, &residuals, kinetics.as_ref())?;
        totals.add(&reference, &residuals, kinetics.as_ref());
        let s = &report.summary;
        let block = BlockOut {
            strides: [first, last],
            strides_processed: s.strides,
            frames: [s.segments.first().map_or(0, |r| r[0]), s.segments.last().map_or(0, |r| r[1])],
            dimensions: s.dimensions,
            ik_rms_residual_m: s.ik_rms_residual_m,
        };
        out.subjects.push(serde_json::json!({ "strides": [first, last], "subject": f.subject }));
        out.iks.push(serde_json::json!({ "strides": [first, last], "ik": f.ik }));
        match &mut combined {
            None => {
                f.figure7.write(&dir.join("figure7_reference_trajectories.svg"))?;
                if let Some((_, figure)) = &f.kinetics {
                    figure.write(&dir.join("figure_kinetics.svg"))?;
                }
                if let Some((csv, figure)) = &f.cc {
                    csv.write(&dir.join("cc_knee_reference.csv"))?;
                    figure.write(&dir.join("figure3_cc_spline.svg"))?;
                }
                let mut summary = report.summary.clone();
                summary.blocks.push(block);
                combined = Some((summary, report.solvers, report.spread));
            }
            Some((summary, _, _)) => {
                merge(summary, &report.summary);
                summary.blocks.push(block);
            }
        }
        out.events = Some(f.events.clone());
    }
    let Some((mut summary, solvers, spread)) = combined else {
        return Err(StudyError::NoCompleteStride {
            path: config.trial.resolved_path(),
            strides: n,
            reasons: left_out_total.iter().map(|d| d.message.clone()).collect(),
        });
    };
    totals.into_summary(&mut summary);
    summary.strides_excluded = left_out_total.len();
    summary.diagnostics.extend(left_out_total);
    summary.diagnostics.push(Diagnostic::new(
        Severity::Note,
        "whole_record_in_blocks",
        format!(
            "the record's {n} heel-strike strides were processed in {} blocks of up to {block_strides}, each with its own subject dimensions and IK (summary.json `blocks`); the figures, `dimensions` and the spread show the first block",
            summary.blocks.len()
        ),
    ));
    if let Some(mut events) = out.events.take() {
        events["strides_heel_strike_used"] = serde_json::json!(summary.strides_used);
        write_json(&dir.join("events.json"), &events)?;
    }
    write_json(&dir.join("subject.json"), &serde_json::json!({ "blocks": out.subjects }))?;
    write_json(&dir.join("ik.json"), &serde_json::json!({ "blocks": out.iks }))?;
    out.finish()?;
    let written = Written { summary, solvers, spread };
    crate::report::write_summary_json(&dir.join("summary.json"), &written.summary)?;
    let table = written.table(&final_dir(dir));
    crate::report::write_atomic(&dir.join("table.txt"), table.as_bytes())?;
    crate::report::write_index_html(dir, "Chapter II: reference trajectories and kinetics")?;
    Ok(written)
}

/// What the summary of a run in blocks computes from the rows written
/// (each block's rows inside its own strides' span, so none is counted
/// twice).
#[derive(Debug, Default)]
struct Totals {
    frames: usize,
    ik_frames: usize,
    residual_squares: [f64; 5],
    knee_flexion_deg: [f64; 2],
    knee_moment_min_n_m_per_kg: Option<f64>,
    /// Sum of (leg2d knee angle + q3)^2 (rad^2) and its rows, when every
    /// block has kinetics on the reference's rows.
    knee_difference: Option<(f64, usize)>,
    blocks: usize,
}

impl Totals {
    fn add(&mut self, reference: &CsvTable, residuals: &CsvTable, kinetics: Option<&CsvTable>) {
        if self.blocks == 0 {
            self.knee_flexion_deg = [f64::INFINITY, f64::NEG_INFINITY];
            self.knee_difference = Some((0.0, 0));
            self.knee_moment_min_n_m_per_kg = Some(f64::INFINITY);
        }
        self.blocks += 1;
        self.frames += reference.rows();
        self.ik_frames += residuals.rows();
        for (i, m) in MARKER_NAMES.iter().enumerate() {
            let r = residuals.values(&format!("{m}_residual_m")).unwrap_or(&[]);
            self.residual_squares[i] += r.iter().map(|v| v * v).sum::<f64>();
        }
        let q3 = reference.values("q3_knee_angle_rad").unwrap_or(&[]);
        for v in q3 {
            let deg = -v.to_degrees();
            self.knee_flexion_deg[0] = self.knee_flexion_deg[0].min(deg);
            self.knee_flexion_deg[1] = self.knee_flexion_deg[1].max(deg);
        }
        let moment = kinetics.and_then(|k| k.values("knee_moment_flexion_positive_N_m_per_kg"));
        self.knee_moment_min_n_m_per_kg = self
            .knee_moment_min_n_m_per_kg
            .zip(moment)
            .map(|(m, v)| v.iter().copied().fold(m, f64::min));
        let leg2d = kinetics.and_then(|k| k.values("knee_flexion_angle_leg2d_rad"));
        self.knee_difference = match (self.knee_difference, leg2d) {
            (Some((sq, rows)), Some(a)) if a.len() == q3.len() => Some((
                sq + a.iter().zip(q3).map(|(a, q)| (a + q).powi(2)).sum::<f64>(),
                rows + a.len(),
            )),
            _ => None,
        };
    }

    /// The totals in `summary`, as a run at once computes them.
    fn into_summary(self, summary: &mut Summary) {
        summary.frames = self.frames;
        let n = self.ik_frames.max(1) as f64;
        let per: [f64; 5] = std::array::from_fn(|i| (self.residual_squares[i] / n).sqrt());
        summary.ik_rms_per_marker_m = per;
        summary.ik_rms_residual_m = (per.iter().map(|r| r * r).sum::<f64>() / 5.0).sqrt();
        summary.knee_angle_range_deg = self.knee_flexion_deg;
        summary.knee_peak_extensor_moment_n_m_per_kg =
            self.knee_moment_min_n_m_per_kg.filter(|m| m.is_finite()).map(|m| -m);
        summary.knee_angle_rms_difference_ik_vs_leg2d_deg = self
            .knee_difference
            .filter(|&(_, rows)| rows > 0)
            .map(|(sq, rows)| (sq / rows as f64).sqrt().to_degrees());
    }
}

/// The files a run in blocks appends to, and the per-block JSON details.
#[derive(Default)]
struct BlockFiles {
    reference: Option<CsvRows>,
    residuals: Option<CsvRows>,
    kinetics: Option<CsvRows>,
    subjects: Vec<serde_json::Value>,
    iks: Vec<serde_json::Value>,
    events: Option<serde_json::Value>,
}

/// Appends `table`'s rows to the file `rows` (created like `table` at
/// `path` on the first call).
fn append_rows(
    rows: &mut Option<CsvRows>,
    path: &Path,
    table: &CsvTable,
) -> Result<(), StudyError> {
    let file = match rows {
        Some(f) => f,
        None => rows.insert(CsvRows::create_like(path, &[], table)?),
    };
    file.append(&[], table)?;
    Ok(())
}

impl BlockFiles {
    fn append(
        &mut self,
        dir: &Path,
        reference: &CsvTable,
        residuals: &CsvTable,
        kinetics: Option<&CsvTable>,
    ) -> Result<(), StudyError> {
        append_rows(&mut self.reference, &dir.join("reference_trajectories.csv"), reference)?;
        append_rows(&mut self.residuals, &dir.join("ik_residuals.csv"), residuals)?;
        if let Some(csv) = kinetics {
            append_rows(&mut self.kinetics, &dir.join("kinetics.csv"), csv)?;
        }
        Ok(())
    }

    fn finish(self) -> Result<(), StudyError> {
        for rows in [self.reference, self.residuals, self.kinetics].into_iter().flatten() {
            rows.finish()?;
        }
        Ok(())
    }
}

/// `into` (the blocks so far) with the block `next` added: counts and
/// per-stride lists (the totals over rows are [`Totals`]').
fn merge(into: &mut Summary, next: &Summary) {
    into.strides += next.strides;
    into.strides_toe_off_to_toe_off += next.strides_toe_off_to_toe_off;
    into.strides_used.extend(&next.strides_used);
    into.gap_samples_filled += next.gap_samples_filled;
    into.gap_samples_unfilled += next.gap_samples_unfilled;
    into.segments.extend(&next.segments);
    into.knee_net_work_per_stride_j_per_kg.extend(&next.knee_net_work_per_stride_j_per_kg);
    into.diagnostics.extend(next.diagnostics.iter().cloned());
}
