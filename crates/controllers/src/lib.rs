//! `controllers`: switched robust tracking/impedance control with a gait
//! state machine (thesis Ch. V).
//!
//! # Contents
//! - [`plant`]: the [`Plant`](plant::Plant) trait (M, C, G, R and the
//!   regressor Y of Thesis eq. (5.3)-(5.4)) the controllers are generic over.
//! - [`toy`]: a two-link arm plant for tests and examples.
//! - [`robust`]: robust tracking/impedance control, Thesis eq. (5.5)-(5.19).
//! - [`fsm`]: the five-state gait state machine of §5.3, transitions as data.
//! - [`switched`]: the 50 switched gains of §5.4 and Tables XIII-XV, XVII.
//! - [`reference`](mod@reference): sampled reference trajectories, quintic Hermite interpolation.
//! - [`cost`]: the stride cost (5.21) and divergence rules of §5.5.
//! - [`physics`]: switching rule, T_IC rows, drive limits, knee energy split.
//! - [`hip`]: the hip robot + treadmill contact + switched controller closed loop.
//! - [`knee_drive`]: the Chapter III actuator as the loop's knee drive, the
//!   powered ankle and the battery on its supercapacitor.
//! - [`stride`]: one closed-loop stride, its cost, and the 50-gain BBO problem.
//! - [`sim`]: a fixed-gain closed loop of any plant as an ODE system.
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]
#![allow(
    clippy::needless_range_loop,
    reason = "index loops mirror the matrix equations of the thesis"
)]

pub mod cost;
mod error;
pub mod fsm;
pub mod hip;
pub mod knee_drive;
pub mod physics;
pub mod plant;
pub mod reference;
pub mod robust;
pub mod sim;
pub mod stride;
pub mod switched;
pub mod toy;

pub use error::ControlError;
