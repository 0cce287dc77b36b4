//! Bounds on the work and the output of a command, all checked before an output folder exists
//! (documented in `docs/outputs.md`, "Bounds"). The bounds of a run and a study are
//! [`vrp_study::limits`] (shared with the Python package); the ones here are the command line's own.

/// `--jobs`: worker threads, 1 ..= this.
pub const MAX_JOBS: u64 = 256;
/// `--mc-count`: Monte Carlo draws per current type, 1 ..= this.
pub const MAX_MC_COUNT: u64 = 1_000;
pub use vrp_study::config::{read_capped, MAX_SCENARIO_BYTES};
pub use vrp_study::limits::*;
pub use vrp_study::ocp::{MAX_OCP_STATES, MAX_OCP_WORK};
/// Largest `vrpg ocp` input JSON read (bytes).
pub const MAX_OCP_INPUT_BYTES: u64 = 16 << 20;
