//! # vrp-guidance
//!
//! Virtual-reference-point (VRP) kinematic guidance and control of underactuated marine vehicles,
//! after Mallipeddi, Menghini, Simani & Castaldi, "Kinematic guidance using virtual reference point for
//! underactuated marine vehicles with sideslip compensation", *Control Engineering Practice* (2026),
//! doi:10.1016/j.conengprac.2026.106769. Equation numbers in the docs are the paper's.
//!
//! Conventions: NED frame, SNAME notation (Fossen 2021), SI units, angles in radians (degrees only in
//! scenario-file fields ending in `_deg`). The crate is I/O-free: no files, plots or terminal.
//!
//! Module map (dependencies point down the list):
//! - [`math`] — angle wrap, rotation, RK4, saturation, seeded RNG
//! - [`model`] — plant (truth) and nominal (controller) models, vehicle presets
//! - [`env`](mod@env) — currents
//! - [`geo`] — WGS-84 latitude/longitude to a local NED frame about a datum
//! - [`path`] — reference paths
//! - [`vrp`] — VRP errors and their derivatives
//! - [`auxiliary`] — what guidance and solver share: `Reference`, `InputBox`, the auxiliary law (43)
//! - [`solver`] — the LNMPC optimal control problem and its PANOC solver
//! - [`observer`], [`guidance`], [`control`] — the three controller parts
//! - [`system`] — the embeddable guidance system: timestamped measurements in, references out
//! - [`navigation`] — navigation filters: position by dead reckoning corrected by late fixes, gyro-aided heading
//! - [`sensors`] — the simulator's sensor models (noise, rates, latency, dropout, gyro bias)
//! - [`sim`] — the closed-loop engine (plant, current, sensors, guidance system, inner loop) and recorders
//! - [`fault`] — fault-injection wrappers for reliability tests
//! - [`metrics`] — performance indices of a run (IAE, ISE, ITAE, RMS, effort, saturation, solve times)
//! - [`scenario`] — serialisable run descriptions, presets, builders

#![deny(missing_docs)]
#![warn(clippy::all)]

pub mod auxiliary;
pub mod control;
pub mod env;
pub mod error;
pub mod fault;
pub mod geo;
pub mod guidance;
pub mod math;
pub mod metrics;
pub mod model;
pub mod navigation;
pub mod observer;
pub mod path;
#[cfg(feature = "serde")]
pub mod scenario;
pub mod sensors;
pub mod sim;
pub mod solver;
pub mod system;
pub mod vrp;

pub use error::ConfigError;
