//! `actuator`: Regenerative crank-slider knee actuator models, u-inversion and BBO design (thesis Ch. III).
//!
//! **Status: not implemented yet.** This crate is an empty placeholder that a
//! later issue fills; nothing here is presented as working.
