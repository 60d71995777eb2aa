//! `contact`: Heel/toe ground contact models and their PSO fit to measured vertical GRF (thesis Ch. IV).
//!
//! **Status: not implemented yet.** This crate is an empty placeholder that a
//! later issue fills; nothing here is presented as working.
