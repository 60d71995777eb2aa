//! `controllers`: Switched robust tracking/impedance control with a gait state machine (thesis Ch. V).
//!
//! **Status: not implemented yet.** This crate is an empty placeholder that a
//! later issue fills; nothing here is presented as working.
