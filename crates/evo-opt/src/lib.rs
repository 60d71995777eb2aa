//! `evo-opt`: deterministic, parallel population optimizers (BBO, PSO, CMA-ES)
//! and the Nelder-Mead simplex method.
//!
//! This crate knows nothing about legs, actuators or gait: it minimises a cost
//! over a search space.
//!
//! # Modules
//! - [`nelder_mead`]: the downhill simplex of MATLAB's `fminsearch`, used by the
//!   thesis for inverse kinematics.
//! - [`error`]: the crate error type [`EvoOptError`].

pub mod error;
pub mod nelder_mead;

pub use error::EvoOptError;
