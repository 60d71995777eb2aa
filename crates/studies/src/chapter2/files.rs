//! The files of a Chapter II run ([`Report::write`]), its text table
//! ([`Report::table`]) and the Cleveland Clinic stride's spline (thesis
//! §2.1, Figure 3).

use std::path::{Path, PathBuf};

use gait_data::readers::orthotrak::read_cc_knee_stride;
use gait_data::resample::resample_signal;
use gait_data::spline::SplineDerivatives;
use gait_data::subject::{DIMENSION_NAMES, MARKER_NAMES};

use super::Report;
use crate::StudyError;
use crate::report::{CsvTable, Figure, LinePlot, write_json};

/// Thesis §2.1: spline the CC knee angle, derive velocity and acceleration by
/// the coefficient-matrix product, spline the moment; evaluate on a 1 ms grid.
pub(super) fn cc_stride(dir: &Path) -> Result<(CsvTable, Figure), StudyError> {
    let s = read_cc_knee_stride(dir)?;
    let angle = SplineDerivatives::fit(&s.time_s, &s.knee_angle_rad)?;
    let moment = SplineDerivatives::fit(&s.time_s, &s.knee_moment_nm)?;
    let (t0, t1) = angle.position.domain();
    let steps = ((t1 - t0) / 1e-3).round() as usize;
    let fine: Vec<f64> = (0..=steps).map(|k| t0 + (t1 - t0) * k as f64 / steps as f64).collect();
    let csv = CsvTable::new()
        .column("time_s", &fine)?
        .column("knee_angle_flexion_positive_rad", &angle.position.evaluate_many(&fine))?
        .column("knee_angular_velocity_rad_per_s", &angle.velocity.evaluate_many(&fine))?
        .column("knee_angular_acceleration_rad_per_s2", &angle.acceleration.evaluate_many(&fine))?
        .column("knee_moment_extensor_positive_N_m", &moment.position.evaluate_many(&fine))?;
    // Also the samples themselves, resampled with factor 1 (the §2.1 processing).
    let at_samples = resample_signal(&s.time_s, &s.knee_angle_rad, 1)?;
    let figure = Figure::new(2)
        .panel(
            LinePlot::new("CC knee angle: data and spline", "time (s)", "rad")
                .dashed_series("data (60 Hz)", &s.time_s, &s.knee_angle_rad)
                .series("spline", &fine, &angle.position.evaluate_many(&fine)),
        )
        .panel(
            LinePlot::new("Knee angular velocity", "time (s)", "rad/s")
                .series("spline derivative", &fine, &angle.velocity.evaluate_many(&fine))
                .dashed_series("at samples", &s.time_s, &at_samples.velocity),
        )
        .panel(LinePlot::new("Knee angular acceleration", "time (s)", "rad/s²").series(
            "spline 2nd derivative",
            &fine,
            &angle.acceleration.evaluate_many(&fine),
        ))
        .panel(
            LinePlot::new("CC knee moment (extensor +)", "time (s)", "N m")
                .dashed_series("data", &s.time_s, &s.knee_moment_nm)
                .series("spline", &fine, &moment.position.evaluate_many(&fine)),
        );
    eprintln!(
        "chapter2: CC stride {} ({} samples, {} pieces)",
        s.source.display(),
        s.time_s.len(),
        angle.position.pieces()
    );
    Ok((csv, figure))
}

impl Report {
    /// Writes every file of the run into `dir`: `reference_trajectories.csv`,
    /// `kinetics.csv`, `ik_residuals.csv`, `events.json`, `subject.json`,
    /// `ik.json`, `summary.json`, `table.txt`, `figure7_reference_trajectories.svg`,
    /// `figure_kinetics.svg`, with the shared data `cc_knee_reference.csv`
    /// and `figure3_cc_spline.svg`, and last `index.html` (its path is returned).
    ///
    /// # Errors
    /// [`crate::report::ReportError`] naming the file.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, StudyError> {
        let f = &self.files;
        f.reference.write(&dir.join("reference_trajectories.csv"))?;
        f.residuals.write(&dir.join("ik_residuals.csv"))?;
        write_json(&dir.join("subject.json"), &f.subject)?;
        write_json(&dir.join("ik.json"), &f.ik)?;
        write_json(&dir.join("events.json"), &f.events)?;
        if let Some((csv, figure)) = &f.kinetics {
            csv.write(&dir.join("kinetics.csv"))?;
            figure.write(&dir.join("figure_kinetics.svg"))?;
        }
        f.figure7.write(&dir.join("figure7_reference_trajectories.svg"))?;
        if let Some((csv, figure)) = &f.cc {
            csv.write(&dir.join("cc_knee_reference.csv"))?;
            figure.write(&dir.join("figure3_cc_spline.svg"))?;
        }
        crate::report::write_summary_json(&dir.join("summary.json"), &self.summary)?;
        crate::report::write_atomic(
            &dir.join("table.txt"),
            self.table(&crate::report::final_dir(dir)).as_bytes(),
        )?;
        Ok(crate::report::write_index_html(dir, "Chapter II: reference trajectories and kinetics")?)
    }

    /// The summary table `reproduce chapter2` prints (and writes to
    /// `table.txt`), naming `dir` as where the outputs are.
    pub fn table(&self, dir: &Path) -> String {
        table_text(&self.summary, &self.solvers, &self.spread, dir)
    }
}

/// The text table of [`Report::table`].
pub(super) fn table_text(
    s: &super::Summary,
    solvers: &[super::SolverRun; 3],
    spread: &[gait_data::subject::DimensionSpread; 6],
    dir: &Path,
) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "chapter2: {} ({} frames, {} leg, walking {:?})",
        s.input, s.frames, s.side, s.walking_direction
    );
    let _ = writeln!(o, "  complete strides (HS->HS)   {}", s.strides);
    let _ = writeln!(o, "  strides (TO->TO)            {}", s.strides_toe_off_to_toe_off);
    let _ = writeln!(o, "  marker samples gap-filled   {}", s.gap_samples_filled);
    if s.strides_excluded > 0 || s.gap_samples_unfilled > 0 {
        let _ = writeln!(o, "  marker samples left missing {}", s.gap_samples_unfilled);
        let _ = writeln!(o, "  strides left out (gaps)     {}", s.strides_excluded);
    }
    let _ = writeln!(o, "  subject dimensions (median over walking, MAD, IQR):");
    for (name, d) in DIMENSION_NAMES.iter().zip(spread) {
        let _ = writeln!(
            o,
            "    {name:<3} {:>7.4} m   MAD {:.4} m   IQR {:.4} m",
            d.median_m, d.mad_m, d.iqr_m
        );
    }
    let _ = writeln!(o, "  IK RMS residual             {:.4} m", s.ik_rms_residual_m);
    for (m, r) in MARKER_NAMES.iter().zip(s.ik_rms_per_marker_m) {
        let _ = writeln!(o, "    {m:<4} {r:.4} m");
    }
    let _ = writeln!(
        o,
        "  IK solvers                  RMS (m)   evaluations   time (s)   max |dq| vs LM"
    );
    for r in solvers {
        let dq = r.max_abs_difference_from_lm.iter().copied().fold(0.0, f64::max);
        let _ = writeln!(
            o,
            "    {:<36} {:.6}  {:>10}   {:>8.4}   {:.2e}",
            r.method, r.rms_residual_m, r.total_evaluations, r.wall_time_s, dq
        );
    }
    let _ = writeln!(
        o,
        "  knee flexion range          {:.1} .. {:.1} deg",
        s.knee_angle_range_deg[0], s.knee_angle_range_deg[1]
    );
    if let Some(p) = s.knee_peak_extensor_moment_n_m_per_kg {
        let _ = writeln!(o, "  knee peak extensor moment   {p:.3} N m/kg");
    }
    if let Some(d) = s.knee_angle_rms_difference_ik_vs_leg2d_deg {
        let _ = writeln!(o, "  knee angle, IK vs leg2d     {d:.2} deg RMS");
    }
    for (k, w) in s.knee_net_work_per_stride_j_per_kg.iter().enumerate() {
        let number = s.strides_used.get(k).copied().unwrap_or(k + 1);
        let _ = writeln!(o, "  knee net work, stride {number}     {w:.3} J/kg");
    }
    for d in &s.diagnostics {
        let _ = writeln!(o, "  {d}");
    }
    let _ = writeln!(o, "  outputs in {}", dir.display());
    o
}
