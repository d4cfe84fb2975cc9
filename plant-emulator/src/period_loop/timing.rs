//! Timing statistics of a run: durations recorded into an HDR histogram (the
//! `hdrhistogram` crate, 3 significant digits, 1 ns to 60 s), reported as p50 / p99 / max in
//! microseconds.
//!
//! ```
//! use plant_emulator::period_loop::timing::DurationStats;
//! use std::time::Duration;
//! let mut s = DurationStats::new();
//! for us in 1..=1000 {
//!     s.record(Duration::from_micros(us));
//! }
//! let p = s.percentiles().unwrap();
//! assert!((p.p50 - 500.0).abs() <= 0.5, "{p:?}");
//! assert!((p.p99 - 990.0).abs() <= 1.0, "{p:?}");
//! assert!((p.max - 1000.0).abs() <= 1.0, "{p:?}");
//! ```

use hdrhistogram::Histogram;
use serde::Serialize;
use std::time::Duration;

/// Largest duration the histogram resolves; longer ones are recorded as this, ns.
pub const MAX_RECORDED_NS: u64 = 60_000_000_000;

/// p50 / p99 / max of a set of durations, µs. Quantiles are the histogram's: within 0.1 %
/// (3 significant digits) of the exact order statistic, rounded up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Percentiles {
    /// Median, µs.
    pub p50: f64,
    /// 99th percentile, µs.
    pub p99: f64,
    /// Largest, µs.
    pub max: f64,
}

/// A histogram of durations.
#[derive(Debug, Clone)]
pub struct DurationStats {
    histogram: Histogram<u64>,
}

impl Default for DurationStats {
    fn default() -> Self {
        Self::new()
    }
}

impl DurationStats {
    /// An empty histogram (1 ns to [`MAX_RECORDED_NS`], 3 significant digits).
    pub fn new() -> Self {
        // Constant bounds that hdrhistogram accepts (low >= 1, high >= 2 low, sigfig <= 5);
        // the unit test `histogram_bounds_are_valid` builds it.
        let histogram = Histogram::new_with_bounds(1, MAX_RECORDED_NS, 3)
            .expect("constant histogram bounds are valid");
        Self { histogram }
    }

    /// Record one duration (clamped to 1 ns ..= [`MAX_RECORDED_NS`]).
    pub fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        self.histogram
            .saturating_record(ns.clamp(1, MAX_RECORDED_NS));
    }

    /// Durations recorded.
    pub fn count(&self) -> u64 {
        self.histogram.len()
    }

    /// p50 / p99 / max, µs; `None` when nothing was recorded.
    pub fn percentiles(&self) -> Option<Percentiles> {
        if self.histogram.is_empty() {
            return None;
        }
        let us = |ns: u64| ns as f64 / 1000.0;
        Some(Percentiles {
            p50: us(self.histogram.value_at_quantile(0.5)),
            p99: us(self.histogram.value_at_quantile(0.99)),
            max: us(self.histogram.max()),
        })
    }
}
