//! The five leg markers of thesis §2.2.1 and the subject dimensions
//! (2.1)-(2.6) computed from them.
//!
//! # Markers and frame
//! [`LegMarkers`] holds the greater trochanter (GTRO), lateral epicondyle
//! (LEK), lateral malleolus (LM), heel (HEE) and fifth metatarsal head (MT5)
//! of one leg, in the sagittal plane of the lab: `x` horizontal along the
//! walkway, `z` up, metres. (The CSU and Winter files call the vertical axis
//! `y`; it is the thesis' `z`.) The thesis used the left leg, our data sets
//! the right one; the 2-D model does not care which.
//!
//! # Dimensions
//! [`SubjectDimensions`] are `l2` thigh (GTRO–LEK), `l3` shank (LEK–LM), `l4`
//! foot (HEE–MT5), `aT` ankle to toe (LM–MT5), `aH` ankle to heel (LM–HEE),
//! `ah` ankle height above the heel–toe line.
//!
//! - [`SubjectDimensions::from_standing`] applies (2.1)-(2.6) as printed to
//!   every frame of a standing trial and takes the median.
//! - [`SubjectDimensions::from_walking`] is for recordings without a
//!   standing trial (the bundled CSU trial). It uses rotation-invariant
//!   forms: (2.1), (2.2), (2.4), (2.5) are distances already; (2.3)
//!   `l4 = MT5x - HEEx` becomes the distance `|MT5 - HEE|`, and (2.6)
//!   `ah = LMz - (MT5z + HEEz)/2` becomes the perpendicular distance of LM
//!   from the line through HEE and MT5. Both equal the printed forms when
//!   the foot is level, and do not change as the foot rotates during
//!   walking. Each dimension is the **median** over all frames; the spread
//!   (MAD, IQR, range) is reported in [`DimensionSpread`], because skin
//!   motion over the trochanter and the knee makes `l2` and `l3` vary by a
//!   centimetre or more during a stride.
//!
//! # References
//! - Thesis §2.2.1, eqs. (2.1)-(2.6), Figure 4.

use serde::Serialize;

use crate::error::GaitDataError;
use crate::table::Trial2d;

/// One sagittal point `[x, z]` (m).
pub type Point2 = [f64; 2];

/// The five leg markers at one frame, `[x, z]` in metres (lab frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LegMarkerFrame {
    /// Greater trochanter (the model's hip joint).
    pub gtro: Point2,
    /// Lateral femoral epicondyle (knee joint).
    pub lek: Point2,
    /// Lateral malleolus (ankle joint).
    pub lm: Point2,
    /// Heel.
    pub hee: Point2,
    /// Fifth metatarsal head (the model's toe).
    pub mt5: Point2,
}

impl LegMarkerFrame {
    /// The markers in model order: hip, knee, ankle, heel, toe (the order of
    /// thesis (2.13)-(2.17)).
    pub fn as_array(&self) -> [Point2; 5] {
        [self.gtro, self.lek, self.lm, self.hee, self.mt5]
    }
}

/// Names of the five markers in model order, without the side prefix.
pub const MARKER_NAMES: [&str; 5] = ["GTRO", "LEK", "LM", "HEE", "MT5"];

/// A recording of the five leg markers: times and one [`LegMarkerFrame`] per
/// frame, without missing samples.
#[derive(Debug, Clone, PartialEq)]
pub struct LegMarkers {
    /// Time of each frame (s), strictly increasing.
    pub time_s: Vec<f64>,
    /// Markers at each frame.
    pub frames: Vec<LegMarkerFrame>,
}

impl LegMarkers {
    /// Takes the markers `{side}GTRO`, `{side}LEK`, `{side}LM`, `{side}HEE` and
    /// `{side}MT5` of a [`Trial2d`] (`side` is `"R"` or `"L"`; the trial's `y`
    /// is the vertical `z`). Gaps must have been filled before (see
    /// `crate::gaps`).
    ///
    /// # Errors
    /// [`GaitDataError::MissingColumn`] when a marker is absent and
    /// [`GaitDataError::MissingSample`] at the first NaN, naming the marker,
    /// file line and time.
    pub fn from_trial(trial: &Trial2d, side: &str) -> Result<Self, GaitDataError> {
        let names: [String; 5] = MARKER_NAMES.map(|m| format!("{side}{m}"));
        Self::from_trial_named(trial, &names.each_ref().map(String::as_str))
    }

    /// Like [`LegMarkers::from_trial`] with the trial's own names of the five
    /// markers in model order GTRO, LEK, LM, HEE, MT5 (e.g. Winter's
    /// `["gtro_hip", "lek_knee", "lm_ankle", "heel", "mt5"]`).
    ///
    /// # Errors
    /// As [`LegMarkers::from_trial`].
    pub fn from_trial_named(trial: &Trial2d, names: &[&str; 5]) -> Result<Self, GaitDataError> {
        let mut tracks = Vec::with_capacity(5);
        for full in names {
            let marker = trial.markers.get(*full).ok_or_else(|| GaitDataError::MissingColumn {
                path: trial.source.clone(),
                line: 0,
                column: (*full).to_owned(),
            })?;
            for (k, (x, z)) in marker.x_m.iter().zip(&marker.y_m).enumerate() {
                if !(x.is_finite() && z.is_finite()) {
                    return Err(GaitDataError::MissingSample {
                        path: trial.source.clone(),
                        line: trial.row_lines.get(k).copied().unwrap_or(0),
                        column: (*full).to_owned(),
                        time_s: trial.time_s[k],
                    });
                }
            }
            tracks.push(marker);
        }
        let frames = (0..trial.len())
            .map(|k| {
                let p = |i: usize| [tracks[i].x_m[k], tracks[i].y_m[k]];
                LegMarkerFrame { gtro: p(0), lek: p(1), lm: p(2), hee: p(3), mt5: p(4) }
            })
            .collect();
        Ok(Self { time_s: trial.time_s.clone(), frames })
    }

    /// Like [`LegMarkers::from_trial`], but frames where any of the five
    /// markers is missing are left out instead of being an error; returns
    /// the markers and the indices of the trial frames that were dropped.
    /// Frame-by-frame IK does not need a uniform time base, and the splines
    /// of `crate::resample` accept non-uniform sites.
    ///
    /// # Errors
    /// [`GaitDataError::MissingColumn`] when a marker is absent.
    pub fn from_trial_complete_frames(
        trial: &Trial2d,
        side: &str,
    ) -> Result<(Self, Vec<usize>), GaitDataError> {
        let mut tracks = Vec::with_capacity(5);
        for name in MARKER_NAMES {
            let full = format!("{side}{name}");
            let marker = trial.markers.get(&full).ok_or_else(|| GaitDataError::MissingColumn {
                path: trial.source.clone(),
                line: 0,
                column: format!("{full}.PosX"),
            })?;
            tracks.push(marker);
        }
        let mut time_s = Vec::new();
        let mut frames = Vec::new();
        let mut dropped = Vec::new();
        for k in 0..trial.len() {
            let p = |i: usize| [tracks[i].x_m[k], tracks[i].y_m[k]];
            let f = LegMarkerFrame { gtro: p(0), lek: p(1), lm: p(2), hee: p(3), mt5: p(4) };
            if f.as_array().iter().flatten().all(|v| v.is_finite()) {
                time_s.push(trial.time_s[k]);
                frames.push(f);
            } else {
                dropped.push(k);
            }
        }
        Ok((Self { time_s, frames }, dropped))
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True when there are no frames.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}

/// The six subject dimensions of thesis §2.2.1 (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SubjectDimensions {
    /// Thigh length `l2`: hip (GTRO) to knee (LEK), eq. (2.1) (m).
    pub thigh_length_m: f64,
    /// Shank length `l3`: knee (LEK) to ankle (LM), eq. (2.2) (m).
    pub shank_length_m: f64,
    /// Foot length `l4`: heel (HEE) to toe (MT5), eq. (2.3) (m).
    pub foot_length_m: f64,
    /// Ankle to toe `aT`: LM to MT5, eq. (2.4) (m).
    pub ankle_to_toe_m: f64,
    /// Ankle to heel `aH`: LM to HEE, eq. (2.5) (m).
    pub ankle_to_heel_m: f64,
    /// Ankle height `ah` above the heel–toe line, eq. (2.6) (m), positive.
    pub ankle_height_m: f64,
}

/// Spread of one dimension over the frames it was computed from (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DimensionSpread {
    /// Median (the value used).
    pub median_m: f64,
    /// Median absolute deviation from the median, unscaled (m).
    pub mad_m: f64,
    /// Interquartile range (75th minus 25th percentile, linear interpolation) (m).
    pub iqr_m: f64,
    /// Smallest per-frame value (m).
    pub min_m: f64,
    /// Largest per-frame value (m).
    pub max_m: f64,
}

/// How a [`SubjectEstimate`] was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DimensionMethod {
    /// (2.1)-(2.6) as printed, median over a standing trial.
    Standing,
    /// Rotation-invariant forms, median over a walking trial.
    WalkingMedian,
}

/// Subject dimensions with the per-dimension spread and the method used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SubjectEstimate {
    /// The dimensions (medians).
    pub dimensions: SubjectDimensions,
    /// Spread of `l2`, `l3`, `l4`, `aT`, `aH`, `ah` in that order.
    pub spread: [DimensionSpread; 6],
    /// Frames used.
    pub frames: usize,
    /// Method.
    pub method: DimensionMethod,
}

/// Names of the six dimensions in the order of [`SubjectEstimate::spread`].
pub const DIMENSION_NAMES: [&str; 6] = ["l2", "l3", "l4", "aT", "aH", "ah"];

fn distance(a: Point2, b: Point2) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

impl SubjectDimensions {
    /// Thesis eqs. (2.1)-(2.6) as printed, for one frame of a standing trial
    /// with the subject facing +x (`l4 = MT5x - HEEx` is then positive).
    pub fn standing_frame(m: &LegMarkerFrame) -> Self {
        Self {
            thigh_length_m: distance(m.gtro, m.lek), // (2.1)
            shank_length_m: distance(m.lek, m.lm),   // (2.2)
            foot_length_m: m.mt5[0] - m.hee[0],      // (2.3)
            ankle_to_toe_m: distance(m.lm, m.mt5),   // (2.4)
            ankle_to_heel_m: distance(m.lm, m.hee),  // (2.5)
            ankle_height_m: m.lm[1] - 0.5 * (m.mt5[1] + m.hee[1]), // (2.6)
        }
    }

    /// The rotation-invariant forms used for walking trials (see the module
    /// docs): `l4 = |MT5 - HEE|` and `ah` = distance of LM from the HEE–MT5
    /// line; the other four as (2.1), (2.2), (2.4), (2.5).
    pub fn walking_frame(m: &LegMarkerFrame) -> Self {
        let foot = [m.mt5[0] - m.hee[0], m.mt5[1] - m.hee[1]];
        let l4 = foot[0].hypot(foot[1]);
        let w = [m.lm[0] - m.hee[0], m.lm[1] - m.hee[1]];
        let ah = (foot[0] * w[1] - foot[1] * w[0]).abs() / l4;
        Self {
            thigh_length_m: distance(m.gtro, m.lek),
            shank_length_m: distance(m.lek, m.lm),
            foot_length_m: l4,
            ankle_to_toe_m: distance(m.lm, m.mt5),
            ankle_to_heel_m: distance(m.lm, m.hee),
            ankle_height_m: ah,
        }
    }

    /// Dimensions from a standing trial: (2.1)-(2.6) per frame, median over
    /// the frames, with the spread.
    ///
    /// # Errors
    /// [`GaitDataError::TooFewSamples`] for an empty recording and
    /// [`GaitDataError::InvalidParameter`] when the result is not a valid
    /// leg (see [`SubjectDimensions::validate`]).
    pub fn from_standing(markers: &LegMarkers) -> Result<SubjectEstimate, GaitDataError> {
        estimate(markers, Self::standing_frame, DimensionMethod::Standing)
    }

    /// Dimensions from a walking trial (robust statistics; see the module
    /// docs).
    ///
    /// # Errors
    /// As [`SubjectDimensions::from_standing`].
    pub fn from_walking(markers: &LegMarkers) -> Result<SubjectEstimate, GaitDataError> {
        estimate(markers, Self::walking_frame, DimensionMethod::WalkingMedian)
    }

    /// The dimensions in the order of [`DIMENSION_NAMES`].
    pub fn as_array(&self) -> [f64; 6] {
        [
            self.thigh_length_m,
            self.shank_length_m,
            self.foot_length_m,
            self.ankle_to_toe_m,
            self.ankle_to_heel_m,
            self.ankle_height_m,
        ]
    }

    /// Checks that every dimension is finite and positive and that
    /// `ah < min(aH, aT)`, so that the foot points of (2.16)-(2.17) and the
    /// `acos(ah/aH)`, `acos(ah/aT)` of (2.19)-(2.22) exist.
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] naming the dimension.
    pub fn validate(&self) -> Result<(), GaitDataError> {
        for (name, v) in DIMENSION_NAMES.iter().zip(self.as_array()) {
            if !(v.is_finite() && v > 0.0) {
                return Err(GaitDataError::InvalidParameter {
                    parameter: name,
                    value: v,
                    reason: "subject dimensions must be finite and positive".into(),
                });
            }
        }
        if self.ankle_height_m >= self.ankle_to_heel_m.min(self.ankle_to_toe_m) {
            return Err(GaitDataError::InvalidParameter {
                parameter: "ah",
                value: self.ankle_height_m,
                reason: format!(
                    "the ankle height must be below aH = {} m and aT = {} m",
                    self.ankle_to_heel_m, self.ankle_to_toe_m
                ),
            });
        }
        Ok(())
    }
}

fn estimate(
    markers: &LegMarkers,
    per_frame: fn(&LegMarkerFrame) -> SubjectDimensions,
    method: DimensionMethod,
) -> Result<SubjectEstimate, GaitDataError> {
    if markers.is_empty() {
        return Err(GaitDataError::TooFewSamples {
            what: "marker frames for the subject dimensions".into(),
            required: 1,
            found: 0,
        });
    }
    let values: Vec<[f64; 6]> = markers.frames.iter().map(|m| per_frame(m).as_array()).collect();
    let spread: [DimensionSpread; 6] = std::array::from_fn(|j| {
        let column: Vec<f64> = values.iter().map(|v| v[j]).collect();
        spread_of(&column)
    });
    let d = SubjectDimensions {
        thigh_length_m: spread[0].median_m,
        shank_length_m: spread[1].median_m,
        foot_length_m: spread[2].median_m,
        ankle_to_toe_m: spread[3].median_m,
        ankle_to_heel_m: spread[4].median_m,
        ankle_height_m: spread[5].median_m,
    };
    d.validate()?;
    Ok(SubjectEstimate { dimensions: d, spread, frames: markers.len(), method })
}

/// Quantile `p` in `[0, 1]` of sorted data, linear interpolation between
/// order statistics (NumPy's default, MATLAB `quantile` differs slightly).
fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let pos = p * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (pos - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Median, MAD, IQR and range of non-empty data.
pub(crate) fn spread_of(values: &[f64]) -> DimensionSpread {
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    let median = quantile_sorted(&s, 0.5);
    let mut dev: Vec<f64> = s.iter().map(|v| (v - median).abs()).collect();
    dev.sort_by(f64::total_cmp);
    DimensionSpread {
        median_m: median,
        mad_m: quantile_sorted(&dev, 0.5),
        iqr_m: quantile_sorted(&s, 0.75) - quantile_sorted(&s, 0.25),
        min_m: s[0],
        max_m: s[s.len() - 1],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_of_known_data() {
        let s = spread_of(&[5.0, 1.0, 3.0, 2.0, 4.0]);
        assert!((s.median_m - 3.0).abs() < 1e-15);
        assert!((s.mad_m - 1.0).abs() < 1e-15);
        assert!((s.iqr_m - 2.0).abs() < 1e-15); // 4 - 2 (NumPy linear)
        assert!((s.min_m - 1.0).abs() < 1e-15 && (s.max_m - 5.0).abs() < 1e-15);
        let even = spread_of(&[1.0, 2.0, 3.0, 10.0]);
        assert!((even.median_m - 2.5).abs() < 1e-15);
    }
}
