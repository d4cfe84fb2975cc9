//! Configuration errors.

use core::fmt;

/// A configuration was rejected. Carries the offending field's path (`"vic.j_high_kg_m2"`) and
/// the reason. Raised only by `try_build` at configuration time, never by the periodic step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigError {
    /// The value lies outside its allowed range.
    OutOfRange {
        /// Dotted path of the field.
        field: &'static str,
        /// Why the value was rejected (the allowed range).
        reason: &'static str,
    },
    /// Two fields contradict each other (for example a threshold pair without hysteresis).
    Inconsistent {
        /// Dotted path of the field that was checked last.
        field: &'static str,
        /// The relation that failed.
        reason: &'static str,
    },
    /// A derived fixed-point coefficient does not fit its Q format.
    CoefficientRange {
        /// Which coefficient.
        field: &'static str,
    },
}

impl ConfigError {
    /// The dotted path of the offending field.
    pub const fn field(&self) -> &'static str {
        match self {
            Self::OutOfRange { field, .. }
            | Self::Inconsistent { field, .. }
            | Self::CoefficientRange { field } => field,
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::OutOfRange { field, reason } => {
                write!(f, "config field `{field}` out of range: {reason}")
            }
            Self::Inconsistent { field, reason } => {
                write!(f, "config field `{field}` inconsistent: {reason}")
            }
            Self::CoefficientRange { field } => {
                write!(
                    f,
                    "config field `{field}`: derived fixed-point coefficient does not fit its Q format"
                )
            }
        }
    }
}

impl core::error::Error for ConfigError {}

/// [`ConfigError::OutOfRange`] of `field` (for `try_build`s).
pub(crate) const fn range(field: &'static str, reason: &'static str) -> ConfigError {
    ConfigError::OutOfRange { field, reason }
}

/// [`ConfigError::Inconsistent`] of `field` (for `try_build`s).
pub(crate) const fn inconsistent(field: &'static str, reason: &'static str) -> ConfigError {
    ConfigError::Inconsistent { field, reason }
}
