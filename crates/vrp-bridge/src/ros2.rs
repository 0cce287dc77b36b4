//! ROS 2 over DDS without a ROS installation (the `rustdds` crate): `nav_msgs/msg/Odometry` in,
//! `geometry_msgs/msg/Twist` (and `TwistStamped`) out, REP-103 frames converted to NED in one place
//! ([`frames`]).
//!
//! ROS 2 maps a topic `/odom` of type `nav_msgs/msg/Odometry` to the DDS topic `rt/odom` of type
//! `nav_msgs::msg::dds_::Odometry_`, serialised as CDR; the message structs here follow the ROS 2
//! interface definitions field for field (their CDR layout is the field order). Time is the
//! vehicle's `/clock` (`rosgraph_msgs/msg/Clock`, the ROS sim-time convention) when it is
//! published; until a clock message arrives, every Odometry is its own tick at its header stamp.
//! Each tick hands the Odometry messages received since the last one to
//! [`GuidanceSystem::step`] and calls [`GuidanceSystem::hold`] at the tick — the guidance system's
//! rules as over MQTT (docs/bridge.md) — and publishes `Twist` on `/cmd_vel` and `TwistStamped`
//! (stamped with the tick) on `/cmd_vel_stamped`. Readers are best-effort (compatible with any
//! publisher), writers reliable (compatible with any subscriber), history keep-last 10, volatile.

use crate::bridge::BridgeStats;
use rustdds::policy::{Durability, History, Reliability};
use rustdds::{DomainParticipantBuilder, QosPolicies, QosPolicyBuilder, TopicKind};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::net::IpAddr;
use thiserror::Error;
use vrp_guidance::guidance::GuidanceCommand;
use vrp_guidance::system::{
    GuidanceSystem, Measurement, MeasurementStatus, Rejection, SystemError,
};

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, [0, 10⁹).
    pub nanosec: u32,
}

impl Time {
    /// The time `t` (s, ≥ 0), to the nearest nanosecond.
    pub fn from_seconds(t: f64) -> Self {
        let ns = (t.max(0.0) * 1e9).round() as i64;
        Self {
            sec: (ns / 1_000_000_000).min(i32::MAX as i64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
    /// Seconds.
    pub fn seconds(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Stamp.
    pub stamp: Time,
    /// Frame id.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Vector3` (also `Point`: the same layout).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position (m).
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// Pose.
    pub pose: Pose,
    /// Row-major 6×6 covariance.
    pub covariance: [[f64; 6]; 6],
}

/// `geometry_msgs/msg/Twist`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity (m/s).
    pub linear: Vector3,
    /// Angular velocity (rad/s).
    pub angular: Vector3,
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// Twist.
    pub twist: Twist,
    /// Row-major 6×6 covariance.
    pub covariance: [[f64; 6]; 6],
}

/// `nav_msgs/msg/Odometry`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and the pose's frame (`odom`, ENU).
    pub header: Header,
    /// The twist's frame (`base_link`, FLU).
    pub child_frame_id: String,
    /// Pose in `header.frame_id`.
    pub pose: PoseWithCovariance,
    /// Twist in `child_frame_id`.
    pub twist: TwistWithCovariance,
}

/// `geometry_msgs/msg/TwistStamped`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TwistStamped {
    /// Stamp (the tick) and frame (`base_link`).
    pub header: Header,
    /// Twist.
    pub twist: Twist,
}

/// `rosgraph_msgs/msg/Clock`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// The time.
    pub clock: Time,
}

/// REP-103 (ENU world, FLU body) ↔ this crate's NED / SNAME body frame: the one place where
/// the conversion is done.
///
/// World: ENU `(x_E, y_N, z_U)` ↔ NED `(x_N, y_E, z_D)`: `x_N = y_enu`, `y_E = x_enu`. Heading: ROS yaw
/// ψ_ENU is counter-clockwise from East; NED ψ is clockwise from North: `ψ = ssa(π/2 − ψ_ENU)`. Body:
/// FLU (x forward, y left, z up) ↔ FRD (x forward, y starboard, z down): `u = linear.x`,
/// `v = −linear.y`, `r = −angular.z`. The yaw of a quaternion is
/// `ψ_ENU = atan2(2(w z + x y), 1 − 2(y² + z²))` (roll and pitch are ignored: a surface or
/// constant-depth vehicle).
pub mod frames {
    use super::*;
    use std::f64::consts::FRAC_PI_2;
    use vrp_guidance::math::ssa;

    /// The measurement (NED) of an Odometry (ENU pose, FLU twist), stamped with its header.
    pub fn odometry_to_measurement(o: &Odometry) -> Measurement {
        let p = &o.pose.pose.position;
        let q = &o.pose.pose.orientation;
        let yaw_enu = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
        let t = &o.twist.twist;
        Measurement::pose(o.header.stamp.seconds(), p.y, p.x, ssa(FRAC_PI_2 - yaw_enu))
            .with_ground_velocity(t.linear.x, -t.linear.y)
            .with_yaw_rate(-t.angular.z)
    }

    /// The Odometry (frames `odom` / `base_link`) of a NED measurement; velocity and yaw rate zero when
    /// the measurement has none.
    pub fn measurement_to_odometry(m: &Measurement) -> Odometry {
        let yaw_enu = ssa(FRAC_PI_2 - m.psi);
        let [u, v] = m.ground_velocity.unwrap_or([0.0, 0.0]);
        let r = m.yaw_rate.unwrap_or(0.0);
        let zero = [[0.0; 6]; 6];
        Odometry {
            header: Header {
                stamp: Time::from_seconds(m.t),
                frame_id: "odom".into(),
            },
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Vector3 {
                        x: m.y,
                        y: m.x,
                        z: 0.0,
                    },
                    orientation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: (0.5 * yaw_enu).sin(),
                        w: (0.5 * yaw_enu).cos(),
                    },
                },
                covariance: zero,
            },
            twist: TwistWithCovariance {
                twist: Twist {
                    linear: Vector3 {
                        x: u,
                        y: -v,
                        z: 0.0,
                    },
                    angular: Vector3 {
                        x: 0.0,
                        y: 0.0,
                        z: -r,
                    },
                },
                covariance: zero,
            },
        }
    }

    /// The Twist (FLU) of a command `(u_r, r_r)` (NED/FRD).
    pub fn command_to_twist(c: &GuidanceCommand) -> Twist {
        Twist {
            linear: Vector3 {
                x: c.u_ref,
                y: 0.0,
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: -c.r_ref,
            },
        }
    }

    /// The command `(u_r, r_r)` of a Twist.
    pub fn twist_to_command(t: &Twist) -> GuidanceCommand {
        GuidanceCommand {
            u_ref: t.linear.x,
            r_ref: -t.angular.z,
        }
    }
}

/// A DDS failure (participant, topic, reader or writer could not be made, or a write failed).
#[derive(Debug, Error)]
#[error("DDS: {0}")]
pub struct DdsError(pub String);

fn dds<E: std::fmt::Debug>(what: &str) -> impl Fn(E) -> DdsError + '_ {
    move |e| DdsError(format!("{what}: {e:?}"))
}

/// The topic names (ROS names; DDS adds `rt/`).
#[derive(Debug, Clone, PartialEq)]
pub struct Ros2Topics {
    /// Odometry (default `/odom`).
    pub odom: String,
    /// Twist out (default `/cmd_vel`).
    pub cmd_vel: String,
    /// TwistStamped out (default `/cmd_vel_stamped`).
    pub cmd_vel_stamped: String,
    /// Clock (default `/clock`).
    pub clock: String,
}

impl Default for Ros2Topics {
    fn default() -> Self {
        Self {
            odom: "/odom".into(),
            cmd_vel: "/cmd_vel".into(),
            cmd_vel_stamped: "/cmd_vel_stamped".into(),
            clock: "/clock".into(),
        }
    }
}

fn dds_name(ros: &str) -> String {
    format!("rt/{}", ros.trim_start_matches('/'))
}

fn qos(reliable: bool) -> QosPolicies {
    QosPolicyBuilder::new()
        .reliability(if reliable {
            Reliability::Reliable {
                max_blocking_time: rustdds::Duration::from_millis(100),
            }
        } else {
            Reliability::BestEffort
        })
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
        .build()
}

/// One DDS participant with the bridge's (or the vehicle's) readers and writers.
pub struct Ros2Node {
    _participant: rustdds::DomainParticipant,
    odom_r: Option<rustdds::no_key::DataReader<Odometry>>,
    clock_r: Option<rustdds::no_key::DataReader<Clock>>,
    stamped_r: Option<rustdds::no_key::DataReader<TwistStamped>>,
    odom_w: Option<rustdds::no_key::DataWriter<Odometry>>,
    clock_w: Option<rustdds::no_key::DataWriter<Clock>>,
    twist_w: Option<rustdds::no_key::DataWriter<Twist>>,
    stamped_w: Option<rustdds::no_key::DataWriter<TwistStamped>>,
}

impl std::fmt::Debug for Ros2Node {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Ros2Node")
    }
}

/// Which side a [`Ros2Node`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The guidance bridge: reads odometry and clock, writes Twist and TwistStamped.
    Bridge,
    /// The (simulated) vehicle: writes odometry and clock, reads TwistStamped.
    Vehicle,
}

impl Ros2Node {
    /// A participant on `domain` (0–232) for `side`; `interfaces` (if not empty) restricts the
    /// network interfaces used for multicast and advertised in discovery (e.g. `127.0.0.1`).
    pub fn new(
        domain: u16,
        interfaces: &[IpAddr],
        topics: &Ros2Topics,
        side: Side,
    ) -> Result<Self, DdsError> {
        let mut b = DomainParticipantBuilder::new(domain);
        if !interfaces.is_empty() {
            b = b.with_only_networks(interfaces.iter().copied());
        }
        let dp = b.build().map_err(dds("participant"))?;
        let topic = |name: &str, ty: &str| {
            dp.create_topic(dds_name(name), ty.into(), &qos(true), TopicKind::NoKey)
                .map_err(dds("topic"))
        };
        let odom = topic(&topics.odom, "nav_msgs::msg::dds_::Odometry_")?;
        let clock = topic(&topics.clock, "rosgraph_msgs::msg::dds_::Clock_")?;
        let twist = topic(&topics.cmd_vel, "geometry_msgs::msg::dds_::Twist_")?;
        let stamped = topic(
            &topics.cmd_vel_stamped,
            "geometry_msgs::msg::dds_::TwistStamped_",
        )?;
        let sub = dp
            .create_subscriber(&qos(false))
            .map_err(dds("subscriber"))?;
        let publ = dp.create_publisher(&qos(true)).map_err(dds("publisher"))?;
        let mut n = Self {
            _participant: dp.clone(),
            odom_r: None,
            clock_r: None,
            stamped_r: None,
            odom_w: None,
            clock_w: None,
            twist_w: None,
            stamped_w: None,
        };
        match side {
            Side::Bridge => {
                n.odom_r = Some(
                    sub.create_datareader_no_key_cdr(&odom, Some(qos(false)))
                        .map_err(dds("reader"))?,
                );
                n.clock_r = Some(
                    sub.create_datareader_no_key_cdr(&clock, Some(qos(false)))
                        .map_err(dds("reader"))?,
                );
                n.twist_w = Some(
                    publ.create_datawriter_no_key_cdr(&twist, Some(qos(true)))
                        .map_err(dds("writer"))?,
                );
                n.stamped_w = Some(
                    publ.create_datawriter_no_key_cdr(&stamped, Some(qos(true)))
                        .map_err(dds("writer"))?,
                );
            }
            Side::Vehicle => {
                n.odom_w = Some(
                    publ.create_datawriter_no_key_cdr(&odom, Some(qos(true)))
                        .map_err(dds("writer"))?,
                );
                n.clock_w = Some(
                    publ.create_datawriter_no_key_cdr(&clock, Some(qos(true)))
                        .map_err(dds("writer"))?,
                );
                n.stamped_r = Some(
                    sub.create_datareader_no_key_cdr(&stamped, Some(qos(false)))
                        .map_err(dds("reader"))?,
                );
            }
        }
        Ok(n)
    }

    /// The next Odometry received, if any (bridge side).
    pub fn take_odometry(&mut self) -> Option<Odometry> {
        take(self.odom_r.as_mut())
    }

    /// The next Clock received, if any (bridge side).
    pub fn take_clock(&mut self) -> Option<Clock> {
        take(self.clock_r.as_mut())
    }

    /// The next TwistStamped received, if any (vehicle side).
    pub fn take_twist_stamped(&mut self) -> Option<TwistStamped> {
        take(self.stamped_r.as_mut())
    }

    /// Publish the command as Twist and as TwistStamped at `t` (bridge side).
    pub fn publish_command(&self, c: &GuidanceCommand, t: f64) -> Result<(), DdsError> {
        let twist = frames::command_to_twist(c);
        if let Some(w) = &self.twist_w {
            w.write(twist, None).map_err(dds("write"))?;
        }
        if let Some(w) = &self.stamped_w {
            let msg = TwistStamped {
                header: Header {
                    stamp: Time::from_seconds(t),
                    frame_id: "base_link".into(),
                },
                twist,
            };
            w.write(msg, None).map_err(dds("write"))?;
        }
        Ok(())
    }

    /// Publish a measurement as Odometry, then the clock at `t` (vehicle side).
    pub fn publish_navigation(&self, m: Option<&Measurement>, t: f64) -> Result<(), DdsError> {
        if let (Some(w), Some(m)) = (&self.odom_w, m) {
            w.write(frames::measurement_to_odometry(m), None)
                .map_err(dds("write"))?;
        }
        if let Some(w) = &self.clock_w {
            w.write(
                Clock {
                    clock: Time::from_seconds(t),
                },
                None,
            )
            .map_err(dds("write"))?;
        }
        Ok(())
    }
}

fn take<D: 'static + serde::de::DeserializeOwned>(
    r: Option<&mut rustdds::no_key::DataReader<D>>,
) -> Option<D> {
    let r = r?;
    loop {
        match r.take_next_sample() {
            Ok(Some(s)) => return Some(s.into_value()),
            Ok(None) => return None,
            // A sample that does not deserialise: skip it.
            Err(_) => continue,
        }
    }
}

/// The ROS 2 bridge core: Odometry and clock ticks in, the guidance system's command out (module
/// docs). Free of DDS, like [`crate::bridge::Bridge`].
pub struct Ros2Core {
    system: GuidanceSystem,
    pending: VecDeque<Measurement>,
    clock_seen: bool,
    stats: BridgeStats,
    last_rejection: Option<Rejection>,
}

impl std::fmt::Debug for Ros2Core {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Core")
            .field("stats", &self.stats)
            .finish()
    }
}

/// Most Odometry messages kept between two ticks (the oldest dropped first).
pub const MAX_PENDING: usize = 64;

impl Ros2Core {
    /// A core running `system`.
    pub fn new(system: GuidanceSystem) -> Self {
        Self {
            system,
            pending: VecDeque::with_capacity(MAX_PENDING),
            clock_seen: false,
            stats: BridgeStats::default(),
            last_rejection: None,
        }
    }

    /// The guidance system.
    pub fn system(&self) -> &GuidanceSystem {
        &self.system
    }

    /// Counters.
    pub fn stats(&self) -> &BridgeStats {
        &self.stats
    }

    /// Take the newest rejection reason since the last call.
    pub fn take_rejection(&mut self) -> Option<Rejection> {
        self.last_rejection.take()
    }

    /// One Odometry; returns the tick time when it is its own tick (no clock seen yet).
    pub fn on_odometry(&mut self, o: &Odometry) -> Option<f64> {
        self.stats.nav_messages += 1;
        let m = frames::odometry_to_measurement(o);
        if self.pending.len() == MAX_PENDING {
            self.pending.pop_front();
            self.stats.incomplete_dropped += 1;
        }
        self.pending.push_back(m);
        (!self.clock_seen).then_some(m.t)
    }

    /// One clock message; returns its time (a tick).
    pub fn on_clock(&mut self, c: &Clock) -> f64 {
        self.clock_seen = true;
        self.stats.ticks += 1;
        c.clock.seconds()
    }

    /// A tick at `now` (s): the pending measurements to `step`, then `hold(now)`; the command and
    /// whether it is the safe command.
    pub fn tick(&mut self, now: f64) -> Result<(GuidanceCommand, bool), SystemError> {
        let offered = !self.pending.is_empty();
        while let Some(m) = self.pending.pop_front() {
            match self.system.step(&m)?.report.measurement {
                MeasurementStatus::Accepted => self.stats.accepted += 1,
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
        self.stats.held += (!offered) as u64;
        let out = self.system.hold(now)?;
        self.stats.safe_command += out.report.safe_command as u64;
        Ok((out.command, out.report.safe_command))
    }
}

/// How long (wall clock) a clock tick waits for an Odometry stamped at it before the bridge holds
/// without one (DDS orders samples per topic, not across `/odom` and `/clock`).
pub const ODOMETRY_GRACE: std::time::Duration = std::time::Duration::from_millis(5);

/// Run the ROS 2 bridge until the vehicle's clock reaches `end_time` (s) or `shutdown` is set
/// (polling the readers every millisecond); the tick processing times (µs) go to `times`.
pub fn run_bridge(
    core: &mut Ros2Core,
    node: &mut Ros2Node,
    end_time: f64,
    shutdown: &std::sync::atomic::AtomicBool,
    times: &mut Vec<u32>,
) -> Result<crate::mqtt::BridgeEnd, Ros2RunError> {
    use crate::mqtt::BridgeEnd;
    use std::sync::atomic::Ordering;
    let at_path_end =
        core.system().settings().mission.end == vrp_guidance::system::MissionEnd::AtPathEnd;
    let mut newest_odom = f64::NEG_INFINITY;
    loop {
        if shutdown.load(Ordering::Relaxed) {
            return Ok(BridgeEnd::Signal);
        }
        let mut tick = None;
        while let Some(o) = node.take_odometry() {
            newest_odom = newest_odom.max(o.header.stamp.seconds());
            if let Some(t) = core.on_odometry(&o) {
                tick = Some(tick.map_or(t, |x: f64| x.max(t)));
            }
        }
        let mut clock_tick = false;
        while let Some(c) = node.take_clock() {
            let t = core.on_clock(&c);
            tick = Some(tick.map_or(t, |x: f64| x.max(t)));
            clock_tick = true;
        }
        let Some(now) = tick else {
            std::thread::sleep(std::time::Duration::from_millis(1));
            continue;
        };
        // DDS orders samples per topic only: the Odometry of this instant may arrive just after its
        // clock tick. Give it ODOMETRY_GRACE before holding without it.
        if clock_tick && newest_odom < now - 1e-9 {
            let until = std::time::Instant::now() + ODOMETRY_GRACE;
            while newest_odom < now - 1e-9 && std::time::Instant::now() < until {
                match node.take_odometry() {
                    Some(o) => {
                        newest_odom = newest_odom.max(o.header.stamp.seconds());
                        core.on_odometry(&o);
                    }
                    None => std::thread::sleep(std::time::Duration::from_micros(100)),
                }
            }
        }
        let t0 = std::time::Instant::now();
        let (cmd, _) = core.tick(now)?;
        node.publish_command(&cmd, now)?;
        times.push(t0.elapsed().as_micros().min(u32::MAX as u128) as u32);
        if now >= end_time - 1e-9 {
            return Ok(BridgeEnd::MissionOver);
        }
        if at_path_end && core.system().mission_complete().is_some() {
            return Ok(BridgeEnd::MissionComplete);
        }
    }
}

/// Why the ROS 2 bridge stopped with an error.
#[derive(Debug, Error)]
pub enum Ros2RunError {
    /// DDS failed.
    #[error(transparent)]
    Dds(#[from] DdsError),
    /// A component produced a non-finite value.
    #[error(transparent)]
    System(#[from] SystemError),
}

/// The simulated vehicle's end over ROS 2: publishes Odometry and `/clock` at each guidance instant
/// and waits (lock-step) for the TwistStamped stamped at that instant; keeps the last command when
/// none comes within the reply timeout.
pub struct Ros2Vehicle {
    node: Ros2Node,
    reply_timeout: std::time::Duration,
    start_timeout: std::time::Duration,
    answered_once: bool,
    last: GuidanceCommand,
    shutdown: std::sync::Arc<std::sync::atomic::AtomicBool>,
    /// Round trip per answered instant (µs).
    pub latency_us: Vec<u32>,
    /// Counters (as over MQTT).
    pub stats: crate::mqtt::VehicleLinkStats,
    /// DDS write failures.
    pub write_errors: u64,
}

impl std::fmt::Debug for Ros2Vehicle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Vehicle")
            .field("stats", &self.stats)
            .finish()
    }
}

impl Ros2Vehicle {
    /// The vehicle on `node` (a [`Side::Vehicle`] node).
    pub fn new(
        node: Ros2Node,
        reply_timeout: std::time::Duration,
        start_timeout: std::time::Duration,
        shutdown: std::sync::Arc<std::sync::atomic::AtomicBool>,
    ) -> Self {
        Self {
            node,
            reply_timeout,
            start_timeout,
            answered_once: false,
            last: GuidanceCommand::default(),
            shutdown,
            latency_us: Vec::new(),
            stats: Default::default(),
            write_errors: 0,
        }
    }

    /// Publish the final clock tick at `t` (the bridge exits).
    pub fn finish(&mut self, t: f64) {
        if self.node.publish_navigation(None, t).is_err() {
            self.write_errors += 1;
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
}

impl vrp_guidance::sim::RemoteGuidance for Ros2Vehicle {
    fn exchange(
        &mut self,
        t: f64,
        measured: Option<&Measurement>,
    ) -> vrp_guidance::sim::RemoteAnswer {
        use std::time::{Duration, Instant};
        let publish = |node: &Ros2Node| node.publish_navigation(measured, t);
        if publish(&self.node).is_err() {
            self.write_errors += 1;
        }
        let sent = Instant::now();
        let mut resent = sent;
        let timeout = if self.answered_once {
            self.reply_timeout
        } else {
            self.start_timeout
        };
        // Half a nanosecond-stamp of slack (stamps are rounded to the nanosecond).
        let due = t - 1e-9;
        loop {
            while let Some(ts) = self.node.take_twist_stamped() {
                if ts.header.stamp.seconds() >= due {
                    self.last = frames::twist_to_command(&ts.twist);
                    self.answered_once = true;
                    self.stats.answered += 1;
                    self.latency_us
                        .push(sent.elapsed().as_micros().min(u32::MAX as u128) as u32);
                    return vrp_guidance::sim::RemoteAnswer {
                        command: self.last,
                        ..Default::default()
                    };
                }
            }
            if sent.elapsed() >= timeout || self.shutdown.load(std::sync::atomic::Ordering::Relaxed)
            {
                break;
            }
            if !self.answered_once && resent.elapsed() >= Duration::from_secs(1) {
                resent = Instant::now();
                if publish(&self.node).is_err() {
                    self.write_errors += 1;
                }
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        self.stats.timeouts += 1;
        vrp_guidance::sim::RemoteAnswer {
            command: self.last,
            ..Default::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::frames::*;
    use super::*;

    #[test]
    fn rep103_to_ned_by_hand() {
        // A vehicle 20 m East and 5 m North of the origin, ROS yaw 30° (counter-clockwise from East):
        // in NED it is at x = 5 (North), y = 20 (East), heading 60° (clockwise from North).
        let yaw = 30f64.to_radians();
        let mut o = measurement_to_odometry(&Measurement::pose(0.0, 0.0, 0.0, 0.0));
        o.header.stamp = Time {
            sec: 12,
            nanosec: 500_000_000,
        };
        o.pose.pose.position = Vector3 {
            x: 20.0,
            y: 5.0,
            z: 0.0,
        };
        o.pose.pose.orientation = Quaternion {
            x: 0.0,
            y: 0.0,
            z: (yaw / 2.0).sin(),
            w: (yaw / 2.0).cos(),
        };
        // Moving forward at 1 m/s, drifting left (port) at 0.1 m/s, turning left at 0.05 rad/s.
        o.twist.twist.linear = Vector3 {
            x: 1.0,
            y: 0.1,
            z: 0.0,
        };
        o.twist.twist.angular.z = 0.05;
        let m = odometry_to_measurement(&o);
        assert_eq!(m.t, 12.5);
        assert!((m.x - 5.0).abs() < 1e-12 && (m.y - 20.0).abs() < 1e-12);
        assert!((m.psi - 60f64.to_radians()).abs() < 1e-12, "{}", m.psi);
        // FRD: sway to starboard is −0.1; yaw rate clockwise (seen from above) is −0.05.
        assert_eq!(m.ground_velocity, Some([1.0, -0.1]));
        assert_eq!(m.yaw_rate, Some(-0.05));
        // And back, and the command: r_r > 0 (turn to starboard) is a negative angular.z.
        let back = odometry_to_measurement(&measurement_to_odometry(&m));
        assert!((back.psi - m.psi).abs() < 1e-12 && back.x == m.x && back.y == m.y);
        let t = command_to_twist(&GuidanceCommand {
            u_ref: 0.5,
            r_ref: 0.1,
        });
        assert_eq!((t.linear.x, t.angular.z), (0.5, -0.1));
        assert_eq!(
            twist_to_command(&t),
            GuidanceCommand {
                u_ref: 0.5,
                r_ref: 0.1
            }
        );
        // Heading West (ROS yaw 180°) is NED −90° (270°).
        let mut o2 = o.clone();
        o2.pose.pose.orientation = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 1.0,
            w: 0.0,
        };
        assert!((odometry_to_measurement(&o2).psi + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn time_round_trips_to_the_nanosecond() {
        let t = Time::from_seconds(370.1);
        assert_eq!((t.sec, t.nanosec), (370, 100_000_000));
        assert!((t.seconds() - 370.1).abs() < 1e-9);
    }
}
