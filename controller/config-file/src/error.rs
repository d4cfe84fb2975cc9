//! Errors of the configuration file.

use controller::ConfigError;
use std::path::PathBuf;

/// A configuration file was rejected. Every variant names what was wrong: the path, the TOML
/// key (with line and column), or the dotted config field and the reason.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigFileError {
    /// The file could not be read.
    #[error("cannot read config file {}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error (in the message, not repeated as a source).
        error: std::io::Error,
    },
    /// Not valid TOML, an unknown or missing key, or a value of the wrong type. The message
    /// is `toml`'s: it names the key, line and column.
    #[error("config file: {0}")]
    Syntax(String),
    /// A number that does not fit the field's fixed-point type.
    #[error("config field `{field}`: {reason}")]
    Value {
        /// Dotted path of the field (`vic.center_hz`).
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// The values parse but the controller rejects them ([`controller::Config::try_build`]).
    #[error(transparent)]
    Invalid(#[from] ConfigError),
}

impl ConfigFileError {
    /// The dotted config field at fault, when the error is about one field.
    #[must_use]
    pub fn field(&self) -> Option<&'static str> {
        match self {
            Self::Value { field, .. } => Some(field),
            Self::Invalid(e) => Some(e.field()),
            Self::Io { .. } | Self::Syntax(_) => None,
        }
    }
}
