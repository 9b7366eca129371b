//! The core's one error type. Every variant names the offending field and value, so the Python layer
//! can pass the message through unchanged.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// A scenario value (geometry, speed, start or goal) is unusable.
    #[error("{field} = {value}: {reason}")]
    InvalidInput { field: String, value: String, reason: String },
    /// A planner setting is unusable or contradicts another.
    #[error("{field} = {value}: {reason}")]
    InvalidConfig { field: String, value: String, reason: String },
}

impl PlanError {
    pub fn input(field: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> Self {
        Self::InvalidInput { field: field.into(), value: value.to_string(), reason: reason.into() }
    }

    pub fn config(field: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> Self {
        Self::InvalidConfig { field: field.into(), value: value.to_string(), reason: reason.into() }
    }
}

pub type Result<T> = std::result::Result<T, PlanError>;

/// A number as an error message shows it: plainly, or in exponent form beyond 1e15 (where plain
/// decimals run to hundreds of digits).
pub fn number(value: f64) -> String {
    if value.is_finite() && value != 0.0 && !(1e-6..1e15).contains(&value.abs()) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

/// Rejects NaN and infinities in a named field.
pub(crate) fn finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() { Ok(value) } else { Err(PlanError::input(field, number(value), "must be finite")) }
}

/// Rejects anything but a finite, strictly positive number.
pub(crate) fn positive(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(PlanError::input(field, number(value), "must be finite and > 0"))
    }
}

/// Largest magnitude, km, of any coordinate or size: ten times the Earth's circumference, so no real
/// map is refused, and squares of differences stay far from overflow (the geometry relies on it).
pub const MAX_COORDINATE: f64 = 4.0e5;

/// Rejects a coordinate that is not finite or lies beyond `MAX_COORDINATE`.
pub fn coordinate(field: &str, value: f64) -> Result<f64> {
    finite(field, value)?;
    if value.abs() <= MAX_COORDINATE {
        Ok(value)
    } else {
        Err(PlanError::input(field, number(value), format!("must lie within +-{MAX_COORDINATE} km")))
    }
}

/// Smallest size, km, of a threat or obstacle (a millimetre): below it squared distances underflow
/// long before any real threat is that small, and the geometry's bounds would disagree by rounding.
pub const MIN_SIZE: f64 = 1e-6;

/// Rejects a size (radius, semi-axis) outside [`MIN_SIZE`, `MAX_COORDINATE`] (or not finite).
pub(crate) fn size(field: &str, value: f64) -> Result<f64> {
    positive(field, value)?;
    if value < MIN_SIZE {
        Err(PlanError::input(field, number(value), format!("must be at least {MIN_SIZE} km")))
    } else if value <= MAX_COORDINATE {
        Ok(value)
    } else {
        Err(PlanError::input(field, number(value), format!("must not exceed {MAX_COORDINATE} km")))
    }
}

/// Rejects a speed, km/s, outside [`MIN_SIZE`, `MAX_COORDINATE`] (a millimetre per second to far
/// beyond orbital speed): slower, flight times over a map overflow to infinity.
pub fn speed(field: &str, value: f64) -> Result<f64> {
    positive(field, value)?;
    if (MIN_SIZE..=MAX_COORDINATE).contains(&value) {
        Ok(value)
    } else {
        Err(PlanError::input(field, number(value), format!("must be between {MIN_SIZE} and {MAX_COORDINATE} km/s")))
    }
}

/// Rejects a clearance margin (safety margin, inflation) that is not finite, negative or beyond
/// `MAX_COORDINATE`.
pub fn margin(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && (0.0..=MAX_COORDINATE).contains(&value) {
        Ok(value)
    } else {
        Err(PlanError::config(field, number(value), format!("must be >= 0 and <= {MAX_COORDINATE} km")))
    }
}
