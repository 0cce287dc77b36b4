//! The closed-loop simulation engine: plant + environment + sensors + [`GuidanceSystem`] + inner
//! loop, in a multi-rate `step()` loop with pluggable recorders.
//!
//! The guidance chain (ζ and Eq. 8, VRP errors, observer, law, fallback) is not here: it is the
//! embeddable [`GuidanceSystem`] a vehicle would run, fed with the measurements the sensors give.
//! One plant step (period `plant_dt`) does, in order:
//! 1. at each guidance instant (every `guidance_dt`): measure (ideal sensors: the true pose, ground
//!    velocity and yaw rate); [`GuidanceSystem::step`] integrates ζ (Eq. 8) over the period,
//!    updates the sideslip observer, computes the VRP errors with β̂ (Eq. 11, 21) and calls the
//!    guidance law for `(u_r, r_r)`;
//! 2. at each inner-loop instant (every `inner_dt`): call the inner loop for `τ`, saturate it to the
//!    actuator limits;
//! 3. record a [`Sample`] at every `record_every`-th guidance instant;
//! 4. integrate the plant by RK4 over `plant_dt`, the current evaluated at each stage time; advance
//!    a stochastic current; wrap ψ;
//! 5. stop with [`SimError::NonFinite`] if any state or recorded signal is not finite (naming the
//!    signal and the step), and with [`SimError::Diverged`] if a plant velocity exceeds
//!    [`DIVERGENCE_LIMIT`].
//!
//! The guidance system's settings are [`SystemSettings::for_period`]`(guidance_dt, plant_dt)`: ζ is
//! integrated in RK4 steps of `plant_dt`, as it was when it was integrated together with the
//! plant, so the split changed no number of any run.
//!
//! On an open path (spline, polyline) the reference point stops at the end with a set deceleration
//! and the run records when the mission is complete ([`MissionSettings`], in the guidance system);
//! with [`MissionEnd::AtPathEnd`] [`Simulation::run_for`] ends there.
//!
//! A run is a pure function of its inputs (and the current's seed): deterministic.

use crate::control::{InnerLoop, InnerLoopContext};
use crate::env::{Current, CurrentSample};
use crate::guidance::{
    Guidance, GuidanceCommand, GuidanceContext, GuidanceReport, InputBox, Reference,
};
use crate::math::{rk4, ssa, RecentValues};
use crate::model::{Plant, PlantState, Tau};
use crate::observer::{ObserverReport, SideslipObserver};
use crate::path::Path;
use crate::sensors::{SensorModels, SensorSuite};
use crate::system::{
    ideal_measurement, GuidanceSystem, GuidanceSystemParts, Measurement, SystemError,
    SystemSettings,
};
pub use crate::system::{MissionComplete, MissionEnd, MissionSettings};
use crate::vrp::{crab_angle, vrp_errors, VrpErrors};
use crate::ConfigError;
use thiserror::Error;

/// Step sizes and duration.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Rates {
    /// Plant integration step (s). Default 0.01.
    pub plant_dt: f64,
    /// Inner-loop period (s), a whole multiple of `plant_dt`. Default 0.01.
    pub inner_dt: f64,
    /// Guidance period δ (s), a whole multiple of `inner_dt`. Default 0.1 (paper §6.1).
    pub guidance_dt: f64,
    /// Record every this many guidance steps (≥ 1). Default 1.
    pub record_every: u32,
}

impl Default for Rates {
    fn default() -> Self {
        Self {
            plant_dt: 0.01,
            inner_dt: 0.01,
            guidance_dt: 0.1,
            record_every: 1,
        }
    }
}

fn ratio(field: &str, big: f64, small: f64) -> Result<u64, ConfigError> {
    let k = (big / small).round();
    // Relative tolerance: 0.1/0.01 is 10.000000000000002 in binary, but 0.01 vs 0.00333 is not whole.
    if k < 1.0 || ((k * small - big).abs() > 1e-9 * big) {
        return Err(ConfigError::Invalid {
            field: field.into(),
            message: format!("{big} s is not a whole multiple (≥ 1) of {small} s"),
        });
    }
    Ok(k as u64)
}

impl Rates {
    /// Positive steps that divide each other; returns (plant steps per inner step, inner steps per guidance step).
    pub fn validate(&self) -> Result<(u64, u64), ConfigError> {
        ConfigError::require_in_range_unit("rates.plant_dt", self.plant_dt, 1e-5, 1.0, "s")?;
        ConfigError::require_in_range_unit("rates.inner_dt", self.inner_dt, 1e-5, 10.0, "s")?;
        ConfigError::require_in_range_unit("rates.guidance_dt", self.guidance_dt, 1e-5, 10.0, "s")?;
        if self.record_every == 0 {
            return Err(ConfigError::OutOfRange {
                field: "rates.record_every".into(),
                value: 0.0,
                allowed: ">= 1".into(),
            });
        }
        Ok((
            ratio("rates.inner_dt", self.inner_dt, self.plant_dt)?,
            ratio("rates.guidance_dt", self.guidance_dt, self.inner_dt)?,
        ))
    }
}

/// One recorded row. Units SI, angles rad. Optional fields are NaN-free: `None` means "not produced".
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// True pose `[x, y, ψ]`.
    pub eta: [f64; 3],
    /// True ground-referenced body velocity `[u, v, r]`.
    pub nu: [f64; 3],
    /// What the sensors handed to the guidance system at this instant (`None` with ideal sensors,
    /// and when nothing was handed on and the system held).
    pub measured: Option<Measurement>,
    /// Path parameter ζ.
    pub zeta: f64,
    /// Desired point `P_d(ζ)`.
    pub pd: [f64; 2],
    /// VRP errors (with β̂) of the *true* pose against `P_d(ζ)` (with ideal sensors, those the
    /// guidance system computed; with sensor models, recomputed from the true pose, so metrics
    /// measure the real tracking).
    pub errors: VrpErrors,
    /// True crab angle `atan2(v, u)` (rad).
    pub beta_true: f64,
    /// Observer's β̂ (rad), if an observer runs.
    pub beta_hat: Option<f64>,
    /// Guidance output.
    pub command: GuidanceCommand,
    /// Applied (saturated) actuator force and torque.
    pub tau: Tau,
    /// Whether the command was saturated (surge, yaw).
    pub saturated: (bool, bool),
    /// The current.
    pub current: CurrentSample,
    /// Guidance diagnostics.
    pub guidance: GuidanceReport,
    /// Observer internals, if an observer runs.
    pub observer: Option<ObserverReport>,
    /// Inner-loop internals.
    pub inner: crate::control::InnerLoopReport,
}

impl Sample {
    /// The context the guidance law saw at this sample, for replaying a recorded closed loop (the
    /// LNMPC's benchmarks): exact with ideal sensors and a reference point that moves at `U_d`
    /// (the recorded pose, velocity, errors and β̂ are then those the guidance system used); with
    /// sensor models the law saw the measurements instead, and near the end of an open path a
    /// slowed reference speed. `dt` is the guidance period (s).
    pub fn guidance_context<'a>(
        &self,
        path: &'a dyn Path,
        reference: Reference,
        input_box: InputBox,
        dt: f64,
    ) -> GuidanceContext<'a> {
        GuidanceContext {
            t: self.t,
            dt,
            eta: self.eta,
            nu: self.nu,
            path,
            zeta: self.zeta,
            point: path.eval(self.zeta),
            reference,
            beta_hat: self.beta_hat.unwrap_or(0.0),
            errors: self.errors,
            input_box,
        }
    }

    /// The first signal of this sample that is NaN or infinite, by name, or `None` if all are finite
    /// (optional fields count only when present).
    pub fn first_non_finite(&self) -> Option<&'static str> {
        let fin = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let e = &self.errors;
        let g = &self.guidance;
        let checks: [(&'static str, bool); 12] = [
            ("time", self.t.is_finite()),
            ("pose eta", fin(&self.eta)),
            ("velocity nu", fin(&self.nu)),
            (
                "path parameter zeta / P_d",
                self.zeta.is_finite() && fin(&self.pd),
            ),
            (
                "VRP errors",
                fin(&[e.x_e, e.y_e, e.psi_e, e.gamma_d, e.gamma_d_rate]),
            ),
            (
                "crab angle beta / beta_hat",
                self.beta_true.is_finite() && self.beta_hat.is_none_or(f64::is_finite),
            ),
            (
                "guidance command (u_ref, r_ref)",
                fin(&[self.command.u_ref, self.command.r_ref]),
            ),
            (
                "inner-loop force/torque",
                fin(&[self.tau.surge, self.tau.yaw]),
            ),
            (
                "current",
                fin(&[
                    self.current.speed,
                    self.current.direction,
                    self.current.ned.velocity[0],
                    self.current.ned.velocity[1],
                ]),
            ),
            (
                "guidance report (solve_time_us, cost, beta_estimate)",
                [g.solve_time_us, g.cost, g.beta_estimate]
                    .iter()
                    .all(|v| v.is_none_or(f64::is_finite)),
            ),
            (
                "observer report (s_eps, s_beta, lambda)",
                self.observer.is_none_or(|o| {
                    fin(&[
                        o.s_eps[0][0],
                        o.s_eps[0][1],
                        o.s_eps[1][0],
                        o.s_eps[1][1],
                        o.s_beta,
                        o.lambda[0],
                        o.lambda[1],
                    ])
                }),
            ),
            (
                "inner-loop report (s_u, s_r, adaptive_max)",
                fin(&[self.inner.s_u, self.inner.s_r, self.inner.adaptive_max]),
            ),
        ];
        checks.iter().find(|(_, ok)| !ok).map(|(name, _)| *name)
    }
}

/// Where samples go.
pub trait Recorder {
    /// Take one sample.
    fn record(&mut self, sample: &Sample);
}

/// Keeps every sample in memory.
#[derive(Debug, Default, Clone)]
pub struct MemoryRecorder {
    /// The samples, in time order.
    pub samples: Vec<Sample>,
}

impl Recorder for MemoryRecorder {
    fn record(&mut self, sample: &Sample) {
        self.samples.push(*sample);
    }
}

/// Discards samples (for benchmarks and soak runs that only need the summary).
#[derive(Debug, Default, Clone, Copy)]
pub struct NullRecorder;

impl Recorder for NullRecorder {
    fn record(&mut self, _: &Sample) {}
}

impl<F: FnMut(&Sample)> Recorder for F {
    fn record(&mut self, sample: &Sample) {
        self(sample)
    }
}

/// Counters over a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunSummary {
    /// Simulated time (s).
    pub duration: f64,
    /// Plant steps taken.
    pub plant_steps: u64,
    /// Guidance steps taken.
    pub guidance_steps: u64,
    /// Guidance steps where the law used its fallback.
    pub fallbacks: u64,
    /// Inner-loop steps with the surge force saturated.
    pub surge_saturated_steps: u64,
    /// Inner-loop steps with the yaw torque saturated.
    pub yaw_saturated_steps: u64,
    /// Inner-loop steps.
    pub inner_steps: u64,
    /// When the mission was complete (open paths only; see [`MissionSettings`]).
    pub mission_complete: Option<MissionComplete>,
    /// Guidance instants at which the sensors handed nothing on (the guidance system held).
    pub held_steps: u64,
    /// Guidance instants at which the output was the guidance system's safe command.
    pub safe_command_steps: u64,
}

/// A plant speed (m/s) or yaw rate (rad/s) beyond this magnitude means the integration diverged (no
/// marine vehicle moves at 1 km/s); the run stops with [`SimError::Diverged`] while the numbers are
/// still finite, rather than a step later with an overflow somewhere downstream.
pub const DIVERGENCE_LIMIT: f64 = 1e3;

/// Failures during a run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The plant state grew beyond [`DIVERGENCE_LIMIT`]: almost always an integration step
    /// (`rates.plant_dt`) too coarse for the vehicle's fastest (e.g. quadratic-damping) dynamics.
    #[error(
        "plant state diverged: {signal} = {value:.3e} is beyond +-{limit} at step {step} (t = {t:.3} s); \
         rates.plant_dt is probably too coarse for this vehicle"
    )]
    Diverged {
        /// Which state component.
        signal: &'static str,
        /// Its value.
        value: f64,
        /// The limit.
        limit: f64,
        /// Plant step index (the state after this many steps).
        step: u64,
        /// Time (s).
        t: f64,
    },
    /// A signal became NaN or infinite.
    #[error("non-finite value in {signal} at step {step} (t = {t:.3} s)")]
    NonFinite {
        /// Which signal.
        signal: &'static str,
        /// Plant step index: the step being computed for a controller output or a recorded
        /// sample, the number of steps taken for the integrated state (ψ, ν_r, ζ).
        step: u64,
        /// Time (s).
        t: f64,
    },
}

/// What a guidance system running elsewhere (another process, across a bus) answered at a guidance
/// instant of [`Simulation::step_remote`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RemoteAnswer {
    /// The references to apply from this instant on (the last ones received, if none came).
    pub command: GuidanceCommand,
    /// The remote guidance system's path parameter ζ, if it publishes it: the recorded VRP errors are
    /// those of the true pose against `P_d(ζ)`. `None` (or a non-finite value): the simulation's own
    /// guidance system is stepped with the same measurement as a shadow, for its ζ and β̂ only.
    pub zeta: Option<f64>,
    /// The remote observer's β̂ (rad), if published (used with `zeta`).
    pub beta_hat: Option<f64>,
    /// Whether the command is the remote system's safe command.
    pub safe_command: bool,
}

/// A guidance system the simulated vehicle reaches over a link (e.g. an MQTT broker): the vehicle
/// hands on its measurement at each guidance instant and applies what comes back.
pub trait RemoteGuidance {
    /// At the guidance instant `t` (s): publish what the sensors measured (`None`: nothing was
    /// delivered at this instant) and return the references to apply. A link that loses the
    /// connection returns the last references it had (the vehicle's inner loop keeps following
    /// them, as a real one would); it never fails the run.
    fn exchange(&mut self, t: f64, measured: Option<&Measurement>) -> RemoteAnswer;
}

/// Largest initial speed magnitude accepted by [`Simulation::new`] (m/s, rad/s): ground speed ≤ 20
/// plus a current ≤ 10 gives a relative speed ≤ 30; this leaves margin and keeps the quadratic damping
/// terms far from overflow.
pub const MAX_INITIAL_SPEED: f64 = 50.0;

/// Everything a closed-loop run is made of: plant, environment (current), sensors, the
/// [`GuidanceSystem`] and the inner loop.
///
/// Usually built from a [`Scenario`](crate::scenario::Scenario); [`Simulation::new`] takes the parts
/// directly. A run is deterministic for a seed.
///
/// ```
/// use vrp_guidance::scenario::Scenario;
/// use vrp_guidance::sim::Sample;
///
/// // Defaults: the auxiliary law (43) and a PI inner loop on Blucy, the R = 30 m circle, no current.
/// let scenario = Scenario { duration: 10.0, ..Scenario::default() };
/// let mut sim = scenario.build()?;
/// let mut recorded = 0;
/// let mut count = |_: &Sample| recorded += 1; // any FnMut(&Sample) is a recorder
/// let summary = sim.run_for(10.0, &mut count)?;
///
/// assert_eq!(summary.guidance_steps, 100); // δ = 0.1 s over 10 s
/// assert_eq!(recorded, 100); // one sample per guidance step (`record_every` = 1)
/// // ζ moves at ζ̇ = U_d/R (Eq. 8 on the circle), independent of the vehicle; the guidance system
/// // advanced it last at the guidance instant t = 9.9 s: 9.9 · 0.5/30 rad.
/// assert!((sim.zeta() - 9.9 * 0.5 / 30.0).abs() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Simulation {
    plant: Plant,
    current: Current,
    system: GuidanceSystem,
    sensors: Option<SensorSuite>,
    inner: Box<dyn InnerLoop>,
    rates: Rates,
    plant_per_inner: u64,
    inner_per_guidance: u64,
    initial: PlantState,
    // Run state.
    state: PlantState,
    step: u64,
    command: GuidanceCommand,
    tau: Tau,
    saturated: (bool, bool),
    last_sample: Option<Sample>,
    summary: RunSummary,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("guidance", &self.system.guidance().name())
            .field("inner", &self.inner.name())
            .field("t", &self.time())
            .finish()
    }
}

/// The parts of a [`Simulation`].
pub struct SimulationParts {
    /// The plant.
    pub plant: Plant,
    /// The current.
    pub current: Current,
    /// The path.
    pub path: Box<dyn Path>,
    /// The guidance law.
    pub guidance: Box<dyn Guidance>,
    /// The inner loop.
    pub inner: Box<dyn InnerLoop>,
    /// The sideslip observer, if any.
    pub observer: Option<Box<dyn SideslipObserver>>,
    /// `U_d`, `E_x`.
    pub reference: Reference,
    /// The admissible input set.
    pub input_box: InputBox,
    /// Step sizes.
    pub rates: Rates,
    /// Initial plant state (the vehicle starts at rest relative to the *ground* if `nu_r` is set so).
    pub initial: PlantState,
    /// Initial path parameter ζ(0).
    pub initial_zeta: f64,
    /// The end of an open path and of the run.
    pub mission: MissionSettings,
    /// Sensor models (`None`: ideal sensors, the true state at every guidance instant).
    pub sensors: Option<SensorModels>,
    /// Seed of the sensor noise and dropouts (the scenario's seed).
    pub sensor_seed: u64,
}

impl Simulation {
    /// Assemble a simulation; validates the rates, reference and input box.
    pub fn new(p: SimulationParts) -> Result<Self, ConfigError> {
        let (plant_per_inner, inner_per_guidance) = p.rates.validate()?;
        p.reference.validate()?;
        p.input_box.validate()?;
        p.current.validate()?;
        let (c, v) = (crate::path::MAX_COORDINATE, MAX_INITIAL_SPEED);
        let x = &p.initial;
        ConfigError::require_in_range("initial.eta[0] (x)", x.eta[0], -c, c)?;
        ConfigError::require_in_range("initial.eta[1] (y)", x.eta[1], -c, c)?;
        ConfigError::require_finite("initial.eta[2] (psi)", x.eta[2])?;
        ConfigError::require_in_range("initial.nu_r[0] (u_r)", x.nu_r[0], -v, v)?;
        ConfigError::require_in_range("initial.nu_r[1] (v_r)", x.nu_r[1], -v, v)?;
        ConfigError::require_in_range("initial.nu_r[2] (r)", x.nu_r[2], -v, v)?;
        let system = GuidanceSystem::new(GuidanceSystemParts {
            path: p.path,
            initial_zeta: p.initial_zeta,
            reference: p.reference,
            input_box: p.input_box,
            observer: p.observer,
            guidance: p.guidance,
            settings: SystemSettings {
                mission: p.mission,
                ..SystemSettings::for_period(p.rates.guidance_dt, p.rates.plant_dt)
            },
        })?;
        let sensors = match &p.sensors {
            Some(m) => Some(SensorSuite::new(
                m,
                p.rates.plant_dt,
                system.settings().stale_after,
                p.sensor_seed,
            )?),
            None => None,
        };
        let mut initial = p.initial;
        initial.eta[2] = ssa(initial.eta[2]);
        Ok(Self {
            plant: p.plant,
            current: p.current,
            system,
            sensors,
            inner: p.inner,
            rates: p.rates,
            plant_per_inner,
            inner_per_guidance,
            initial,
            state: initial,
            step: 0,
            command: GuidanceCommand::default(),
            tau: Tau::default(),
            saturated: (false, false),
            last_sample: None,
            summary: RunSummary::default(),
        })
    }

    /// Current simulated time (s).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.rates.plant_dt
    }

    /// The plant state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// The path parameter ζ, as of the last guidance instant (Eq. 8; integrated by the
    /// [`GuidanceSystem`]).
    pub fn zeta(&self) -> f64 {
        self.system.zeta()
    }

    /// The guidance system (ζ, observer, law, fallback, diagnostics).
    pub fn system(&self) -> &GuidanceSystem {
        &self.system
    }

    /// The counters so far.
    pub fn summary(&self) -> &RunSummary {
        &self.summary
    }

    /// The guidance law.
    pub fn guidance(&self) -> &dyn Guidance {
        self.system.guidance()
    }

    /// The current model.
    pub fn current(&self) -> &Current {
        &self.current
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The most recent guidance-instant sample.
    pub fn last_sample(&self) -> Option<&Sample> {
        self.last_sample.as_ref()
    }

    /// Back to the initial conditions; every component reset.
    pub fn reset(&mut self) {
        self.state = self.initial;
        self.step = 0;
        self.command = GuidanceCommand::default();
        self.tau = Tau::default();
        self.saturated = (false, false);
        self.last_sample = None;
        self.summary = RunSummary::default();
        self.current.reset();
        self.system.reset();
        if let Some(s) = self.sensors.as_mut() {
            s.reset();
        }
        self.inner.reset();
    }

    /// Advance one plant step, recording at guidance instants.
    pub fn step(&mut self, recorder: &mut dyn Recorder) -> Result<(), SimError> {
        self.advance(recorder, None)
    }

    /// Advance one plant step with the guidance system elsewhere: at a guidance instant the
    /// measurement (ideal, or the sensor models') goes to `remote` and its answer is the command; the
    /// plant, current, sensors, inner loop, recording and checks are those of [`Simulation::step`].
    /// The recorded errors are the true pose's against the remote's `P_d(ζ)` ([`RemoteAnswer`]); the
    /// guidance and observer reports are empty (they live in the remote process), and
    /// [`RunSummary::mission_complete`] is not tracked.
    pub fn step_remote(
        &mut self,
        recorder: &mut dyn Recorder,
        remote: &mut dyn RemoteGuidance,
    ) -> Result<(), SimError> {
        self.advance(recorder, Some(remote))
    }

    fn advance(
        &mut self,
        recorder: &mut dyn Recorder,
        remote: Option<&mut dyn RemoteGuidance>,
    ) -> Result<(), SimError> {
        let t = self.time();
        let current = self.current.sample(t);
        let nu = self.state.ground_velocity(current.ned.velocity);
        let eta = self.state.eta;
        let guidance_period = self.plant_per_inner * self.inner_per_guidance;
        let at_guidance = self.step.is_multiple_of(guidance_period);
        let mut sample = None;
        if let Some(s) = self.sensors.as_mut() {
            s.sample(self.step, t, &eta, &nu);
        }
        if let (true, Some(remote)) = (at_guidance, remote) {
            let measured = match self.sensors.as_mut() {
                None => Some(ideal_measurement(t, &eta, &nu)),
                Some(s) => s.measure(self.step, t),
            };
            let answer = remote.exchange(t, measured.as_ref());
            self.command = answer.command;
            let (zeta, beta_hat) = match answer.zeta.filter(|z| z.is_finite()) {
                Some(z) => (z, answer.beta_hat.filter(|b| b.is_finite())),
                None => {
                    let out = match &measured {
                        Some(m) => self.system.step(m),
                        None => self.system.hold(t),
                    };
                    let r = out
                        .map_err(|e| match e {
                            SystemError::NonFinite { signal, .. } => SimError::NonFinite {
                                signal,
                                step: self.step,
                                t,
                            },
                        })?
                        .report;
                    (r.zeta, r.beta_hat)
                }
            };
            self.summary.guidance_steps += 1;
            self.summary.held_steps += measured.is_none() as u64;
            self.summary.safe_command_steps += answer.safe_command as u64;
            sample = Some(Sample {
                t,
                eta,
                nu,
                measured: if self.sensors.is_some() {
                    measured
                } else {
                    None
                },
                zeta,
                pd: self.system.path().eval(zeta).p,
                errors: self.true_errors(&eta, zeta, beta_hat),
                beta_true: crab_angle(&nu),
                beta_hat,
                command: self.command,
                tau: Tau::default(),
                saturated: (false, false),
                current,
                guidance: GuidanceReport::default(),
                observer: None,
                inner: Default::default(),
            });
        } else if at_guidance {
            let (measured, out) = match self.sensors.as_mut() {
                None => (None, self.system.step(&ideal_measurement(t, &eta, &nu))),
                Some(s) => match s.measure(self.step, t) {
                    Some(m) => (Some(m), self.system.step(&m)),
                    None => (None, self.system.hold(t)),
                },
            };
            let out = out.map_err(|e| match e {
                SystemError::NonFinite { signal, .. } => SimError::NonFinite {
                    signal,
                    step: self.step,
                    t,
                },
            })?;
            let r = out.report;
            self.command = out.command;
            self.summary.guidance_steps += 1;
            if r.law_ran && r.guidance.fallback {
                self.summary.fallbacks += 1;
            }
            self.summary.mission_complete = self.system.mission_complete();
            self.summary.held_steps += (self.sensors.is_some() && measured.is_none()) as u64;
            self.summary.safe_command_steps += r.safe_command as u64;
            let errors = if self.sensors.is_none() {
                r.errors
            } else {
                self.true_errors(&eta, r.zeta, r.beta_hat)
            };
            sample = Some(Sample {
                t,
                eta,
                nu,
                measured,
                zeta: r.zeta,
                pd: r.pd,
                errors,
                beta_true: crab_angle(&nu),
                beta_hat: r.beta_hat,
                command: self.command,
                tau: Tau::default(),
                saturated: (false, false),
                current,
                guidance: r.guidance,
                observer: r.observer,
                inner: Default::default(),
            });
        }
        if self.step.is_multiple_of(self.plant_per_inner) {
            let p = self.plant.params();
            let cmd = self.inner.step(&InnerLoopContext {
                t,
                dt: self.rates.inner_dt,
                nu,
                u_ref: self.command.u_ref,
                r_ref: self.command.r_ref,
                surge_max: p.surge_force_max,
                surge_reverse_max: p.surge_force_reverse_max,
                yaw_max: p.yaw_torque_max,
            });
            if !(cmd.surge.is_finite() && cmd.yaw.is_finite()) {
                return Err(SimError::NonFinite {
                    signal: "inner-loop force/torque",
                    step: self.step,
                    t,
                });
            }
            self.tau = self.plant.saturate(cmd);
            self.saturated = (self.tau.surge != cmd.surge, self.tau.yaw != cmd.yaw);
            self.summary.inner_steps += 1;
            self.summary.surge_saturated_steps += self.saturated.0 as u64;
            self.summary.yaw_saturated_steps += self.saturated.1 as u64;
        }
        if let Some(mut s) = sample {
            s.tau = self.tau;
            s.saturated = self.saturated;
            s.inner = self.inner.report();
            // Nothing non-finite is ever handed to a recorder (no silent NaN in an output file): this
            // also covers the components' diagnostic reports.
            if let Some(signal) = s.first_non_finite() {
                return Err(SimError::NonFinite {
                    signal,
                    step: self.step,
                    t,
                });
            }
            if (self.summary.guidance_steps - 1).is_multiple_of(self.rates.record_every as u64) {
                recorder.record(&s);
            }
            self.last_sample = Some(s);
        }
        self.integrate(t, &current);
        self.step += 1;
        self.summary.plant_steps = self.step;
        self.summary.duration = self.time();
        let x = &self.state;
        if !x.eta.iter().chain(x.nu_r.iter()).all(|v| v.is_finite()) {
            return Err(SimError::NonFinite {
                signal: "plant state (eta, nu_r)",
                step: self.step,
                t: self.time(),
            });
        }
        for (signal, v) in [("u_r", x.nu_r[0]), ("v_r", x.nu_r[1]), ("r", x.nu_r[2])] {
            if v.abs() > DIVERGENCE_LIMIT {
                return Err(SimError::Diverged {
                    signal,
                    value: v,
                    limit: DIVERGENCE_LIMIT,
                    step: self.step,
                    t: self.time(),
                });
            }
        }
        if !self.system.zeta().is_finite() {
            return Err(SimError::NonFinite {
                signal: "path parameter zeta",
                step: self.step,
                t: self.time(),
            });
        }
        Ok(())
    }

    /// VRP errors (Eq. 11) and ψ_e = ssa(γ_d − β̂ − ψ) (Eq. 21) of the true pose `eta` against
    /// `P_d(zeta)`: the same formulas as the guidance system's, on the truth.
    fn true_errors(&self, eta: &[f64; 3], zeta: f64, beta_hat: Option<f64>) -> VrpErrors {
        let point = self.system.path().eval(zeta);
        let r = self.system.reference();
        let raw = vrp_errors(eta, &point, r.ex, r.ud, 0.0);
        VrpErrors {
            psi_e: ssa(raw.gamma_d - beta_hat.unwrap_or(0.0) - eta[2]),
            ..raw
        }
    }

    /// One RK4 step of the plant from `t`, where the current is `current_at_t`.
    fn integrate(&mut self, t: f64, current_at_t: &CurrentSample) {
        let h = self.rates.plant_dt;
        let x0 = [
            self.state.eta[0],
            self.state.eta[1],
            self.state.eta[2],
            self.state.nu_r[0],
            self.state.nu_r[1],
            self.state.nu_r[2],
        ];
        let (plant, current, tau) = (&self.plant, &self.current, self.tau);
        // The current is a function of time alone within the step: k₁ takes the sample the step
        // already drew at `t`, k₂ and k₃ share the one at `t + h/2` (same numbers, fewer sin/cos).
        let mut at = RecentValues::<CurrentSample, 2>::default();
        at.insert(t, *current_at_t);
        let mut f = |ti: f64, x: &[f64; 6]| -> [f64; 6] {
            let c = at.get(ti, |ti| current.sample(ti));
            plant.derivative(x, tau, &c.ned)
        };
        let x = rk4(&mut f, t, &x0, h);
        self.current.advance(h);
        self.state.eta = [x[0], x[1], ssa(x[2])];
        self.state.nu_r = [x[3], x[4], x[5]];
    }

    /// Run until `duration` (s), recording into `recorder`.
    pub fn run_for(
        &mut self,
        duration: f64,
        recorder: &mut dyn Recorder,
    ) -> Result<RunSummary, SimError> {
        let n = (duration / self.rates.plant_dt).round() as u64;
        let stop_at_end = self.system.settings().mission.end == MissionEnd::AtPathEnd;
        for _ in 0..n {
            self.step(recorder)?;
            if stop_at_end && self.summary.mission_complete.is_some() {
                break;
            }
        }
        Ok(self.summary)
    }
}
