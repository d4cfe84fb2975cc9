//! Detrending for fatigue metrics: the signal minus its centred moving mean.
//!
//! A shaft-torque record of a turbine that accelerates through a resonance carries the torque
//! law's mean rise with speed (tens of kN·m over the run) under the resonant cycles. Rainflow
//! counting turns that rise into one large half cycle that no compensator can or should change,
//! so the resonant damage is judged on the detrended record. The centred mean over
//! [`DETREND_WINDOW_S`] = 2 s has a gain of `|sin(π f T)/(π f T)|` = 0.07 at the 2.24 Hz mode,
//! so the resonant cycles pass nearly unchanged (×0.93 … ×1.07), while everything slower than
//! about 0.3 Hz is removed.

/// Length of the centred moving mean, s.
pub const DETREND_WINDOW_S: f64 = 2.0;

/// `x` minus its centred moving mean over `2·half + 1` samples (`half = round(window_s /
/// (2·dt_s))`), the mean shortened at both ends to the samples available. O(n) by a running
/// prefix sum.
pub fn detrend(x: &[f64], dt_s: f64, window_s: f64) -> Vec<f64> {
    let half = if dt_s > 0.0 {
        (0.5 * window_s / dt_s).round() as usize
    } else {
        0
    };
    let mut prefix = Vec::with_capacity(x.len() + 1);
    prefix.push(0.0);
    let mut acc = 0.0;
    for v in x {
        acc += v;
        prefix.push(acc);
    }
    (0..x.len())
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(half), (i + half + 1).min(x.len()));
            x[i] - (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect()
}
