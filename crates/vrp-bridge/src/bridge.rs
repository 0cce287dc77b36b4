//! The bridge's core, free of any transport: topic messages in, the guidance system's references
//! out as topic messages ([`Bridge`]).
//!
//! All decisions about the *data* are the [`GuidanceSystem`]'s (docs/guidance-system.md): the bridge
//! only turns messages into [`Measurement`]s and calls [`GuidanceSystem::step`] and
//! [`GuidanceSystem::hold`]; duplicates, stamps from the past, non-finite or out-of-range values,
//! stale data and the safe command are the system's rules, counted here by the reasons it reports.
//!
//! - **Assembling a measurement.** The vehicle's INS publishes one burst of topics per fix, all with
//!   the same stamp. Readings are grouped by stamp; a group with a position (both coordinates) and a
//!   heading is a measurement, with the ground velocity (both components) and the yaw rate if the
//!   group has them. At most [`MAX_GROUPS`] groups are kept (the oldest dropped first). A reading for
//!   a group already handed on starts the group again, so a duplicated burst reaches the system as a
//!   duplicate stamp. A reading whose flag says "not valid" is ignored (counted); latitude/longitude
//!   outside their ranges become a non-finite position, which the system rejects by field.
//! - **Time.** The vehicle's clock topic is the time: each tick hands the complete groups received
//!   since the last tick to [`GuidanceSystem::step`], in the order they became complete, then calls
//!   [`GuidanceSystem::hold`] at the tick's time (so data older than `stale_after` by the vehicle's
//!   clock gives the safe command) and publishes the result stamped with the tick. A simulated vehicle
//!   that runs its clock faster than real time is followed exactly. Without a tick the bridge
//!   publishes nothing (it has no time to stamp with); the transport publishes the safe command
//!   when the clock itself falls silent ([`Bridge::clock_lost`]).
//! - **Heading reference.** Blucy's heading autopilot takes ψ_r, not r_r. The bridge publishes
//!   `ψ_r(t_k) = ssa(ψ_r(t_{k−1}) + r_r(t_k)·Δt_k)`, `Δt_k = min(t_k − t_{k−1}, max_period)`,
//!   anchored to the measured heading at the first command and whenever guidance resumes after the
//!   safe command (during which it is held): its finite difference over a tick is exactly `r_r`, the
//!   feed-forward that Blucy's autopilot's derivative term `(ψ_r − ψ_r,prev)/dt − r` expects.

use crate::map::{Position, TopicMap};
use crate::payload::{self, PayloadError, StampUnit};
use std::collections::VecDeque;
use vrp_guidance::geo::Datum;
use vrp_guidance::math::ssa;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::system::{
    GuidanceSystem, GuidanceSystemParts, Measurement, MeasurementStatus, Rejection, SystemError,
};
use vrp_guidance::ConfigError;

/// Most stamp groups kept while they wait for their other topics.
pub const MAX_GROUPS: usize = 64;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Signal {
    Clock,
    Pos0,
    Pos1,
    Heading,
    Surge,
    Sway,
    YawRate,
}

#[derive(Debug, Clone, Copy, Default)]
struct Group {
    stamp: f64,
    values: [Option<f64>; 6],
    offered: bool,
    /// When it became complete (a counter), if it has.
    completed: Option<u64>,
}

impl Group {
    fn complete(&self) -> bool {
        self.values[0].is_some() && self.values[1].is_some() && self.values[2].is_some()
    }
}

/// What happened to the messages and measurements so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct BridgeStats {
    /// Messages received on navigation topics.
    pub nav_messages: u64,
    /// Clock ticks received.
    pub ticks: u64,
    /// Payloads that could not be read (garbage).
    pub payload_errors: u64,
    /// Readings flagged not valid by the vehicle.
    pub flagged_invalid: u64,
    /// Messages on a topic the map does not name.
    pub unknown_topic: u64,
    /// Groups dropped incomplete (a topic of the burst never came).
    pub incomplete_dropped: u64,
    /// Measurements the guidance system accepted.
    pub accepted: u64,
    /// Rejected as a duplicate stamp.
    pub rejected_duplicate: u64,
    /// Rejected as a stamp before the last accepted one.
    pub rejected_backwards: u64,
    /// Rejected as too soon after the last one.
    pub rejected_too_soon: u64,
    /// Rejected for a non-finite or out-of-range field.
    pub rejected_invalid: u64,
    /// Ticks without a new measurement (the system held).
    pub held: u64,
    /// Ticks whose output was the safe command.
    pub safe_command: u64,
}

/// A message to publish: topic and payload text.
pub type Outgoing = (String, String);

/// The bridge core (module docs).
pub struct Bridge {
    system: GuidanceSystem,
    map: TopicMap,
    datum: Datum,
    geodetic: bool,
    topics: Vec<(String, Signal)>,
    heading_rad: f64,
    yaw_rate_rad: f64,
    heading_ref_unit: f64,
    groups: VecDeque<Group>,
    completions: u64,
    clock: Option<f64>,
    last_tick: Option<f64>,
    heading_ref: Option<f64>,
    last_heading: Option<f64>,
    was_safe: bool,
    stats: BridgeStats,
    last_payload_error: Option<(String, PayloadError)>,
    last_rejection: Option<Rejection>,
}

impl std::fmt::Debug for Bridge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bridge")
            .field("map", &self.map.name)
            .field("clock", &self.clock)
            .field("stats", &self.stats)
            .finish()
    }
}

impl Bridge {
    /// A bridge running `system` on the topics of `map`, positions about `datum`.
    pub fn new(system: GuidanceSystem, map: TopicMap, datum: Datum) -> Self {
        let mut topics = vec![(map.clock.clone(), Signal::Clock)];
        let geodetic = match map.position() {
            Position::Geodetic {
                latitude,
                longitude,
            } => {
                topics.push((latitude, Signal::Pos0));
                topics.push((longitude, Signal::Pos1));
                true
            }
            Position::Ned { north, east } => {
                topics.push((north, Signal::Pos0));
                topics.push((east, Signal::Pos1));
                false
            }
        };
        topics.push((map.heading.topic.clone(), Signal::Heading));
        if let Some(v) = &map.velocity {
            topics.push((v.surge.clone(), Signal::Surge));
            topics.push((v.sway.clone(), Signal::Sway));
        }
        if let Some(r) = &map.yaw_rate {
            topics.push((r.topic.clone(), Signal::YawRate));
        }
        Self {
            heading_rad: map.heading.unit.radians(),
            yaw_rate_rad: map
                .yaw_rate
                .as_ref()
                .map_or(1.0, |r| r.unit.radians_per_second()),
            heading_ref_unit: map
                .references
                .heading_unit
                .unwrap_or(crate::map::AngleUnit::Radians)
                .radians(),
            system,
            map,
            datum,
            geodetic,
            topics,
            groups: VecDeque::with_capacity(MAX_GROUPS + 1),
            completions: 0,
            clock: None,
            last_tick: None,
            heading_ref: None,
            last_heading: None,
            was_safe: true,
            stats: BridgeStats::default(),
            last_payload_error: None,
            last_rejection: None,
        }
    }

    /// The topics to subscribe to.
    pub fn subscriptions(&self) -> Vec<String> {
        self.topics.iter().map(|(t, _)| t.clone()).collect()
    }

    /// The guidance system.
    pub fn system(&self) -> &GuidanceSystem {
        &self.system
    }

    /// The map.
    pub fn map(&self) -> &TopicMap {
        &self.map
    }

    /// The counters so far.
    pub fn stats(&self) -> &BridgeStats {
        &self.stats
    }

    /// The vehicle's clock as of the last tick (s).
    pub fn clock(&self) -> Option<f64> {
        self.clock
    }

    /// Take the newest payload error (topic and error) since the last call, for logging.
    pub fn take_payload_error(&mut self) -> Option<(String, PayloadError)> {
        self.last_payload_error.take()
    }

    /// Take the newest rejection reason since the last call, for logging.
    pub fn take_rejection(&mut self) -> Option<Rejection> {
        self.last_rejection.take()
    }

    fn stamp_unit(&self) -> StampUnit {
        self.map.stamp_unit
    }

    /// One message. Returns the tick time (s) when it is a clock tick: then call [`Bridge::tick`].
    pub fn on_message(&mut self, topic: &str, bytes: &[u8]) -> Option<f64> {
        let Some(&(_, signal)) = self.topics.iter().find(|(t, _)| t == topic) else {
            self.stats.unknown_topic += 1;
            return None;
        };
        let reading = match payload::parse(bytes, self.stamp_unit()) {
            Ok(r) => r,
            Err(e) => {
                self.stats.payload_errors += 1;
                self.last_payload_error = Some((topic.to_string(), e));
                return None;
            }
        };
        if signal == Signal::Clock {
            self.stats.ticks += 1;
            return Some(reading.stamp);
        }
        self.stats.nav_messages += 1;
        if !reading.valid {
            self.stats.flagged_invalid += 1;
            return None;
        }
        let slot = match signal {
            Signal::Pos0 => 0,
            Signal::Pos1 => 1,
            Signal::Heading => 2,
            Signal::Surge => 3,
            Signal::Sway => 4,
            Signal::YawRate => 5,
            Signal::Clock => unreachable!(),
        };
        let idx = match self
            .groups
            .iter()
            .position(|g| g.stamp.to_bits() == reading.stamp.to_bits())
        {
            Some(i) if self.groups[i].offered => {
                self.groups[i] = Group {
                    stamp: reading.stamp,
                    ..Group::default()
                };
                i
            }
            Some(i) => i,
            None => {
                if self.groups.len() == MAX_GROUPS {
                    if let Some(g) = self.groups.pop_front() {
                        self.stats.incomplete_dropped += (!g.complete()) as u64;
                    }
                }
                self.groups.push_back(Group {
                    stamp: reading.stamp,
                    ..Group::default()
                });
                self.groups.len() - 1
            }
        };
        let g = &mut self.groups[idx];
        let was_complete = g.complete();
        g.values[slot] = Some(reading.value);
        if !was_complete && g.complete() {
            self.completions += 1;
            g.completed = Some(self.completions);
        }
        None
    }

    fn measurement(&self, g: &Group) -> Measurement {
        let (a, b) = (
            g.values[0].unwrap_or(f64::NAN),
            g.values[1].unwrap_or(f64::NAN),
        );
        let (x, y) = if self.geodetic {
            // Out-of-range coordinates become NaN: the system rejects them naming x.
            match self.datum.to_ned(a, b, 0.0) {
                Ok(ned) => (ned[0], ned[1]),
                Err(_) => (f64::NAN, f64::NAN),
            }
        } else {
            (a, b)
        };
        let psi = g.values[2].unwrap_or(f64::NAN) * self.heading_rad;
        let mut m = Measurement::pose(g.stamp, x, y, psi);
        if let (Some(u), Some(v)) = (g.values[3], g.values[4]) {
            m = m.with_ground_velocity(u, v);
        }
        if let Some(r) = g.values[5] {
            m = m.with_yaw_rate(r * self.yaw_rate_rad);
        }
        m
    }

    /// A clock tick at `now` (s): hand on the complete groups, hold at `now`, and return the
    /// messages to publish (module docs). An error only for a component that produced a non-finite
    /// value (a bug or a broken configuration, as in [`GuidanceSystem::step`]).
    pub fn tick(&mut self, now: f64) -> Result<Vec<Outgoing>, SystemError> {
        let mut ready: Vec<(u64, usize)> = self
            .groups
            .iter()
            .enumerate()
            .filter(|(_, g)| g.complete() && !g.offered)
            .map(|(i, g)| (g.completed.unwrap_or(0), i))
            .collect();
        ready.sort_unstable();
        let offered = !ready.is_empty();
        for (_, i) in ready {
            let m = self.measurement(&self.groups[i]);
            self.groups[i].offered = true;
            let out = self.system.step(&m)?;
            match out.report.measurement {
                MeasurementStatus::Accepted => {
                    self.stats.accepted += 1;
                    self.last_heading = Some(m.psi);
                }
                MeasurementStatus::Rejected(r) => {
                    match r {
                        Rejection::Duplicate => self.stats.rejected_duplicate += 1,
                        Rejection::Backwards => self.stats.rejected_backwards += 1,
                        Rejection::TooSoon => self.stats.rejected_too_soon += 1,
                        Rejection::Invalid(_) => self.stats.rejected_invalid += 1,
                    }
                    self.last_rejection = Some(r);
                }
                MeasurementStatus::Missing => {}
            }
        }
        // Groups handed on stay (so a repeated burst is seen as a repeat) until pushed out.
        if !offered {
            self.stats.held += 1;
        }
        let out = self.system.hold(now)?;
        self.clock = Some(self.clock.map_or(now, |c| c.max(now)));
        let safe = out.report.safe_command;
        self.stats.safe_command += safe as u64;
        let (u, r) = (out.command.u_ref, out.command.r_ref);
        // Heading reference (module docs).
        let max_dt = self.system.settings().max_period;
        self.heading_ref = match (self.heading_ref, self.last_tick) {
            _ if safe => self.heading_ref.or(self.last_heading),
            (Some(h), Some(t0)) if !self.was_safe => {
                Some(ssa(h + r * (now - t0).clamp(0.0, max_dt)))
            }
            _ => self.last_heading,
        };
        self.was_safe = safe;
        self.last_tick = Some(now);
        let unit = self.stamp_unit();
        let refs = &self.map.references;
        let diag = &self.map.diagnostics;
        let mut msgs = vec![(refs.surge.clone(), payload::format(u, now, unit))];
        if let Some(t) = &refs.yaw_rate {
            msgs.push((t.clone(), payload::format(r, now, unit)));
        }
        if let (Some(t), Some(h)) = (&refs.heading, self.heading_ref) {
            msgs.push((
                t.clone(),
                payload::format(h / self.heading_ref_unit, now, unit),
            ));
        }
        if let Some(t) = &diag.zeta {
            msgs.push((t.clone(), payload::format(self.system.zeta(), now, unit)));
        }
        if let (Some(t), Some(b)) = (&diag.beta_hat, out.report.beta_hat) {
            msgs.push((t.clone(), payload::format(b, now, unit)));
        }
        if let Some(t) = &diag.safe_command {
            msgs.push((t.clone(), payload::format(safe as u8 as f64, now, unit)));
        }
        Ok(msgs)
    }

    /// The messages of the safe command ([`vrp_guidance::system::SystemSettings::safe_command`]),
    /// stamped with the last tick, for a transport whose vehicle clock has fallen silent: with no time
    /// there is no guidance. The guidance system is not stepped (its clock is the vehicle's).
    pub fn clock_lost(&mut self) -> Vec<Outgoing> {
        let now = self.clock.unwrap_or(0.0);
        let sc = self.system.settings().safe_command;
        let unit = self.stamp_unit();
        let refs = &self.map.references;
        let mut msgs = vec![(refs.surge.clone(), payload::format(sc.u_ref, now, unit))];
        if let Some(t) = &refs.yaw_rate {
            msgs.push((t.clone(), payload::format(sc.r_ref, now, unit)));
        }
        if let (Some(t), Some(h)) = (&refs.heading, self.heading_ref) {
            msgs.push((
                t.clone(),
                payload::format(h / self.heading_ref_unit, now, unit),
            ));
        }
        if let Some(t) = &self.map.diagnostics.safe_command {
            msgs.push((t.clone(), payload::format(1.0, now, unit)));
        }
        self.was_safe = true;
        msgs
    }
}

/// The guidance system of scenario `scn` for a bridge: its path, reference, input box, observer, law
/// and settings, exactly as [`Scenario::build_guidance_system`] builds it, with `stale_after` (s)
/// in place of the default when given (range as `system.stale_after`).
pub fn guidance_system(
    scn: &Scenario,
    stale_after: Option<f64>,
) -> Result<GuidanceSystem, ConfigError> {
    scn.validate()?;
    let (path, initial_zeta) = scn.path.build()?;
    let mut settings = scn.system_settings()?;
    if let Some(s) = stale_after {
        settings.stale_after = s;
    }
    GuidanceSystem::new(GuidanceSystemParts {
        path,
        initial_zeta,
        reference: scn.reference,
        input_box: scn.input_box,
        observer: scn.build_observer()?,
        guidance: scn.build_guidance()?,
        settings,
    })
}

/// The scenario's own datum (`path.datum`, waypoint paths only), if it has one.
pub fn scenario_datum(scn: &Scenario) -> Option<[f64; 2]> {
    let mut p = scn.path.clone();
    p.waypoint_source_mut().and_then(|(_, _, d)| *d)
}
