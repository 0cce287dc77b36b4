//! Topic maps: which topic carries which signal, in which unit, and how time stamps are written.
//!
//! A map is a TOML file (`maps/blucy.toml` is the built-in `blucy` map and the template; every key
//! in docs/bridge.md). Frames are NED (heading clockwise from North, as Blucy's INS gives it);
//! positions come either as WGS-84 latitude/longitude, converted to the local NED frame about the
//! datum ([`vrp_guidance::geo::Datum`]), or as NED north/east in metres.

use crate::payload::StampUnit;
use serde::Deserialize;
use std::path::Path;
use thiserror::Error;
use vrp_guidance::geo::Datum;

/// The built-in maps: name and TOML text.
pub const BUILTIN_MAPS: &[(&str, &str)] = &[("blucy", include_str!("../maps/blucy.toml"))];

/// Longest map file read (bytes).
pub const MAX_MAP_BYTES: u64 = 1 << 20;

/// A map that cannot be used.
#[derive(Debug, Error)]
pub enum MapError {
    /// The file could not be read.
    #[error("map file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// Not a valid map (TOML syntax, unknown key, wrong type).
    #[error("map {name}: {message}")]
    Parse {
        /// Map name or file.
        name: String,
        /// The parser's message, on one line.
        message: String,
    },
    /// A field with a value outside what is allowed.
    #[error("map {name}: {field}: {message}")]
    Invalid {
        /// Map name or file.
        name: String,
        /// The field.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

/// An angle unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum AngleUnit {
    /// Degrees.
    #[serde(rename = "deg")]
    Degrees,
    /// Radians.
    #[serde(rename = "rad")]
    Radians,
}

impl AngleUnit {
    /// Radians per unit.
    pub fn radians(self) -> f64 {
        match self {
            AngleUnit::Degrees => std::f64::consts::PI / 180.0,
            AngleUnit::Radians => 1.0,
        }
    }
}

/// An angular-rate unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum RateUnit {
    /// Degrees per second.
    #[serde(rename = "deg/s")]
    DegreesPerSecond,
    /// Radians per second.
    #[serde(rename = "rad/s")]
    RadiansPerSecond,
}

impl RateUnit {
    /// rad/s per unit.
    pub fn radians_per_second(self) -> f64 {
        match self {
            RateUnit::DegreesPerSecond => std::f64::consts::PI / 180.0,
            RateUnit::RadiansPerSecond => 1.0,
        }
    }
}

/// `[position]`: either `latitude` + `longitude` (deg) or `north` + `east` (m, NED).
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PositionTopics {
    /// Latitude topic (deg, WGS-84).
    pub latitude: Option<String>,
    /// Longitude topic (deg, WGS-84).
    pub longitude: Option<String>,
    /// North topic (m, NED about the datum).
    pub north: Option<String>,
    /// East topic (m).
    pub east: Option<String>,
}

/// `[heading]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadingTopic {
    /// The topic.
    pub topic: String,
    /// `deg` or `rad`, clockwise from North.
    pub unit: AngleUnit,
}

/// `[velocity]`: ground velocity in body axes (m/s).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocityTopics {
    /// Surge `u` (m/s).
    pub surge: String,
    /// Sway `v` (m/s).
    pub sway: String,
}

/// `[yaw_rate]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YawRateTopic {
    /// The topic.
    pub topic: String,
    /// `rad/s` or `deg/s`.
    pub unit: RateUnit,
}

/// `[references]`: what the bridge publishes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceTopics {
    /// Surge-speed reference `u_r` (m/s).
    pub surge: String,
    /// Yaw-rate reference `r_r` (rad/s).
    pub yaw_rate: Option<String>,
    /// Heading reference ψ_r (integrated `r_r`, docs/bridge.md).
    pub heading: Option<String>,
    /// Unit of the heading reference (default `rad`).
    pub heading_unit: Option<AngleUnit>,
}

/// `[diagnostics]`: vrp-guidance's own topics.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DiagnosticTopics {
    /// Path parameter ζ of the reference point.
    pub zeta: Option<String>,
    /// The observer's β̂ (rad).
    pub beta_hat: Option<String>,
    /// 1 while the safe command is out, else 0.
    pub safe_command: Option<String>,
}

/// A topic map (module docs; keys in docs/bridge.md).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicMap {
    /// Name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Unit of the payload stamps: `ms` (integer) or `s`.
    pub stamp_unit: StampUnit,
    /// The vehicle's clock topic (its stamp is the time; the value is ignored).
    pub clock: String,
    /// `[latitude, longitude]` (deg) of the local NED frame (required with latitude/longitude
    /// topics unless the scenario has a `path.datum`).
    pub datum: Option<[f64; 2]>,
    /// Position topics.
    pub position: PositionTopics,
    /// Heading topic.
    pub heading: HeadingTopic,
    /// Ground-velocity topics (optional).
    pub velocity: Option<VelocityTopics>,
    /// Yaw-rate topic (optional).
    pub yaw_rate: Option<YawRateTopic>,
    /// The references the bridge publishes.
    pub references: ReferenceTopics,
    /// Diagnostics the bridge publishes (optional).
    #[serde(default)]
    pub diagnostics: DiagnosticTopics,
}

/// How a map gives the position.
#[derive(Debug, Clone, PartialEq)]
pub enum Position {
    /// Latitude, longitude topics (deg).
    Geodetic {
        /// Latitude topic.
        latitude: String,
        /// Longitude topic.
        longitude: String,
    },
    /// North, east topics (m).
    Ned {
        /// North topic.
        north: String,
        /// East topic.
        east: String,
    },
}

impl TopicMap {
    /// A built-in map by name, or a map file by path (a name that is not built in is a path).
    pub fn load(name_or_path: &str) -> Result<Self, MapError> {
        if let Some((_, text)) = BUILTIN_MAPS.iter().find(|(n, _)| *n == name_or_path) {
            return Self::parse(name_or_path, text);
        }
        let path = Path::new(name_or_path);
        let io = |source| MapError::Io {
            path: name_or_path.into(),
            source,
        };
        let len = std::fs::metadata(path).map_err(io)?.len();
        if len > MAX_MAP_BYTES {
            return Err(MapError::Invalid {
                name: name_or_path.into(),
                field: "file".into(),
                message: format!("{len} bytes; at most {MAX_MAP_BYTES} accepted"),
            });
        }
        let text = std::fs::read_to_string(path).map_err(io)?;
        Self::parse(name_or_path, &text)
    }

    /// Parse and validate a map's TOML text; `name` names it in errors.
    pub fn parse(name: &str, text: &str) -> Result<Self, MapError> {
        let map: TopicMap = toml::from_str(text).map_err(|e| MapError::Parse {
            name: name.into(),
            message: e
                .to_string()
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
        })?;
        map.validate(name)?;
        Ok(map)
    }

    /// The position topics.
    pub fn position(&self) -> Position {
        let p = &self.position;
        match (&p.latitude, &p.longitude, &p.north, &p.east) {
            (Some(la), Some(lo), None, None) => Position::Geodetic {
                latitude: la.clone(),
                longitude: lo.clone(),
            },
            (_, _, Some(n), Some(e)) => Position::Ned {
                north: n.clone(),
                east: e.clone(),
            },
            _ => unreachable!("validated"),
        }
    }

    /// The datum: the scenario's (`path.datum`) if given, else the map's.
    pub fn datum(&self, scenario_datum: Option<[f64; 2]>) -> Result<Datum, MapError> {
        let invalid = |message: String| MapError::Invalid {
            name: self.name.clone(),
            field: "datum".into(),
            message,
        };
        match scenario_datum.or(self.datum) {
            Some([lat, lon]) => Datum::new(lat, lon, 0.0).map_err(|e| invalid(e.to_string())),
            None if matches!(self.position(), Position::Ned { .. }) => {
                Datum::new(0.0, 0.0, 0.0).map_err(|e| invalid(e.to_string()))
            }
            None => Err(invalid(
                "required with latitude/longitude topics (or set path.datum in the scenario)"
                    .into(),
            )),
        }
    }

    /// Every topic the bridge subscribes to: the clock first, then the navigation topics.
    pub fn inputs(&self) -> Vec<String> {
        let mut v = vec![self.clock.clone()];
        match self.position() {
            Position::Geodetic {
                latitude,
                longitude,
            } => v.extend([latitude, longitude]),
            Position::Ned { north, east } => v.extend([north, east]),
        }
        v.push(self.heading.topic.clone());
        if let Some(vel) = &self.velocity {
            v.extend([vel.surge.clone(), vel.sway.clone()]);
        }
        if let Some(r) = &self.yaw_rate {
            v.push(r.topic.clone());
        }
        v
    }

    /// Every topic the bridge publishes.
    pub fn outputs(&self) -> Vec<String> {
        let r = &self.references;
        let d = &self.diagnostics;
        std::iter::once(r.surge.clone())
            .chain(
                [
                    &r.yaw_rate,
                    &r.heading,
                    &d.zeta,
                    &d.beta_hat,
                    &d.safe_command,
                ]
                .into_iter()
                .flatten()
                .cloned(),
            )
            .collect()
    }

    fn validate(&self, name: &str) -> Result<(), MapError> {
        let invalid = |field: &str, message: String| MapError::Invalid {
            name: name.into(),
            field: field.into(),
            message,
        };
        let p = &self.position;
        let geo = p.latitude.is_some() || p.longitude.is_some();
        let ned = p.north.is_some() || p.east.is_some();
        let pair = (p.latitude.is_some() && p.longitude.is_some() && !ned)
            || (p.north.is_some() && p.east.is_some() && !geo);
        if !pair {
            return Err(invalid(
                "position",
                "give either latitude + longitude (deg) or north + east (m), not a mix".into(),
            ));
        }
        if self.references.yaw_rate.is_none() && self.references.heading.is_none() {
            return Err(invalid(
                "references",
                "give yaw_rate (rad/s) or heading (or both)".into(),
            ));
        }
        if let Some([lat, lon]) = self.datum {
            Datum::new(lat, lon, 0.0).map_err(|e| invalid("datum", e.to_string()))?;
        }
        let all: Vec<String> = self.inputs().into_iter().chain(self.outputs()).collect();
        for (i, t) in all.iter().enumerate() {
            if t.is_empty()
                || t.len() > 1024
                || t.contains(['+', '#', '\0'])
                || t.chars().any(char::is_control)
            {
                return Err(invalid(
                    "topic",
                    format!(
                        "{t:?}: a topic is 1-1024 characters without wildcards (+, #) or control characters"
                    ),
                ));
            }
            if all[..i].contains(t) {
                return Err(invalid(
                    "topic",
                    format!("{t:?} is used twice (every signal needs its own topic)"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_blucy_map_loads_with_the_vehicles_topics() {
        let m = TopicMap::load("blucy").unwrap();
        assert_eq!(m.clock, "clock/timestamp");
        assert_eq!(m.heading.topic, "ib_ins/heading");
        assert_eq!(m.heading.unit, AngleUnit::Degrees);
        assert!(
            matches!(m.position(), Position::Geodetic { latitude, .. } if latitude == "ib_ins/navigation/latitude")
        );
        assert_eq!(
            m.references.heading.as_deref(),
            Some("NGC/pose/psi/reference")
        );
        assert_eq!(m.inputs().len(), 7);
        let d = m.datum(None).unwrap();
        assert_eq!(d.lat_lon_deg(), (44.395762, 8.931207));
        assert_eq!(
            m.datum(Some([10.0, 20.0])).unwrap().lat_lon_deg(),
            (10.0, 20.0)
        );
    }

    #[test]
    fn bad_maps_are_one_line_errors_naming_the_field() {
        let blucy = BUILTIN_MAPS[0].1;
        let e = |t: &str| TopicMap::parse("m", t).unwrap_err().to_string();
        let s = e(&blucy.replace("unit = \"deg\"", "unit = \"grad\""));
        assert!(s.contains("grad") && !s.contains('\n'), "{s}");
        let s = e(&blucy.replace(
            "\"NGC/velocity/body/v/actual\"",
            "\"NGC/velocity/body/u/actual\"",
        ));
        assert!(s.contains("used twice"), "{s}");
        let s = e(&blucy.replace("ib_ins/heading", "ib_ins/#"));
        assert!(s.contains("wildcards"), "{s}");
        let s = e(&blucy.replace(
            "longitude = \"ib_ins/navigation/longitude\"",
            "north = \"x\"",
        ));
        assert!(s.contains("position"), "{s}");
        let s = e(&blucy.replace("datum = [44.395762, 8.931207]", "datum = [95.0, 0.0]"));
        assert!(s.contains("datum"), "{s}");
        let s = e(&format!("{blucy}\nextra = 1\n"));
        assert!(s.contains("extra"), "{s}");
        assert!(TopicMap::load("/nonexistent/map.toml").is_err());
    }
}
