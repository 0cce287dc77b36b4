//! Inner (kinetic) loops: from the guidance references `(u_r, r_r)` to surge force and yaw torque.
//!
//! Every loop implements [`InnerLoop`]; the simulator calls it at the inner-loop rate and saturates
//! the result to the actuator limits before it reaches the plant.

pub mod nasmc;
pub mod pi;

pub use nasmc::{NasmcInnerLoop, NasmcSettings, Switching};
pub use pi::{PiGains, PiInnerLoop};

use crate::model::{NominalModel, Tau};

/// What an inner loop sees at one step.
#[derive(Debug, Clone, Copy)]
pub struct InnerLoopContext {
    /// Time (s).
    pub t: f64,
    /// Inner-loop period (s).
    pub dt: f64,
    /// Measured ground-referenced body velocity `[u, v, r]` (m/s, m/s, rad/s).
    pub nu: [f64; 3],
    /// Surge-speed reference `u_r` (m/s), held between guidance steps.
    pub u_ref: f64,
    /// Yaw-rate reference `r_r` (rad/s), held between guidance steps.
    pub r_ref: f64,
    /// Actuator limits: largest forward surge force (N).
    pub surge_max: f64,
    /// Actuator limits: largest reverse surge force magnitude (N).
    pub surge_reverse_max: f64,
    /// Actuator limits: largest yaw torque magnitude (N·m).
    pub yaw_max: f64,
}

/// Internal signals an inner loop may expose for recording.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InnerLoopReport {
    /// Surge sliding variable / integrator (loop-specific).
    pub s_u: f64,
    /// Yaw sliding variable / integrator (loop-specific).
    pub s_r: f64,
    /// Largest magnitude among the adaptive quantities (weights, bounds), for boundedness checks.
    pub adaptive_max: f64,
}

/// A kinetic inner loop.
pub trait InnerLoop: Send {
    /// The name the CLI and scenario files use.
    fn name(&self) -> &'static str;
    /// Forget all internal state.
    fn reset(&mut self);
    /// One step: the commanded (not yet saturated) surge force and yaw torque.
    fn step(&mut self, ctx: &InnerLoopContext) -> Tau;
    /// Internal signals of the last step.
    fn report(&self) -> InnerLoopReport {
        InnerLoopReport::default()
    }
    /// The nominal model the loop uses (for converting normalised inputs).
    fn nominal(&self) -> &NominalModel;
}
