//! A number with its provenance: the value, where it comes from ([`Source`]) and a note that
//! says how (the scheme of [`crate::params`]).

use serde::{Deserialize, Serialize};

/// Where a number comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// Taken from a publication (the paper or public GRC documents).
    Published,
    /// Computed from published numbers (the note says how).
    Derived,
    /// An engineering assumption (the note gives the reasoning).
    Assumed,
    /// Tuned so that the model meets a published target (the note names the target).
    Calibrated,
}

/// A number with its provenance tag.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Quantity {
    /// The value, in the unit named by the field.
    pub value: f64,
    /// Where the value comes from.
    pub source: Source,
    /// Reasoning, reference or derivation (must not be empty).
    pub note: String,
}

impl Quantity {
    /// A quantity with the given value, tag and note.
    pub fn new(value: f64, source: Source, note: &str) -> Self {
        Self {
            value,
            source,
            note: note.to_owned(),
        }
    }

    /// The value if it is finite and > 0 and has a provenance note; else why not, as
    /// `section.field`.
    pub fn positive_in(
        &self,
        section: &'static str,
        field: &'static str,
    ) -> Result<f64, InvalidParam> {
        let reason = if !(self.value.is_finite() && self.value > 0.0) {
            "must be finite and > 0"
        } else if self.note.trim().is_empty() {
            "has an empty provenance note"
        } else {
            return Ok(self.value);
        };
        Err(InvalidParam {
            section,
            field,
            reason,
            value: self.value,
        })
    }
}

/// A parameter outside its valid range, named by its section of the parameter file
/// (`aero`, `generator.dfig`, `generator.torque_lag`) and its field: the error of every
/// model block's `try_build`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{section}.{field} {reason}, got {value}")]
pub struct InvalidParam {
    /// The section (a dotted path).
    pub section: &'static str,
    /// The field name inside the section.
    pub field: &'static str,
    /// Why the value is rejected.
    pub reason: &'static str,
    /// The rejected value.
    pub value: f64,
}
