//! The embeddable guidance system: timestamped measurements in, references `(u_r, r_r)` out.
//!
//! [`GuidanceSystem`] is the whole kinematic guidance chain of the paper's architecture (Fig. 2) in
//! one object, as a vehicle's computer or another simulator runs it: it owns the path parameter ζ of
//! the moving reference point and its integration (Eq. 8), computes the VRP errors (Eq. 11) from the
//! measured pose, updates the sideslip observer (Eq. 25, or any [`SideslipObserver`]), forms
//! `ψ_e = ssa(γ_d − β̂ − ψ)` (Eqs. 21, 35), calls the guidance law (e.g. the LNMPC of Eq. 39 with its
//! Eq. 43 fallback, or any [`Guidance`]) and returns the references with a [`StepReport`]. The
//! closed-loop simulator ([`crate::sim::Simulation`]) drives the very same object, fed by its sensor
//! models: there is one code path.
//!
//! # What real data does, and what the system does about it
//! - **Irregular periods.** The period handed to the observer and the law is the difference of
//!   the time stamps of consecutive accepted measurements. A difference within
//!   [`SystemSettings::period_tolerance`] of [`SystemSettings::nominal_period`] is taken as exactly
//!   nominal (this removes the round-off of `t_k − t_{k−1}`, so a regular stream behaves as a
//!   fixed-rate discrete controller); a longer gap than [`SystemSettings::max_period`] is clamped to
//!   it (reported as `dt_clamped`). ζ advances by the same period: across a long gap the reference
//!   point waits for the vehicle instead of running away while guidance is blind.
//! - **Rejected measurements.** A measurement whose time stamp is not after the last accepted one
//!   ([`Rejection::Duplicate`], [`Rejection::Backwards`]), closer to it than
//!   [`SystemSettings::min_period`] ([`Rejection::TooSoon`]), or with a non-finite or out-of-range
//!   value ([`Rejection::Invalid`]) is not integrated: ζ, the observer and the law are untouched,
//!   and the step returns the held command with the reason in the report.
//! - **Missing or stale measurements.** [`GuidanceSystem::hold`] is the step without a measurement:
//!   it returns the last command. Once the newest accepted measurement is older than
//!   [`SystemSettings::stale_after`] (and before the first one) the output is the **safe command**
//!   [`SystemSettings::safe_command`] (default `u_r = 0`, `r_r = 0`: stop and do not turn; the inner
//!   loop brings the vehicle to rest relative to the water) and [`StepReport::safe_command`] says so.
//!   The next accepted measurement resumes guidance.
//! - **Optional velocity.** The ground velocity `(u, v)` and the yaw rate `r` are optional in a
//!   [`Measurement`]. When absent, the last measured value is used while it is no older than
//!   `stale_after` ([`VelocitySource::Held`]); otherwise the kinematic assumption that the inner loop
//!   tracks the last references without sway: `u = u_r`, `v = 0`, `r = r_r`
//!   ([`VelocitySource::Commanded`]). The report says which was used.
//!
//! A step allocates nothing (if the law and the observer do not: the crate's do not;
//! `tests/system.rs` counts).
//!
//! # Example
//! A few steps with the Lyapunov law (Eq. 43) on the paper's circle, a duplicate and a backwards
//! time stamp rejected, then a gap that ends in the safe command:
//!
//! ```
//! use vrp_guidance::guidance::{InputBox, LyapunovLaw, Reference};
//! use vrp_guidance::path::Circle;
//! use vrp_guidance::system::{GuidanceSystem, GuidanceSystemParts, Measurement, MeasurementStatus,
//!                            Rejection, SystemSettings};
//!
//! let mut gs = GuidanceSystem::new(GuidanceSystemParts {
//!     path: Box::new(Circle::new([0.0, 0.0], 30.0).unwrap()),
//!     initial_zeta: 0.0,
//!     reference: Reference::default(),          // U_d = 0.5 m/s, E_x = 0.8 m
//!     input_box: InputBox::default(),
//!     observer: None,
//!     guidance: Box::new(LyapunovLaw::default()),
//!     settings: SystemSettings::default(),      // nominal period 0.1 s, stale after 2 s
//! })
//! .unwrap();
//! // Pose only (no velocity sensor): (x, y) in m, ψ in rad, NED.
//! let out = gs.step(&Measurement::pose(0.0, 20.0, 0.0, 0.0)).unwrap();
//! assert_eq!(out.report.measurement, MeasurementStatus::Accepted);
//! assert!(!out.report.safe_command);
//! let (u_r, r_r) = (out.command.u_ref, out.command.r_ref);
//! assert!((0.0..=1.0).contains(&u_r) && (-0.2..=0.2).contains(&r_r));
//! // With ground velocity and yaw rate, 0.1 s later.
//! let m = Measurement::pose(0.1, 20.05, 0.0, 0.0).with_ground_velocity(0.5, 0.0).with_yaw_rate(0.0);
//! let out = gs.step(&m).unwrap();
//! assert_eq!(out.report.dt, 0.1);
//! // The same time stamp again, then one from the past: rejected, command held.
//! let again = gs.step(&m).unwrap();
//! assert_eq!(again.report.measurement, MeasurementStatus::Rejected(Rejection::Duplicate));
//! assert_eq!(again.command, out.command);
//! let old = gs.step(&Measurement::pose(0.05, 20.0, 0.0, 0.0)).unwrap();
//! assert_eq!(old.report.measurement, MeasurementStatus::Rejected(Rejection::Backwards));
//! // No measurement for 1 s: hold; for more than 2 s: the safe command.
//! assert!(!gs.hold(1.1).unwrap().report.safe_command);
//! let safe = gs.hold(2.2).unwrap();
//! assert!(safe.report.safe_command);
//! assert_eq!((safe.command.u_ref, safe.command.r_ref), (0.0, 0.0));
//! ```

use crate::guidance::{
    Guidance, GuidanceCommand, GuidanceContext, GuidanceReport, InputBox, Reference,
};
use crate::math::{rk4, ssa, RecentValues};
use crate::observer::{ObserverContext, ObserverReport, SideslipObserver};
use crate::path::{Path, MAX_COORDINATE};
use crate::vrp::{vrp_errors, VrpErrors};
use crate::ConfigError;
use std::f64::consts::PI;
use thiserror::Error;

/// Largest measured ground-speed component accepted (m/s); beyond it a measurement is rejected as
/// [`Rejection::Invalid`] (no marine vehicle this crate models moves at 50 m/s).
pub const MAX_MEASURED_SPEED: f64 = 50.0;
/// Largest measured yaw-rate magnitude accepted (rad/s).
pub const MAX_MEASURED_YAW_RATE: f64 = 10.0;

/// One timestamped measurement: pose, and optionally ground velocity and yaw rate.
///
/// NED frame, SI units: `x` North and `y` East (m), heading `psi` (rad, any value; wrapped to
/// [−π, π)), ground-referenced body velocity `(u, v)` (m/s, i.e. velocity over ground in body
/// axes, as a DVL in bottom-track or a GNSS velocity rotated by the heading gives), yaw rate `r`
/// (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Time stamp (s), any origin; must increase from one accepted measurement to the next.
    pub t: f64,
    /// North position (m).
    pub x: f64,
    /// East position (m).
    pub y: f64,
    /// Heading ψ (rad).
    pub psi: f64,
    /// Ground-referenced body velocity `[u, v]` (m/s), if measured.
    pub ground_velocity: Option<[f64; 2]>,
    /// Yaw rate `r` (rad/s), if measured.
    pub yaw_rate: Option<f64>,
}

impl Measurement {
    /// A pose-only measurement at time `t` (s): `x`, `y` (m), `psi` (rad).
    pub fn pose(t: f64, x: f64, y: f64, psi: f64) -> Self {
        Self {
            t,
            x,
            y,
            psi,
            ground_velocity: None,
            yaw_rate: None,
        }
    }

    /// With a measured ground velocity `u`, `v` (m/s, body axes).
    pub fn with_ground_velocity(mut self, u: f64, v: f64) -> Self {
        self.ground_velocity = Some([u, v]);
        self
    }

    /// With a measured yaw rate `r` (rad/s).
    pub fn with_yaw_rate(mut self, r: f64) -> Self {
        self.yaw_rate = Some(r);
        self
    }

    /// The first field that is not finite or out of range, as a [`Rejection::Invalid`] name.
    fn invalid_field(&self) -> Option<&'static str> {
        let c = MAX_COORDINATE;
        let inr = |v: f64, lim: f64| v.is_finite() && v.abs() <= lim;
        if !self.t.is_finite() {
            return Some("t");
        }
        if !inr(self.x, c) {
            return Some("x");
        }
        if !inr(self.y, c) {
            return Some("y");
        }
        if !self.psi.is_finite() {
            return Some("psi");
        }
        if let Some([u, v]) = self.ground_velocity {
            if !inr(u, MAX_MEASURED_SPEED) {
                return Some("u");
            }
            if !inr(v, MAX_MEASURED_SPEED) {
                return Some("v");
            }
        }
        if let Some(r) = self.yaw_rate {
            if !inr(r, MAX_MEASURED_YAW_RATE) {
                return Some("r");
            }
        }
        None
    }
}

/// Settings of a [`GuidanceSystem`], with documented defaults; check them with
/// [`SystemSettings::validate`] (done by [`GuidanceSystem::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SystemSettings {
    /// Nominal guidance period δ (s), the period the law and observer were designed for. Default 0.1
    /// (paper §6.1). Range [1e-5, 10].
    pub nominal_period: f64,
    /// Periods within this of `nominal_period` are taken as exactly nominal (s). Default 1e-6.
    /// Range [0, nominal_period / 10].
    pub period_tolerance: f64,
    /// Measurements closer than this to the last accepted one are rejected as too soon (s). Default
    /// 1e-3. Range (0, nominal_period].
    pub min_period: f64,
    /// Longer periods are clamped to this (s) for the observer, the law and ζ. Default 1.0.
    /// Range [nominal_period, 100].
    pub max_period: f64,
    /// Age of the newest accepted measurement beyond which the safe command is output (s).
    /// Default 2.0 (two missed fixes of a 1 Hz GNSS). Range [nominal_period, 3600].
    pub stale_after: f64,
    /// Step of the RK4 integration of ζ (Eq. 8) within a period (s). Default 0.01. Range
    /// [1e-6, nominal_period].
    pub zeta_step: f64,
    /// The safe command `(u_r, r_r)` (m/s, rad/s) output before the first measurement and when the
    /// measurements are stale. Default `(0, 0)`: stop, do not turn. Clipped into the input box by
    /// [`GuidanceSystem::new`] (so the default is admissible for any box). Range ±20 m/s, ±10 rad/s.
    pub safe_command: GuidanceCommandSetting,
    /// The end of an open path: the reference point's deceleration, the arrival radius, whether a
    /// simulation ends there ([`MissionSettings`]).
    pub mission: MissionSettings,
}

/// When a run ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum MissionEnd {
    /// After the scenario's `duration` (the default).
    #[default]
    Duration,
    /// When the mission is complete (reference point stopped at the end of an open path and the
    /// vehicle within `arrival_radius` of it), or after `duration` if that comes first.
    AtPathEnd,
}

/// The end of an open path (spline, polyline): how the reference point stops there and when the
/// mission counts as complete.
///
/// On a path with an end `ζ_end` ([`Path::end`]) the reference point's speed along the path is
/// limited so that it stops there with a constant deceleration `a`: `U(ζ) = min(U_d, √(2·a·s))`,
/// where `s = (ζ_end − ζ)·‖P_d′(ζ)‖` is the arc length still to go (exact for a polyline, whose ζ is
/// arc length), and ζ̇ = U(ζ)/‖P_d′(ζ)‖ replaces Eq. (8). It starts braking `U_d²/(2a)` before the end
/// and holds ζ = ζ_end afterwards; the guidance laws and the observer see `U` in place of `U_d`
/// (floored at 10⁻³·U_d so that laws which need a positive path speed stay defined), so the VRP laws
/// station-keep on the final point. The mission is complete at the first accepted measurement with
/// ζ = ζ_end and the vehicle (its measured position) within `arrival_radius` of P_d(ζ_end)
/// ([`GuidanceSystem::mission_complete`]). Closed and unbounded paths (circle, lemniscate, line) have
/// no end: nothing changes for them.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct MissionSettings {
    /// When a simulation ends ([`crate::sim::Simulation::run_for`]). Default `duration`.
    pub end: MissionEnd,
    /// Deceleration `a` of the reference point before the end of the path (m/s²), in [10⁻⁴, 10].
    /// Default 0.05 (from U_d = 0.5 m/s it brakes over the last 2.5 m).
    pub deceleration: f64,
    /// Distance (m) of the vehicle from the final point within which the mission is complete, in
    /// [10⁻³, 10⁴]. Default 2.
    pub arrival_radius: f64,
}

impl Default for MissionSettings {
    fn default() -> Self {
        Self {
            end: MissionEnd::Duration,
            deceleration: 0.05,
            arrival_radius: 2.0,
        }
    }
}

impl MissionSettings {
    /// Ranges as documented on the fields.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::require_in_range("mission.deceleration", self.deceleration, 1e-4, 10.0)?;
        ConfigError::require_in_range("mission.arrival_radius", self.arrival_radius, 1e-3, 1e4)
    }
}

/// The moment the mission was complete (see [`MissionSettings`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MissionComplete {
    /// Time (s).
    pub t: f64,
    /// Along-track VRP error then (m).
    pub x_e: f64,
    /// Cross-track VRP error then (m).
    pub y_e: f64,
    /// Heading error then (rad).
    pub psi_e: f64,
    /// Distance of the vehicle from the final point (m).
    pub distance: f64,
}

/// Reference speed `U(ζ)` (m/s) on a path ending at `end` ([`MissionSettings`]).
fn reference_speed(path: &dyn Path, end: Option<f64>, ud: f64, decel: f64, zeta: f64) -> f64 {
    match end {
        None => ud,
        Some(e) => {
            let s = (e - zeta).max(0.0) * path.eval(zeta).speed();
            ud.min((2.0 * decel * s).sqrt())
        }
    }
}

/// A `(u_r, r_r)` pair in a settings struct (serialisable twin of [`GuidanceCommand`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct GuidanceCommandSetting {
    /// Surge-speed reference `u_r` (m/s). Default 0.
    pub u_ref: f64,
    /// Yaw-rate reference `r_r` (rad/s). Default 0.
    pub r_ref: f64,
}

impl Default for SystemSettings {
    fn default() -> Self {
        Self {
            nominal_period: 0.1,
            period_tolerance: 1e-6,
            min_period: 1e-3,
            max_period: 1.0,
            stale_after: 2.0,
            zeta_step: 0.01,
            safe_command: GuidanceCommandSetting::default(),
            mission: MissionSettings::default(),
        }
    }
}

impl SystemSettings {
    /// The defaults for a nominal period `period` (s) and a ζ step `zeta_step` (s): the bounds that
    /// the defaults express in periods scale with it (`max_period = max(1, period)`, `stale_after =
    /// max(2, 2·period)`, `min_period = min(1e-3, period/2)`, `period_tolerance = min(1e-6,
    /// period/10)`). The simulator uses `(rates.guidance_dt, rates.plant_dt)`.
    pub fn for_period(period: f64, zeta_step: f64) -> Self {
        Self {
            nominal_period: period,
            period_tolerance: 1e-6_f64.min(period / 10.0),
            min_period: 1e-3_f64.min(period / 2.0),
            max_period: 1.0_f64.max(period),
            stale_after: 2.0_f64.max(2.0 * period),
            zeta_step,
            safe_command: GuidanceCommandSetting::default(),
            mission: MissionSettings::default(),
        }
    }

    /// Every field in its documented range (names as `system.FIELD`). `input_box` is the box the
    /// safe command will be clipped into (not an error if outside).
    pub fn validate(&self, input_box: &InputBox) -> Result<(), ConfigError> {
        use ConfigError as E;
        let d = self.nominal_period;
        E::require_in_range("system.nominal_period", d, 1e-5, 10.0)?;
        E::require_in_range(
            "system.period_tolerance",
            self.period_tolerance,
            0.0,
            d / 10.0,
        )?;
        if !(self.min_period > 0.0 && self.min_period <= d) {
            return Err(E::OutOfRange {
                field: "system.min_period".into(),
                value: self.min_period,
                allowed: format!("(0, {d}] s (up to system.nominal_period)"),
            });
        }
        E::require_in_range("system.max_period", self.max_period, d, 100.0)?;
        E::require_in_range("system.stale_after", self.stale_after, d, 3600.0)?;
        E::require_in_range("system.zeta_step", self.zeta_step, 1e-6, d)?;
        self.mission.validate()?;
        let s = self.safe_command;
        let _ = input_box;
        E::require_in_range(
            "system.safe_command.u_ref",
            s.u_ref,
            -InputBox::MAX_SPEED,
            InputBox::MAX_SPEED,
        )?;
        E::require_in_range(
            "system.safe_command.r_ref",
            s.r_ref,
            -InputBox::MAX_YAW_RATE,
            InputBox::MAX_YAW_RATE,
        )
    }
}

/// Why a measurement was not integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// Same time stamp as the last accepted measurement.
    Duplicate,
    /// Time stamp before the last accepted measurement's.
    Backwards,
    /// Less than [`SystemSettings::min_period`] after the last accepted measurement.
    TooSoon,
    /// This field is not finite or out of range (`t`, `x`, `y`, `psi`, `u`, `v`, `r`; positions
    /// within ±[`MAX_COORDINATE`] m, speeds ±[`MAX_MEASURED_SPEED`] m/s, yaw rate
    /// ±[`MAX_MEASURED_YAW_RATE`] rad/s).
    Invalid(&'static str),
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejection::Duplicate => write!(f, "duplicate time stamp"),
            Rejection::Backwards => write!(f, "time stamp before the last accepted one"),
            Rejection::TooSoon => write!(f, "less than system.min_period after the last one"),
            Rejection::Invalid(field) => write!(f, "{field} is not finite or out of range"),
        }
    }
}

/// What happened to the step's measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeasurementStatus {
    /// Accepted and integrated.
    Accepted,
    /// No measurement this step ([`GuidanceSystem::hold`]).
    #[default]
    Missing,
    /// Rejected for this reason; nothing integrated.
    Rejected(Rejection),
}

/// Where the velocity given to the observer and the law came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VelocitySource {
    /// This step's measurement.
    #[default]
    Measured,
    /// The last measured value (no older than [`SystemSettings::stale_after`]).
    Held,
    /// The kinematic assumption `u = u_r`, `v = 0`, `r = r_r` (last references).
    Commanded,
}

/// Diagnostics of one step. Values that a rejected or missing measurement does not recompute
/// (ζ, errors, β̂, reports) are those of the last accepted step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// The step's clock (s): the measurement's time stamp, or the `now` of [`GuidanceSystem::hold`]
    /// (never earlier than a previous step's).
    pub t: f64,
    /// What happened to the measurement.
    pub measurement: MeasurementStatus,
    /// Whether the guidance law ran this step (an accepted measurement).
    pub law_ran: bool,
    /// Period handed to the observer and the law (s); 0 when nothing was integrated.
    pub dt: f64,
    /// Whether the period was clamped to [`SystemSettings::max_period`].
    pub dt_clamped: bool,
    /// Age of the newest accepted measurement at `t` (s); `None` before the first.
    pub measurement_age: Option<f64>,
    /// Whether the output is the safe command (stale or no measurement yet).
    pub safe_command: bool,
    /// Path parameter ζ (Eq. 8).
    pub zeta: f64,
    /// Desired point `P_d(ζ)` (m).
    pub pd: [f64; 2],
    /// VRP errors ε = (x_e, y_e), ψ_e (with β̂), γ_d (Eqs. 11, 21).
    pub errors: VrpErrors,
    /// The observer's β̂ (rad), if an observer runs.
    pub beta_hat: Option<f64>,
    /// The ground velocity `[u, v, r]` handed to the observer and the law.
    pub nu: [f64; 3],
    /// Source of `(u, v)` in `nu`.
    pub velocity_source: VelocitySource,
    /// Source of `r` in `nu`.
    pub yaw_rate_source: VelocitySource,
    /// The law's diagnostics (solver status, iterations, cost, fallback, own β estimate).
    pub guidance: GuidanceReport,
    /// The observer's internals, if an observer runs.
    pub observer: Option<ObserverReport>,
}

/// One step's result: the references for the inner loop and the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// `(u_r, r_r)` (m/s, rad/s).
    pub command: GuidanceCommand,
    /// Diagnostics.
    pub report: StepReport,
}

/// A component produced a non-finite value (a bug or a broken configuration, not bad data: bad data
/// is rejected and reported). The system's command stays the last good one; the caller should use
/// the safe command and [`GuidanceSystem::reset`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SystemError {
    /// A signal became NaN or infinite.
    #[error("non-finite value in {signal} at t = {t:.3} s")]
    NonFinite {
        /// Which signal.
        signal: &'static str,
        /// The step's clock (s).
        t: f64,
    },
}

/// The parts a [`GuidanceSystem`] is built from.
pub struct GuidanceSystemParts {
    /// The reference path.
    pub path: Box<dyn Path>,
    /// Initial path parameter ζ(0) (reduced modulo the period of a closed path).
    pub initial_zeta: f64,
    /// `U_d`, `E_x`.
    pub reference: Reference,
    /// The admissible references `𝒰`.
    pub input_box: InputBox,
    /// The sideslip observer, if any (β̂ = 0 without).
    pub observer: Option<Box<dyn SideslipObserver>>,
    /// The guidance law.
    pub guidance: Box<dyn Guidance>,
    /// Settings.
    pub settings: SystemSettings,
}

/// The guidance chain: measurements in, references out (module docs).
pub struct GuidanceSystem {
    path: Box<dyn Path>,
    guidance: Box<dyn Guidance>,
    observer: Option<Box<dyn SideslipObserver>>,
    reference: Reference,
    input_box: InputBox,
    settings: SystemSettings,
    initial_zeta: f64,
    path_end: Option<f64>,
    // State.
    zeta: f64,
    mission_complete: Option<MissionComplete>,
    clock: Option<f64>,
    last_t: Option<f64>,
    last_velocity: Option<(f64, [f64; 2])>,
    last_yaw_rate: Option<(f64, f64)>,
    command: GuidanceCommand,
    report: StepReport,
}

impl std::fmt::Debug for GuidanceSystem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GuidanceSystem")
            .field("guidance", &self.guidance.name())
            .field("observer", &self.observer.as_ref().map(|o| o.name()))
            .field("zeta", &self.zeta)
            .field("last_t", &self.last_t)
            .finish()
    }
}

impl GuidanceSystem {
    /// Assemble; validates the reference, the input box, the settings and the path at ζ(0).
    pub fn new(p: GuidanceSystemParts) -> Result<Self, ConfigError> {
        p.reference.validate()?;
        p.input_box.validate()?;
        p.settings.validate(&p.input_box)?;
        let mut settings = p.settings;
        let (u, r) = p
            .input_box
            .clip(settings.safe_command.u_ref, settings.safe_command.r_ref);
        settings.safe_command = GuidanceCommandSetting { u_ref: u, r_ref: r };
        let c = MAX_COORDINATE;
        ConfigError::require_in_range("path.zeta0", p.initial_zeta, -c, c)?;
        // A closed path's ζ lives in [lo, lo + period): reduce ζ(0) once so it starts there too.
        let initial_zeta = match p.path.period() {
            Some(per) => {
                let (lo, _) = p.path.domain();
                lo + (p.initial_zeta - lo).rem_euclid(per)
            }
            None => p.initial_zeta,
        };
        let pt = p.path.eval(initial_zeta);
        let finite =
            pt.p.iter()
                .chain(pt.d1.iter())
                .chain(pt.d2.iter())
                .all(|v| v.is_finite());
        if !(finite && pt.speed() > 1e-9) {
            return Err(ConfigError::Invalid {
                field: "path".into(),
                message: format!(
                    "at zeta0 = {initial_zeta} the path point is {:?} with derivative norm {}; \
                     it must be finite with norm > 0",
                    pt.p,
                    pt.speed()
                ),
            });
        }
        let path_end = p.path.end();
        if settings.mission.end == MissionEnd::AtPathEnd && path_end.is_none() {
            return Err(ConfigError::Invalid {
                field: "mission.end".into(),
                message:
                    "at-path-end needs an open path with an end (spline, polyline); this path \
                          is closed or unbounded"
                        .into(),
            });
        }
        let mut s = Self {
            path: p.path,
            guidance: p.guidance,
            observer: p.observer,
            reference: p.reference,
            input_box: p.input_box,
            settings,
            initial_zeta,
            path_end,
            zeta: initial_zeta,
            mission_complete: None,
            clock: None,
            last_t: None,
            last_velocity: None,
            last_yaw_rate: None,
            command: GuidanceCommand::default(),
            report: StepReport::default(),
        };
        s.reset();
        Ok(s)
    }

    /// Back to the state after [`GuidanceSystem::new`]: ζ(0), no measurement yet, law and
    /// observer reset.
    pub fn reset(&mut self) {
        self.zeta = self.initial_zeta;
        self.mission_complete = None;
        self.clock = None;
        self.last_t = None;
        self.last_velocity = None;
        self.last_yaw_rate = None;
        self.guidance.reset();
        if let Some(o) = self.observer.as_mut() {
            o.reset();
        }
        let sc = self.settings.safe_command;
        self.command = GuidanceCommand {
            u_ref: sc.u_ref,
            r_ref: sc.r_ref,
        };
        let point = self.path.eval(self.zeta);
        self.report = StepReport {
            zeta: self.zeta,
            pd: point.p,
            safe_command: true,
            beta_hat: self.observer.as_ref().map(|o| o.beta_hat()),
            observer: self.observer.as_ref().map(|o| o.report()),
            ..StepReport::default()
        };
    }

    /// Path parameter ζ of the reference point (Eq. 8), as of the last accepted measurement.
    pub fn zeta(&self) -> f64 {
        self.zeta
    }

    /// When the mission was complete, if it was (open paths only; [`MissionSettings`]).
    pub fn mission_complete(&self) -> Option<MissionComplete> {
        self.mission_complete
    }

    /// The guidance law.
    pub fn guidance(&self) -> &dyn Guidance {
        self.guidance.as_ref()
    }

    /// The observer, if any.
    pub fn observer(&self) -> Option<&dyn SideslipObserver> {
        self.observer.as_deref()
    }

    /// The path.
    pub fn path(&self) -> &dyn Path {
        self.path.as_ref()
    }

    /// `U_d`, `E_x`.
    pub fn reference(&self) -> Reference {
        self.reference
    }

    /// The input box.
    pub fn input_box(&self) -> InputBox {
        self.input_box
    }

    /// The settings.
    pub fn settings(&self) -> &SystemSettings {
        &self.settings
    }

    /// The last output command.
    pub fn command(&self) -> GuidanceCommand {
        self.command
    }

    /// The last report.
    pub fn report(&self) -> &StepReport {
        &self.report
    }

    /// One step with a measurement: integrate ζ over the period since the last accepted
    /// measurement, update the observer, run the law; or, for a rejected measurement, hold
    /// (module docs).
    pub fn step(&mut self, m: &Measurement) -> Result<Output, SystemError> {
        let rejection = match (m.invalid_field(), self.last_t) {
            (Some(field), _) => Some(Rejection::Invalid(field)),
            (None, Some(last)) if m.t == last => Some(Rejection::Duplicate),
            (None, Some(last)) if m.t < last => Some(Rejection::Backwards),
            (None, Some(last)) if m.t - last < self.settings.min_period => Some(Rejection::TooSoon),
            _ => None,
        };
        if let Some(r) = rejection {
            // A rejected stamp does not move the clock.
            let now = self.clock.unwrap_or(f64::NEG_INFINITY);
            return Ok(self.held(now, MeasurementStatus::Rejected(r)));
        }
        let t = m.t;
        let st = self.settings;
        let (dt, dt_clamped) = match self.last_t {
            None => (st.nominal_period, false),
            Some(last) => {
                let raw = t - last;
                if (raw - st.nominal_period).abs() <= st.period_tolerance {
                    (st.nominal_period, false)
                } else if raw > st.max_period {
                    (st.max_period, true)
                } else {
                    (raw, false)
                }
            }
        };
        if self.last_t.is_some() {
            self.advance_zeta(dt);
        }
        self.last_t = Some(t);
        self.clock = Some(self.clock.map_or(t, |c| c.max(t)));
        let nonfinite = |signal| SystemError::NonFinite { signal, t };
        if !self.zeta.is_finite() {
            return Err(nonfinite("path parameter zeta"));
        }
        // ψ as given when already wrapped (ssa is not bitwise idempotent).
        let psi = if (-PI..PI).contains(&m.psi) {
            m.psi
        } else {
            ssa(m.psi)
        };
        let eta = [m.x, m.y, psi];
        // Velocity: measured, held, or the kinematic assumption.
        let stale = st.stale_after;
        let (uv, velocity_source) = match m.ground_velocity {
            Some(uv) => {
                self.last_velocity = Some((t, uv));
                (uv, VelocitySource::Measured)
            }
            None => match self.last_velocity {
                Some((tv, uv)) if t - tv <= stale => (uv, VelocitySource::Held),
                _ => ([self.command.u_ref, 0.0], VelocitySource::Commanded),
            },
        };
        let (r, yaw_rate_source) = match m.yaw_rate {
            Some(r) => {
                self.last_yaw_rate = Some((t, r));
                (r, VelocitySource::Measured)
            }
            None => match self.last_yaw_rate {
                Some((tr, r)) if t - tr <= stale => (r, VelocitySource::Held),
                _ => (self.command.r_ref, VelocitySource::Commanded),
            },
        };
        let nu = [uv[0], uv[1], r];
        let point = self.path.eval(self.zeta);
        // The reference point's speed: U_d, or less while it stops at the end of an open path; the
        // observer and the law see it floored at 10⁻³·U_d (MissionSettings).
        let reference = Reference {
            ud: self
                .reference_speed(self.zeta)
                .max(1e-3 * self.reference.ud),
            ..self.reference
        };
        let raw = vrp_errors(&eta, &point, reference.ex, reference.ud, 0.0);
        if !(point.p.iter().chain(point.d1.iter()).all(|v| v.is_finite())
            && [raw.x_e, raw.y_e, raw.gamma_d, raw.gamma_d_rate]
                .iter()
                .all(|v| v.is_finite()))
        {
            return Err(nonfinite("path point P_d(zeta) / VRP errors"));
        }
        let beta_hat = self.observer.as_mut().map(|o| {
            o.update(&ObserverContext {
                t,
                dt,
                eps: [raw.x_e, raw.y_e],
                gamma_d: raw.gamma_d,
                psi: eta[2],
                nu,
                ud: reference.ud,
                ex: reference.ex,
            })
        });
        // Checked before β̂ reaches ψ_e and the guidance law, so the error names the observer.
        if beta_hat.is_some_and(|b| !b.is_finite()) {
            return Err(nonfinite("observer beta_hat"));
        }
        let errors = VrpErrors {
            psi_e: ssa(raw.gamma_d - beta_hat.unwrap_or(0.0) - eta[2]),
            ..raw
        };
        let ctx = GuidanceContext {
            t,
            dt,
            eta,
            nu,
            path: self.path.as_ref(),
            zeta: self.zeta,
            point,
            reference,
            beta_hat: beta_hat.unwrap_or(0.0),
            errors,
            input_box: self.input_box,
        };
        let command = self.guidance.step(&ctx);
        let guidance = self.guidance.report();
        if !(command.u_ref.is_finite() && command.r_ref.is_finite()) {
            return Err(nonfinite("guidance command (u_ref, r_ref)"));
        }
        self.command = command;
        if let (Some(end), None) = (self.path_end, self.mission_complete) {
            let distance = (eta[0] - point.p[0]).hypot(eta[1] - point.p[1]);
            if self.zeta >= end && distance <= st.mission.arrival_radius {
                self.mission_complete = Some(MissionComplete {
                    t,
                    x_e: errors.x_e,
                    y_e: errors.y_e,
                    psi_e: errors.psi_e,
                    distance,
                });
            }
        }
        self.report = StepReport {
            t,
            measurement: MeasurementStatus::Accepted,
            law_ran: true,
            dt,
            dt_clamped,
            measurement_age: Some(0.0),
            safe_command: false,
            zeta: self.zeta,
            pd: point.p,
            errors,
            beta_hat,
            nu,
            velocity_source,
            yaw_rate_source,
            guidance,
            observer: self.observer.as_ref().map(|o| o.report()),
        };
        Ok(Output {
            command,
            report: self.report,
        })
    }

    /// One step without a measurement at clock time `now` (s): the last command is held, or the
    /// safe command once the newest accepted measurement is older than
    /// [`SystemSettings::stale_after`] (or before the first). A `now` earlier than a previous step's
    /// clock does not move the clock back.
    pub fn hold(&mut self, now: f64) -> Result<Output, SystemError> {
        if !now.is_finite() {
            return Err(SystemError::NonFinite {
                signal: "hold(now): now",
                t: now,
            });
        }
        let now = self.clock.map_or(now, |c| c.max(now));
        self.clock = Some(now);
        Ok(self.held(now, MeasurementStatus::Missing))
    }

    /// Nothing integrated: the last command, or the safe command when stale.
    fn held(&mut self, now: f64, status: MeasurementStatus) -> Output {
        let age = self.last_t.map(|lt| (now - lt).max(0.0));
        let safe = age.is_none_or(|a| a > self.settings.stale_after);
        let sc = self.settings.safe_command;
        let command = if safe {
            GuidanceCommand {
                u_ref: sc.u_ref,
                r_ref: sc.r_ref,
            }
        } else {
            self.command
        };
        self.command = command;
        self.report = StepReport {
            t: if now.is_finite() { now } else { 0.0 },
            measurement: status,
            law_ran: false,
            dt: 0.0,
            dt_clamped: false,
            measurement_age: age,
            safe_command: safe,
            ..self.report
        };
        Output {
            command,
            report: self.report,
        }
    }

    /// Integrate ζ̇ = U_d / |p'(ζ)| (Eq. 8) over `dt` by RK4 in steps of `zeta_step` (the last one
    /// shorter if `dt` is not a whole multiple), reducing ζ modulo a closed path's period after each.
    fn advance_zeta(&mut self, dt: f64) {
        let h = self.settings.zeta_step;
        let n = (dt / h).round();
        let (full, rest) = if n >= 1.0 && (n * h - dt).abs() <= 1e-9 * dt {
            (n as u64, 0.0)
        } else {
            let k = (dt / h).floor();
            (k as u64, dt - k * h)
        };
        // ζ̇ depends on ζ alone during the call: repeated stage values are answered once.
        let mut rates = RecentValues::<f64, 4>::default();
        for _ in 0..full {
            self.zeta_rk4(h, &mut rates);
        }
        if rest > 0.0 {
            self.zeta_rk4(rest, &mut rates);
        }
    }

    /// `U(ζ)` (m/s): `U_d`, limited before the end of an open path ([`MissionSettings`]).
    fn reference_speed(&self, zeta: f64) -> f64 {
        reference_speed(
            self.path.as_ref(),
            self.path_end,
            self.reference.ud,
            self.settings.mission.deceleration,
            zeta,
        )
    }

    /// One RK4 step of ζ over `h`; `rates` remembers ζ̇ at recent ζ (the same path and speed).
    fn zeta_rk4(&mut self, h: f64, rates: &mut RecentValues<f64, 4>) {
        let (path, ud) = (self.path.as_ref(), self.reference.ud);
        let (end, decel) = (self.path_end, self.settings.mission.deceleration);
        let mut f = |_t: f64, x: &[f64; 1]| {
            [rates.get(x[0], |z| {
                path.eval(z)
                    .zeta_rate(reference_speed(path, end, ud, decel, z))
            })]
        };
        let z = rk4(&mut f, 0.0, &[self.zeta], h)[0];
        self.zeta = match self.path.period() {
            Some(p) => {
                let (lo, _) = self.path.domain();
                lo + (z - lo).rem_euclid(p)
            }
            // Held at the end of an open path (the last step's √ profile may overshoot by a
            // rounding error; within 1 µm of arc length the reference point has arrived).
            None => match end {
                Some(e) if z >= e || (e - z) * path.eval(z).speed() < 1e-6 => e,
                _ => z,
            },
        };
    }
}

/// The pose/velocity a measurement would report for a plant state: helper for simulators and
/// tests (ideal sensors).
pub fn ideal_measurement(t: f64, eta: &[f64; 3], nu: &[f64; 3]) -> Measurement {
    Measurement {
        t,
        x: eta[0],
        y: eta[1],
        psi: eta[2],
        ground_velocity: Some([nu[0], nu[1]]),
        yaw_rate: Some(nu[2]),
    }
}
