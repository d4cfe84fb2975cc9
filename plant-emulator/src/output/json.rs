//! The metrics JSON (serde_json, pretty-printed), written atomically.

use super::{OutputError, write_atomic};
use serde::Serialize;
use std::path::Path;

/// Serialize `value` as pretty JSON into `path`.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), OutputError> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

/// The metrics document of a run: `{"scenario": .., "runs": [..]}`, plus `"bus"` (the
/// [`crate::hil::BusReport`]) for a run over a CAN bus.
pub fn metrics_document(
    scenario: &crate::scenario::Scenario,
    runs: &[&crate::closed_loop::RunMetrics],
    bus: Option<&crate::hil::BusReport>,
) -> serde_json::Value {
    let mut doc = serde_json::json!({ "scenario": scenario, "runs": runs });
    if let (Some(bus), Some(map)) = (bus, doc.as_object_mut()) {
        map.insert(
            "bus".to_string(),
            serde_json::to_value(bus).unwrap_or(serde_json::Value::Null),
        );
    }
    doc
}
