//! `actuator`: the regenerative crank-slider knee actuator of thesis
//! Chapter III: geometry, three dynamic models, u-inversion, open-loop
//! stride simulation with energy accounting, and the BBO design problem.
//!
//! # Manual
//! 1. Build a [`reference::StrideReference`] from the knee angle (and its two
//!    derivatives) and moment of one stride, on the RK4 grid.
//! 2. Build an [`model::Actuator`]: [`model::Actuator::basic`] (Figure 13,
//!    (3.7)-(3.9)), [`model::Actuator::complex`] (Figure 15, (3.12)-(3.14)),
//!    [`model::Actuator::generalized`] (Appendix E, (3.20)-(3.22)), from
//!    [`params::DesignParams`] (Tables III-V) and Table I.
//! 3. [`simulate::simulate_stride`] inverts `u` (§3.2, Appendix C) and runs the
//!    open-loop simulation, returning per-step outputs and totals;
//!    [`simulate::charge_gain`] is the allocation-free cost path.
//! 4. [`design::DesignProblem`] is the Table III problem for `evo-opt`.
//! 5. [`bond_graph::actuator_bond_graph`] builds the same models with the
//!    `bondgraph` API, for cross-checking; [`bond_graph::bond_graph_params`]
//!    and [`bond_graph::table_iv_bond_graph_params`] give the graph's
//!    parameters from the tables above.
//!
//! Conventions (units, the sign of G, extension in (3.11), the eta switch)
//! are in the module docs and `docs/chapter3.md`.
//!
//! # Example
//! ```
//! use actuator::model::Actuator;
//! use actuator::params::DesignParams;
//! use actuator::reference::{KneeSample, StrideReference};
//! use actuator::simulate::simulate_stride;
//! let w = 2.0 * std::f64::consts::PI;
//! let stride = StrideReference::from_fn(0.0, 1.0, 50, 8, |t| KneeSample {
//!     knee_angle_rad: 0.6 + 0.45 * (w * t).sin(),
//!     knee_velocity_rad_per_s: 0.45 * w * (w * t).cos(),
//!     knee_acceleration_rad_per_s2: -0.45 * w * w * (w * t).sin(),
//!     knee_moment_nm: 35.0 * (w * t + 0.6).sin() - 8.0,
//! })?;
//! let design = DesignParams { initial_charge_c: 12000.0, ..DesignParams::table_iv() };
//! let sim = simulate_stride(&Actuator::basic(design)?, &stride)?;
//! assert!(sim.summary.tracking_rms_rad < 1e-6);
//! assert!(sim.summary.energy_residual_j.abs() < 1e-6 * sim.summary.energy_moved_j);
//! # Ok::<(), actuator::ActuatorError>(())
//! ```
//!
//! # Modules
//! - [`params`]: Table I fixed parameters, Table III-V design parameters,
//!   ballscrew data for the complex friction model.
//! - [`geometry`]: crank-slider kinematics (3.1)-(3.6) with typed feasibility.
//! - [`reference`](mod@reference): the sampled reference stride.
//! - [`model`]: the three models' state equations and the u-inversion terms.
//! - [`simulate`]: stride simulation, energy accounting, cost path.
//! - [`design`]: the BBO design problem (Tables II, III, cost (3.23)).
//! - [`bond_graph`]: the models as bond graphs (Figures 13, 15, 48).
//! - [`error`]: [`ActuatorError`] and [`Infeasibility`].
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

pub mod bond_graph;
pub mod design;
pub mod error;
pub mod geometry;
pub mod model;
pub mod params;
pub mod reference;
pub mod simulate;

pub use error::{ActuatorError, Infeasibility};

/// What a typical program simulating or designing the actuator writes.
pub mod prelude {
    pub use crate::design::DesignProblem;
    pub use crate::model::Actuator;
    pub use crate::params::DesignParams;
    pub use crate::reference::{KneeSample, StrideReference};
    pub use crate::simulate::{charge_gain, simulate_stride};
    pub use crate::{ActuatorError, Infeasibility};
}
