//! `gait-data`: gait-lab data readers, splines, inverse kinematics and
//! dynamics producing robot-frame reference trajectories (thesis Ch. II).
//!
//! **Status: under construction.** Modules whose doc says "not implemented
//! yet" are placeholders.

pub mod data_dirs;

// Readers, gaps, events, filtering, inverse dynamics.
pub mod error;
pub mod events;
pub mod filter;
pub mod gaps;
pub mod inverse_dynamics;
pub mod readers;
pub mod table;

// Splines, resampling, subject dimensions, IK, alignment, foot kinematics.
pub mod alignment;
pub mod foot;
pub mod ik;
pub mod resample;
pub mod spline;
pub mod subject;
