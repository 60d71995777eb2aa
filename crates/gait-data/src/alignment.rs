//! Alignment of the IK solution with the hip-robot coordinates (thesis
//! §2.2.3), and the robot-frame reference trajectories with velocities and
//! accelerations (§2.2.4).
//!
//! # The map
//! The IK of `crate::ik` gives `[hip_x, hip_z, hip_rot, knee_rot, foot_rot]`
//! in the lab frame. The robot frame (`crate::foot`: x forward, z up) keeps
//! only what the hip robot can do, so **the hip's horizontal motion is
//! discarded** (thesis: "to match the constraints of the robot"):
//!
//! | walking direction in the lab | `q1` | `q2` | `q3` | `q4` |
//! |---|---|---|---|---|
//! | toward +x (thesis AB01)      | `hip_z - datum` | `hip_rot` | `knee_rot` | `foot_rot` |
//! | toward -x                     | `hip_z - datum` | `π - hip_rot` | `-knee_rot` | `-foot_rot` |
//!
//! The second row is the mirror image `x → -x` of the lab: absolute angles
//! `θ` become `π - θ`, relative angles change sign, and the foot's `+ah`
//! becomes the robot's `-ah`, so both directions give the same robot
//! trajectories. The angles are then shifted by whole turns so that the
//! first frame is nearest to standing (`q2 = -π/2`, `q3 = 0`, `q4 = π/2`);
//! the IK's warm start keeps them continuous from there.
//!
//! `datum` is the height of the robot's `q1 = 0` in the lab's vertical axis
//! ([`AlignmentOptions::vertical_datum_m`]); with 0, `q1` is the hip height
//! above the lab origin (the treadmill belt surface for the CSU data), and
//! the heel and toe heights of `crate::foot` are marker heights above it.
//!
//! # Departure from the thesis
//! The thesis negates every IK coordinate of its +x walker and, for the -x
//! walkers, negates the hip height and adds π to the hip angle, to reach its
//! Figure 6 frame. That frame is the vertical mirror image of the z-up frame
//! this workspace uses (docs/thesis-reading.md; `hiprobot-dynamics`), so here the +x
//! walker needs no change and the -x walker the mirror above. The thesis'
//! `-q1` (hip height measured downward) is `-(q1 + datum)` here.
//!
//! # References
//! - Thesis §2.2.3 (coordinate system alignment), §2.2.4, Figure 7.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use serde::Serialize;

use crate::error::GaitDataError;
use crate::foot::RobotCoordinates;
use crate::ik::{IkCoordinates, IkSolution, WalkingDirection};
use crate::resample::{ResampledSignal, resample_signal};
use crate::subject::{LegMarkerFrame, Point2};

/// Options of [`align`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AlignmentOptions {
    /// Lab height of the robot's `q1 = 0` (m).
    pub vertical_datum_m: f64,
}

impl AlignmentOptions {
    /// `q1` measured from the lab's vertical origin (datum 0 m).
    pub fn lab_origin() -> Self {
        Self { vertical_datum_m: 0.0 }
    }
}

/// The standing posture the angles are unwrapped toward (rad): `q2 = -π/2`,
/// `q3 = 0`, `q4 = π/2`.
pub const STANDING_ANGLES_RAD: [f64; 3] = [-FRAC_PI_2, 0.0, FRAC_PI_2];

/// One frame of §2.2.3 without unwrapping: the table in the module docs.
pub fn align_frame(
    q: &IkCoordinates,
    direction: WalkingDirection,
    datum_m: f64,
) -> RobotCoordinates {
    match direction {
        WalkingDirection::PositiveX => [q[1] - datum_m, q[2], q[3], q[4]],
        WalkingDirection::NegativeX => [q[1] - datum_m, PI - q[2], -q[3], -q[4]],
    }
}

/// The measured markers of one frame in the robot frame: relative to the
/// hip's horizontal position `hip_x_m` (lab), mirrored for a -x walker,
/// heights relative to the datum. Order: GTRO, LEK, LM, HEE, MT5.
pub fn markers_in_robot_frame(
    m: &LegMarkerFrame,
    hip_x_m: f64,
    direction: WalkingDirection,
    datum_m: f64,
) -> [Point2; 5] {
    let sign = match direction {
        WalkingDirection::PositiveX => 1.0,
        WalkingDirection::NegativeX => -1.0,
    };
    m.as_array().map(|p| [sign * (p[0] - hip_x_m), p[1] - datum_m])
}

/// Robot-frame joint trajectories of a whole trial (positions only).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlignedTrajectory {
    /// Time of each frame (s).
    pub time_s: Vec<f64>,
    /// `[q1, q2, q3, q4]` per frame (m, rad, rad, rad).
    pub q: Vec<RobotCoordinates>,
    /// The lab's horizontal hip position that was discarded (m), per frame.
    pub discarded_hip_x_m: Vec<f64>,
    /// Direction of walking in the lab.
    pub direction: WalkingDirection,
    /// Options used.
    pub options: AlignmentOptions,
}

/// Aligns a whole IK solution (thesis §2.2.3): [`align_frame`] for every
/// frame, then each angle shifted by the whole number of turns that brings
/// the first frame nearest to [`STANDING_ANGLES_RAD`].
///
/// # Errors
/// [`GaitDataError::TooFewSamples`] for an empty solution.
pub fn align(
    ik: &IkSolution,
    direction: WalkingDirection,
    options: AlignmentOptions,
) -> Result<AlignedTrajectory, GaitDataError> {
    let Some(first) = ik.frames.first() else {
        return Err(GaitDataError::TooFewSamples {
            what: "IK frames to align".into(),
            required: 1,
            found: 0,
        });
    };
    let q0 = align_frame(&first.q, direction, options.vertical_datum_m);
    let shift: [f64; 3] =
        std::array::from_fn(|j| TAU * ((STANDING_ANGLES_RAD[j] - q0[j + 1]) / TAU).round());
    let q = ik
        .frames
        .iter()
        .map(|f| {
            let a = align_frame(&f.q, direction, options.vertical_datum_m);
            [a[0], a[1] + shift[0], a[2] + shift[1], a[3] + shift[2]]
        })
        .collect();
    Ok(AlignedTrajectory {
        time_s: ik.time_s.clone(),
        q,
        discarded_hip_x_m: ik.frames.iter().map(|f| f.q[0]).collect(),
        direction,
        options,
    })
}

/// Robot-frame reference trajectories with velocities and accelerations at
/// the original sampling times (thesis §2.2.4, Figure 7).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceTrajectories {
    /// Sampling times (s).
    pub time_s: Vec<f64>,
    /// `q1 .. q4`, each with position, velocity and acceleration.
    pub joints: [ResampledSignal; 4],
    /// The decimation factor used.
    pub decimation_factor: usize,
}

impl ReferenceTrajectories {
    /// Thesis §2.2.4 on an aligned trajectory: keep every `factor`-th
    /// sample, spline, evaluate `q`, `q'`, `q''` at every original time.
    ///
    /// # Errors
    /// Those of [`resample_signal`].
    pub fn from_aligned(aligned: &AlignedTrajectory, factor: usize) -> Result<Self, GaitDataError> {
        let channel = |j: usize| -> Result<ResampledSignal, GaitDataError> {
            let v: Vec<f64> = aligned.q.iter().map(|q| q[j]).collect();
            resample_signal(&aligned.time_s, &v, factor)
        };
        Ok(Self {
            time_s: aligned.time_s.clone(),
            joints: [channel(0)?, channel(1)?, channel(2)?, channel(3)?],
            decimation_factor: factor,
        })
    }

    /// Positions `[q1..q4]` at frame `k`.
    pub fn position(&self, k: usize) -> RobotCoordinates {
        std::array::from_fn(|j| self.joints[j].position[k])
    }

    /// Velocities at frame `k` (m/s, rad/s).
    pub fn velocity(&self, k: usize) -> RobotCoordinates {
        std::array::from_fn(|j| self.joints[j].velocity[k])
    }

    /// Accelerations at frame `k` (m/s², rad/s²).
    pub fn acceleration(&self, k: usize) -> RobotCoordinates {
        std::array::from_fn(|j| self.joints[j].acceleration[k])
    }
}
