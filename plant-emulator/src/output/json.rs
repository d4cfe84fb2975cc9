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
