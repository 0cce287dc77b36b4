//! vrp-guidance on a vehicle's bus.
//!
//! - [`payload`] — the `"<value> <timestamp> <flag>"` text of the vehicle's topics;
//! - [`map`] — topic maps (which topic carries which signal, units, stamps; built-in `blucy`);
//! - [`bridge`] — the bridge core: messages in, the [`GuidanceSystem`]'s references out, no
//!   transport (all data rules are the guidance system's);
//! - [`vehicle`] — the simulated vehicle's side: its navigation and clock as messages, the
//!   references it reads back, injected faults;
//! - [`ros2`] — ROS 2 over DDS (`rustdds`): Odometry in, Twist out, REP-103 ↔ NED in one place;
//! - [`mqtt`] — the MQTT transport (`rumqttc`): reconnects with back-off, bounded-rate logging,
//!   the run loops of `vrpg bridge mqtt` and `vrpg sim-vehicle mqtt`.
//!
//! Everything but [`mqtt`] and the DDS node of [`ros2`] is free of I/O and tested without a broker; docs/bridge.md has the
//! whole design, the `blucy` map's sources and the end-to-end results.
//!
//! [`GuidanceSystem`]: vrp_guidance::system::GuidanceSystem

#![deny(missing_docs)]

pub mod bridge;
pub mod map;
pub mod mqtt;
pub mod payload;
pub mod ros2;
pub mod vehicle;
