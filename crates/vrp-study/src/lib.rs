//! Studies and campaigns over the `vrp-guidance` core, shared by the `vrpg` command line and the
//! Python package: the paper's study as data ([`study`]), the parallel job runner ([`runner`]), the
//! dotted-field grid and campaign runner ([`campaign`]), the metrics table ([`table`]), the verdicts
//! on the paper's findings ([`verdict`]), scenario loading ([`config`]), waypoint files ([`waypoints`]),
//! the time-series CSV schema ([`output`]), the LNMPC's recorded predictions ([`horizon`]), the
//! commented scenario template of `vrpg show` ([`template`]), the optimal-control-problem tool
//! ([`ocp`]), one run as `vrpg run` makes it ([`single`]) and the bounds checked before work starts
//! ([`limits`]).
//!
//! No plotting, no command line; the only files this crate reads are a scenario named by path
//! ([`config::load_scenario`]) and the waypoint file it names ([`waypoints`]); writing results is left to the caller (see [`runner::Sink`]).

#![deny(missing_docs)]

pub mod ablation;
pub mod campaign;
pub mod config;
pub mod error;
pub mod horizon;
pub mod limits;
pub mod noise;
pub mod ocp;
pub mod output;
pub mod runner;
pub mod single;
pub mod study;
pub mod table;
pub mod template;
pub mod verdict;
pub mod waypoints;

pub use error::{Result, StudyError};
