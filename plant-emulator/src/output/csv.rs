//! CSV time series with units in the header, decimated to the scenario's output rate.
//!
//! One header line, comma separated, every column `name [unit]` from the trace's column
//! table ([`crate::trace::COLUMNS`]), numbers in Rust's shortest round-trip form:
//! `pandas.read_csv` and pyDatView read it as is (pyDatView takes the unit from the brackets).

use super::{OutputError, write_atomic};
use crate::trace::{COLUMNS, Trace};
use std::path::Path;

/// The header cells of `columns` ([`COLUMNS`] indices).
pub fn header(columns: &[usize]) -> Vec<String> {
    columns.iter().map(|&c| COLUMNS[c].header()).collect()
}

/// Write every `every`-th sample (at least 1) of the `columns` of `trace` to `path`,
/// atomically.
pub fn write_trace(
    path: &Path,
    trace: &Trace,
    every: usize,
    columns: &[usize],
) -> Result<(), OutputError> {
    write_atomic(path, |w| {
        writeln!(w, "{}", header(columns).join(","))?;
        trace.write_rows(w, every, columns, b',')
    })
}
