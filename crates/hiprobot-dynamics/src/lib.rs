//! `hiprobot-dynamics`: 4-DOF hip robot with knee-ankle prosthesis and foot: kinematics, Lagrangian dynamics, simulation (thesis Ch. V).
//!
//! **Status: not implemented yet.** This crate is an empty placeholder that a
//! later issue fills; nothing here is presented as working.
