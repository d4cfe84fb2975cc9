//! CSV time series with units in the header, decimated to the scenario's output rate.
//!
//! One header line, comma separated, every column named `<quantity>_<unit>`, numbers in
//! Rust's shortest round-trip form: `pandas.read_csv` and pyDatView read it as is.

use super::{OutputError, write_atomic};
use crate::closed_loop::Trace;
use std::path::Path;

/// The header, in column order.
pub const HEADER: [&str; 11] = [
    "time_s",
    "wind_m_s",
    "rotor_speed_rpm",
    "gen_speed_rpm",
    "torque_lss_knm",
    "torque_aero_knm",
    "torque_em_nm",
    "torque_ref_nm",
    "torque_comp_nm",
    "power_kw",
    "vic_level",
];

/// Write every `every`-th sample of `trace` (at least 1) to `path`, atomically.
pub fn write_trace(path: &Path, trace: &Trace, every: usize) -> Result<(), OutputError> {
    let every = every.max(1);
    write_atomic(path, |w| {
        writeln!(w, "{}", HEADER.join(","))?;
        for i in (0..trace.time_s.len()).step_by(every) {
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{}",
                trace.time_s[i],
                trace.wind_m_s[i],
                trace.rotor_speed_rpm[i],
                trace.gen_speed_rpm[i],
                trace.torque_lss_knm[i],
                trace.torque_aero_knm[i],
                trace.torque_em_nm[i],
                trace.torque_ref_nm[i],
                trace.torque_comp_nm[i],
                trace.power_kw[i],
                trace.vic_level[i],
            )?;
        }
        Ok(())
    })
}
