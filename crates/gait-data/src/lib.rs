//! `gait-data`: gait-lab data readers, splines, inverse kinematics and
//! dynamics producing robot-frame reference trajectories (thesis Ch. II).
//!
//! **Status: under construction.** Only [`data_dirs`] is implemented so far.

pub mod data_dirs;
