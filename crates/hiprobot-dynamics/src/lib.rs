//! `hiprobot-dynamics`: the Cleveland State University hip robot (vertical
//! slide `q1`, hip `q2`) carrying a knee (`q3`) and ankle (`q4`) prosthesis
//! with a triangular foot whose heel and toe touch a treadmill — the plant of
//! thesis Chapter V (§5.1, Appendices H and I, Table X). Kinematics,
//! Lagrangian dynamics, the regressor, and stride simulation.
//!
//! # Parts
//! - [`params`]: [`HipRobotParams`] (Table X masses, CG distances, inertias,
//!   slide friction 83.33 N, hip damping 9.75 N m s; subject link lengths;
//!   foot `aH`, `aT`, `ah`), the parameter vector [`Theta`] of Appendix I.
//! - [`kinematics`]: heel and toe positions (2.19)-(2.22), velocities and
//!   Jacobians (Appendix H).
//! - [`dynamics`]: `M(q)`, `C(q, q')`, `G(q)`, `R(q')` in Theta form derived
//!   from the Lagrangian (derivation in the module doc, `C` from Christoffel
//!   symbols), the regressor `Y` with `Y Theta = M a + C v + G + R` (5.4),
//!   forward dynamics by a hand-written 4x4 Cholesky, inverse dynamics, and
//!   the slide friction models ([`SlideFriction`]: smoothed or stick–slip).
//! - [`appendix_i`]: Appendix I as printed, and the list of printed entries
//!   that differ from the derivation (M(3,3), C(1,3), C(2,4)).
//! - [`ground`]: ground forces at heel and toe through `J^T` (5.1)-(5.2),
//!   the sign convention (the ground pushes the foot up; `T_e = -J^T F`), and
//!   the [`ground::GroundContact`] plug-in trait for contact laws.
//! - [`simulate`]: the closed-loop system on the `ode` crate's RK4, a control
//!   callback ([`simulate::ControlLaw`]), and recorded outputs (q, q', u,
//!   contact forces and states, energy per joint).
//!
//! # Example
//! ```
//! use hiprobot_dynamics::{HipRobotParams, RobotModel, SlideFriction};
//! use nalgebra::Vector4;
//! let robot = RobotModel::new(HipRobotParams::table_x_example(), SlideFriction::smoothed_default())?;
//! let half_pi = std::f64::consts::FRAC_PI_2;
//! let q = Vector4::new(0.95, -half_pi, 0.0, half_pi); // standing, foot level
//! // Torques that hold the leg still against gravity (no contact):
//! let u = robot.inverse_dynamics(&q, &Vector4::zeros(), &Vector4::zeros(), &Vector4::zeros());
//! assert!((u[0] - 52.5475 * 9.81).abs() < 1e-9); // the slide carries the whole weight
//! # Ok::<(), hiprobot_dynamics::DynamicsError>(())
//! ```
//!
//! # References
//! - Thesis Chapter V §5.1, eqs. (5.1)-(5.4); Appendix H (Jacobians);
//!   Appendix I (M, C, G, R, Theta); Table X (parameters); §2.2.5 eqs.
//!   (2.19)-(2.22) (foot kinematics); docs/thesis-reading.md (z up, signed gravity,
//!   M(3,3), C(1,3), the sign of `T_e`, `sign()` at zero velocity).
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

pub mod appendix_i;
pub mod dynamics;
mod error;
pub mod ground;
pub mod kinematics;
pub mod params;
pub mod simulate;

pub use dynamics::{RobotModel, SlideFriction};
pub use error::DynamicsError;
pub use params::{FootGeometry, HipRobotParams, LinkLengths, Theta};

/// What a typical simulation program uses.
pub mod prelude {
    pub use crate::ground::{FootForces, GroundContact, PointForce};
    pub use crate::simulate::{ControlInput, ControlLaw, Simulation, SimulationConfig};
    pub use crate::{DynamicsError, FootGeometry, HipRobotParams, LinkLengths, RobotModel};
    pub use crate::{SlideFriction, Theta};
}
