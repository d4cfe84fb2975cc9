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
        transform(x, dt_s, |bins| Self {
            freq_hz: (0..bins.len()).map(|k| bins.freq_hz(k)).collect(),
            amplitude: (0..bins.len()).map(|k| bins.amplitude(k)).collect(),
        })
        .unwrap_or(Self {
            freq_hz: Vec::new(),
            amplitude: Vec::new(),
        })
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

    /// `Spectrum::of(x, dt_s).band_peak(lo_hz, hi_hz)` (the same bits) without building the
    /// spectrum: only the bins in the band are evaluated, and the transform runs in buffers
    /// kept per thread.
    pub fn band_peak_of(x: &[f64], dt_s: f64, lo_hz: f64, hi_hz: f64) -> Option<BandPeak> {
        transform(x, dt_s, |bins| {
            (0..bins.len())
                .map(|k| (k, bins.freq_hz(k)))
                .filter(|(_, f)| *f >= lo_hz && *f <= hi_hz)
                .map(|(k, f)| (f, bins.amplitude(k)))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(freq_hz, amplitude)| BandPeak { freq_hz, amplitude })
        })
        .flatten()
    }
}

/// The transformed, windowed record: bin `k`'s frequency and amplitude.
struct Bins<'a> {
    buf: &'a [Complex<f64>],
    n: usize,
    df_hz: f64,
    wsum: f64,
}

impl Bins<'_> {
    /// Number of one-sided bins, `n / 2 + 1`.
    fn len(&self) -> usize {
        self.n / 2 + 1
    }

    fn freq_hz(&self, k: usize) -> f64 {
        k as f64 * self.df_hz
    }

    /// Amplitude of bin `k` (DC and, for even `n`, Nyquist once; the others twice).
    fn amplitude(&self, k: usize) -> f64 {
        let scale = if k == 0 || (self.n.is_multiple_of(2) && k == self.n / 2) {
            1.0
        } else {
            2.0
        };
        scale * self.buf[k].norm() / self.wsum
    }
}

/// Remove the mean of `x`, apply the Hann window, transform, and hand the bins to `f`.
/// `None` for fewer than two samples or a non-positive `dt_s`. The buffers are kept per
/// thread (a run takes several spectra of the same lengths; fresh buffers of a long record
/// would each be new memory the kernel has to map).
fn transform<R>(x: &[f64], dt_s: f64, f: impl FnOnce(&Bins<'_>) -> R) -> Option<R> {
    let n = x.len();
    if n < 2 || dt_s.is_nan() || dt_s <= 0.0 {
        return None;
    }
    /// The transform's buffer and its scratch.
    type Buffers = (Vec<Complex<f64>>, Vec<Complex<f64>>);
    thread_local! {
        static BUFFERS: RefCell<Buffers> = const { RefCell::new((Vec::new(), Vec::new())) };
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let (fft, w, wsum) = plan(n);
    BUFFERS.with_borrow_mut(|(buf, scratch)| {
        buf.clear();
        buf.extend(
            x.iter()
                .zip(w.iter())
                .map(|(v, wi)| Complex::new((v - mean) * wi, 0.0)),
        );
        scratch.resize(fft.get_inplace_scratch_len(), Complex::new(0.0, 0.0));
        fft.process_with_scratch(buf, scratch);
        Some(f(&Bins {
            buf,
            n,
            df_hz: 1.0 / (n as f64 * dt_s),
            wsum,
        }))
    })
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
    fn the_band_peak_without_the_spectrum_has_the_bits_of_the_spectrums() {
        let dt = 1e-3;
        for n in [2_usize, 3, 999, 1000, 4096, 20_001] {
            let x: Vec<f64> = (0..n)
                .map(|i| {
                    (2.3 * i as f64 * dt * core::f64::consts::TAU).sin() + 0.01 * (i % 5) as f64
                })
                .collect();
            let s = Spectrum::of(&x, dt);
            for (lo, hi) in [
                (1.9, 2.5),
                (0.0, 500.0),
                (2.0, 2.0),
                (600.0, 700.0),
                (-1.0, 0.0),
            ] {
                let want = s.band_peak(lo, hi);
                let got = Spectrum::band_peak_of(&x, dt, lo, hi);
                assert_eq!(
                    got.map(|p| (p.freq_hz.to_bits(), p.amplitude.to_bits())),
                    want.map(|p| (p.freq_hz.to_bits(), p.amplitude.to_bits())),
                    "n = {n}, band [{lo}, {hi}]"
                );
            }
        }
        // A flat record: every in-band bin ties at 0, and both pick the same (the last) one.
        let flat = vec![1.0; 1000];
        assert_eq!(
            Spectrum::band_peak_of(&flat, dt, 1.0, 5.0),
            Spectrum::of(&flat, dt).band_peak(1.0, 5.0)
        );
        assert_eq!(Spectrum::band_peak_of(&[1.0], dt, 0.0, 1.0), None);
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
