//! `gait-data`: gait-lab data readers, splines, inverse kinematics and
//! dynamics producing robot-frame reference trajectories (thesis Ch. II).
//!
//! # From a recording to a reference
//! 1. **Read** ([`readers`]): the CSU tab-separated format, plain CSV (Winter's
//!    tables, Orthotrak exports and the thesis' Cleveland Clinic stride),
//!    OpenSim `.trc` markers and `.mot`/`.sto` forces, into a
//!    [`table::TimeSeriesTable`] or a sagittal [`table::Trial2d`] (markers x
//!    forward / y up in m, force plate Fx, Fy, Mz). Errors
//!    ([`error::GaitDataError`]) name the file, line and column.
//!    C3D files ([`c3d`]): 3-D markers, TYPE-2/TYPE-4 force plates and events
//!    in the lab frame, their sagittal projection, marker-set mapping (CSU,
//!    Plug-in Gait, JSON user maps) and, for overground trials with one or two
//!    plates, per-foot GRF with a mask of where it is known
//!    ([`c3d::overground::read_leg`]).
//!    [`plausibility`] checks a trial's values against human gait ranges
//!    (sampling rate, coordinates, segment lengths, marker speed, forces).
//! 2. **Fill gaps** ([`gaps`]): NaN or exact-zero marker runs, spline- or
//!    linearly filled up to a limit, with a report.
//! 3. **Events and strides** ([`events`]): heel strike and toe off from the
//!    vertical GRF (threshold + hysteresis), strides HS→HS and TO→TO.
//! 4. **Splines** ([`spline`]): MATLAB-equal not-a-knot cubic splines in
//!    piecewise-polynomial form, derivatives by the coefficient-matrix product
//!    of §2.1; [`resample`] is the §2.2.4 VA resampling.
//! 5. **Subject and IK** ([`subject`], [`ik`]): dimensions (2.1)-(2.6) from a
//!    standing or a walking trial; 2-D marker IK (2.7)-(2.18) by Nelder–Mead
//!    (the thesis) or Levenberg–Marquardt.
//! 6. **Robot frame** ([`alignment`], [`foot`]): the hip-robot coordinates of
//!    §2.2.3 (q1 hip height, q2 hip, q3 knee, q4 ankle; x forward, z up) with
//!    q, q', q'', and heel/toe kinematics (2.19)-(2.22).
//! 7. **Kinetics** ([`filter`], [`inverse_dynamics`]): Winter's 2-D inverse
//!    dynamics as the CSU lab's `leg2d` does it, giving joint moments and
//!    powers per kg.
//!
//! [`data_dirs`] locates the bundled fixtures and the shared data folder
//! (`REGEN_LEG_DATA_DIR`).
//!
//! # Example
//! ```
//! use gait_data::events::{EventConfig, StrideBoundary, detect_events, strides};
//! use gait_data::{data_dirs, readers};
//! let path = data_dirs::bundled_csu_trial();
//! let trial = readers::csu::read_csu_trial(&path, data_dirs::BUNDLED_CSU_BODY_MASS_KG)?;
//! let plate = trial.force_plate()?;
//! let events = detect_events(&path, &trial.time_s, &plate.fy_n, &EventConfig::default_50n())?;
//! // Heel strikes at 7.22, 8.42 and 9.61 s: two complete strides.
//! assert_eq!(strides(&events, StrideBoundary::HeelStrike).len(), 2);
//! # Ok::<(), gait_data::error::GaitDataError>(())
//! ```
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

pub mod c3d;
pub mod data_dirs;

// Readers, gaps, events, filtering, inverse dynamics.
pub mod error;
pub mod events;
pub mod filter;
pub mod gaps;
pub mod inverse_dynamics;
pub mod plausibility;
pub mod readers;
pub mod table;

// Splines, resampling, subject dimensions, IK, alignment, foot kinematics.
pub mod alignment;
pub mod foot;
pub mod ik;
pub mod resample;
pub mod spline;
pub mod subject;

/// What a typical program reading a trial writes.
pub mod prelude {
    pub use crate::error::GaitDataError;
    pub use crate::events::{EventConfig, Stride, StrideBoundary, detect_events, strides};
    pub use crate::gaps::{GapPolicy, fill_trial_gaps};
    pub use crate::inverse_dynamics::{InverseDynamicsConfig, inverse_dynamics_2d};
    pub use crate::readers::read_trial2d;
    pub use crate::table::Trial2d;
}
