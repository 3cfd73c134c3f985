//! The error every parameter section returns, and small range-check helpers.
//!
//! A bad value names the key (`section.key`), the value and the allowed range, so that a bad
//! `vehicle.toml` fails at start-up with a message a person can act on.

use thiserror::Error;

/// A parameter that failed validation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// A value outside its allowed range (NaN and infinities are always out of range).
    #[error("{section}.{key} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        section: String,
        key: String,
        value: String,
        /// Interval notation, e.g. `(0, 0.5]` with units, e.g. `(0, 0.5] m`.
        allowed: String,
    },
    /// Values that are each in range but disagree with each other.
    #[error("{section}.{key} = {value} is inconsistent: {reason}")]
    Inconsistent {
        section: String,
        key: String,
        value: String,
        reason: String,
    },
}

impl ParamError {
    /// Builds an [`ParamError::OutOfRange`] for any displayable value.
    pub fn out_of_range(
        section: &str,
        key: &str,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        ParamError::OutOfRange {
            section: section.to_owned(),
            key: key.to_owned(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Builds an [`ParamError::Inconsistent`].
    pub fn inconsistent(
        section: &str,
        key: &str,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        ParamError::Inconsistent {
            section: section.to_owned(),
            key: key.to_owned(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Checks `lo <= value <= hi` (finite). `unit` is appended to the allowed range in the message.
pub fn check_closed(
    section: &str,
    key: &str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError::out_of_range(
            section,
            key,
            value,
            format!("[{lo}, {hi}]{}", unit_suffix(unit)),
        ))
    }
}

/// Checks `lo < value <= hi` (finite). `unit` is appended to the allowed range in the message.
pub fn check_open_closed(
    section: &str,
    key: &str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), ParamError> {
    if value.is_finite() && value > lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError::out_of_range(
            section,
            key,
            value,
            format!("({lo}, {hi}]{}", unit_suffix(unit)),
        ))
    }
}

fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_message_names_key_value_and_range() {
        let err = check_open_closed("fin", "span_m", -0.5, 0.0, 0.5, "m").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("fin.span_m"), "{text}");
        assert!(text.contains("-0.5"), "{text}");
        assert!(text.contains("(0, 0.5] m"), "{text}");
    }

    #[test]
    fn nan_and_infinity_are_rejected_and_bounds_are_inclusive_as_stated() {
        assert!(check_closed("s", "k", f64::NAN, 0.0, 1.0, "").is_err());
        assert!(check_closed("s", "k", f64::INFINITY, 0.0, f64::MAX, "").is_err());
        assert!(check_closed("s", "k", 0.0, 0.0, 1.0, "").is_ok());
        assert!(check_closed("s", "k", 1.0, 0.0, 1.0, "").is_ok());
        assert!(check_open_closed("s", "k", 0.0, 0.0, 1.0, "").is_err());
        assert!(check_open_closed("s", "k", 1.0, 0.0, 1.0, "").is_ok());
        assert!(check_open_closed("s", "k", 1.0 + 1e-12, 0.0, 1.0, "").is_err());
    }
}
