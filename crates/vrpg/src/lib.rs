//! Library half of the `vrpg` command: loading scenario files, writing run outputs (CSV, JSON).
//! Kept as a library so integration tests and the fuzz target can call the same code as the binary.

#![deny(missing_docs)]

pub mod config;
pub mod ocp;
pub mod output;
