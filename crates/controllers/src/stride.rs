//! One closed-loop stride of the Chapter V system and its cost (5.21), and
//! the 50-gain optimization problem of §5.5.
//!
//! [`StrideSetup`] holds everything but the gains: the simulated robot, the
//! controller's nominal model (Θ0), the treadmill contact, the reference
//! stride (q1..q4 with derivatives at uniform samples), the measured vertical
//! GRF at the same samples, the reference knee energy, the FSM table and the
//! robust term. [`StrideSetup::simulate`] runs the `hiprobot-dynamics`
//! closed-loop system with the linearly implicit ROS2 method
//! ([`ode::AdaptiveRosenbrock`] with error control by default, or fixed steps: the
//! loop is too stiff for RK4), the FSM updated after every step, from the
//! reference's first sample, and returns everything recorded at the
//! reference's sample times.
//! [`GainProblem`] is the `evo-opt` problem over the 50 gains.

mod demo;
mod energy;
mod problem;
mod run;
mod setup;

pub use demo::{demo_setup, demo_trajectory};
pub use problem::GainProblem;
pub use run::{StrideFailure, StrideRun};
pub use setup::{DrivenRun, E3Target, LoopStart, StrideSetup};

#[cfg(test)]
mod integration_tests;
#[cfg(test)]
mod sampled_tests;
#[cfg(test)]
mod tests;
