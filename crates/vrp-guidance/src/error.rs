//! Errors for bad input. Solver *status* (converged, max-iterations, time-out) is not an error and lives
//! with the solver; these are for parameters a user got wrong, each naming the field and the allowed range.

use thiserror::Error;

/// A configuration or parameter value outside what the model allows.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A number outside its allowed range (or not finite).
    #[error("{field} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// Dotted path of the field, as in the scenario file (e.g. `reference.ex`).
        field: String,
        /// The offending value.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A value that is inconsistent for another reason.
    #[error("{field}: {message}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// An unknown name (preset, law, vehicle).
    #[error("{field}: unknown name '{name}' (known: {known})")]
    UnknownName {
        /// Dotted path of the field.
        field: String,
        /// The name given.
        name: String,
        /// The names accepted, comma separated.
        known: String,
    },
}

impl ConfigError {
    /// `value` must be finite.
    pub fn require_finite(field: &str, value: f64) -> Result<(), Self> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(Self::OutOfRange {
                field: field.into(),
                value,
                allowed: "a finite number".into(),
            })
        }
    }

    /// `value` must be finite and > 0.
    pub fn require_positive(field: &str, value: f64) -> Result<(), Self> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(Self::OutOfRange {
                field: field.into(),
                value,
                allowed: "a finite number > 0".into(),
            })
        }
    }

    /// `value` must lie in `[lo, hi]` (and be a number; `hi` may be infinite).
    pub fn require_in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), Self> {
        if !value.is_nan() && value >= lo && value <= hi && value.is_finite() {
            Ok(())
        } else {
            Err(Self::OutOfRange {
                field: field.into(),
                value,
                allowed: format!("[{lo}, {hi}]"),
            })
        }
    }

    /// `lo < hi`, both finite: a non-empty interval.
    pub fn require_interval(field: &str, lo: f64, hi: f64) -> Result<(), Self> {
        Self::require_finite(&format!("{field} (lower bound)"), lo)?;
        Self::require_finite(&format!("{field} (upper bound)"), hi)?;
        if lo < hi {
            Ok(())
        } else {
            Err(Self::Invalid {
                field: field.into(),
                message: format!("empty or inverted interval [{lo}, {hi}]: the lower bound must be below the upper"),
            })
        }
    }
}
