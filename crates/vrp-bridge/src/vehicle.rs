//! The simulated vehicle's side of the bus, free of any transport ([`VehicleTopics`]): its
//! measurements as the vehicle's INS would publish them, its clock, and the references it reads back;
//! plus the faults a test injects into what it publishes ([`NavFaults`]).

use crate::map::{Position, TopicMap};
use crate::payload::{self, StampUnit};
use std::f64::consts::PI;
use vrp_guidance::geo::Datum;
use vrp_guidance::guidance::GuidanceCommand;
use vrp_guidance::math::{ssa, Rng};
use vrp_guidance::sim::RemoteAnswer;
use vrp_guidance::system::Measurement;

/// A message to publish: topic and payload text.
pub type Outgoing = (String, String);

/// The newest value and stamp of one reference topic.
#[derive(Debug, Clone, Copy, Default)]
struct Latest {
    value: f64,
    stamp: Option<f64>,
}

impl Latest {
    fn set(&mut self, value: f64, stamp: f64) {
        if self.stamp.is_none_or(|s| stamp >= s) {
            *self = Latest {
                value,
                stamp: Some(stamp),
            };
        }
    }
    fn at_least(&self, t: f64) -> bool {
        self.stamp.is_some_and(|s| s >= t)
    }
}

/// The vehicle's topics (module docs).
#[derive(Debug, Clone)]
pub struct VehicleTopics {
    map: TopicMap,
    datum: Datum,
    unit: StampUnit,
    u_ref: Latest,
    r_ref: Latest,
    heading_ref: Latest,
    prev_heading_ref: Option<(f64, f64)>,
    zeta: Latest,
    beta_hat: Latest,
    safe: Latest,
    command: GuidanceCommand,
    /// Reference messages that could not be read.
    pub payload_errors: u64,
}

impl VehicleTopics {
    /// The vehicle's side of `map`, positions about `datum`.
    pub fn new(map: TopicMap, datum: Datum) -> Self {
        Self {
            unit: map.stamp_unit,
            map,
            datum,
            u_ref: Latest::default(),
            r_ref: Latest::default(),
            heading_ref: Latest::default(),
            prev_heading_ref: None,
            zeta: Latest::default(),
            beta_hat: Latest::default(),
            safe: Latest::default(),
            command: GuidanceCommand::default(),
            payload_errors: 0,
        }
    }

    /// The topics the vehicle subscribes to (the bridge's outputs).
    pub fn subscriptions(&self) -> Vec<String> {
        self.map.outputs()
    }

    /// The clock tick at `t` (s).
    pub fn clock(&self, t: f64) -> Outgoing {
        (self.map.clock.clone(), payload::format(t, t, self.unit))
    }

    /// The navigation burst of a measurement, as the INS publishes it: position (latitude/longitude
    /// through the datum, or north/east), heading in the map's unit (degrees in [0, 360)), and the
    /// ground velocity and yaw rate when the measurement has them; all with the measurement's stamp.
    pub fn navigation(&self, m: &Measurement) -> Vec<Outgoing> {
        let f = |v: f64| payload::format(v, m.t, self.unit);
        let mut out = Vec::with_capacity(6);
        match self.map.position() {
            Position::Geodetic {
                latitude,
                longitude,
            } => {
                let (lat, lon) = match self.datum.to_geodetic([m.x, m.y, 0.0]) {
                    Ok((lat, lon, _)) => (lat, lon),
                    Err(_) => (f64::NAN, f64::NAN),
                };
                out.push((latitude, f(lat)));
                out.push((longitude, f(lon)));
            }
            Position::Ned { north, east } => {
                out.push((north, f(m.x)));
                out.push((east, f(m.y)));
            }
        }
        let per_unit = self.map.heading.unit.radians();
        let heading = match self.map.heading.unit {
            crate::map::AngleUnit::Degrees => m.psi.rem_euclid(2.0 * PI) / per_unit,
            crate::map::AngleUnit::Radians => m.psi,
        };
        out.push((self.map.heading.topic.clone(), f(heading)));
        if let (Some(v), Some([u, vv])) = (&self.map.velocity, m.ground_velocity) {
            out.push((v.surge.clone(), f(u)));
            out.push((v.sway.clone(), f(vv)));
        }
        if let (Some(r), Some(rate)) = (&self.map.yaw_rate, m.yaw_rate) {
            out.push((r.topic.clone(), f(rate / r.unit.radians_per_second())));
        }
        out
    }

    /// A message on one of the bridge's topics.
    pub fn on_message(&mut self, topic: &str, bytes: &[u8]) {
        let Ok(r) = payload::parse(bytes, self.unit) else {
            self.payload_errors += 1;
            return;
        };
        if !r.value.is_finite() {
            self.payload_errors += 1;
            return;
        }
        let refs = &self.map.references;
        let d = &self.map.diagnostics;
        let is = |t: &Option<String>| t.as_deref() == Some(topic);
        if topic == refs.surge {
            self.u_ref.set(r.value, r.stamp);
        } else if is(&refs.yaw_rate) {
            self.r_ref.set(r.value, r.stamp);
        } else if is(&refs.heading) {
            let unit = refs
                .heading_unit
                .unwrap_or(crate::map::AngleUnit::Radians)
                .radians();
            if self.heading_ref.stamp.is_some_and(|s| r.stamp > s) {
                self.prev_heading_ref = Some((
                    self.heading_ref.value,
                    self.heading_ref.stamp.unwrap_or(0.0),
                ));
            }
            self.heading_ref.set(r.value * unit, r.stamp);
        } else if is(&d.zeta) {
            self.zeta.set(r.value, r.stamp);
        } else if is(&d.beta_hat) {
            self.beta_hat.set(r.value, r.stamp);
        } else if is(&d.safe_command) {
            self.safe.set(r.value, r.stamp);
        }
    }

    /// The answer for the guidance instant `t`, once every reference topic has a value stamped at
    /// `t` or later (`None` before). The yaw rate is the `yaw_rate` topic's, or, in a map with only
    /// a heading reference, the heading reference's difference quotient (the inverse of the bridge's
    /// integration, docs/bridge.md).
    pub fn answer(&mut self, t: f64) -> Option<RemoteAnswer> {
        let t = t - 0.5 * self.unit.seconds(); // the stamp is rounded to the unit
        let refs = &self.map.references;
        let d = &self.map.diagnostics;
        // The bridge publishes a tick's topics in the map's order, the safe-command flag last: wait
        // for every one it always publishes, so ζ and β̂ are the same tick's.
        if !self.u_ref.at_least(t)
            || (d.zeta.is_some() && !self.zeta.at_least(t))
            || (d.safe_command.is_some() && !self.safe.at_least(t))
        {
            return None;
        }
        let r = if refs.yaw_rate.is_some() {
            if !self.r_ref.at_least(t) {
                return None;
            }
            self.r_ref.value
        } else {
            if !self.heading_ref.at_least(t) {
                return None;
            }
            match (self.prev_heading_ref, self.heading_ref.stamp) {
                (Some((h0, t0)), Some(t1)) if t1 > t0 => {
                    ssa(self.heading_ref.value - h0) / (t1 - t0)
                }
                _ => 0.0,
            }
        };
        self.command = GuidanceCommand {
            u_ref: self.u_ref.value,
            r_ref: r,
        };
        Some(self.last_answer(t))
    }

    /// The last references received (zero before any), with ζ and β̂ if published.
    pub fn last_answer(&self, t: f64) -> RemoteAnswer {
        let d = &self.map.diagnostics;
        RemoteAnswer {
            command: self.command,
            zeta: d
                .zeta
                .as_ref()
                .and(self.zeta.stamp)
                .map(|_| self.zeta.value),
            beta_hat: d
                .beta_hat
                .as_ref()
                .and(self.beta_hat.stamp)
                .map(|_| self.beta_hat.value),
            safe_command: self.safe.at_least(t - 1e-9) && self.safe.value != 0.0,
        }
    }
}

/// Faults injected into the navigation a simulated vehicle publishes (a test tool; docs/bridge.md,
/// "Faults"). Parsed from `drop=P,blackout=START+DURATION,garbage=N,nonfinite=N,reorder=N,seed=S`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NavFaults {
    /// Probability in [0, 1] that one navigation message (one topic of a burst) is not published.
    pub drop: f64,
    /// Windows `[start, start + duration)` (s) with no navigation at all (the clock goes on).
    pub blackouts: Vec<(f64, f64)>,
    /// Every N-th navigation message is replaced by garbage text (0: never).
    pub garbage_every: u64,
    /// Every N-th navigation message carries a non-finite value (NaN, +inf, −inf in turn; 0: never).
    pub nonfinite_every: u64,
    /// Every N-th burst is followed by the previous burst again (stamps from the past; 0: never).
    pub reorder_every: u64,
    /// Seed of the drops.
    pub seed: u64,
}

/// What the faults did.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct FaultCounts {
    /// Messages dropped at random.
    pub dropped: u64,
    /// Bursts not published in a blackout.
    pub blacked_out: u64,
    /// Garbage payloads published.
    pub garbage: u64,
    /// Non-finite values published.
    pub nonfinite: u64,
    /// Old bursts published again after a newer one.
    pub reordered: u64,
}

impl NavFaults {
    /// Parse the `--faults` text (see the type's docs); errors name the item and its range.
    pub fn parse(spec: &str) -> Result<Self, String> {
        let mut f = NavFaults::default();
        for item in spec.split(',').filter(|s| !s.trim().is_empty()) {
            let (k, v) = item
                .split_once('=')
                .ok_or_else(|| format!("--faults item {item:?}: expected KEY=VALUE"))?;
            let num = |v: &str| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x >= 0.0)
                    .ok_or_else(|| format!("--faults {k}={v}: expected a finite number >= 0"))
            };
            let count = |v: &str| {
                v.trim()
                    .parse::<u64>()
                    .map_err(|_| format!("--faults {k}={v}: expected a whole number >= 0"))
            };
            match k.trim() {
                "drop" => {
                    f.drop = num(v)?;
                    if f.drop > 1.0 {
                        return Err(format!("--faults drop={v}: a probability in [0, 1]"));
                    }
                }
                "blackout" => {
                    let (s, d) = v.split_once('+').ok_or_else(|| {
                        format!("--faults blackout={v}: expected START+DURATION (s)")
                    })?;
                    f.blackouts.push((num(s)?, num(d)?));
                }
                "garbage" => f.garbage_every = count(v)?,
                "nonfinite" => f.nonfinite_every = count(v)?,
                "reorder" => f.reorder_every = count(v)?,
                "seed" => f.seed = count(v)?,
                other => {
                    return Err(format!(
                        "--faults key {other:?}: one of drop, blackout, garbage, nonfinite, reorder, seed"
                    ))
                }
            }
        }
        Ok(f)
    }

    /// Whether any fault is set.
    pub fn any(&self) -> bool {
        *self
            != NavFaults {
                seed: self.seed,
                ..NavFaults::default()
            }
    }
}

/// Applies [`NavFaults`] to the bursts a vehicle publishes.
#[derive(Debug, Clone)]
pub struct FaultInjector {
    faults: NavFaults,
    rng: Rng,
    messages: u64,
    bursts: u64,
    previous: Vec<Outgoing>,
    /// What was done.
    pub counts: FaultCounts,
}

impl FaultInjector {
    /// An injector for `faults`.
    pub fn new(faults: NavFaults) -> Self {
        Self {
            rng: Rng::new(faults.seed),
            faults,
            messages: 0,
            bursts: 0,
            previous: Vec::new(),
            counts: FaultCounts::default(),
        }
    }

    /// The messages to publish for the burst `burst` of the measurement at `t` (s).
    pub fn apply(&mut self, t: f64, burst: Vec<Outgoing>) -> Vec<Outgoing> {
        let f = &self.faults;
        if f.blackouts.iter().any(|&(s, d)| t >= s && t < s + d) {
            self.counts.blacked_out += 1;
            return Vec::new();
        }
        self.bursts += 1;
        let mut out = Vec::with_capacity(burst.len() * 2);
        for (topic, payload) in &burst {
            self.messages += 1;
            if f.drop > 0.0 && self.rng.uniform() < f.drop {
                self.counts.dropped += 1;
                continue;
            }
            let n = self.messages;
            if f.garbage_every > 0 && n.is_multiple_of(f.garbage_every) {
                self.counts.garbage += 1;
                let junk = [
                    "garbage",
                    "1.0 abc 1",
                    "",
                    "\u{fffd}\u{fffd}",
                    "1 2 3 4 5 6",
                ];
                out.push((
                    topic.clone(),
                    junk[(n / f.garbage_every) as usize % junk.len()].into(),
                ));
                continue;
            }
            if f.nonfinite_every > 0 && n.is_multiple_of(f.nonfinite_every) {
                self.counts.nonfinite += 1;
                let stamp = payload.split_whitespace().nth(1).unwrap_or("0");
                let v = ["NaN", "inf", "-inf"][(n / f.nonfinite_every) as usize % 3];
                out.push((topic.clone(), format!("{v} {stamp} 1")));
                continue;
            }
            out.push((topic.clone(), payload.clone()));
        }
        if f.reorder_every > 0
            && self.bursts.is_multiple_of(f.reorder_every)
            && !self.previous.is_empty()
        {
            self.counts.reordered += 1;
            out.extend(self.previous.iter().cloned());
        }
        self.previous = burst;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_and_refuse_with_the_item_named() {
        let f =
            NavFaults::parse("drop=0.2,blackout=100+2,garbage=37,nonfinite=53,reorder=41,seed=3")
                .unwrap();
        assert_eq!(f.drop, 0.2);
        assert_eq!(f.blackouts, vec![(100.0, 2.0)]);
        assert_eq!(
            (f.garbage_every, f.nonfinite_every, f.reorder_every, f.seed),
            (37, 53, 41, 3)
        );
        assert!(f.any() && !NavFaults::parse("seed=4").unwrap().any());
        assert!(NavFaults::parse("drop=2").unwrap_err().contains("[0, 1]"));
        assert!(NavFaults::parse("blackout=5")
            .unwrap_err()
            .contains("START+DURATION"));
        assert!(NavFaults::parse("nope=1").unwrap_err().contains("nope"));
    }

    #[test]
    fn injector_drops_about_the_asked_fraction_and_blacks_out() {
        let mut inj = FaultInjector::new(NavFaults::parse("drop=0.2,blackout=10+2").unwrap());
        let burst: Vec<Outgoing> = (0..5)
            .map(|i| (format!("t{i}"), "1 0 1".to_string()))
            .collect();
        let mut sent = 0;
        for k in 0..2000 {
            sent += inj.apply(k as f64 * 0.1 + 20.0, burst.clone()).len();
        }
        let frac = 1.0 - sent as f64 / 10_000.0;
        assert!((frac - 0.2).abs() < 0.02, "{frac}");
        assert_eq!(inj.counts.blacked_out, 0);
        let mut only_blackout = FaultInjector::new(NavFaults::parse("blackout=10+2").unwrap());
        assert!(only_blackout.apply(9.9, burst.clone()).len() == 5);
        assert!(only_blackout.apply(10.0, burst.clone()).is_empty());
        assert!(only_blackout.apply(11.9, burst.clone()).is_empty());
        assert!(only_blackout.apply(12.0, burst).len() == 5);
        assert_eq!(only_blackout.counts.blacked_out, 2);
    }
}
