//! `actuator`: the regenerative crank-slider knee actuator of thesis
//! Chapter III: geometry, three dynamic models, u-inversion, stride
//! simulation with energy accounting, and the BBO design problem.
//!
//! # Modules
//! - [`params`]: Table I fixed parameters, Table III-V design parameters,
//!   ballscrew data for the complex friction model.
//! - [`geometry`]: crank-slider kinematics (3.1)-(3.6) with typed feasibility.
//! - [`error`]: [`ActuatorError`] and [`Infeasibility`].

pub mod error;
pub mod geometry;
pub mod params;

pub use error::{ActuatorError, Infeasibility};
pub mod bond_graph;
pub mod design;
pub mod model;
pub mod reference;
pub mod simulate;
