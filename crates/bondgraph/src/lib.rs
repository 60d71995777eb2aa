//! `bondgraph`: Bond graphs: build, assign causality (SCAP), simulate and account for energy per element.
//!
//! **Status: not implemented yet.** This crate is an empty placeholder that a
//! later issue fills; nothing here is presented as working.
