//! The IK side of Chapter II: one solver's run over the trial's segments
//! (for the solver comparison, thesis §2.2), RMS residuals merged over
//! segments, and the diagnostics of frames with a large residual or a knee
//! angle outside its range.

use std::time::Instant;

use gait_data::ik::{IkMethod, IkSolution, InitialGuess, MarkerModel, solve_trial};
use gait_data::subject::LegMarkers;

use super::summary::SolverRun;
use super::{IK_FRAME_RESIDUAL_LIMIT_M, KNEE_FLEXION_RANGE_DEG};
use crate::trial::LoadedTrial;
use crate::{Diagnostic, Severity, StudyError};

fn angle_difference(k: usize, a: f64, b: f64) -> f64 {
    let d = a - b;
    if k < 2 {
        d.abs()
    } else {
        (d - std::f64::consts::TAU * (d / std::f64::consts::TAU).round()).abs()
    }
}

/// IK of each segment with one solver, merged over the segments.
pub(super) fn run_solver(
    name: &'static str,
    model: &MarkerModel,
    segments: &[LegMarkers],
    method: &IkMethod,
    reference: Option<&[IkSolution]>,
) -> Result<(Vec<IkSolution>, SolverRun), StudyError> {
    let start = Instant::now();
    let mut sols = Vec::with_capacity(segments.len());
    for m in segments {
        sols.push(solve_trial(model, m, method, InitialGuess::ThesisStanding)?);
    }
    let wall_time_s = start.elapsed().as_secs_f64();
    let mut diff = [0.0_f64; 5];
    if let Some(r) = reference {
        for (sol, r) in sols.iter().zip(r) {
            for (a, b) in sol.frames.iter().zip(&r.frames) {
                for (k, d) in diff.iter_mut().enumerate() {
                    *d = d.max(angle_difference(k, a.q[k], b.q[k]));
                }
            }
        }
    }
    let (rms_m, rms_per_marker_m) = merged_rms(&sols);
    let run = SolverRun {
        method: name,
        rms_residual_m: rms_m,
        rms_per_marker_m,
        total_evaluations: sols.iter().flat_map(|s| &s.frames).map(|f| f.evaluations).sum(),
        unconverged_frames: sols.iter().map(|s| s.unconverged_frames).sum(),
        wall_time_s,
        max_abs_difference_from_lm: diff,
    };
    Ok((sols, run))
}

/// RMS over all frames of all segments (each segment's RMS weighted by its
/// frames); one segment's own values when there is one.
fn merged_rms(sols: &[IkSolution]) -> (f64, [f64; 5]) {
    if let [one] = sols {
        return (one.rms_m, one.rms_per_marker_m);
    }
    let n: usize = sols.iter().map(|s| s.frames.len()).sum();
    let per: [f64; 5] = std::array::from_fn(|i| {
        (sols.iter().map(|s| s.rms_per_marker_m[i].powi(2) * s.frames.len() as f64).sum::<f64>()
            / n as f64)
            .sqrt()
    });
    ((per.iter().map(|r| r * r).sum::<f64>() / 5.0).sqrt(), per)
}

/// The times of the samples `idx`, the first five and a count of the rest.
fn frame_list(time_s: &[f64], idx: &[usize]) -> String {
    let shown: Vec<String> = idx.iter().take(5).map(|&k| format!("{:.3} s", time_s[k])).collect();
    let more = if idx.len() > 5 { format!(" and {} more", idx.len() - 5) } else { String::new() };
    format!("{}{more}", shown.join(", "))
}

/// An `ik_residual_high` warning naming the frames whose IK residual (RMS
/// over the five markers) exceeds [`IK_FRAME_RESIDUAL_LIMIT_M`].
pub(super) fn ik_residual_diagnostics(
    loaded: &LoadedTrial,
    ik: &[IkSolution],
    diagnostics: &mut Vec<Diagnostic>,
) {
    let time_s: Vec<f64> = ik.iter().flat_map(|s| s.time_s.iter().copied()).collect();
    let frames: Vec<&gait_data::ik::FrameSolution> = ik.iter().flat_map(|s| &s.frames).collect();
    let rms = |f: &gait_data::ik::FrameSolution| {
        (f.marker_residuals_m.iter().map(|r| r * r).sum::<f64>() / 5.0).sqrt()
    };
    let bad: Vec<usize> = (0..frames.len())
        .filter(|&k| rms(frames[k]).is_nan() || rms(frames[k]) > IK_FRAME_RESIDUAL_LIMIT_M)
        .collect();
    if bad.is_empty() {
        return;
    }
    let worst = bad.iter().map(|&k| rms(frames[k])).fold(0.0, f64::max);
    diagnostics.push(Diagnostic::new(
        Severity::Warning,
        "ik_residual_high",
        format!(
            "{}: IK residual above {IK_FRAME_RESIDUAL_LIMIT_M} m on {} of {} frames (worst {worst:.4} m), at t = {}: the markers do not move as one rigid leg there (a frozen, swapped or misplaced marker); the joint angles there are not measured",
            loaded.path.display(),
            bad.len(),
            frames.len(),
            frame_list(&time_s, &bad)
        ),
    ));
}

/// A `knee_angle_implausible` warning naming the reference samples whose
/// knee flexion is outside [`KNEE_FLEXION_RANGE_DEG`].
pub(super) fn knee_range_diagnostic(
    loaded: &LoadedTrial,
    time_s: &[f64],
    knee_deg: &[f64],
    diagnostics: &mut Vec<Diagnostic>,
) {
    let (lo, hi) = KNEE_FLEXION_RANGE_DEG;
    let bad: Vec<usize> =
        (0..knee_deg.len()).filter(|&k| !(lo..=hi).contains(&knee_deg[k])).collect();
    if bad.is_empty() {
        return;
    }
    let (min, max) =
        knee_deg.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    diagnostics.push(Diagnostic::new(
        Severity::Warning,
        "knee_angle_implausible",
        format!(
            "{}: knee flexion {min:.1}..{max:.1} deg leaves the human walking range {lo}..{hi} deg on {} of {} reference samples, at t = {}: check the knee and ankle markers",
            loaded.path.display(),
            bad.len(),
            knee_deg.len(),
            frame_list(time_s, &bad)
        ),
    ));
}
