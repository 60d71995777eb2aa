//! The typed `summary.json` of a Chapter II run, and the solver
//! comparison of `ik.json`.

use gait_data::ik::WalkingDirection;
use gait_data::subject::SubjectDimensions;
use serde::Serialize;

use crate::Diagnostic;

/// One solver's run over the whole trial, for the comparison in `ik.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolverRun {
    /// The solver.
    pub method: &'static str,
    /// RMS residual over markers and frames (m).
    pub rms_residual_m: f64,
    /// RMS residual per marker (m).
    pub rms_per_marker_m: [f64; 5],
    /// Cost evaluations over all frames.
    pub total_evaluations: usize,
    /// Frames that stopped at a limit.
    pub unconverged_frames: usize,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Largest |q - q_LM| per coordinate (angles modulo 2π).
    pub max_abs_difference_from_lm: [f64; 5],
}

/// `summary.json` of Chapter II.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The trial file.
    pub input: String,
    /// Body mass (kg).
    pub body_mass_kg: f64,
    /// Frames of the reference trajectories.
    pub frames: usize,
    /// Leg: `R`, `L`, `named` or `Winter`.
    pub side: String,
    /// Walking direction.
    pub walking_direction: WalkingDirection,
    /// Heel-strike strides processed (free of unfilled gaps).
    pub strides: usize,
    /// Toe-off strides free of unfilled gaps.
    pub strides_toe_off_to_toe_off: usize,
    /// Heel-strike strides left out for an unfilled marker gap.
    pub strides_excluded: usize,
    /// Numbers (from 1, among all heel-strike strides of the trial) of the
    /// strides processed, in the order of the per-stride values.
    pub strides_used: Vec<usize>,
    /// IK RMS residual (m).
    pub ik_rms_residual_m: f64,
    /// IK RMS residual per marker (m).
    pub ik_rms_per_marker_m: [f64; 5],
    /// Marker order of the per-marker values.
    pub ik_marker_order: [&'static str; 5],
    /// The IK solver used.
    pub ik_solver: &'static str,
    /// Decimation factor.
    pub decimation_factor: usize,
    /// Marker samples gap-filled.
    pub gap_samples_filled: usize,
    /// Marker samples left missing (gaps too long or at the edge).
    pub gap_samples_unfilled: usize,
    /// Frame ranges `[start, end)` processed.
    pub segments: Vec<[usize; 2]>,
    /// Subject dimensions.
    pub dimensions: SubjectDimensions,
    /// Knee flexion range (deg).
    pub knee_angle_range_deg: [f64; 2],
    /// Peak knee extensor moment (N m/kg); `"not computed: ..."` in
    /// `summary.json` without inverse dynamics.
    #[serde(serialize_with = "crate::report::none_without_kinetics")]
    pub knee_peak_extensor_moment_n_m_per_kg: Option<f64>,
    /// RMS of IK (−q3) minus `leg2d` knee angle (deg); `"not computed:
    /// ..."` in `summary.json` without inverse dynamics.
    #[serde(serialize_with = "crate::report::none_without_kinetics")]
    pub knee_angle_rms_difference_ik_vs_leg2d_deg: Option<f64>,
    /// Knee net work of each processed stride, over its closed window (J/kg).
    pub knee_net_work_per_stride_j_per_kg: Vec<f64>,
    /// Whether the CC stride (Figure 3) was processed.
    pub cc_stride_processed: bool,
    /// What the run left out or found doubtful.
    pub diagnostics: Vec<Diagnostic>,
    /// The blocks of a whole-record run of a long trial
    /// ([`super::run_into`]), each processed on its own; empty (and left
    /// out of `summary.json`) for a run at once.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub blocks: Vec<BlockOut>,
}

/// One block of a whole-record run in blocks ([`super::run_into`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BlockOut {
    /// First and last heel-strike stride of the block (the record's
    /// numbers, from 1).
    pub strides: [usize; 2],
    /// Strides of the block processed.
    pub strides_processed: usize,
    /// The record's frames `[start, end)` its IK ran on (first and last
    /// segment).
    pub frames: [usize; 2],
    /// The block's subject dimensions (medians over its frames).
    pub dimensions: SubjectDimensions,
    /// Its IK RMS residual (m).
    pub ik_rms_residual_m: f64,
}
