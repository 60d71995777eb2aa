//! The Chapter II pipeline that Chapters IV and V share: from a 2-D marker
//! trial to the hip-robot reference and its heel/toe kinematics.
//!
//! Subject dimensions from the walking trial (medians, thesis (2.1)-(2.6) in
//! their rotation-invariant form), 2-D marker IK by Levenberg–Marquardt
//! ((2.7)-(2.18)), alignment to the hip-robot coordinates with the lab origin
//! as height datum (§2.2.3: q1 is the hip height above the walking surface),
//! the §2.2.4 resampling (decimate by 3, not-a-knot splines), the robot's
//! Table X parameters with the subject's link lengths and foot, and the heel
//! and toe kinematics (2.19)-(2.22), `v = J q'` of `hiprobot-dynamics`.
//!
//! # Example
//! ```
//! use studies::pipeline::robot_reference;
//! use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
//! let trial =
//!     gait_data::readers::csu::read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG)?;
//! let mut trial = trial;
//! gait_data::gaps::fill_trial_gaps(&mut trial, &[], &gait_data::gaps::GapPolicy::default_for_markers())?;
//! let robot = robot_reference(&trial, "R")?;
//! assert_eq!(robot.heel_z_m.len(), robot.reference.time_s.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use gait_data::alignment::{AlignmentOptions, ReferenceTrajectories, align};
use gait_data::error::GaitDataError;
use gait_data::foot::RobotLeg;
use gait_data::ik::{
    IkMethod, IkSolution, InitialGuess, MarkerModel, WalkingDirection, solve_trial,
};
use gait_data::subject::{LegMarkers, SubjectDimensions};
use gait_data::table::Trial2d;
use hiprobot_dynamics::{DynamicsError, FootGeometry, HipRobotParams, LinkLengths};

/// Decimation factor of the §2.2.4 resampling.
pub const RESAMPLE_DECIMATION: usize = 3;

/// What can go wrong in the pipeline.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// Reading, IK, alignment or resampling failed.
    #[error(transparent)]
    GaitData(#[from] GaitDataError),
    /// The subject's dimensions do not make a valid robot.
    #[error(transparent)]
    Robot(#[from] DynamicsError),
}

/// A trial carried through the pipeline.
#[derive(Debug, Clone)]
pub struct RobotReference {
    /// Subject dimensions estimated from the walking trial.
    pub dimensions: SubjectDimensions,
    /// Walking direction detected from the markers.
    pub direction: WalkingDirection,
    /// Per-frame IK solution and residuals.
    pub ik: IkSolution,
    /// Reference q, q', q'' in the hip-robot coordinates (SI).
    pub reference: ReferenceTrajectories,
    /// The subject's leg in the robot frame (link lengths, foot).
    pub leg: RobotLeg,
    /// Table X robot with the subject's link lengths and foot.
    pub params: HipRobotParams,
    /// Heel height above the walking surface per reference sample (m).
    pub heel_z_m: Vec<f64>,
    /// Toe height above the walking surface per reference sample (m).
    pub toe_z_m: Vec<f64>,
    /// Heel horizontal velocity per sample (m/s).
    pub heel_vx_m_per_s: Vec<f64>,
    /// Toe horizontal velocity per sample (m/s).
    pub toe_vx_m_per_s: Vec<f64>,
}

/// Runs the pipeline on the `side` ("R" or "L") leg markers of `trial`
/// (gaps must already be filled).
///
/// # Errors
/// [`PipelineError`] from the step that failed.
pub fn robot_reference(trial: &Trial2d, side: &str) -> Result<RobotReference, PipelineError> {
    let markers = LegMarkers::from_trial(trial, side)?;
    let dimensions = SubjectDimensions::from_walking(&markers)?.dimensions;
    let direction = WalkingDirection::detect(&markers);
    let model = MarkerModel::new(&dimensions, direction)?;
    let ik =
        solve_trial(&model, &markers, &IkMethod::levenberg_marquardt(), InitialGuess::FromMarkers)?;
    let aligned = align(&ik, direction, AlignmentOptions::lab_origin())?;
    let reference = ReferenceTrajectories::from_aligned(&aligned, RESAMPLE_DECIMATION)?;
    let leg = RobotLeg::from_dimensions(&dimensions)?;
    let params = HipRobotParams::table_x(
        LinkLengths {
            thigh_m: leg.thigh_length_m,
            shank_m: leg.shank_length_m,
            foot_m: dimensions.foot_length_m,
        },
        FootGeometry {
            heel_distance_m: leg.foot.heel_distance_m,
            toe_distance_m: leg.foot.toe_distance_m,
            sole_height_m: leg.foot.sole_height_m,
        },
    )?;
    let n = reference.time_s.len();
    let mut out = RobotReference {
        dimensions,
        direction,
        ik,
        reference,
        leg,
        params,
        heel_z_m: Vec::with_capacity(n),
        toe_z_m: Vec::with_capacity(n),
        heel_vx_m_per_s: Vec::with_capacity(n),
        toe_vx_m_per_s: Vec::with_capacity(n),
    };
    for k in 0..n {
        let q = nalgebra::Vector4::from(out.reference.position(k));
        let qd = nalgebra::Vector4::from(out.reference.velocity(k));
        let f = hiprobot_dynamics::kinematics::foot_kinematics(&out.params, &q, &qd);
        out.heel_z_m.push(f.heel.z_m);
        out.toe_z_m.push(f.toe.z_m);
        out.heel_vx_m_per_s.push(f.heel.vx_m_per_s);
        out.toe_vx_m_per_s.push(f.toe.vx_m_per_s);
    }
    Ok(out)
}

/// [`robot_reference`] of a trial loaded by [`crate::trial::load`], whatever
/// its leg markers are called: a side prefix (`R`, `L`, none) is passed on,
/// other names (`--markers`, Winter's) are first copied to the model's
/// names `GTRO`, `LEK`, `LM`, `HEE`, `MT5`.
///
/// # Errors
/// As [`robot_reference`].
pub fn robot_reference_of(
    loaded: &crate::trial::LoadedTrial,
) -> Result<RobotReference, PipelineError> {
    if matches!(loaded.side_label.as_str(), "R" | "L" | "") {
        return robot_reference(&loaded.trial, &loaded.side_label);
    }
    robot_reference_named(&loaded.trial, &loaded.leg_markers)
}

/// [`robot_reference`] with the trial's own names of the five leg markers
/// in model order (greater trochanter, lateral knee, lateral malleolus,
/// heel, fifth metatarsal).
///
/// # Errors
/// As [`robot_reference`]; [`GaitDataError::MissingColumn`] for a name the
/// trial lacks.
pub fn robot_reference_named(
    trial: &Trial2d,
    names: &[String; 5],
) -> Result<RobotReference, PipelineError> {
    let mut renamed = trial.clone();
    renamed.markers.clear();
    for (from, to) in names.iter().zip(gait_data::subject::MARKER_NAMES) {
        renamed.markers.insert(to.to_owned(), trial.marker(from)?.clone());
    }
    robot_reference(&renamed, "")
}

/// The frames `frames` of a trial as a trial of their own (markers, force
/// plate, times and file lines).
pub fn slice_trial(trial: &Trial2d, frames: std::ops::Range<usize>) -> Trial2d {
    let cut = |v: &[f64]| v[frames.clone()].to_vec();
    Trial2d {
        source: trial.source.clone(),
        time_s: cut(&trial.time_s),
        row_lines: trial.row_lines.get(frames.clone()).map(<[usize]>::to_vec).unwrap_or_default(),
        markers: trial
            .markers
            .iter()
            .map(|(k, m)| {
                (k.clone(), gait_data::table::Marker2d { x_m: cut(&m.x_m), y_m: cut(&m.y_m) })
            })
            .collect(),
        force_plate: trial.force_plate.as_ref().map(|p| gait_data::table::ForcePlate2d {
            fx_n: cut(&p.fx_n),
            fy_n: cut(&p.fy_n),
            mz_nm: cut(&p.mz_nm),
        }),
        body_mass_kg: trial.body_mass_kg,
    }
}

/// Heel and toe kinematics of a trial with marker gaps left unfilled
/// ([`crate::trial::complete_segments`]): the pipeline
/// ([`robot_reference_of`]) on each complete segment of at least
/// `min_frames` frames separately, its heel and toe series written at the
/// segment's frames, NaN elsewhere; the time base is the trial's. The
/// subject's dimensions are estimated per segment. Returns the series
/// `[heel z, toe z, heel vx, toe vx]` with the reference of the longest
/// segment (for its IK residuals).
///
/// # Errors
/// As [`robot_reference_of`], for a segment; [`GaitDataError::TooFewSamples`]
/// when no segment is long enough.
pub fn segmented_foot_kinematics(
    loaded: &crate::trial::LoadedTrial,
    min_frames: usize,
) -> Result<([Vec<f64>; 4], RobotReference), PipelineError> {
    let n = loaded.trial.len();
    let mut out: [Vec<f64>; 4] = std::array::from_fn(|_| vec![f64::NAN; n]);
    let mut longest: Option<(usize, RobotReference)> = None;
    for seg in crate::trial::complete_segments(loaded) {
        if seg.len() < min_frames {
            continue;
        }
        let part = crate::trial::LoadedTrial {
            trial: slice_trial(&loaded.trial, seg.clone()),
            ..loaded.clone()
        };
        let r = robot_reference_of(&part)?;
        if r.heel_z_m.len() != seg.len() {
            return Err(GaitDataError::LengthMismatch {
                what: "robot reference of a complete segment".into(),
                expected: seg.len(),
                found: r.heel_z_m.len(),
            }
            .into());
        }
        for (series, v) in
            out.iter_mut().zip([&r.heel_z_m, &r.toe_z_m, &r.heel_vx_m_per_s, &r.toe_vx_m_per_s])
        {
            series[seg.clone()].copy_from_slice(v);
        }
        if longest.as_ref().is_none_or(|(len, _)| seg.len() > *len) {
            longest = Some((seg.len(), r));
        }
    }
    let (_, reference) = longest.ok_or(GaitDataError::TooFewSamples {
        what: "frames of a complete marker segment".into(),
        required: min_frames,
        found: 0,
    })?;
    Ok((out, reference))
}

/// Treadmill belt surface velocity (m/s), which the files do not record:
/// the median horizontal velocity of the lower contact point (heel or toe)
/// over the samples where the vertical GRF exceeds `min_force_n`; 0 when
/// there are none. Missing (non-finite) samples are skipped.
pub fn belt_surface_velocity(
    heel_z_m: &[f64],
    toe_z_m: &[f64],
    heel_vx_m_per_s: &[f64],
    toe_vx_m_per_s: &[f64],
    vertical_grf_n: &[f64],
    min_force_n: f64,
) -> f64 {
    let mut v: Vec<f64> = (0..vertical_grf_n.len())
        .filter(|&i| vertical_grf_n[i] > min_force_n)
        .map(|i| if heel_z_m[i] <= toe_z_m[i] { heel_vx_m_per_s[i] } else { toe_vx_m_per_s[i] })
        .filter(|v| v.is_finite())
        .collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Thesis §4.4's remedy for a non-level marker set: the height (m) by which
/// the heel must be lowered to be level with the toe when the foot is flat.
/// It is the median of `heel_z_m - toe_z_m` over the middle third of every
/// complete stance (vertical GRF above `stance_level_n`, not cut by the start
/// or end of the record, at least 6 samples; missing samples skipped); 0
/// when there is no such stance.
/// The same rule as `reproduce chapter4`'s `*-leveled` datasets.
pub fn heel_leveling_offset(
    heel_z_m: &[f64],
    toe_z_m: &[f64],
    vertical_grf_n: &[f64],
    stance_level_n: f64,
) -> f64 {
    let n = vertical_grf_n.len().min(heel_z_m.len()).min(toe_z_m.len());
    let mut d = Vec::new();
    let mut i = 0;
    while i < n {
        if vertical_grf_n[i] > stance_level_n {
            let start = i;
            while i < n && vertical_grf_n[i] > stance_level_n {
                i += 1;
            }
            let len = i - start;
            if start > 0 && i < n && len >= 6 {
                d.extend(
                    (start + len / 3..start + 2 * len / 3)
                        .map(|k| heel_z_m[k] - toe_z_m[k])
                        .filter(|x| x.is_finite()),
                );
            }
        } else {
            i += 1;
        }
    }
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied().unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::events::EVENT_LEVEL_N;

    #[test]
    fn belt_velocity_is_the_median_of_the_lower_point_under_load() {
        // Samples 0-2 loaded; the heel is lower at 0 and 1, the toe at 2.
        let heel_z = [0.0, 0.0, 0.1, 0.0];
        let toe_z = [0.1, 0.1, 0.0, 0.1];
        let heel_vx = [-1.0, -0.9, 5.0, 9.0];
        let toe_vx = [7.0, 7.0, -1.1, 9.0];
        let grf = [600.0, 650.0, 700.0, 10.0];
        let v = belt_surface_velocity(&heel_z, &toe_z, &heel_vx, &toe_vx, &grf, 300.0);
        assert!((v - (-1.0)).abs() < 1e-15, "median of -1.0, -0.9, -1.1 is -1.0, got {v}");
        assert!(
            belt_surface_velocity(&heel_z, &toe_z, &heel_vx, &toe_vx, &grf, 1e4).abs() < 1e-300
        );
    }

    #[test]
    fn leveling_offset_is_the_median_mid_stance_heel_over_toe_height() {
        // Two complete stances of 9 samples (middle thirds: 3 samples each,
        // heel 30, 31, 32 mm and 33, 34, 90 mm above the toe) and one stance
        // cut by the end of the record (ignored). Median of the six: 33 mm.
        let mut grf = vec![0.0; 30];
        let mut heel = vec![0.2; 30];
        let toe = vec![0.1; 30];
        let mids = [[0.030, 0.031, 0.032], [0.033, 0.034, 0.090]];
        for (s, start) in [2usize, 14].into_iter().enumerate() {
            for k in start..start + 9 {
                grf[k] = 600.0;
                heel[k] = 0.1 + 0.5;
            }
            for (j, d) in mids[s].iter().enumerate() {
                heel[start + 3 + j] = 0.1 + d;
            }
        }
        for k in 26..30 {
            grf[k] = 600.0;
            heel[k] = 0.1 + 0.5;
        }
        let off = heel_leveling_offset(&heel, &toe, &grf, EVENT_LEVEL_N);
        assert!((off - 0.033).abs() < 1e-12, "got {off}");
        assert!(heel_leveling_offset(&heel, &toe, &[0.0; 30], EVENT_LEVEL_N).abs() < 1e-300);
    }
}
