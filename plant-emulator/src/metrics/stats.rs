//! Basic statistics of a sampled signal: mean, standard deviation, extremes, peak-to-peak.

use serde::Serialize;

/// Summary statistics of a window of samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Number of samples.
    pub n: usize,
    /// Arithmetic mean, in the signal's unit.
    pub mean: f64,
    /// Population standard deviation (divides by `n`), in the signal's unit.
    pub std: f64,
    /// Smallest sample.
    pub min: f64,
    /// Largest sample.
    pub max: f64,
    /// `max - min`.
    pub peak_to_peak: f64,
}

impl Stats {
    /// Statistics of `x`; all zero for an empty slice. Two-pass (mean first) for accuracy.
    pub fn of(x: &[f64]) -> Self {
        if x.is_empty() {
            return Self {
                n: 0,
                mean: 0.0,
                std: 0.0,
                min: 0.0,
                max: 0.0,
                peak_to_peak: 0.0,
            };
        }
        let n = x.len();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
        let min = x.iter().copied().fold(f64::INFINITY, f64::min);
        let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self {
            n,
            mean,
            std: var.sqrt(),
            min,
            max,
            peak_to_peak: max - min,
        }
    }
}
