//! The MQTT transport (the `rumqttc` client): connection with reconnects, and the run loops of
//! `vrpg bridge mqtt` ([`run_bridge`]) and of the simulated vehicle ([`MqttVehicle`]).
//!
//! **Broker loss.** A connection error never ends a run: the client reconnects with exponential
//! back-off (50 ms doubling to 2 s, reset on success), subscribes again after every connection
//! (clean sessions), and logs at a bounded rate ([`RateLog`]: one line per kind of event per 5 s,
//! with the count of the lines it held back). Messages published while the broker is away wait in the
//! client's queue ([`QUEUE_CAPACITY`]) and go out after the reconnect; beyond it they are dropped and
//! counted. Payloads are QoS 0 (at most once), as the vehicle's own software publishes them.

use crate::bridge::Bridge;
use crate::vehicle::{FaultInjector, VehicleTopics};
use rumqttc::{Client, Connection, Event, MqttOptions, Packet, QoS, RecvTimeoutError};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use vrp_guidance::sim::{RemoteAnswer, RemoteGuidance};
use vrp_guidance::system::{Measurement, MissionEnd, SystemError};

/// Requests (publishes, subscriptions) the client queues while it cannot send.
pub const QUEUE_CAPACITY: usize = 20_000;
/// First reconnect delay.
pub const BACKOFF_MIN: Duration = Duration::from_millis(50);
/// Longest reconnect delay.
pub const BACKOFF_MAX: Duration = Duration::from_secs(2);
/// Interval of [`RateLog`].
pub const LOG_INTERVAL: Duration = Duration::from_secs(5);

/// `HOST:PORT` of a broker.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BrokerAddr {
    /// Host name or address.
    pub host: String,
    /// TCP port.
    pub port: u16,
}

impl std::str::FromStr for BrokerAddr {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (host, port) = s
            .rsplit_once(':')
            .ok_or_else(|| format!("--broker {s:?}: expected HOST:PORT, e.g. 127.0.0.1:1883"))?;
        let port: u16 = port
            .parse()
            .ok()
            .filter(|p| *p > 0)
            .ok_or_else(|| format!("--broker {s:?}: port must be 1-65535"))?;
        if host.is_empty() {
            return Err(format!("--broker {s:?}: the host is empty"));
        }
        Ok(Self {
            host: host.trim_start_matches('[').trim_end_matches(']').into(),
            port,
        })
    }
}

impl std::fmt::Display for BrokerAddr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.host, self.port)
    }
}

/// Logging at a bounded rate: at most one line per kind per [`LOG_INTERVAL`]; the next line of a
/// kind says how many were held back.
pub struct RateLog {
    prefix: String,
    sink: Box<dyn FnMut(&str) + Send>,
    last: HashMap<&'static str, (Instant, u64)>,
}

impl std::fmt::Debug for RateLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RateLog")
            .field("prefix", &self.prefix)
            .finish()
    }
}

impl RateLog {
    /// Lines go to standard error, each starting with `prefix`.
    pub fn stderr(prefix: &str) -> Self {
        Self::with_sink(prefix, Box::new(|l| eprintln!("{l}")))
    }

    /// Lines go to `sink`.
    pub fn with_sink(prefix: &str, sink: Box<dyn FnMut(&str) + Send>) -> Self {
        Self {
            prefix: prefix.into(),
            sink,
            last: HashMap::new(),
        }
    }

    /// Log `msg` (built only if it is printed) under `kind`.
    pub fn log(&mut self, kind: &'static str, msg: impl FnOnce() -> String) {
        let now = Instant::now();
        match self.last.get_mut(kind) {
            Some((t, held)) if now.duration_since(*t) < LOG_INTERVAL => *held += 1,
            entry => {
                let held = entry.map_or(0, |(_, h)| *h);
                let more = if held > 0 {
                    format!(" ({held} more like it held back)")
                } else {
                    String::new()
                };
                let line = format!("{}{}{more}", self.prefix, msg());
                (self.sink)(&line);
                self.last.insert(kind, (now, 0));
            }
        }
    }

    /// Log unconditionally.
    pub fn always(&mut self, msg: &str) {
        let line = format!("{}{msg}", self.prefix);
        (self.sink)(&line);
    }
}

/// Connection counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct LinkStats {
    /// Successful connections (1 + reconnects).
    pub connections: u64,
    /// Connection errors seen.
    pub connection_errors: u64,
    /// Publishes dropped because the queue was full.
    pub publish_dropped: u64,
}

/// An MQTT client with reconnects (module docs).
pub struct MqttLink {
    client: Client,
    conn: Connection,
    broker: BrokerAddr,
    subscriptions: Vec<String>,
    backoff: Duration,
    /// Bounded-rate log.
    pub log: RateLog,
    /// Counters.
    pub stats: LinkStats,
}

impl std::fmt::Debug for MqttLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MqttLink")
            .field("broker", &self.broker)
            .field("stats", &self.stats)
            .finish()
    }
}

impl MqttLink {
    /// A client `client_id` of `broker` that subscribes to `subscriptions` on every connection. No
    /// I/O happens before the first [`MqttLink::poll`].
    pub fn new(
        broker: &BrokerAddr,
        client_id: &str,
        subscriptions: Vec<String>,
        log: RateLog,
    ) -> Self {
        let mut opts = MqttOptions::new(client_id, broker.host.clone(), broker.port);
        opts.set_keep_alive(Duration::from_secs(5))
            .set_clean_session(true)
            .set_max_packet_size(64 * 1024, 64 * 1024);
        let (client, mut conn) = Client::new(opts, QUEUE_CAPACITY);
        // Small payloads, answered at once: no Nagle delay (with delayed ACKs it costs ~40 ms a hop).
        let mut net = rumqttc::NetworkOptions::new();
        net.set_tcp_nodelay(true);
        conn.eventloop.set_network_options(net);
        Self {
            client,
            conn,
            broker: broker.clone(),
            subscriptions,
            backoff: BACKOFF_MIN,
            log,
            stats: LinkStats::default(),
        }
    }

    /// Drive the connection for up to `timeout`; returns the first message received (topic,
    /// payload), or `None` when the time is up.
    pub fn poll(&mut self, timeout: Duration) -> Option<(String, Vec<u8>)> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return None;
            }
            match self.conn.recv_timeout(left) {
                Ok(Ok(Event::Incoming(Packet::Publish(p)))) => {
                    return Some((p.topic, p.payload.to_vec()));
                }
                Ok(Ok(Event::Incoming(Packet::ConnAck(_)))) => {
                    self.stats.connections += 1;
                    self.backoff = BACKOFF_MIN;
                    if self.stats.connections > 1 {
                        let (b, n) = (&self.broker, self.stats.connections - 1);
                        self.log.log("reconnect", || {
                            format!("reconnected to {b} (reconnect {n})")
                        });
                    }
                    for t in &self.subscriptions {
                        if self
                            .client
                            .try_subscribe(t.clone(), QoS::AtMostOnce)
                            .is_err()
                        {
                            self.log.log("subscribe", || {
                                format!("cannot queue the subscription to {t}")
                            });
                        }
                    }
                }
                Ok(Ok(_)) => {}
                Ok(Err(e)) => {
                    self.stats.connection_errors += 1;
                    let (b, d) = (&self.broker, self.backoff);
                    self.log.log("connection", || {
                        format!("broker {b}: {e}; retrying in {} ms", d.as_millis())
                    });
                    std::thread::sleep(self.backoff.min(left));
                    self.backoff = (self.backoff * 2).min(BACKOFF_MAX);
                }
                Err(RecvTimeoutError::Timeout) => return None,
                Err(RecvTimeoutError::Disconnected) => return None,
            }
        }
    }

    /// Queue a publish (QoS 0); a full queue drops it (counted, logged at a bounded rate).
    pub fn publish(&mut self, topic: String, payload: String) {
        if self
            .client
            .try_publish(topic, QoS::AtMostOnce, false, payload.into_bytes())
            .is_err()
        {
            self.stats.publish_dropped += 1;
            self.log.log("queue", || {
                format!("publish queue full ({QUEUE_CAPACITY}): message dropped")
            });
        }
    }

    /// Send what is queued, then disconnect (for up to `timeout`).
    pub fn close(&mut self, timeout: Duration) {
        let _ = self.client.try_disconnect();
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            match self
                .conn
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            {
                Ok(Ok(Event::Outgoing(rumqttc::Outgoing::Disconnect))) | Ok(Err(_)) | Err(_) => {
                    break
                }
                Ok(Ok(_)) => {}
            }
        }
    }
}

/// Why [`run_bridge`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BridgeEnd {
    /// The vehicle's clock reached the end time.
    MissionOver,
    /// The mission was complete (open path, `mission.end = "at-path-end"`).
    MissionComplete,
    /// SIGINT or SIGTERM.
    Signal,
}

/// Options of [`run_bridge`].
#[derive(Debug, Clone)]
pub struct BridgeRun {
    /// The vehicle's clock time (s) at which the mission is over.
    pub end_time: f64,
    /// Set by a signal handler: stop.
    pub shutdown: Arc<AtomicBool>,
    /// Wall-clock silence of the clock topic after which the safe command is published (at the
    /// nominal period) until the clock resumes.
    pub clock_timeout: Duration,
}

/// Wall-clock processing time of the bridge's ticks (µs), for the load report.
#[derive(Debug, Clone, Default)]
pub struct TickTimes(pub Vec<u32>);

/// Run the bridge until the mission is over or a signal (module docs). An error only for a
/// component that produced a non-finite value.
pub fn run_bridge(
    bridge: &mut Bridge,
    link: &mut MqttLink,
    run: &BridgeRun,
    times: &mut TickTimes,
) -> Result<BridgeEnd, SystemError> {
    let period = Duration::from_secs_f64(bridge.system().settings().nominal_period);
    let at_path_end = bridge.system().settings().mission.end == MissionEnd::AtPathEnd;
    let mut last_tick_wall: Option<Instant> = None;
    let mut last_lost = Instant::now();
    loop {
        if run.shutdown.load(Ordering::Relaxed) {
            return Ok(BridgeEnd::Signal);
        }
        if let Some((topic, payload)) = link.poll(Duration::from_millis(50)) {
            let t0 = Instant::now();
            if let Some(now) = bridge.on_message(&topic, &payload) {
                last_tick_wall = Some(t0);
                let msgs = bridge.tick(now)?;
                for (t, p) in msgs {
                    link.publish(t, p);
                }
                times
                    .0
                    .push(t0.elapsed().as_micros().min(u32::MAX as u128) as u32);
                if now >= run.end_time - 1e-9 {
                    return Ok(BridgeEnd::MissionOver);
                }
                if at_path_end && bridge.system().mission_complete().is_some() {
                    return Ok(BridgeEnd::MissionComplete);
                }
            }
            if let Some((topic, e)) = bridge.take_payload_error() {
                link.log.log("payload", || format!("{topic}: {e}"));
            }
            if let Some(r) = bridge.take_rejection() {
                link.log
                    .log("rejected", || format!("measurement rejected: {r}"));
            }
        }
        if let Some(w) = last_tick_wall {
            if w.elapsed() > run.clock_timeout && last_lost.elapsed() >= period {
                last_lost = Instant::now();
                let secs = w.elapsed().as_secs_f64();
                link.log.log("clock", || {
                    format!("no clock tick for {secs:.1} s: publishing the safe command")
                });
                for (t, p) in bridge.clock_lost() {
                    link.publish(t, p);
                }
            }
        }
    }
}

/// Counters of the simulated vehicle's link.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct VehicleLinkStats {
    /// Guidance instants answered by the bridge.
    pub answered: u64,
    /// Guidance instants with no answer within the reply timeout (the last references were kept).
    pub timeouts: u64,
    /// Answers that were the bridge's safe command.
    pub safe_command_answers: u64,
    /// Reference payloads that could not be read.
    pub payload_errors: u64,
}

/// The simulated vehicle's end of the bus: publishes each guidance instant's measurement and clock
/// tick, waits for the bridge's answer stamped at that instant (lock-step, so a run faster than real
/// time is the same run as in-process), and keeps the last references when none comes within the
/// reply timeout.
pub struct MqttVehicle {
    link: MqttLink,
    topics: VehicleTopics,
    faults: Option<FaultInjector>,
    reply_timeout: Duration,
    start_timeout: Duration,
    answered_once: bool,
    pace: Option<(Instant, f64)>,
    shutdown: Arc<AtomicBool>,
    /// Round-trip latency of each answered instant (µs): from publishing the measurement to having
    /// the references.
    pub latency_us: Vec<u32>,
    /// Counters.
    pub stats: VehicleLinkStats,
}

impl std::fmt::Debug for MqttVehicle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MqttVehicle")
            .field("stats", &self.stats)
            .finish()
    }
}

impl MqttVehicle {
    /// The vehicle on `link` with the topics of `topics`; `faults` altered navigation (a test
    /// tool); `reply_timeout` per instant (`start_timeout` until the first answer, re-publishing
    /// every second meanwhile); `realtime_factor` paces simulated time at that multiple of real time
    /// (`None`: as fast as the bridge answers).
    pub fn new(
        link: MqttLink,
        topics: VehicleTopics,
        faults: Option<FaultInjector>,
        reply_timeout: Duration,
        start_timeout: Duration,
        realtime_factor: Option<f64>,
        shutdown: Arc<AtomicBool>,
    ) -> Self {
        Self {
            link,
            topics,
            faults,
            reply_timeout,
            start_timeout,
            answered_once: false,
            pace: realtime_factor.map(|f| (Instant::now(), f)),
            shutdown,
            latency_us: Vec::new(),
            stats: VehicleLinkStats::default(),
        }
    }

    /// The fault counts, if faults are injected.
    pub fn fault_counts(&self) -> Option<crate::vehicle::FaultCounts> {
        self.faults.as_ref().map(|f| f.counts)
    }

    /// The link's counters.
    pub fn link_stats(&self) -> LinkStats {
        self.link.stats
    }

    /// Publish the final clock tick at `t` (the end of the mission: the bridge exits) and close.
    pub fn finish(&mut self, t: f64) {
        let (topic, payload) = self.topics.clock(t);
        self.link.publish(topic, payload);
        // Give the bridge its last answer's time; then disconnect.
        let _ = self.link.poll(Duration::from_millis(100));
        self.link.close(Duration::from_secs(2));
    }

    fn publish_instant(&mut self, burst: &[(String, String)], t: f64) {
        for (topic, payload) in burst {
            self.link.publish(topic.clone(), payload.clone());
        }
        let (topic, payload) = self.topics.clock(t);
        self.link.publish(topic, payload);
    }
}

impl RemoteGuidance for MqttVehicle {
    fn exchange(&mut self, t: f64, measured: Option<&Measurement>) -> RemoteAnswer {
        if let Some((start, factor)) = self.pace {
            let due = start + Duration::from_secs_f64((t / factor).max(0.0));
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        let burst = measured
            .map(|m| self.topics.navigation(m))
            .unwrap_or_default();
        let burst = match self.faults.as_mut() {
            Some(f) => f.apply(t, burst),
            None => burst,
        };
        self.publish_instant(&burst, t);
        let sent = Instant::now();
        let mut resent = sent;
        let timeout = if self.answered_once {
            self.reply_timeout
        } else {
            self.start_timeout
        };
        loop {
            if let Some(a) = self.topics.answer(t) {
                self.answered_once = true;
                self.stats.answered += 1;
                self.stats.safe_command_answers += a.safe_command as u64;
                self.latency_us
                    .push(sent.elapsed().as_micros().min(u32::MAX as u128) as u32);
                self.stats.payload_errors = self.topics.payload_errors;
                return a;
            }
            let left = timeout.saturating_sub(sent.elapsed());
            if left.is_zero() || self.shutdown.load(Ordering::Relaxed) {
                break;
            }
            if let Some((topic, payload)) = self.link.poll(left.min(Duration::from_millis(100))) {
                self.topics.on_message(&topic, &payload);
            }
            if !self.answered_once && resent.elapsed() >= Duration::from_secs(1) {
                // Before the bridge's first answer (it may not have subscribed yet): say it again.
                resent = Instant::now();
                self.publish_instant(&burst, t);
            }
        }
        self.stats.timeouts += 1;
        self.stats.payload_errors = self.topics.payload_errors;
        let ms = timeout.as_millis();
        self.link.log.log("timeout", || {
            format!("no answer from the bridge for t = {t:.3} s within {ms} ms: keeping the last references")
        });
        self.topics.last_answer(t - 0.5 * 1e-3)
    }
}

/// Peak resident memory of this process (kB), from `/proc/self/status` (`VmHWM`; Linux only).
pub fn peak_rss_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// Percentile `p` ∈ [0, 1] of `v` (nearest rank; `None` when empty).
pub fn percentile(v: &[u32], p: f64) -> Option<u32> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_unstable();
    let k = ((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1;
    Some(s[k])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn broker_addresses_parse_or_say_why_not() {
        let a: BrokerAddr = "127.0.0.1:18830".parse().unwrap();
        assert_eq!((a.host.as_str(), a.port), ("127.0.0.1", 18830));
        let a: BrokerAddr = "[::1]:1883".parse().unwrap();
        assert_eq!(a.host, "::1");
        assert!("localhost"
            .parse::<BrokerAddr>()
            .unwrap_err()
            .contains("HOST:PORT"));
        assert!("h:0".parse::<BrokerAddr>().unwrap_err().contains("1-65535"));
        assert!("h:99999".parse::<BrokerAddr>().is_err());
        assert!(":1883".parse::<BrokerAddr>().is_err());
    }

    #[test]
    fn rate_log_holds_back_repeats_and_counts_them() {
        let lines = Arc::new(Mutex::new(Vec::<String>::new()));
        let l2 = lines.clone();
        let mut log =
            RateLog::with_sink("x: ", Box::new(move |s| l2.lock().unwrap().push(s.into())));
        for i in 0..1000 {
            log.log("a", || format!("event {i}"));
        }
        log.log("b", || "other".into());
        let got = lines.lock().unwrap().clone();
        assert_eq!(got, vec!["x: event 0".to_string(), "x: other".to_string()]);
        // The held-back count is reported with the next line after the interval.
        log.last.get_mut("a").unwrap().0 -= LOG_INTERVAL;
        log.log("a", || "again".into());
        assert_eq!(
            lines.lock().unwrap().last().unwrap(),
            "x: again (999 more like it held back)"
        );
    }

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<u32> = (1..=100).collect();
        assert_eq!(percentile(&v, 0.5), Some(50));
        assert_eq!(percentile(&v, 0.99), Some(99));
        assert_eq!(percentile(&v, 1.0), Some(100));
        assert_eq!(percentile(&[], 0.5), None);
    }
}
