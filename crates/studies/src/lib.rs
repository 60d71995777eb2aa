//! `studies`: the thesis' chapter studies as a library.
//!
//! Each chapter of the thesis is a study that runs on any gait trial the
//! `gait-data` readers take, not only on the bundled one. [`pipeline`]
//! carries a marker trial to the hip-robot reference and heel/toe
//! kinematics (Chapter II, shared by Chapters IV and V); [`chapter5`] builds
//! the Chapter V closed-loop stride; [`report`] writes results (atomic
//! files, CSV, JSON, SVG plots). The `reproduce` binary behind
//! `cargo xtask reproduce chapterN` is argument parsing on top of them.

pub mod chapter5;
pub mod cross_strides;
pub mod diagnostic;
pub mod error;
pub mod pipeline;
pub mod report;
pub mod report_heatmap;
pub mod sensitivity;
pub mod trial;

pub use diagnostic::{Diagnostic, Severity};
pub use error::StudyError;
