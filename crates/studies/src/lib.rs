//! `studies`: the thesis' chapter studies as a library.
//!
//! Each chapter of the thesis is a study that runs on any gait trial the
//! `gait-data` readers take, not only on the bundled one. [`pipeline`]
//! carries a marker trial to the hip-robot reference and heel/toe
//! kinematics (Chapter II, shared by Chapters IV and V); [`chapter5`] builds
//! the Chapter V closed-loop stride; [`report`] writes results (atomic
//! files, CSV, JSON, SVG plots). The `reproduce` binary behind
//! `cargo xtask reproduce chapterN` is argument parsing on top of them.
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

pub mod chapter2;
pub mod chapter3;
pub mod chapter3_front;
pub mod chapter4;
pub mod chapter5;
pub mod chapter5_front;
pub mod chapter5_strides;
pub mod cross_strides;
pub mod diagnostic;
pub mod error;
pub mod events;
pub mod knee_stride;
pub mod pipeline;
pub mod report;
pub mod report_heatmap;
pub mod sensitivity;
pub mod system;
pub mod tasks;
pub mod trial;

pub use diagnostic::{Diagnostic, Severity};
pub use error::StudyError;

/// The Rust examples of `docs/USER-GUIDE.md`, compiled as doctests so that
/// the guide cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/USER-GUIDE.md")]
struct UserGuideExamples;
