//! Marker gaps: detection, filling of short ones, and a report.
//!
//! Lab exports code a lost marker either as NaN (CSU/D-Flow `NaN`, empty
//! `.trc` cells) or as exact zeros (Vicon/Motion Analysis write `0 0 0`).
//! A frame of a marker is **missing** when x or y is NaN, or — with
//! [`GapPolicy::zeros_are_missing`] — when x and y are both exactly 0.0 (a
//! real marker at the lab origin in both coordinates is not plausible, while
//! a single coordinate crossing 0 is).
//!
//! A run of missing frames is a gap. Gaps of at most
//! [`GapPolicy::max_gap_samples`] frames are filled; longer ones are a
//! [`GaitDataError::GapTooLong`] error naming the file, line and column, and
//! gaps touching the first or last frame are a [`GaitDataError::GapAtEdge`]
//! error (they cannot be interpolated; extrapolating a marker is guesswork).
//!
//! [`fill_short_gaps`] is the fill that loses nothing: it fills the same
//! short gaps the same way, but leaves a longer or an edge gap missing
//! (every frame of it NaN, also when the file coded it as zeros) and lists
//! it in [`GapReport::unfilled`] instead of failing, so that a study can
//! leave out only the strides that hold one.
//!
//! Fill methods ([`FillMethod`]):
//! * `Linear`: straight line between the two valid neighbours of the gap;
//! * `Spline`: MATLAB `interp1(..., 'spline')` — a not-a-knot cubic spline
//!   ([`crate::spline::spline`]) through **all** valid samples of the
//!   coordinate, evaluated at the missing times. This is the default: it is
//!   C² across the gap, so velocities and accelerations computed later do not
//!   see a kink.

use std::fmt;

use crate::error::{GaitDataError, Result};
use crate::table::Trial2d;

/// How gaps are filled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FillMethod {
    /// Linear interpolation between the neighbours of the gap.
    Linear,
    /// Not-a-knot cubic spline through all valid samples.
    Spline,
}

/// What counts as a gap and what is filled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapPolicy {
    /// Longest gap (frames) that is filled; a longer one is an error of
    /// [`fill_trial_gaps`], or left missing and listed by [`fill_short_gaps`].
    pub max_gap_samples: usize,
    /// Treat frames where both coordinates are exactly zero as missing.
    pub zeros_are_missing: bool,
    /// Fill method.
    pub method: FillMethod,
}

impl GapPolicy {
    /// Fill gaps of up to 10 frames (0.1 s at 100 Hz: the longest gap of the
    /// bundled trial is 5 frames) by spline; exact zeros are missing.
    pub fn default_for_markers() -> Self {
        Self { max_gap_samples: 10, zeros_are_missing: true, method: FillMethod::Spline }
    }
}

/// How a missing frame was coded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GapKind {
    /// NaN (or an empty cell).
    NaN,
    /// Exact zeros.
    Zero,
}

/// One run of missing frames of one marker.
#[derive(Debug, Clone, PartialEq)]
pub struct Gap {
    /// Marker (or column) name.
    pub column: String,
    /// First missing frame (0-based).
    pub start: usize,
    /// Number of missing frames.
    pub len: usize,
    /// Time of the first missing frame (s).
    pub start_time_s: f64,
    /// File line of the first missing frame (0 when not from a file).
    pub line: usize,
    /// How the first missing frame was coded.
    pub kind: GapKind,
}

/// Why [`fill_short_gaps`] left a gap missing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnfilledReason {
    /// Longer than [`GapPolicy::max_gap_samples`] (the limit is given).
    TooLong {
        /// The policy's limit (frames).
        max_samples: usize,
    },
    /// Touches the first or last frame: nothing to interpolate from.
    AtEdge,
}

impl fmt::Display for UnfilledReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooLong { max_samples } => {
                write!(f, "longer than the {max_samples}-frame fill limit")
            }
            Self::AtEdge => write!(f, "at the edge of the record (cannot be interpolated)"),
        }
    }
}

/// A gap left missing, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct UnfilledGap {
    /// The gap.
    pub gap: Gap,
    /// Why it was not filled.
    pub reason: UnfilledReason,
}

impl UnfilledGap {
    /// Its frames, `start..start + len`.
    pub fn frames(&self) -> std::ops::Range<usize> {
        self.gap.start..self.gap.start + self.gap.len
    }
}

/// What [`fill_trial_gaps`] or [`fill_short_gaps`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct GapReport {
    /// Method used.
    pub method: FillMethod,
    /// Every gap that was filled.
    pub filled: Vec<Gap>,
    /// Every gap left missing (always empty after [`fill_trial_gaps`]).
    pub unfilled: Vec<UnfilledGap>,
}

impl GapReport {
    /// Total number of filled frames (summed over markers).
    pub fn filled_samples(&self) -> usize {
        self.filled.iter().map(|g| g.len).sum()
    }

    /// Longest filled gap (frames), 0 when nothing was filled.
    pub fn longest_gap(&self) -> usize {
        self.filled.iter().map(|g| g.len).max().unwrap_or(0)
    }
}

/// Filled gaps the report's text lists one per line (a long trial fills
/// thousands; the rest are counted). Unfilled gaps are all listed.
pub const REPORT_LISTED_GAPS: usize = 20;

impl fmt::Display for GapReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} gaps filled ({:?}), {} samples, longest {}",
            self.filled.len(),
            self.method,
            self.filled_samples(),
            self.longest_gap()
        )?;
        for g in self.filled.iter().take(REPORT_LISTED_GAPS) {
            writeln!(
                f,
                "  {}: {} frames from t = {:.3} s (line {}, {:?})",
                g.column, g.len, g.start_time_s, g.line, g.kind
            )?;
        }
        if self.filled.len() > REPORT_LISTED_GAPS {
            writeln!(f, "  ... and {} more filled gaps", self.filled.len() - REPORT_LISTED_GAPS)?;
        }
        for u in &self.unfilled {
            let g = &u.gap;
            writeln!(
                f,
                "  NOT filled: {}: {} frames from t = {:.3} s (line {}): {}",
                g.column, g.len, g.start_time_s, g.line, u.reason
            )?;
        }
        Ok(())
    }
}

/// Exact zero (the test avoids `==` on floats; subnormals count as zero too).
fn is_zero(v: f64) -> bool {
    v.abs() < f64::MIN_POSITIVE
}

/// Missing-frame mask of a 2-D marker: NaN in x or y, or (optionally) both exactly zero.
pub fn missing_mask(x: &[f64], y: &[f64], zeros_are_missing: bool) -> Vec<Option<GapKind>> {
    x.iter()
        .zip(y)
        .map(|(&a, &b)| {
            if a.is_nan() || b.is_nan() {
                Some(GapKind::NaN)
            } else if zeros_are_missing && is_zero(a) && is_zero(b) {
                Some(GapKind::Zero)
            } else {
                None
            }
        })
        .collect()
}

/// Runs of missing frames in a mask: `(start, len, kind of first frame)`.
pub fn runs(mask: &[Option<GapKind>]) -> Vec<(usize, usize, GapKind)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < mask.len() {
        if let Some(kind) = mask[i] {
            let start = i;
            while i < mask.len() && mask[i].is_some() {
                i += 1;
            }
            out.push((start, i - start, kind));
        } else {
            i += 1;
        }
    }
    out
}

/// Find the gaps of every marker of `trial` without changing it.
pub fn find_trial_gaps(trial: &Trial2d, zeros_are_missing: bool) -> Vec<Gap> {
    let mut gaps = Vec::new();
    for (name, m) in &trial.markers {
        for (start, len, kind) in runs(&missing_mask(&m.x_m, &m.y_m, zeros_are_missing)) {
            gaps.push(Gap {
                column: name.clone(),
                start,
                len,
                start_time_s: trial.time_s[start],
                line: trial.line_of_frame(start),
                kind,
            });
        }
    }
    gaps
}

/// Fill the gaps of the markers named in `markers` (all markers when empty).
///
/// Nothing is changed when an error is returned.
///
/// # Errors
/// [`GaitDataError::GapTooLong`], [`GaitDataError::GapAtEdge`],
/// [`GaitDataError::MissingColumn`] (unknown marker),
/// [`GaitDataError::TooFewSamples`] (fewer than 2 valid frames).
///
/// # Example
/// ```
/// use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
/// use gait_data::{gaps, readers::csu::read_csu_trial};
/// let mut trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG)?;
/// let report = gaps::fill_trial_gaps(&mut trial, &[], &gaps::GapPolicy::default_for_markers())?;
/// assert_eq!(report.filled_samples(), 11); // RSHO 1, RGTRO 2, RLEK 3, RLM 5
/// trial.require_complete(&[])?;
/// # Ok::<(), gait_data::error::GaitDataError>(())
/// ```
pub fn fill_trial_gaps(
    trial: &mut Trial2d,
    markers: &[&str],
    policy: &GapPolicy,
) -> Result<GapReport> {
    fill(trial, markers, policy, false)
}

/// Fill the gaps of the markers named in `markers` (all markers when empty)
/// that [`fill_trial_gaps`] fills, the same way, and leave the others
/// missing: a gap longer than [`GapPolicy::max_gap_samples`] or touching the
/// first or last frame keeps its frames, set to NaN (also when coded as
/// zeros, so no later step can take them for a position), and is listed in
/// [`GapReport::unfilled`] with its reason.
///
/// The spline of [`FillMethod::Spline`] runs through the valid samples
/// only, so an unfilled gap's frames never shape a filled one.
///
/// Nothing is changed when an error is returned.
///
/// # Errors
/// [`GaitDataError::MissingColumn`] (unknown marker),
/// [`GaitDataError::TooFewSamples`] (fewer than 2 valid frames).
///
/// # Example
/// ```
/// use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
/// use gait_data::{gaps, readers::csu::read_csu_trial};
/// let mut trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG)?;
/// let hip = trial.markers.get_mut("RGTRO").expect("a right hip marker");
/// for k in 100..123 {
///     hip.x_m[k] = f64::NAN; // 23 frames (0.23 s at 100 Hz) lost
/// }
/// let report = gaps::fill_short_gaps(&mut trial, &[], &gaps::GapPolicy::default_for_markers())?;
/// assert_eq!(report.unfilled.len(), 1);
/// assert_eq!(report.unfilled[0].frames(), 100..123);
/// assert!(trial.markers["RGTRO"].y_m[110].is_nan());
/// # Ok::<(), gait_data::error::GaitDataError>(())
/// ```
pub fn fill_short_gaps(
    trial: &mut Trial2d,
    markers: &[&str],
    policy: &GapPolicy,
) -> Result<GapReport> {
    fill(trial, markers, policy, true)
}

/// [`fill_trial_gaps`] (`keep_going = false`: a long or edge gap is an
/// error) and [`fill_short_gaps`] (`true`: it is left missing and listed).
fn fill(
    trial: &mut Trial2d,
    markers: &[&str],
    policy: &GapPolicy,
    keep_going: bool,
) -> Result<GapReport> {
    let names: Vec<String> = if markers.is_empty() {
        trial.markers.keys().cloned().collect()
    } else {
        for m in markers {
            trial.marker(m)?;
        }
        markers.iter().map(|s| (*s).to_owned()).collect()
    };
    let n = trial.len();
    let mut filled = Vec::new();
    let mut unfilled = Vec::new();
    let mut new_values = Vec::new();
    for name in &names {
        let m = &trial.markers[name];
        let mask = missing_mask(&m.x_m, &m.y_m, policy.zeros_are_missing);
        let all_runs = runs(&mask);
        if all_runs.is_empty() {
            continue;
        }
        let mut gap_runs = Vec::with_capacity(all_runs.len());
        let mut left = Vec::new();
        for &(start, len, kind) in &all_runs {
            let line = trial.line_of_frame(start);
            let reason = if start == 0 || start + len == n {
                if !keep_going {
                    return Err(GaitDataError::GapAtEdge {
                        path: trial.source.clone(),
                        line,
                        column: name.clone(),
                        edge: if start == 0 { "start" } else { "end" },
                        gap_samples: len,
                    });
                }
                Some(UnfilledReason::AtEdge)
            } else if len > policy.max_gap_samples {
                if !keep_going {
                    return Err(GaitDataError::GapTooLong {
                        path: trial.source.clone(),
                        line,
                        column: name.clone(),
                        start_time_s: trial.time_s[start],
                        gap_samples: len,
                        max_samples: policy.max_gap_samples,
                    });
                }
                Some(UnfilledReason::TooLong { max_samples: policy.max_gap_samples })
            } else {
                None
            };
            let gap = Gap {
                column: name.clone(),
                start,
                len,
                start_time_s: trial.time_s[start],
                line,
                kind,
            };
            match reason {
                Some(reason) => left.push(UnfilledGap { gap, reason }),
                None => {
                    gap_runs.push((start, len, kind));
                    filled.push(gap);
                }
            }
        }
        let (mut x, mut y) = if gap_runs.is_empty() {
            (m.x_m.clone(), m.y_m.clone())
        } else {
            (
                fill_column(&trial.time_s, &m.x_m, &mask, &gap_runs, policy.method, name)?,
                fill_column(&trial.time_s, &m.y_m, &mask, &gap_runs, policy.method, name)?,
            )
        };
        for u in &left {
            for k in u.frames() {
                x[k] = f64::NAN;
                y[k] = f64::NAN;
            }
        }
        new_values.push((name.clone(), x, y));
        unfilled.extend(left);
    }
    for (name, x, y) in new_values {
        let m = trial.markers.get_mut(&name).expect("name taken from the map above");
        m.x_m = x;
        m.y_m = y;
    }
    Ok(GapReport { method: policy.method, filled, unfilled })
}

/// Fill one coordinate at the `gap_runs` frames (interior gaps); the
/// spline runs through the frames `mask` marks valid.
fn fill_column(
    time_s: &[f64],
    v: &[f64],
    mask: &[Option<GapKind>],
    gap_runs: &[(usize, usize, GapKind)],
    method: FillMethod,
    name: &str,
) -> Result<Vec<f64>> {
    let mut out = v.to_vec();
    match method {
        FillMethod::Linear => {
            for &(start, len, _) in gap_runs {
                let (a, b) = (start - 1, start + len);
                for (i, o) in out.iter_mut().enumerate().skip(start).take(len) {
                    let s = (time_s[i] - time_s[a]) / (time_s[b] - time_s[a]);
                    *o = v[a] + s * (v[b] - v[a]);
                }
            }
        }
        FillMethod::Spline => {
            let (tv, vv): (Vec<f64>, Vec<f64>) = time_s
                .iter()
                .zip(v)
                .zip(mask)
                .filter(|(_, m)| m.is_none())
                .map(|((t, x), _)| (*t, *x))
                .unzip();
            if tv.len() < 2 {
                return Err(GaitDataError::TooFewSamples {
                    what: format!("valid samples of {name}"),
                    required: 2,
                    found: tv.len(),
                });
            }
            let pp = crate::spline::spline(&tv, &vv)?;
            for &(start, len, _) in gap_runs {
                for (i, o) in out.iter_mut().enumerate().skip(start).take(len) {
                    *o = pp.evaluate(time_s[i]);
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::table::Marker2d;

    fn trial(x: Vec<f64>, y: Vec<f64>) -> Trial2d {
        let n = x.len();
        let mut markers = BTreeMap::new();
        markers.insert("M".to_owned(), Marker2d { x_m: x, y_m: y });
        Trial2d {
            source: "mem".into(),
            time_s: (0..n).map(|i| i as f64 * 0.01).collect(),
            row_lines: (2..n + 2).collect(),
            markers,
            force_plate: None,
            body_mass_kg: 70.0,
        }
    }

    #[test]
    fn linear_fill_recovers_a_line_and_reports() {
        let nan = f64::NAN;
        let mut t =
            trial(vec![0.0 + 1.0, 2.0, nan, nan, 5.0, 6.0], vec![1.0, 1.0, 0.0, 0.0, 1.0, 1.0]);
        let policy =
            GapPolicy { max_gap_samples: 2, zeros_are_missing: true, method: FillMethod::Linear };
        let r = fill_trial_gaps(&mut t, &[], &policy).unwrap();
        let m = t.marker("M").unwrap();
        assert!((m.x_m[2] - 3.0).abs() < 1e-12 && (m.x_m[3] - 4.0).abs() < 1e-12);
        assert!((m.y_m[2] - 1.0).abs() < 1e-12);
        assert_eq!(r.filled.len(), 1);
        assert_eq!((r.filled[0].start, r.filled[0].len, r.filled[0].line), (2, 2, 4));
        assert_eq!(r.filled[0].kind, GapKind::NaN);
    }

    #[test]
    fn spline_fill_recovers_a_cubic() {
        // x(t) = t^3 - t sampled at 0.01 s: the not-a-knot spline through the
        // valid samples is the cubic itself, so the fill is exact.
        let f = |t: f64| t * t * t - t;
        let n = 20;
        let x: Vec<f64> = (0..n).map(|i| f(i as f64 * 0.01)).collect();
        let mut xg = x.clone();
        xg[7] = 0.0;
        xg[8] = 0.0;
        xg[9] = 0.0;
        let mut y = vec![0.5; n];
        y[7] = 0.0;
        y[8] = 0.0;
        y[9] = 0.0;
        let mut t = trial(xg, y);
        let r = fill_trial_gaps(&mut t, &["M"], &GapPolicy::default_for_markers()).unwrap();
        assert_eq!(r.filled[0].kind, GapKind::Zero);
        for (i, xi) in x.iter().enumerate().take(10).skip(7) {
            assert!((t.marker("M").unwrap().x_m[i] - xi).abs() < 1e-12);
        }
    }

    #[test]
    fn short_fill_fills_short_gaps_and_leaves_long_and_edge_ones_missing() {
        let nan = f64::NAN;
        // x = 1, 2, ..: a short NaN gap (frame 2), a 3-frame zero-coded gap
        // (frames 5-7) over the limit of 2, and an edge gap (frame 10).
        let x = vec![1.0, 2.0, nan, 4.0, 5.0, 0.0, 0.0, 0.0, 9.0, 10.0, nan];
        let y = vec![1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        let mut t = trial(x, y);
        let policy =
            GapPolicy { max_gap_samples: 2, zeros_are_missing: true, method: FillMethod::Linear };
        assert!(fill_trial_gaps(&mut t.clone(), &[], &policy).is_err());
        let r = fill_short_gaps(&mut t, &[], &policy).unwrap();
        let m = t.marker("M").unwrap();
        assert!((m.x_m[2] - 3.0).abs() < 1e-12, "short gap filled on the line");
        assert_eq!(r.filled.len(), 1);
        assert_eq!(r.filled[0].start, 2);
        assert_eq!(r.unfilled.len(), 2);
        assert_eq!(r.unfilled[0].frames(), 5..8);
        assert_eq!(r.unfilled[0].reason, UnfilledReason::TooLong { max_samples: 2 });
        assert_eq!(r.unfilled[0].gap.kind, GapKind::Zero);
        assert_eq!(r.unfilled[0].gap.line, 7);
        assert_eq!(r.unfilled[1].frames(), 10..11);
        assert_eq!(r.unfilled[1].reason, UnfilledReason::AtEdge);
        for k in [5, 6, 7, 10] {
            assert!(m.x_m[k].is_nan() && m.y_m[k].is_nan(), "frame {k} left missing as NaN");
        }
        for k in [0, 1, 3, 4, 8, 9] {
            assert!(m.x_m[k].is_finite());
        }
        assert!(r.to_string().contains("NOT filled: M: 3 frames"));
    }

    #[test]
    fn single_zero_coordinate_is_not_a_gap() {
        let t = trial(vec![-0.1, 0.0, 0.1], vec![1.0, 1.0, 1.0]);
        assert!(find_trial_gaps(&t, true).is_empty());
    }

    #[test]
    fn long_and_edge_gaps_are_errors_and_leave_data_untouched() {
        let nan = f64::NAN;
        let mut t = trial(vec![1.0, nan, nan, nan, 5.0], vec![1.0; 5]);
        let before = t.clone();
        let policy =
            GapPolicy { max_gap_samples: 2, zeros_are_missing: false, method: FillMethod::Linear };
        let e = fill_trial_gaps(&mut t, &[], &policy).unwrap_err();
        assert!(
            matches!(e, GaitDataError::GapTooLong { line: 3, gap_samples: 3, max_samples: 2, .. }),
            "{e}"
        );
        assert_eq!(
            t.marker("M").unwrap().x_m[4].to_bits(),
            before.marker("M").unwrap().x_m[4].to_bits()
        );
        assert!(t.marker("M").unwrap().x_m[1].is_nan());
        let mut t = trial(vec![nan, 2.0, 3.0], vec![1.0; 3]);
        assert!(matches!(
            fill_trial_gaps(&mut t, &[], &policy),
            Err(GaitDataError::GapAtEdge { edge: "start", .. })
        ));
        let mut t = trial(vec![1.0, 2.0, 3.0], vec![1.0, 1.0, nan]);
        assert!(matches!(
            fill_trial_gaps(&mut t, &[], &policy),
            Err(GaitDataError::GapAtEdge { edge: "end", .. })
        ));
        assert!(matches!(
            fill_trial_gaps(&mut t, &["X"], &policy),
            Err(GaitDataError::MissingColumn { .. })
        ));
    }
}
