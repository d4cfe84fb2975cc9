//! The end-of-run summary table (comfy-table), one row per window, one column group per
//! controller; runs over a CAN bus add the bus and timing figures ([`bus`]).

use crate::closed_loop::RunResult;
use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};

/// Picks one number out of a window report.
type Metric = fn(&crate::closed_loop::WindowReport) -> f64;

/// Percentage change of `v` against the reference `r` (`+12 %`).
fn pct(v: f64, r: f64) -> String {
    if r.abs() < 1e-12 {
        return String::new();
    }
    format!("{:+.0} %", 100.0 * (v - r) / r)
}

/// A table of the LSS-torque metrics per window: peak-to-peak (steady part and whole window),
/// standard deviation, DEL m = 4 (raw and detrended, [`crate::metrics::detrend`]), mean power
/// and power standard deviation; the change against the first run (normally "none") in
/// parentheses. The last rows give each run's VIC engaged fraction and first engagement time.
pub fn table(results: &[RunResult]) -> Table {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    let mut head = vec!["window".to_string(), "metric".to_string()];
    head.extend(results.iter().map(|r| r.metrics.controller.clone()));
    t.set_header(head);
    let Some(first) = results.first() else {
        return t;
    };
    for (i, w) in first.metrics.windows.iter().enumerate() {
        let rows: [(&str, Metric); 7] = [
            ("LSS p2p steady [kN·m]", |w| {
                w.lss_torque_knm.steady.stats.peak_to_peak
            }),
            ("LSS p2p whole [kN·m]", |w| {
                w.lss_torque_knm.whole.stats.peak_to_peak
            }),
            ("LSS std whole [kN·m]", |w| {
                w.lss_torque_knm.whole.stats.std
            }),
            ("LSS DEL m=4 [kN·m]", |w| w.lss_torque_knm.whole.del.m4),
            ("LSS DEL m=4 detrended [kN·m]", |w| {
                w.lss_detrended_del_knm.m4
            }),
            ("mean power [kW]", |w| w.power_kw.mean),
            ("power std [kW]", |w| w.power_kw.std),
        ];
        let win = &w.lss_torque_knm.window;
        let is_sweep_step = win.excitation_hz > 0.0;
        let has_steady = win.steady_start_s > win.start_s;
        let mut first_row = true;
        for (j, (name, f)) in rows.iter().enumerate() {
            // Sweep steps: p2p and DEL only, to keep the table readable; windows without a
            // separate steady part: no steady row.
            if (is_sweep_step && !matches!(j, 0 | 1 | 3 | 4)) || (j == 0 && !has_steady) {
                continue;
            }
            let r0 = f(w);
            let mut row = vec![
                if first_row {
                    win.label.clone()
                } else {
                    String::new()
                },
                name.to_string(),
            ];
            first_row = false;
            for (k, r) in results.iter().enumerate() {
                let v = r.metrics.windows.get(i).map(f).unwrap_or(f64::NAN);
                row.push(if k == 0 {
                    format!("{v:.2}")
                } else {
                    format!("{v:.2} ({})", pct(v, r0))
                });
            }
            t.add_row(row);
        }
    }
    let mut engaged = vec![
        "whole run".to_string(),
        "VIC engaged [% of run]".to_string(),
    ];
    let mut first_on = vec![String::new(), "VIC first engaged [s]".to_string()];
    for r in results {
        engaged.push(format!("{:.1}", 100.0 * r.metrics.vic_engaged_fraction));
        first_on.push(
            r.metrics
                .vic_first_engaged_s
                .map_or_else(|| "never".to_string(), |t| format!("{t:.2}")),
        );
    }
    t.add_row(engaged);
    t.add_row(first_on);
    t
}

/// The bus and timing figures of a HIL run, as printed after the table.
pub fn bus(report: &crate::on_bus::BusReport) -> String {
    report.to_string()
}
