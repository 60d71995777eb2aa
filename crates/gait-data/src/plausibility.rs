//! Plausibility checks of a sagittal trial: values a human gait recording
//! cannot have in the units its file declares. They catch a file that reads
//! without error but would give a wrong answer: lengths in millimetres or
//! centimetres in a metre column, time in milliseconds, a stray huge number,
//! a decimal slip. Each check returns [`GaitDataError::Implausible`] naming
//! the file, the line and the column; [`frozen_runs`] finds a marker stuck
//! at one position, which may be legitimate and is for the caller to flag.
//!
//! The limits are wide (a child to a tall adult, treadmill or overground),
//! so that real trials pass and unit errors (factors 10, 100, 1000) do not.

use std::ops::Range;

use crate::error::{GaitDataError, Result};
use crate::table::Trial2d;

/// Sampling rates of gait-lab marker and force records (Hz): 50-200 Hz for
/// optical markers, up to 2 kHz for a force plate recorded with them.
pub const SAMPLING_RATE_RANGE_HZ: (f64, f64) = (20.0, 2000.0);

/// Largest |coordinate| of a marker in a gait lab or on a treadmill (m).
pub const COORDINATE_LIMIT_M: f64 = 50.0;

/// Median distance of the hip (trochanter) to the knee, and of the knee to
/// the ankle, of a human leg (m).
pub const SEGMENT_LENGTH_RANGE_M: (f64, f64) = (0.15, 0.9);

/// Fastest a leg marker moves between two frames (m/s): the swinging foot
/// of a runner peaks near 10 m/s.
pub const MARKER_SPEED_LIMIT_M_PER_S: f64 = 30.0;

/// Largest |force| of a plate under one walking person (N).
pub const FORCE_LIMIT_N: f64 = 20_000.0;

/// Largest |moment| of a plate about its axis or the lab origin (N m).
pub const MOMENT_LIMIT_NM: f64 = 50_000.0;

/// What a failed check found, for [`implausible`].
struct Check {
    path: std::path::PathBuf,
    line: usize,
    column: String,
    what: String,
    value: f64,
    unit: &'static str,
    lo: f64,
    hi: f64,
    hint: String,
}

/// `x` for a message: exponent form when very large or very small.
fn short_number(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The [`GaitDataError::Implausible`] of a failed check.
fn implausible(c: Check) -> GaitDataError {
    let hint = if c.hint.is_empty() { String::new() } else { format!(": {}", c.hint) };
    GaitDataError::Implausible {
        path: c.path,
        line: c.line,
        column: c.column,
        value: c.value,
        detail: format!(
            "{} = {} {unit} is outside {}..{} {unit}{hint}",
            c.what,
            short_number(c.value),
            c.lo,
            c.hi,
            unit = c.unit
        ),
    }
}

fn line_of(trial: &Trial2d, k: usize) -> usize {
    trial.row_lines.get(k).copied().unwrap_or(0)
}

/// The trial's sampling rate from its median time step (Hz), checked
/// against [`SAMPLING_RATE_RANGE_HZ`].
///
/// # Errors
/// [`GaitDataError::Implausible`] (e.g. time in milliseconds reads as 0.1 Hz).
pub fn check_sampling_rate(trial: &Trial2d) -> Result<f64> {
    let t = &trial.time_s;
    if t.len() < 2 {
        return Err(GaitDataError::Malformed {
            path: trial.source.clone(),
            line: line_of(trial, 0),
            format: "trial",
            reason: format!("{} data row(s); a trial needs at least 2", t.len()),
        });
    }
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let step = steps[steps.len() / 2];
    let rate = 1.0 / step;
    let (lo, hi) = SAMPLING_RATE_RANGE_HZ;
    if !(rate.is_finite() && (lo..=hi).contains(&rate)) {
        let hint = if rate < lo {
            "is the time column in milliseconds or frames instead of seconds?"
        } else {
            "is the time column in minutes or hours instead of seconds?"
        };
        return Err(implausible(Check {
            path: trial.source.clone(),
            line: line_of(trial, 1),
            column: "time".into(),
            what: format!("sampling rate (median step {step} s)"),
            value: rate,
            unit: "Hz",
            lo,
            hi,
            hint: hint.into(),
        }));
    }
    Ok(rate)
}

/// Every present (non-NaN) coordinate of `markers` within
/// ±[`COORDINATE_LIMIT_M`]. Markers not in the trial are skipped. Run it
/// on the values as read, before gaps are filled, so that the line named
/// is the one holding the value.
///
/// # Errors
/// [`GaitDataError::Implausible`] at the first offending sample.
pub fn check_marker_coordinates(trial: &Trial2d, markers: &[&str]) -> Result<()> {
    for name in markers {
        let Some(m) = trial.markers.get(*name) else { continue };
        for (axis, v) in [("PosX", &m.x_m), ("PosY", &m.y_m)] {
            for (k, &x) in v.iter().enumerate() {
                if x.abs() > COORDINATE_LIMIT_M {
                    return Err(implausible(Check {
                        path: trial.source.clone(),
                        line: line_of(trial, k),
                        column: format!("{name}.{axis}"),
                        what: "marker coordinate".into(),
                        value: x,
                        unit: "m",
                        lo: -COORDINATE_LIMIT_M,
                        hi: COORDINATE_LIMIT_M,
                        hint: "lengths in millimetres in a metre column, or a stray value".into(),
                    }));
                }
            }
        }
    }
    Ok(())
}

/// No jump of a marker of `markers` between two frames faster than
/// [`MARKER_SPEED_LIMIT_M_PER_S`] (frames with a missing sample are
/// skipped). Run it after gaps are filled: a gap of exact zeros is not a
/// jump.
///
/// # Errors
/// [`GaitDataError::Implausible`] at the frame ending the jump.
pub fn check_marker_speed(trial: &Trial2d, markers: &[&str]) -> Result<()> {
    for name in markers {
        let Some(m) = trial.markers.get(*name) else { continue };
        for k in 1..trial.len() {
            let dt = trial.time_s[k] - trial.time_s[k - 1];
            let d = (m.x_m[k] - m.x_m[k - 1]).hypot(m.y_m[k] - m.y_m[k - 1]);
            let speed = d / dt;
            if speed.is_finite() && speed > MARKER_SPEED_LIMIT_M_PER_S {
                return Err(implausible(Check {
                    path: trial.source.clone(),
                    line: line_of(trial, k),
                    column: format!("{name}.PosX/{name}.PosY"),
                    what: format!("marker speed from the previous frame ({d} m in {dt} s)"),
                    value: speed,
                    unit: "m/s",
                    lo: 0.0,
                    hi: MARKER_SPEED_LIMIT_M_PER_S,
                    hint: "a jump of the marker: a decimal slip, a swapped label or a cut value"
                        .into(),
                }));
            }
        }
    }
    Ok(())
}

/// The median distance between two markers over the frames where both are
/// present, checked against [`SEGMENT_LENGTH_RANGE_M`]; `what` names the
/// segment (`thigh (GTRO-LEK)`).
///
/// # Errors
/// [`GaitDataError::Implausible`] (line 0: a statistic of the columns).
pub fn check_segment_length(trial: &Trial2d, a: &str, b: &str, what: &str) -> Result<()> {
    let (Some(ma), Some(mb)) = (trial.markers.get(a), trial.markers.get(b)) else {
        return Ok(());
    };
    let mut d: Vec<f64> = (0..trial.len())
        .map(|k| (ma.x_m[k] - mb.x_m[k]).hypot(ma.y_m[k] - mb.y_m[k]))
        .filter(|v| v.is_finite())
        .collect();
    if d.is_empty() {
        return Ok(());
    }
    d.sort_by(f64::total_cmp);
    let median = d[d.len() / 2];
    let (lo, hi) = SEGMENT_LENGTH_RANGE_M;
    if !(lo..=hi).contains(&median) {
        let hint = if median > hi {
            "marker coordinates in cm or mm in a metre column?"
        } else {
            "two labels for one marker, or coordinates in a unit larger than the metre?"
        };
        return Err(implausible(Check {
            path: trial.source.clone(),
            line: 0,
            column: format!("{a}, {b}"),
            what: format!("median {what} length"),
            value: median,
            unit: "m",
            lo,
            hi,
            hint: hint.into(),
        }));
    }
    Ok(())
}

/// Every present force-plate value within [`FORCE_LIMIT_N`] (forces) and
/// [`MOMENT_LIMIT_NM`] (moment).
///
/// # Errors
/// [`GaitDataError::Implausible`] at the first offending sample.
pub fn check_force_plate(trial: &Trial2d) -> Result<()> {
    let Some(p) = &trial.force_plate else { return Ok(()) };
    for (column, v, limit, unit) in [
        ("force plate Fx", &p.fx_n, FORCE_LIMIT_N, "N"),
        ("force plate Fy", &p.fy_n, FORCE_LIMIT_N, "N"),
        ("force plate Mz", &p.mz_nm, MOMENT_LIMIT_NM, "N m"),
    ] {
        if let Some(k) = v.iter().position(|x| x.abs() > limit) {
            return Err(implausible(Check {
                path: trial.source.clone(),
                line: line_of(trial, k),
                column: column.into(),
                what: "ground reaction".into(),
                value: v[k],
                unit,
                lo: -limit,
                hi: limit,
                hint: "a stray value, or a unit other than N and N m".into(),
            }));
        }
    }
    Ok(())
}

/// The runs of at least `min_frames` consecutive frames in which `marker`
/// keeps exactly the same position (a marker frozen by the tracker, or a
/// copied value), as frame ranges.
pub fn frozen_runs(trial: &Trial2d, marker: &str, min_frames: usize) -> Vec<Range<usize>> {
    let Some(m) = trial.markers.get(marker) else { return Vec::new() };
    let same = |k: usize| {
        m.x_m[k].is_finite()
            && m.x_m[k].to_bits() == m.x_m[k - 1].to_bits()
            && m.y_m[k].to_bits() == m.y_m[k - 1].to_bits()
    };
    let mut out = Vec::new();
    let mut k = 1;
    while k < trial.len() {
        if !same(k) {
            k += 1;
            continue;
        }
        let start = k - 1;
        while k < trial.len() && same(k) {
            k += 1;
        }
        if k - start >= min_frames.max(2) {
            out.push(start..k);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;
    use std::path::PathBuf;

    use super::*;
    use crate::table::Marker2d;

    fn trial(step_s: f64, knee_x: Vec<f64>) -> Trial2d {
        let n = knee_x.len();
        let mut markers = BTreeMap::new();
        markers.insert("HIP".into(), Marker2d { x_m: vec![0.0; n], y_m: vec![0.9; n] });
        markers.insert("KNEE".into(), Marker2d { x_m: knee_x, y_m: vec![0.5; n] });
        Trial2d {
            source: PathBuf::from("t.txt"),
            time_s: (0..n).map(|k| k as f64 * step_s).collect(),
            row_lines: (2..n + 2).collect(),
            markers,
            force_plate: None,
            body_mass_kg: 70.0,
        }
    }

    #[test]
    fn time_in_milliseconds_is_refused() {
        let x = vec![0.0; 10];
        assert!((check_sampling_rate(&trial(0.01, x.clone())).unwrap() - 100.0).abs() < 1e-9);
        let e = check_sampling_rate(&trial(10.0, x)).unwrap_err();
        assert!(matches!(e, GaitDataError::Implausible { line: 3, .. }), "{e}");
        assert!(e.to_string().contains("milliseconds"), "{e}");
    }

    #[test]
    fn millimetres_and_jumps_are_refused() {
        let ok = trial(0.01, (0..10).map(|k| 0.01 * k as f64).collect());
        check_marker_coordinates(&ok, &["HIP", "KNEE"]).unwrap();
        check_marker_speed(&ok, &["HIP", "KNEE"]).unwrap();
        check_segment_length(&ok, "HIP", "KNEE", "thigh").unwrap();
        let mm = trial(0.01, vec![400.0; 10]);
        let e = check_marker_coordinates(&mm, &["KNEE"]).unwrap_err();
        assert!(matches!(e, GaitDataError::Implausible { line: 2, .. }), "{e}");
        let mut jump = ok.clone();
        jump.markers.get_mut("KNEE").unwrap().x_m[5] = 0.5;
        let e = check_marker_speed(&jump, &["KNEE"]).unwrap_err();
        assert!(matches!(e, GaitDataError::Implausible { line: 7, .. }), "{e}");
        let cm = trial(0.01, vec![40.0; 10]);
        let e = check_segment_length(&cm, "HIP", "KNEE", "thigh").unwrap_err();
        assert!(e.to_string().contains("median thigh length"), "{e}");
    }

    #[test]
    fn frozen_runs_are_found() {
        let mut x: Vec<f64> = (0..20).map(|k| 0.01 * k as f64).collect();
        for v in &mut x[5..12] {
            *v = 0.3;
        }
        let t = trial(0.01, x);
        assert_eq!(frozen_runs(&t, "KNEE", 5), vec![5..12]);
        assert!(frozen_runs(&t, "KNEE", 8).is_empty());
    }
}
