//! `ode`: Shared ODE integrators: fixed-step RK4 and adaptive Dormand-Prince 5(4) with dense output and events.
//!
//! **Status: not implemented yet.** This crate is an empty placeholder that a
//! later issue fills; nothing here is presented as working.
