//! `regen-leg`: the facade of the regen-leg toolkit.
//!
//! It re-exports the workspace crates so that a program can depend on one
//! crate; each sub-crate is usable on its own. [`pipeline`] carries a marker
//! trial to the hip-robot reference and heel/toe kinematics (Chapter II, used
//! by Chapters IV and V); [`report`] writes results (atomic files, CSV, JSON,
//! SVG plots) for the chapter reproductions.

pub mod chapter5;
pub mod pipeline;
pub mod report;

pub use actuator;
pub use bondgraph;
pub use contact;
pub use controllers;
pub use evo_opt;
pub use gait_data;
pub use hiprobot_dynamics;
pub use nalgebra;
pub use ode;
