//! What a Chapter II run processes: the frame ranges, events and
//! heel-strike strides of the trial ([`plan`]), a `--strides` selection, and
//! the check that `--decimation` leaves enough samples per stride.

use std::ops::Range;
use std::path::Path;

use gait_data::events::{Stride, StrideBoundary, strides};

use super::{MIN_DECIMATED_SAMPLES_PER_STRIDE, MIN_SEGMENT_FRAMES};
use crate::events::EVENT_LEVEL_N;
use crate::trial::{LoadedTrial, complete_segments, gait_events, usable_strides};
use crate::{Diagnostic, Severity, StudyError};

/// What [`plan`] decides: the frame ranges processed, the events, the
/// heel-strike strides used and the diagnostics.
pub(super) struct Plan {
    pub(super) ranges: Vec<Range<usize>>,
    pub(super) events: Option<gait_data::events::GaitEvents>,
    pub(super) used: Vec<Stride>,
    pub(super) diagnostics: Vec<Diagnostic>,
}

/// The frame ranges processed, the strides used and the diagnostics.
pub(super) fn plan(loaded: &LoadedTrial) -> Result<Plan, StudyError> {
    let n = loaded.trial.len();
    let events = gait_events(loaded)?;
    let (used, mut diagnostics) = match &events {
        Some(ev) => usable_strides(loaded, ev),
        None => (Vec::new(), Vec::new()),
    };
    diagnostics.splice(0..0, loaded.diagnostics.iter().cloned());
    if let Some(c3d) = &loaded.c3d {
        let known = c3d.grf_known.iter().filter(|k| **k).count();
        if known < c3d.grf_known.len() {
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "grf_partly_unknown",
                format!(
                    "{}: the {} foot's GRF is known on {known} of {} frames (clean plate stances and swing); the inverse dynamics needs it at every frame, so the knee and ankle kinetics are left out (Chapter V computes the reference knee power on the stride whose GRF is known)",
                    loaded.path.display(),
                    loaded.side_label,
                    c3d.grf_known.len()
                ),
            ));
        }
    }
    if let (Some(ev), Some(fp)) = (&events, &loaded.trial.force_plate) {
        let peak = fp.fy_n.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
        if ev.events.is_empty() && peak < EVENT_LEVEL_N {
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "no_stride_found",
                format!(
                    "{}: the force plate's vertical force peaks at {peak:.1} N, below the {EVENT_LEVEL_N} N event level: no gait event, no per-stride result; is the force in kN, or the plate not the one under this leg?",
                    loaded.path.display()
                ),
            ));
        }
    }
    if loaded.is_complete() {
        return Ok(Plan { ranges: std::iter::once(0..n).collect(), events, used, diagnostics });
    }
    for u in &loaded.gaps.unfilled {
        diagnostics.push(Diagnostic::new(
            Severity::Note,
            "gap_unfilled",
            format!(
                "{}: marker {} missing for {} frames from t = {:.3} s (file line {}): {}",
                loaded.path.display(),
                u.gap.column,
                u.gap.len,
                u.gap.start_time_s,
                u.gap.line,
                u.reason
            ),
        ));
    }
    let segments: Vec<Range<usize>> = match &events {
        Some(ev) => {
            if used.is_empty() {
                return Err(StudyError::NoCompleteStride {
                    path: loaded.path.clone(),
                    strides: strides(ev, StrideBoundary::HeelStrike).len(),
                    reasons: diagnostics
                        .iter()
                        .filter(|d| d.code == "stride_excluded_gap")
                        .map(|d| d.message.clone())
                        .collect(),
                });
            }
            complete_segments(loaded)
                .into_iter()
                .filter(|s| {
                    used.iter().any(|st| s.start <= st.samples().start && st.samples().end <= s.end)
                })
                .collect()
        }
        None => complete_segments(loaded)
            .into_iter()
            .filter(|s| s.len() >= MIN_SEGMENT_FRAMES)
            .collect(),
    };
    if segments.is_empty() {
        return Err(StudyError::NoCompleteStride {
            path: loaded.path.clone(),
            strides: 0,
            reasons: vec![format!("no gap-free segment of {MIN_SEGMENT_FRAMES} frames")],
        });
    }
    Ok(Plan { ranges: segments, events, used, diagnostics })
}

/// The frame ranges of the strides of a `--strides` selection: each
/// stride's closed window, adjacent windows merged.
pub(super) fn select_strides(chosen: &[Stride]) -> Vec<Range<usize>> {
    let mut ranges: Vec<Range<usize>> = Vec::new();
    for s in chosen {
        let w = s.samples();
        match ranges.last_mut() {
            Some(last) if w.start < last.end => last.end = last.end.max(w.end),
            _ => ranges.push(w),
        }
    }
    ranges
}

/// `--decimation N` must leave [`MIN_DECIMATED_SAMPLES_PER_STRIDE`]
/// samples in every stride used (in every range processed without strides).
pub(super) fn check_decimation(
    path: &Path,
    decimation: usize,
    ranges: &[Range<usize>],
    used: &[Stride],
) -> Result<(), StudyError> {
    if decimation == 0 {
        return Err(StudyError::Option {
            option: "--decimation",
            reason: "must be at least 1".into(),
        });
    }
    let shortest = if used.is_empty() {
        ranges.iter().map(ExactSizeIterator::len).min().unwrap_or(0)
    } else {
        used.iter().map(|s| s.samples().len()).min().unwrap_or(0)
    };
    if used.is_empty() && shortest < MIN_SEGMENT_FRAMES {
        return Err(StudyError::Trial {
            path: path.to_owned(),
            reason: format!(
                "the record has {shortest} frames and no complete stride: at least {MIN_SEGMENT_FRAMES} frames are needed"
            ),
        });
    }
    let left = shortest.div_ceil(decimation);
    if left < MIN_DECIMATED_SAMPLES_PER_STRIDE {
        let what = if used.is_empty() { "segment" } else { "stride" };
        return Err(StudyError::Option {
            option: "--decimation",
            reason: format!(
                "{decimation} leaves {left} samples of the shortest {what} ({shortest} frames); at least {MIN_DECIMATED_SAMPLES_PER_STRIDE} are needed (use at most {})",
                (shortest / MIN_DECIMATED_SAMPLES_PER_STRIDE).max(1)
            ),
        });
    }
    Ok(())
}
