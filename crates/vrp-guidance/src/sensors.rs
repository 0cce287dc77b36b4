//! Sensor models for the simulator: what a vehicle's navigation sensors would hand to the
//! [`GuidanceSystem`](crate::system::GuidanceSystem) instead of the true state.
//!
//! Four channels, each with its own sample period, additive white Gaussian noise, latency and
//! dropout probability, and its own seeded random stream:
//!
//! | channel | measures | typical sensor |
//! |---|---|---|
//! | `position` | `x`, `y` (m, NED) | GNSS receiver (surface) or USBL fix (submerged) |
//! | `heading` | `ψ` (rad) | gyrocompass / AHRS |
//! | `velocity` | ground-referenced body velocity `u`, `v` (m/s) | DVL in bottom track |
//! | `yaw_rate` | `r` (rad/s), plus a constant bias | rate gyro |
//!
//! A channel samples the true signal at the plant steps that are whole multiples of its period
//! (`t = 0, T, 2T, …`), adds `N(0, σ²)` per component (and the bias for the yaw rate), loses the
//! sample with probability `dropout`, and delivers it `latency` seconds later. At a guidance instant
//! [`SensorSuite::measure`] collects everything delivered and forms the
//! [`Measurement`] the guidance system gets (rules in `docs/sensors.md`):
//! - the pose is the newest delivered position and heading (zero-order hold between fixes: a 1 Hz
//!   GNSS beside a 10 Hz gyro gives the same position for ten guidance steps);
//! - the ground velocity and the yaw rate are given only when a new sample arrived, otherwise left
//!   out (the guidance system then holds the last one or falls back, see
//!   [`VelocitySource`](crate::system::VelocitySource));
//! - nothing is given (the caller holds) when no channel delivered anything new, before both a
//!   position and a heading have arrived, and when the newest position fix is older than the
//!   guidance system's `stale_after`.
//!
//! The time stamp is the guidance instant: latency is not compensated, as in a loop without a
//! navigation filter. The models are deterministic for a seed; a step allocates nothing (the delay
//! lines are allocated once, by [`SensorSuite::new`]).
//!
//! With [`Navigation::Kalman`] the pose handed on is instead that of two navigation filters: a
//! [`PositionFilter`] (dead reckoning on the DVL samples at their own times, rotated by the compass
//! heading, each fix blended in at the time it was taken) and a [`HeadingFilter`] (the rate gyro
//! integrated, the compass blended in, the gyro bias estimated), both extrapolated to the guidance
//! instant. Their noise parameters are the channels' own (a matched filter): σ_p of the position
//! channel, σ_v and the period of the velocity channel, σ_ψ of the heading channel, σ_r and the
//! period of the yaw-rate channel ([`SensorModels::position_filter`],
//! [`SensorModels::heading_filter`]).

use crate::math::{body_to_ned, Rng};
use crate::navigation::{HeadingFilter, HeadingFilterParams, PositionFilter, PositionFilterParams};
use crate::system::Measurement;
use crate::ConfigError;
use std::collections::VecDeque;

/// One channel's model, SI units (the noise `sigma` and the `bias` in the channel's unit: m, rad,
/// m/s or rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelModel {
    /// Sample period (s), a whole multiple of the plant step.
    pub period: f64,
    /// Standard deviation of the additive white Gaussian noise, per component.
    pub sigma: f64,
    /// Constant bias added to every sample (yaw rate only; 0 elsewhere).
    pub bias: f64,
    /// Delay from sampling to delivery (s), a whole multiple of the plant step (0 allowed).
    pub latency: f64,
    /// Probability in [0, 1] that a sample is lost (1: the sensor never delivers).
    pub dropout: f64,
}

impl ChannelModel {
    /// A perfect channel sampled every `period` seconds: no noise, no bias, no latency, no dropout.
    pub fn ideal(period: f64) -> Self {
        Self {
            period,
            sigma: 0.0,
            bias: 0.0,
            latency: 0.0,
            dropout: 0.0,
        }
    }
}

/// How the pose handed to the guidance system is formed from the position fixes and the compass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Navigation {
    /// The newest fix and compass reading, each held until the next (zero-order hold; the paper's
    /// loop has no navigation filter). The default.
    #[default]
    Hold,
    /// Navigation filters: a [`PositionFilter`] (dead reckoning on the measured ground velocity
    /// between fixes, each fix blended in by a Kalman gain at the time it was taken) and a
    /// [`HeadingFilter`] (gyro integrated, compass blended in; module docs). Without a ground
    /// velocity the fix itself is handed on, without a gyro the compass reading.
    Kalman,
}

/// The four channels of [`SensorSuite`], SI units, and how the pose is formed from them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModels {
    /// `x`, `y` (m).
    pub position: ChannelModel,
    /// `ψ` (rad).
    pub heading: ChannelModel,
    /// `u`, `v` over ground (m/s).
    pub velocity: ChannelModel,
    /// `r` (rad/s).
    pub yaw_rate: ChannelModel,
    /// The pose handed on: the newest readings, or the navigation filters' estimates.
    pub navigation: Navigation,
}

impl SensorModels {
    /// The navigation filter matched to these channels (σ_p of the position, σ_v and the period
    /// of the velocity, σ_ψ of the heading), its delay line long enough for the position's latency
    /// when it is run at most once per plant step `plant_dt` (s): what [`Navigation::Kalman`] runs.
    pub fn position_filter(&self, plant_dt: f64) -> Result<PositionFilter, ConfigError> {
        PositionFilter::new(
            PositionFilterParams {
                fix_sigma: self.position.sigma,
                velocity_sigma: self.velocity.sigma,
                heading_sigma: self.heading.sigma,
                velocity_period: self.velocity.period,
            },
            (self.position.latency / plant_dt).round() as usize + 2,
        )
    }

    /// The gyro-aided heading filter matched to these channels (σ_ψ of the heading, σ_r and the
    /// period of the yaw rate; the bias starts within 0.01 rad/s = 0.57 °/s): what
    /// [`Navigation::Kalman`] runs beside the position filter.
    pub fn heading_filter(&self) -> Result<HeadingFilter, ConfigError> {
        HeadingFilter::new(HeadingFilterParams {
            heading_sigma: self.heading.sigma,
            rate_sigma: self.yaw_rate.sigma,
            rate_period: self.yaw_rate.period,
            initial_bias_sigma: 0.01,
        })
    }

    /// Every channel perfect and sampled at `period` (s): with `period` = the guidance period this
    /// reproduces ideal sensors exactly (tested).
    pub fn ideal(period: f64) -> Self {
        let c = ChannelModel::ideal(period);
        Self {
            position: c,
            heading: c,
            velocity: c,
            yaw_rate: c,
            navigation: Navigation::Hold,
        }
    }
}

/// Largest sample period or latency accepted (s).
pub const MAX_SENSOR_DELAY: f64 = 100.0;

fn steps(field: &str, value: f64, plant_dt: f64, allow_zero: bool) -> Result<u64, ConfigError> {
    let lo = if allow_zero { 0.0 } else { plant_dt };
    ConfigError::require_in_range(field, value, lo, MAX_SENSOR_DELAY)?;
    let k = (value / plant_dt).round();
    if (k * plant_dt - value).abs() > 1e-9 * value.max(plant_dt) || (!allow_zero && k < 1.0) {
        return Err(ConfigError::Invalid {
            field: field.into(),
            message: format!(
                "{value} s is not a whole multiple of the plant step rates.plant_dt = {plant_dt} s"
            ),
        });
    }
    Ok(k as u64)
}

/// A delivered or in-flight sample.
#[derive(Debug, Clone, Copy)]
struct Reading {
    /// Plant step at which it is delivered.
    due: u64,
    /// Sample time (s).
    t: f64,
    value: [f64; 2],
}

#[derive(Debug, Clone)]
struct Channel {
    model: ChannelModel,
    period_steps: u64,
    latency_steps: u64,
    seed: u64,
    rng: Rng,
    in_flight: VecDeque<Reading>,
    newest: Option<Reading>,
    fresh: bool,
}

impl Channel {
    fn new(
        name: &str,
        model: ChannelModel,
        plant_dt: f64,
        sigma_max: f64,
        seed: u64,
    ) -> Result<Self, ConfigError> {
        let f = |s: &str| format!("sensors.{name}.{s}");
        let period_steps = steps(&f("period"), model.period, plant_dt, false)?;
        let latency_steps = steps(&f("latency"), model.latency, plant_dt, true)?;
        ConfigError::require_in_range(&f("sigma"), model.sigma, 0.0, sigma_max)?;
        ConfigError::require_in_range(&f("bias"), model.bias, -sigma_max, sigma_max)?;
        ConfigError::require_in_range(&f("dropout"), model.dropout, 0.0, 1.0)?;
        // At most latency/period + 1 samples are in flight at once.
        let cap = (latency_steps / period_steps + 2) as usize;
        Ok(Self {
            model,
            period_steps,
            latency_steps,
            seed,
            rng: Rng::new(seed),
            in_flight: VecDeque::with_capacity(cap),
            newest: None,
            fresh: false,
        })
    }

    fn reset(&mut self) {
        self.rng = Rng::new(self.seed);
        self.in_flight.clear();
        self.newest = None;
        self.fresh = false;
    }

    /// Sample the true `value` at plant step `step` (time `t`) if the period says so.
    fn sample(&mut self, step: u64, t: f64, value: [f64; 2], components: usize) {
        if !step.is_multiple_of(self.period_steps) {
            return;
        }
        // The draws do not depend on the dropout outcome, so the noise of sample n is the same
        // whatever the dropout probability.
        let lost = self.rng.uniform() < self.model.dropout;
        let mut v = value;
        for x in v.iter_mut().take(components) {
            *x += self.model.bias + self.model.sigma * self.rng.normal();
        }
        if !lost {
            self.in_flight.push_back(Reading {
                due: step + self.latency_steps,
                t,
                value: v,
            });
        }
    }

    /// Move what is due by `step` to `newest`; `fresh` says whether anything arrived.
    fn deliver(&mut self, step: u64) {
        self.fresh = false;
        while self.in_flight.front().is_some_and(|r| r.due <= step) {
            self.newest = self.in_flight.pop_front();
            self.fresh = true;
        }
    }
}

/// Seeds of the four channels for a scenario seed: independent streams, none equal to the
/// current's (which uses the scenario seed itself).
fn channel_seed(seed: u64, channel: u64) -> u64 {
    // SplitMix64 finaliser of (seed, channel): well-mixed and distinct per channel.
    let mut x = seed ^ (0x5E45_0125_0000_0000 | channel);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The simulator's sensors: four channels turning the true state into the [`Measurement`]s a
/// vehicle would see (module docs).
#[derive(Debug, Clone)]
pub struct SensorSuite {
    position: Channel,
    heading: Channel,
    velocity: Channel,
    yaw_rate: Channel,
    stale_after: f64,
    navigation: Option<(PositionFilter, HeadingFilter)>,
}

/// Largest noise standard deviations (and yaw-rate bias magnitude) accepted by the core, per
/// channel: 100 m, 2π rad, 10 m/s, 2 rad/s (the scenario file's limits in degrees are tighter:
/// 180°, 57.29 °/s).
pub const MAX_SIGMA: [f64; 4] = [100.0, 2.0 * std::f64::consts::PI, 10.0, 2.0];

impl SensorSuite {
    /// Validate the models against the plant step `plant_dt` (s) and build the channels, seeded
    /// from `seed`. `stale_after` (s) is the guidance system's age limit
    /// ([`SystemSettings::stale_after`](crate::system::SystemSettings::stale_after)): a position
    /// fix older than it is not handed on.
    pub fn new(
        models: &SensorModels,
        plant_dt: f64,
        stale_after: f64,
        seed: u64,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            position: Channel::new(
                "position",
                models.position,
                plant_dt,
                MAX_SIGMA[0],
                channel_seed(seed, 0),
            )?,
            heading: Channel::new(
                "heading",
                models.heading,
                plant_dt,
                MAX_SIGMA[1],
                channel_seed(seed, 1),
            )?,
            velocity: Channel::new(
                "velocity",
                models.velocity,
                plant_dt,
                MAX_SIGMA[2],
                channel_seed(seed, 2),
            )?,
            yaw_rate: Channel::new(
                "yaw_rate",
                models.yaw_rate,
                plant_dt,
                MAX_SIGMA[3],
                channel_seed(seed, 3),
            )?,
            stale_after,
            navigation: match models.navigation {
                Navigation::Hold => None,
                // measure() runs at most once per plant step, so the fix latency in plant steps
                // (+ 2) bounds the propagation times a late fix can fall between.
                Navigation::Kalman => {
                    Some((models.position_filter(plant_dt)?, models.heading_filter()?))
                }
            },
        })
    }

    /// Back to the initial state: streams re-seeded, nothing in flight.
    pub fn reset(&mut self) {
        self.position.reset();
        self.heading.reset();
        self.velocity.reset();
        self.yaw_rate.reset();
        if let Some((p, h)) = self.navigation.as_mut() {
            p.reset();
            h.reset();
        }
    }

    /// Sample the true pose `eta` and ground velocity `nu` at plant step `step` (time `t`, s). Call
    /// once per plant step, before [`SensorSuite::measure`] of the same step.
    pub fn sample(&mut self, step: u64, t: f64, eta: &[f64; 3], nu: &[f64; 3]) {
        self.position.sample(step, t, [eta[0], eta[1]], 2);
        self.heading.sample(step, t, [eta[2], 0.0], 1);
        self.velocity.sample(step, t, [nu[0], nu[1]], 2);
        self.yaw_rate.sample(step, t, [nu[2], 0.0], 1);
    }

    /// The navigation filters' step at the guidance instant `t` (s), after the channels delivered:
    /// nothing without [`Navigation::Kalman`].
    fn navigate(&mut self, t: f64) -> Result<(), ConfigError> {
        let Some((pf, hf)) = self.navigation.as_mut() else {
            return Ok(());
        };
        // Heading: the gyro integrated and the compass blended in, each at its sample's time
        // (the earlier first); without a gyro the compass reading is handed on as it is.
        let rate = self.yaw_rate.newest.filter(|_| self.yaw_rate.fresh);
        let compass = self.heading.newest.filter(|_| self.heading.fresh);
        let gyro_first = rate.filter(|r| compass.is_none_or(|c| r.t <= c.t));
        if let Some(r) = gyro_first {
            hf.propagate(r.t, r.value[0])?;
        }
        if let Some(c) = compass {
            if self.yaw_rate.newest.is_none() {
                hf.reset();
            }
            hf.advance(c.t)?;
            hf.correct(c.t, c.value[0])?;
        }
        if let Some(r) = rate.filter(|_| gyro_first.is_none()) {
            hf.propagate(r.t, r.value[0])?;
        }
        // Position: dead reckoning on the velocity samples' own times (a DVL sample is
        // `latency` old when it arrives), rotated by the compass heading at that time (taken
        // back from the newest one on the newest yaw rate) — the raw compass, not the filtered
        // heading: its error is white, so dead reckoning averages it out, while the filtered
        // heading's smaller error is correlated over the filter's time constant and would be
        // integrated into a drift. The estimate handed on is extrapolated to `t`.
        let v_ned = match (self.velocity.newest, self.heading.newest) {
            (Some(v), Some(h)) => {
                let r = self.yaw_rate.newest.map_or(0.0, |r| r.value[0]);
                Some((v.t, body_to_ned(h.value[0] - r * (h.t - v.t), v.value)))
            }
            _ => None,
        };
        match v_ned {
            Some((t_v, v)) => pf.propagate(t_v, v)?,
            None => pf.propagate(t, [0.0; 2])?,
        }
        if let (true, Some(p)) = (self.position.fresh, self.position.newest) {
            if v_ned.is_none() {
                // Nothing to dead-reckon on yet: the fix itself is the estimate.
                pf.reset();
                pf.propagate(t, [0.0; 2])?;
            }
            pf.correct(p.t, p.value)?;
        }
        Ok(())
    }

    /// What the guidance system gets at plant step `step` (time `t`, s): a measurement, or `None`
    /// when it should hold (module docs).
    pub fn measure(&mut self, step: u64, t: f64) -> Option<Measurement> {
        for c in [
            &mut self.position,
            &mut self.heading,
            &mut self.velocity,
            &mut self.yaw_rate,
        ] {
            c.deliver(step);
        }
        // A non-finite sample (only from a diverged plant, which the simulation reports itself) is
        // refused by the filters, which keep their last estimate.
        let _refused = self.navigate(t).is_err();
        let any =
            self.position.fresh || self.heading.fresh || self.velocity.fresh || self.yaw_rate.fresh;
        let (p, h) = (self.position.newest?, self.heading.newest?);
        if !any || t - p.t > self.stale_after {
            return None;
        }
        let fresh = |c: &Channel| c.newest.filter(|_| c.fresh).map(|r| r.value);
        let [x, y] = self
            .navigation
            .as_ref()
            .and_then(|(pf, _)| pf.estimate_at(t))
            .unwrap_or([p.value[0], p.value[1]]);
        let psi = self
            .navigation
            .as_ref()
            .and_then(|(_, hf)| hf.estimate_at(t))
            .unwrap_or(h.value[0]);
        Some(Measurement {
            t,
            x,
            y,
            // Wrapped by the guidance system (left as is when already in [−π, π)).
            psi,
            ground_velocity: fresh(&self.velocity),
            yaw_rate: fresh(&self.yaw_rate).map(|v| v[0]),
        })
    }
}

/// The `[sensors]` section of a scenario: ideal sensors unless `enabled = true`; with `enabled`,
/// each channel's fields default to the realistic values below (sources in `docs/sensors.md`).
///
/// Angles are in degrees where the field name ends in `_deg` (deg for the heading, deg/s for the
/// yaw rate), converted to radians by [`SensorConfig::models`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SensorConfig {
    /// `false` (default): ideal sensors — the guidance system sees the true pose, ground velocity and
    /// yaw rate at every guidance instant, and the CSV's `*_meas` columns are empty. `true`: the
    /// four channels below.
    pub enabled: bool,
    /// Position fixes `x`, `y`.
    pub position: PositionSensor,
    /// Heading `ψ`.
    pub heading: HeadingSensor,
    /// Ground velocity `u`, `v` (body axes).
    pub velocity: VelocitySensor,
    /// Yaw rate `r`.
    pub yaw_rate: YawRateSensor,
    /// The pose handed on: `"hold"` (default, the newest fix and compass reading) or `"kalman"`
    /// (navigation filters: [`Navigation`]).
    pub navigation: Navigation,
}

/// Position channel (GNSS / USBL class). Defaults: 1 Hz, σ = 0.7 m per axis (≈ 1 m horizontal
/// RMS), 0.1 s latency, 2 % of fixes lost.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct PositionSensor {
    /// Sample period (s), a whole multiple of `rates.plant_dt`, ≤ 100. Default 1.0.
    pub period: f64,
    /// Noise standard deviation per axis (m), in [0, 100]. Default 0.7.
    pub sigma: f64,
    /// Latency (s), a whole multiple of `rates.plant_dt`, in [0, 100]. Default 0.1.
    pub latency: f64,
    /// Probability that a fix is lost, in [0, 1]. Default 0.02.
    pub dropout: f64,
}

impl Default for PositionSensor {
    fn default() -> Self {
        Self {
            period: 1.0,
            sigma: 0.7,
            latency: 0.1,
            dropout: 0.02,
        }
    }
}

/// Heading channel (fibre-optic gyrocompass class). Defaults: 10 Hz, σ = 0.2°, 0.01 s latency, no
/// loss.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct HeadingSensor {
    /// Sample period (s). Default 0.1.
    pub period: f64,
    /// Noise standard deviation (deg), in [0, 180]. Default 0.2.
    pub sigma_deg: f64,
    /// Latency (s). Default 0.01.
    pub latency: f64,
    /// Probability that a sample is lost, in [0, 1]. Default 0.
    pub dropout: f64,
}

impl Default for HeadingSensor {
    fn default() -> Self {
        Self {
            period: 0.1,
            sigma_deg: 0.2,
            latency: 0.01,
            dropout: 0.0,
        }
    }
}

/// Ground-velocity channel (DVL bottom-track class). Defaults: 10 Hz, σ = 0.01 m/s per axis, 0.05 s
/// latency, 2 % of pings lost.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct VelocitySensor {
    /// Sample period (s). Default 0.1.
    pub period: f64,
    /// Noise standard deviation per axis (m/s), in [0, 10]. Default 0.01.
    pub sigma: f64,
    /// Latency (s). Default 0.05.
    pub latency: f64,
    /// Probability that a sample is lost, in [0, 1]. Default 0.02.
    pub dropout: f64,
}

impl Default for VelocitySensor {
    fn default() -> Self {
        Self {
            period: 0.1,
            sigma: 0.01,
            latency: 0.05,
            dropout: 0.02,
        }
    }
}

/// Yaw-rate channel (fibre-optic rate gyro class). Defaults: 10 Hz, σ = 0.01 °/s, bias 0.001 °/s
/// (3.6 °/h), 0.01 s latency, no loss.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct YawRateSensor {
    /// Sample period (s). Default 0.1.
    pub period: f64,
    /// Noise standard deviation (deg/s), in [0, 57.29]. Default 0.01.
    pub sigma_deg: f64,
    /// Constant bias (deg/s), in [−57.29, 57.29]. Default 0.001.
    pub bias_deg: f64,
    /// Latency (s). Default 0.01.
    pub latency: f64,
    /// Probability that a sample is lost, in [0, 1]. Default 0.
    pub dropout: f64,
}

impl Default for YawRateSensor {
    fn default() -> Self {
        Self {
            period: 0.1,
            sigma_deg: 0.01,
            bias_deg: 0.001,
            latency: 0.01,
            dropout: 0.0,
        }
    }
}

impl SensorConfig {
    /// The documented realistic sensors (`enabled = true`, every channel at its default).
    pub fn realistic() -> Self {
        Self {
            enabled: true,
            ..Self::default()
        }
    }

    /// The channel models in SI units (degrees converted), whether or not `enabled`.
    pub fn models(&self) -> SensorModels {
        let (p, h, v, r) = (self.position, self.heading, self.velocity, self.yaw_rate);
        SensorModels {
            position: ChannelModel {
                period: p.period,
                sigma: p.sigma,
                bias: 0.0,
                latency: p.latency,
                dropout: p.dropout,
            },
            heading: ChannelModel {
                period: h.period,
                sigma: h.sigma_deg.to_radians(),
                bias: 0.0,
                latency: h.latency,
                dropout: h.dropout,
            },
            velocity: ChannelModel {
                period: v.period,
                sigma: v.sigma,
                bias: 0.0,
                latency: v.latency,
                dropout: v.dropout,
            },
            yaw_rate: ChannelModel {
                period: r.period,
                sigma: r.sigma_deg.to_radians(),
                bias: r.bias_deg.to_radians(),
                latency: r.latency,
                dropout: r.dropout,
            },
            navigation: self.navigation,
        }
    }

    /// Check every field, naming it as in the scenario file: ranges always (also when not
    /// `enabled`), and, when `enabled`, that periods and latencies are whole multiples of the plant
    /// step `plant_dt` (s).
    pub fn validate(&self, plant_dt: f64) -> Result<(), ConfigError> {
        // Degree-valued fields are checked in degrees, so the message shows the value as written.
        ConfigError::require_in_range(
            "sensors.heading.sigma_deg",
            self.heading.sigma_deg,
            0.0,
            180.0,
        )?;
        let r_max = 1.0_f64.to_degrees();
        ConfigError::require_in_range(
            "sensors.yaw_rate.sigma_deg",
            self.yaw_rate.sigma_deg,
            0.0,
            r_max,
        )?;
        ConfigError::require_in_range(
            "sensors.yaw_rate.bias_deg",
            self.yaw_rate.bias_deg,
            -r_max,
            r_max,
        )?;
        if self.enabled {
            return SensorSuite::new(&self.models(), plant_dt, f64::INFINITY, 0).map(|_| ());
        }
        // Not used: every value must still be in range (so switching `enabled` on cannot reveal a
        // NaN), but whole multiples of the plant step are required only of sensors that run, so a
        // scenario with ideal sensors may use any `rates.plant_dt`.
        let m = self.models();
        for (i, (name, c)) in [
            ("position", m.position),
            ("heading", m.heading),
            ("velocity", m.velocity),
            ("yaw_rate", m.yaw_rate),
        ]
        .into_iter()
        .enumerate()
        {
            let f = |s: &str| format!("sensors.{name}.{s}");
            if !(c.period > 0.0 && c.period <= MAX_SENSOR_DELAY) {
                return Err(ConfigError::OutOfRange {
                    field: f("period"),
                    value: c.period,
                    allowed: format!("(0, {MAX_SENSOR_DELAY}] s"),
                });
            }
            ConfigError::require_in_range(&f("latency"), c.latency, 0.0, MAX_SENSOR_DELAY)?;
            ConfigError::require_in_range(&f("sigma"), c.sigma, 0.0, MAX_SIGMA[i])?;
            ConfigError::require_in_range(&f("dropout"), c.dropout, 0.0, 1.0)?;
        }
        Ok(())
    }
}
