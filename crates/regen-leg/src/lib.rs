//! `regen-leg`: the facade of the regen-leg toolkit.
//!
//! It re-exports the workspace crates so that a program can depend on one
//! crate; each sub-crate is usable on its own. The chapter studies
//! (`studies`) run each chapter of the thesis on a user's own trial.

pub use actuator;
pub use bondgraph;
pub use contact;
pub use controllers;
pub use evo_opt;
pub use gait_data;
pub use hiprobot_dynamics;
pub use nalgebra;
pub use ode;
pub use studies;
pub use studies::{chapter5, pipeline};
