//! One-sided amplitude spectra with a Hann window (rustfft), and the band around the
//! drivetrain mode.
//!
//! The mean is removed, the window applied, and bins scaled by `2 / Σw` so a sinusoid of
//! amplitude `A` that falls on a bin reads `A` (the Hann window's coherent gain, 0.5, is
//! divided out). Frequency resolution is `1 / T` for a window of `T` seconds; between bins the
//! Hann scalloping loss is at most 1.42 dB (-15 %), which [`Spectrum::band_peak`] accepts.

use rustfft::{Fft, FftPlanner, num_complex::Complex};
use serde::Serialize;
use std::{cell::RefCell, collections::HashMap, rc::Rc, sync::Arc};

/// A one-sided amplitude spectrum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// Bin frequencies, Hz, from 0 to the Nyquist frequency.
    pub freq_hz: Vec<f64>,
    /// Amplitude of each bin, in the signal's unit (peak, not RMS).
    pub amplitude: Vec<f64>,
}

/// The largest bin in a frequency band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BandPeak {
    /// Frequency of the largest bin, Hz.
    pub freq_hz: f64,
    /// Its amplitude, in the signal's unit.
    pub amplitude: f64,
}

impl Spectrum {
    /// Spectrum of `x` sampled every `dt_s` seconds. Empty for fewer than two samples or a
    /// non-positive `dt_s`.
    pub fn of(x: &[f64], dt_s: f64) -> Self {
        let n = x.len();
        if n < 2 || dt_s.is_nan() || dt_s <= 0.0 {
            return Self {
                freq_hz: Vec::new(),
                amplitude: Vec::new(),
            };
        }
        let mean = x.iter().sum::<f64>() / n as f64;
        let (fft, w, wsum) = plan(n);
        let mut buf: Vec<Complex<f64>> = x
            .iter()
            .zip(w.iter())
            .map(|(v, wi)| Complex::new((v - mean) * wi, 0.0))
            .collect();
        fft.process(&mut buf);
        let bins = n / 2 + 1;
        let df = 1.0 / (n as f64 * dt_s);
        let freq_hz = (0..bins).map(|k| k as f64 * df).collect();
        let amplitude = buf[..bins]
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let scale = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                    1.0
                } else {
                    2.0
                };
                scale * c.norm() / wsum
            })
            .collect();
        Self { freq_hz, amplitude }
    }

    /// Largest bin with `lo_hz <= f <= hi_hz`; `None` when the band holds no bin.
    pub fn band_peak(&self, lo_hz: f64, hi_hz: f64) -> Option<BandPeak> {
        self.freq_hz
            .iter()
            .zip(&self.amplitude)
            .filter(|(f, _)| **f >= lo_hz && **f <= hi_hz)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(f, a)| BandPeak {
                freq_hz: *f,
                amplitude: *a,
            })
    }
}

/// Plans kept per thread (a sweep run meets about 40 window lengths).
const MAX_PLANS: usize = 64;

/// An FFT plan of length `n` and its Hann window `sin²(π i / (n − 1))` with the window's sum.
type Plan = (Arc<dyn Fft<f64>>, Rc<[f64]>, f64);

/// The plan and window of length `n`, made once per thread and length: a run computes the
/// spectra of several signals over the same windows, and planning (and the window's `n` sines)
/// cost more than the transform. The values are those a fresh planner and window give.
fn plan(n: usize) -> Plan {
    thread_local! {
        static PLANNER: RefCell<(FftPlanner<f64>, HashMap<usize, Plan>)> =
            RefCell::new((FftPlanner::new(), HashMap::new()));
    }
    PLANNER.with_borrow_mut(|(planner, plans)| {
        // Bounded: a thread that meets many lengths starts over rather than growing.
        if plans.len() >= MAX_PLANS && !plans.contains_key(&n) {
            plans.clear();
            *planner = FftPlanner::new();
        }
        plans
            .entry(n)
            .or_insert_with(|| {
                let w: Rc<[f64]> = (0..n)
                    .map(|i| {
                        let s = (core::f64::consts::PI * i as f64 / (n - 1) as f64).sin();
                        s * s
                    })
                    .collect();
                let wsum: f64 = w.iter().sum();
                (planner.plan_fft_forward(n), w, wsum)
            })
            .clone()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spectrum as computed before plans were kept: a fresh planner and window per call.
    fn fresh(x: &[f64]) -> Vec<f64> {
        let n = x.len();
        let mean = x.iter().sum::<f64>() / n as f64;
        let w: Vec<f64> = (0..n)
            .map(|i| {
                let s = (core::f64::consts::PI * i as f64 / (n - 1) as f64).sin();
                s * s
            })
            .collect();
        let wsum: f64 = w.iter().sum();
        let mut buf: Vec<Complex<f64>> = x
            .iter()
            .zip(&w)
            .map(|(v, wi)| Complex::new((v - mean) * wi, 0.0))
            .collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        (0..=n / 2)
            .map(|k| {
                let scale = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                    1.0
                } else {
                    2.0
                };
                scale * buf[k].norm() / wsum
            })
            .collect()
    }

    #[test]
    fn kept_plans_give_the_bits_of_fresh_ones_also_after_the_cache_starts_over() {
        let signal = |n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| (0.37 * i as f64).sin() + 0.01 * (i % 7) as f64)
                .collect()
        };
        // More lengths than the cache keeps, twice: the second round meets evicted lengths.
        for round in 0..2 {
            for n in (100..100 + MAX_PLANS + 6).chain([1000, 4096]) {
                let x = signal(n);
                let got = Spectrum::of(&x, 1e-3).amplitude;
                let want = fresh(&x);
                assert_eq!(got.len(), want.len(), "n = {n}");
                for (k, (a, b)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(a.to_bits(), b.to_bits(), "round {round}, n = {n}, bin {k}");
                }
            }
        }
    }
}
