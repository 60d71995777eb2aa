//! `evo-opt`: Deterministic, parallel population optimizers: BBO, PSO, CMA-ES, Nelder-Mead.
//!
//! **Status: not implemented yet.** This crate is an empty placeholder that a
//! later issue fills; nothing here is presented as working.
