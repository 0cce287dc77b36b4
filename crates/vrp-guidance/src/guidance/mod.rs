//! Kinematic guidance laws: from the VRP errors to surge-speed and yaw-rate references `(u_r, r_r)`.
//!
//! Every law implements [`Guidance`]. The simulator calls [`Guidance::step`] once per guidance period δ
//! with a [`GuidanceContext`] holding the measurements, the path and the VRP errors.

pub mod ao_los;
pub mod drift;
pub mod heading;
pub mod lnmpc;
pub mod los;
pub mod lyapunov;
pub mod projection;
pub mod vrp_pi;

use crate::path::{Path, PathPoint};
use crate::vrp::VrpErrors;

/// Re-exported from [`crate::auxiliary`] (below both this module and [`crate::solver`]), so the public
/// paths `guidance::{InputBox, Reference, LyapunovGains}` keep working.
pub use crate::auxiliary::{InputBox, LyapunovGains, Reference};
pub use ao_los::{AimPoint, AoLos, AoLosObserverSettings, AoLosSettings};
pub use drift::DriftFrame;
pub use heading::{HeadingLaw, HeadingLawSettings, SpeedLawSettings};
pub use lnmpc::{LnmpcGuidance, LnmpcProblemData};
pub use los::{AlosSettings, IlosSettings, LosGuidance, PlosSettings};
pub use lyapunov::LyapunovLaw;
pub use projection::{ClosestPoint, LegProjection, LegSwitcher, Projection, ProjectorSettings};
pub use vrp_pi::{VrpPi, VrpPiSettings};

/// What a guidance law sees at one guidance step.
#[derive(Debug, Clone, Copy)]
pub struct GuidanceContext<'a> {
    /// Time (s).
    pub t: f64,
    /// Guidance period δ (s).
    pub dt: f64,
    /// Measured pose `[x, y, ψ]` (m, m, rad).
    pub eta: [f64; 3],
    /// Measured ground-referenced body velocity `[u, v, r]` (m/s, m/s, rad/s).
    pub nu: [f64; 3],
    /// The reference path.
    pub path: &'a dyn Path,
    /// Path parameter ζ of the moving reference point (Eq. 8).
    pub zeta: f64,
    /// The path at ζ.
    pub point: PathPoint,
    /// `U_d`, `E_x`.
    pub reference: Reference,
    /// The sideslip observer's estimate β̂ (rad), 0 when no observer runs.
    pub beta_hat: f64,
    /// VRP errors computed with [`GuidanceContext::beta_hat`].
    pub errors: VrpErrors,
    /// The admissible input set.
    pub input_box: InputBox,
}

/// A guidance law's output: references for the inner loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuidanceCommand {
    /// Surge-speed reference `u_r` (m/s).
    pub u_ref: f64,
    /// Yaw-rate reference `r_r` (rad/s).
    pub r_ref: f64,
}

/// Optional per-step diagnostics a law may expose (solver statistics, own sideslip estimate).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuidanceReport {
    /// Wall time of the optimisation (µs), for optimisation-based laws.
    pub solve_time_us: Option<f64>,
    /// Solver iterations.
    pub iterations: Option<u32>,
    /// Solver status code (law-specific; 0 = converged).
    pub status: Option<u8>,
    /// Optimal cost.
    pub cost: Option<f64>,
    /// Whether a Lyapunov constraint was active at the solution.
    pub clf_active: Option<bool>,
    /// Whether this step used the fallback law instead of the optimiser.
    pub fallback: bool,
    /// The law's own sideslip/crab estimate (rad), for laws with an internal estimator (AO-LOS, ALOS).
    pub beta_estimate: Option<f64>,
}

/// A kinematic guidance law.
pub trait Guidance: Send {
    /// The name the CLI and scenario files use for this law.
    fn name(&self) -> &'static str;
    /// Forget all internal state (integrators, warm starts, estimates).
    fn reset(&mut self);
    /// One guidance step.
    fn step(&mut self, ctx: &GuidanceContext<'_>) -> GuidanceCommand;
    /// Diagnostics of the last step. Every number must be finite (use `None` for "not produced"): the
    /// simulator stops with `SimError::NonFinite` rather than record a NaN.
    fn report(&self) -> GuidanceReport {
        GuidanceReport::default()
    }
    /// The predicted error trajectory `[x_e, y_e, ψ_e]` over the horizon of the last step, if any.
    fn predicted_errors(&self) -> Option<&[[f64; 3]]> {
        None
    }
}
