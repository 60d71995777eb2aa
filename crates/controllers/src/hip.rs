//! The Chapter V closed loop: the hip robot (`hiprobot-dynamics`) with the
//! novel treadmill contact model (`contact`, Ch. IV) under the switched
//! robust tracking/impedance controller, over one stride of a reference.
//!
//! - [`Plant`](crate::plant::Plant) is implemented for
//!   [`RobotModel`](hiprobot_dynamics::RobotModel) (4 joints, 12 parameters
//!   of Appendix I), so the generic [`crate::robust::RobustControlLaw`] drives it.
//! - [`TreadmillContact`] (from `contact`) is the robot's ground: the
//!   Chapter IV model with its two filter states, eq. (4.7), implementing
//!   `leg-geometry`'s [`GroundContact`](hiprobot_dynamics::ground::GroundContact).
//! - [`SwitchedController`] is the robot's
//!   [`hiprobot_dynamics::simulate::ControlLaw`]: gains from the
//!   [`GaitStateMachine`](crate::fsm::GaitStateMachine)'s state, the FSM
//!   updated between integrator steps (never inside a stage), the ground
//!   forces seen as `T_e = -J^T F` (the quantity the plant sees).
//! - [`HipSensing`] maps the robot's coordinates to the FSM's signal
//!   conventions.
//! - [`Integration`] and [`Tolerances`] say how [`simulate_closed_loop`]
//!   integrates the loop; it records [`LoopSample`]s.

mod closed_loop;
mod controller;
mod integration;
mod robot_plant;
mod sensing;

pub use closed_loop::{LoopSample, LoopSettings, LoopStats, simulate_closed_loop};
pub use contact::ground::TreadmillContact;
pub use controller::{CONTROLLER_STATES, KNEE_SPLIT_START, SwitchedController};
pub use integration::{Integration, Method, Tolerances};
pub use sensing::HipSensing;

#[cfg(test)]
mod tests;
