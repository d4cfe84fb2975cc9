//! Reading the JSON files the HIL processes write (statistics, metrics), with errors that name
//! the file and the missing field.

use std::path::Path;

use serde_json::Value;

use crate::HilError;

/// Reads and parses the JSON file at `path`.
///
/// # Errors
/// [`HilError::Json`] when it cannot be read or is not JSON.
pub fn read(path: &Path) -> Result<Value, HilError> {
    let error = |reason: String| HilError::Json {
        path: path.display().to_string(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| error(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| error(format!("{e} in {text:?}")))
}

/// The value at the JSON `pointer` (such as `/rejected/bad_crc`) of `value` as `read` gives
/// it, read from the file `path` (for the message); `what` names the expected kind.
///
/// # Errors
/// [`HilError::Json`] naming the pointer when it is absent or not of that kind.
pub fn at<'a, T>(
    value: &'a Value,
    pointer: &str,
    path: &Path,
    what: &str,
    read: impl FnOnce(&'a Value) -> Option<T>,
) -> Result<T, HilError> {
    value
        .pointer(pointer)
        .and_then(read)
        .ok_or_else(|| HilError::Json {
            path: path.display().to_string(),
            reason: format!("no {what} at `{pointer}` in {value}"),
        })
}

/// The unsigned integer at the JSON `pointer` of `value` ([`at`]).
///
/// # Errors
/// [`HilError::Json`] naming the pointer when it is absent or not an unsigned integer.
pub fn u64_at(value: &Value, pointer: &str, path: &Path) -> Result<u64, HilError> {
    at(value, pointer, path, "unsigned integer", Value::as_u64)
}

/// The number at the JSON `pointer` of `value` as `f64` ([`at`]).
///
/// # Errors
/// [`HilError::Json`] naming the pointer when it is absent or not a number.
pub fn f64_at(value: &Value, pointer: &str, path: &Path) -> Result<f64, HilError> {
    at(value, pointer, path, "number", Value::as_f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_found_by_pointer_and_missing_ones_are_named() {
        let v: Value = serde_json::json!({"rejected": {"bad_crc": 2}, "x": 1.5});
        let p = Path::new("stats.json");
        assert_eq!(u64_at(&v, "/rejected/bad_crc", p).ok(), Some(2));
        assert_eq!(f64_at(&v, "/x", p).ok(), Some(1.5));
        let err = u64_at(&v, "/rejected/wrong_length", p).err();
        assert!(
            err.as_ref()
                .is_some_and(|e| e.to_string().contains("/rejected/wrong_length")),
            "{err:?}"
        );
        assert!(matches!(
            read(Path::new("/nonexistent/s.json")),
            Err(HilError::Json { .. })
        ));
    }
}
