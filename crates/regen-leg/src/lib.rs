//! `regen-leg`: the facade of the regen-leg toolkit.
//!
//! It re-exports the workspace crates so that a program can depend on one
//! crate; each sub-crate is usable on its own. The chapter studies
//! (`studies`) run each chapter of the thesis on a user's own trial;
//! [`prelude`] brings what a typical program writes, and [`Error`] is the
//! one error type that wraps every crate's error with its source kept.
//!
//! # Example
//! ```
//! use regen_leg::prelude::*;
//! let loaded = load(&TrialSpec::bundled())?;
//! let robot = robot_reference(&loaded.trial, &loaded.side_label)?;
//! assert_eq!(robot.heel_z_m.len(), robot.reference.time_s.len());
//! # Ok::<(), regen_leg::Error>(())
//! ```
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

pub use actuator;
pub use bondgraph;
pub use contact;
pub use controllers;
pub use evo_opt;
pub use gait_data;
pub use hiprobot_dynamics;
pub use leg_geometry;
pub use nalgebra;
pub use ode;
pub use studies;
pub use studies::{chapter5, pipeline};

/// The one error type of the toolkit: each crate's error as a typed
/// variant, its source chain kept (`std::error::Error::source`).
pub use studies::StudyError as Error;

/// What a typical program writes: the sub-crates' preludes and the studies'
/// entry points.
pub mod prelude {
    pub use actuator::prelude::*;
    pub use contact::prelude::*;
    pub use evo_opt::prelude::*;
    pub use gait_data::prelude::*;
    pub use hiprobot_dynamics::prelude::*;
    pub use ode::prelude::*;
    pub use studies::pipeline::{RobotReference, robot_reference};
    pub use studies::tasks::{charge_of_design, closed_loop_stride, contact_fit, reference};
    pub use studies::trial::{LoadedTrial, TrialSpec, load};
    pub use studies::{Diagnostic, StudyError};
}
