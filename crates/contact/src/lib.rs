//! `contact`: the heel/toe ground contact models of thesis Ch. IV and their
//! fit to measured vertical ground reaction force.
//!
//! The foot touches the treadmill at two points, heel and toe (thesis Fig. 8).
//! This crate maps each point's kinematics (height, vertical velocity,
//! horizontal velocity — from data or from a simulation; it does not care
//! which) to the ground's force on the foot.
//!
//! # Models ([`model`])
//! - [`model::InitialModel`]: the hip robot's original spring + friction law,
//!   eqs. (4.1)-(4.3) with Table VI, in the robot's z-down frame.
//! - [`model::NovelModel`]: the thesis' model, eqs. (4.4)-(4.6): a linear
//!   spring below a fitted threshold, scaled by the velocity "valve"
//!   `1 - sat(b delta'^2, 0, 1)` that stands for soft tissue, with the same
//!   Coulomb friction (4.3) relative to the belt.
//! - [`filter::DerivativeFilter`]: the filtered derivative (4.7)
//!   `s / (0.025 s + 1)`, as a continuous state for dynamic simulation
//!   ([`model::NovelModel::state_derivative`]) and as an exact discretization for
//!   sampled data; the two agree (tests in [`filter`]).
//!
//! # Fitting ([`fit`])
//! [`fit::PreparedStride`] takes one stride of plain slices and evaluates the
//! cost (4.10), the RMS of the total vertical force error, in one pass;
//! [`fit::ContactFitProblem`] exposes Table VIII's decision variables to an
//! optimizer (it implements [`evo_opt::Problem`], so the thesis' PSO of
//! Table VII runs on it directly), [`fit::ContactFitProblem::polish`] refines a
//! result by Nelder-Mead, and [`fit::level_crossings`] finds contact onset and
//! release for comparing modelled and measured heel strike and toe off.
//!
//! # Conventions
//! z up; vertical forces are the ground's force on the foot, up positive;
//! stiffnesses of the novel model are negative (Table VIII); the initial
//! model keeps its own z-down frame (Table VI). See [`model`].
//!
//! # Example
//! ```
//! use contact::filter::DerivativeFilter;
//! use contact::model::{ContactPoint, BeltFriction, NovelModel, NovelParams};
//! let params = NovelParams {
//!     threshold_m: 0.05, k_heel_n_per_m: -30_000.0, k_toe_n_per_m: -50_000.0,
//!     b_heel: 100.0, b_toe: 0.0,
//! };
//! let model = NovelModel::new(params, BeltFriction::thesis(-1.0)?, DerivativeFilter::thesis())?;
//! // Heel 1 cm below the threshold, sinking at 0.05 m/s (filtered):
//! // 30000 N/m * 0.01 m * (1 - 100 * 0.05^2) = 225 N.
//! let f = model.vertical_force(ContactPoint::Heel, 0.04, 0.05);
//! assert!((f - 225.0).abs() < 1e-9);
//! # Ok::<(), contact::ContactError>(())
//! ```
//!
//! # References
//! Thesis Ch. IV, §4.1 (models), §4.2 (optimization), Tables VI-IX;
//! `docs/thesis-reading.md` (frames, signs of k, `b_knee` = `b_toe`).
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

pub mod error;
pub mod filter;
pub mod fit;
pub mod ground;
pub mod model;

pub use error::ContactError;

/// What a typical program fitting or using the contact model writes.
pub mod prelude {
    pub use crate::ContactError;
    pub use crate::filter::DerivativeFilter;
    pub use crate::fit::{
        ContactFitProblem, ModelVariant, ParameterRanges, PreparedStride, StrideInput,
    };
    pub use crate::model::{BeltFriction, NovelModel, NovelParams};
}
