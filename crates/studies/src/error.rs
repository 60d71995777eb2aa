//! The one error type of the chapter studies: each crate's error kept as
//! its typed source, plus what a study itself can find wrong with a trial
//! or a configuration.

use std::path::PathBuf;

/// What can go wrong in a study.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// Reading or processing the trial.
    #[error(transparent)]
    GaitData(#[from] gait_data::error::GaitDataError),
    /// IK and alignment to the robot frame.
    #[error(transparent)]
    Pipeline(#[from] crate::pipeline::PipelineError),
    /// The Chapter V stride set-up.
    #[error(transparent)]
    Setup(#[from] crate::chapter5::SetupError),
    /// The knee actuator (Chapter III).
    #[error(transparent)]
    Actuator(#[from] actuator::ActuatorError),
    /// The contact model or its fit (Chapter IV).
    #[error(transparent)]
    Contact(#[from] contact::ContactError),
    /// The hip robot.
    #[error(transparent)]
    Robot(#[from] hiprobot_dynamics::DynamicsError),
    /// The closed loop (Chapter V).
    #[error(transparent)]
    Control(#[from] controllers::ControlError),
    /// An optimizer.
    #[error(transparent)]
    Optimizer(#[from] evo_opt::EvoOptError),
    /// Writing the report.
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
    /// A configuration value out of its range.
    #[error("option `{option}`: {reason}")]
    Option {
        /// The option, as the command line names it (`--mass`).
        option: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// The trial does not hold what the study needs.
    #[error("{}: {reason}", path.display())]
    Trial {
        /// The trial file.
        path: PathBuf,
        /// What it lacks.
        reason: String,
    },
    /// Every stride of the trial holds a marker gap too long to fill.
    #[error(
        "{}: no complete stride left: all {strides} heel-strike strides hold an unfilled marker gap ({}); raise --max-gap or use another trial",
        path.display(),
        reasons.join("; ")
    )]
    NoCompleteStride {
        /// The trial file.
        path: PathBuf,
        /// Heel-strike strides of the trial.
        strides: usize,
        /// Why each was left out.
        reasons: Vec<String>,
    },
    /// A knee stride's input (a CSV file, a trial's stride) is unusable.
    #[error(transparent)]
    KneeStride(#[from] crate::knee_stride::KneeStrideError),
}
