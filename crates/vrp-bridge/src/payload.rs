//! The payload text of the vehicle's topics: `"<value> <timestamp> <flag>"`.
//!
//! Blucy's software writes every variable as `"%.8lf %llu %d %.8lf"`: value, time stamp (integer
//! milliseconds of the vehicle's clock), validity flag (1 valid, 0 not) and an optional standard
//! deviation (`generic/Variable.h`, `DoubleVariable::toString`; its INS bridge writes `value ts 1`,
//! `bin/ib_ins_src/udp_listener.cpp`; docs/bridge.md cites the commit). [`parse`] reads that text:
//! three or four fields separated by white space. Syntax errors (not UTF-8, a missing or extra field,
//! a value or stamp that is not a number, a non-finite or negative stamp, a flag other than an integer)
//! are a [`PayloadError`] naming the field; a *value* that parses but is NaN or infinite is handed on
//! unchanged, so that the guidance system's own rules reject the measurement and name the field
//! (`docs/guidance-system.md`). [`format()`] writes the same text, the value in Rust's shortest
//! round-trip form (what `%lf` reads back to the same bits; an exponent only for very small or large
//! values).

use thiserror::Error;

/// Longest payload accepted (bytes); a value, a stamp and a flag need far fewer.
pub const MAX_PAYLOAD_BYTES: usize = 256;

/// The unit of a map's time stamps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
pub enum StampUnit {
    /// Integer milliseconds (Blucy's clock).
    #[serde(rename = "ms")]
    Milliseconds,
    /// Seconds, decimal.
    #[serde(rename = "s")]
    Seconds,
}

impl StampUnit {
    /// Seconds per stamp unit.
    pub fn seconds(self) -> f64 {
        match self {
            StampUnit::Milliseconds => 1e-3,
            StampUnit::Seconds => 1.0,
        }
    }

    /// The stamp text of time `t` (s): integer milliseconds rounded to the nearest, or seconds.
    pub fn format(self, t: f64) -> String {
        match self {
            StampUnit::Milliseconds => format!("{}", (t * 1e3).round().max(0.0) as u64),
            StampUnit::Seconds => format!("{t:?}"),
        }
    }
}

/// One reading of one topic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// The value, in the topic's unit (may be non-finite: see the module docs).
    pub value: f64,
    /// Time stamp (s, the vehicle's clock).
    pub stamp: f64,
    /// The validity flag (non-zero: valid).
    pub valid: bool,
}

/// Why a payload could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PayloadError {
    /// Longer than [`MAX_PAYLOAD_BYTES`].
    #[error("payload of {0} bytes; at most {MAX_PAYLOAD_BYTES} accepted")]
    TooLong(usize),
    /// Not UTF-8 text.
    #[error("payload is not UTF-8 text")]
    NotText,
    /// Not three or four fields.
    #[error(
        "payload {text:?} has {found} fields; expected \"<value> <timestamp> <flag> [<std>]\""
    )]
    Fields {
        /// The payload (cut to 40 characters).
        text: String,
        /// How many white-space separated fields it has.
        found: usize,
    },
    /// A field that is not what it must be.
    #[error("payload field {field} = {text:?}: {expected}")]
    Field {
        /// `value`, `timestamp`, `flag` or `std`.
        field: &'static str,
        /// The field's text (cut to 40 characters).
        text: String,
        /// What it must be.
        expected: &'static str,
    },
}

fn cut(s: &str) -> String {
    s.chars().take(40).collect()
}

/// Read a payload whose stamp is in `unit` (module docs).
pub fn parse(bytes: &[u8], unit: StampUnit) -> Result<Reading, PayloadError> {
    if bytes.len() > MAX_PAYLOAD_BYTES {
        return Err(PayloadError::TooLong(bytes.len()));
    }
    let text = std::str::from_utf8(bytes).map_err(|_| PayloadError::NotText)?;
    // Blucy's C strings may carry a trailing NUL.
    let text = text.trim_end_matches('\0');
    let fields: Vec<&str> = text.split_whitespace().collect();
    if !(3..=4).contains(&fields.len()) {
        return Err(PayloadError::Fields {
            text: cut(text),
            found: fields.len(),
        });
    }
    let bad = |field, text: &str, expected| PayloadError::Field {
        field,
        text: cut(text),
        expected,
    };
    let value: f64 = fields[0]
        .parse()
        .map_err(|_| bad("value", fields[0], "a decimal number"))?;
    let stamp: f64 = fields[1]
        .parse()
        .map_err(|_| bad("timestamp", fields[1], "a number"))?;
    if !(stamp.is_finite() && stamp >= 0.0) {
        return Err(bad(
            "timestamp",
            fields[1],
            "a finite number >= 0 (the vehicle's clock)",
        ));
    }
    let flag: i64 = fields[2]
        .parse()
        .map_err(|_| bad("flag", fields[2], "an integer (1 valid, 0 not)"))?;
    if let Some(s) = fields.get(3) {
        s.parse::<f64>()
            .map_err(|_| bad("std", s, "a decimal number"))?;
    }
    Ok(Reading {
        value,
        stamp: stamp * unit.seconds(),
        valid: flag != 0,
    })
}

/// The payload `"<value> <stamp> 1"` of `value` at time `t` (s).
pub fn format(value: f64, t: f64, unit: StampUnit) -> String {
    // `{:?}` is the shortest round-trip form, with an exponent for very small or large values
    // (Display would write 1e-300 with 300 digits).
    format!("{value:?} {} 1", unit.format(t))
}

#[cfg(test)]
mod tests {
    use super::*;
    const MS: StampUnit = StampUnit::Milliseconds;

    #[test]
    fn reads_what_blucy_writes() {
        // `sprintf("%.8lf %llu %d %.8lf", ...)` and the INS bridge's `value + " " + ts + " 1"`.
        let r = parse(b"1.25000001 123400 1 0.00000000", MS).unwrap();
        assert_eq!(r.value, 1.25000001);
        assert!((r.stamp - 123.4).abs() < 1e-12 && r.valid);
        let r = parse(b"44.395762 5000 0\0", MS).unwrap();
        assert!(!r.valid && r.stamp == 5.0);
        let r = parse(b"-3 2.5 1", StampUnit::Seconds).unwrap();
        assert_eq!((r.value, r.stamp), (-3.0, 2.5));
    }

    #[test]
    fn round_trips_bit_for_bit() {
        for v in [0.1 + 0.2, -1e-300, 1.0 / 3.0, 44.395762123456, 0.0] {
            let p = format(v, 12.3, MS);
            let r = parse(p.as_bytes(), MS).unwrap();
            assert_eq!(r.value.to_bits(), v.to_bits(), "{p}");
            assert_eq!(r.stamp, 12.3);
        }
        assert_eq!(format(2.0, 0.30000000000000004, MS), "2.0 300 1");
        assert!(format(-1e-300, 1.0, MS).len() < 30);
    }

    #[test]
    fn garbage_is_an_error_naming_the_field_and_non_finite_values_pass() {
        let e = |b: &[u8]| parse(b, MS).unwrap_err().to_string();
        assert!(e(b"hello").contains("1 fields"), "{}", e(b"hello"));
        assert!(e(b"x 100 1").contains("field value"));
        assert!(e(b"1 -5 1").contains("timestamp"));
        assert!(e(b"1 nan 1").contains("timestamp"));
        assert!(e(b"1 100 yes").contains("field flag"));
        assert!(e(b"1 100 1 2 3").contains("5 fields"));
        assert!(e(&[0xff, 0xfe]).contains("UTF-8"));
        assert!(e(&[b'1'; 300]).contains("300 bytes"));
        assert!(parse(b"nan 100 1", MS).unwrap().value.is_nan());
        assert!(parse(b"inf 100 1", MS).unwrap().value.is_infinite());
    }
}
