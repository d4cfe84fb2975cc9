//! Load and power metrics of a run: statistics, rainflow damage-equivalent loads, spectra.
//!
//! - [`stats`]: mean, standard deviation, peak-to-peak.
//! - [`rainflow`]: ASTM E1049-85 rainflow counting and damage-equivalent loads.
//! - [`spectrum`]: Hann-windowed amplitude spectra and the band around the drivetrain mode.
//! - [`detrend`]: the record minus its centred 2 s mean, for the detrended DEL.
//! - [`band`]: the record's part around the mode; energy above a frequency.
//!
//! [`SignalMetrics`] bundles them for one window of one signal; [`Window`] describes a window
//! (for the sweep: each 40 s frequency step, with its steady part — the last 30 s — and the
//! whole window, so switch-on transients count).

pub mod band;
pub mod counting;
pub mod detrend;
pub mod rainflow;
pub mod spectrum;
pub mod stats;

use serde::Serialize;
pub use spectrum::{BandPeak, Spectrum};
pub use stats::Stats;

/// Wöhler exponents reported: 4 (steel shafts), 8 and 10 (gears, composite blades), as
/// NREL's pCrunch reports them.
pub const WOEHLER_EXPONENTS: [f64; 3] = [4.0, 8.0, 10.0];

/// Half-width of the band around the drivetrain mode searched for the spectral peak, Hz.
pub const MODE_BAND_HALF_WIDTH_HZ: f64 = 0.3;

/// Damage-equivalent loads at a 1 Hz equivalent frequency over the window
/// (`N_eq` = window length in seconds), in the signal's unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Del {
    /// Wöhler slope m = 4.
    pub m4: f64,
    /// Wöhler slope m = 8.
    pub m8: f64,
    /// Wöhler slope m = 10.
    pub m10: f64,
}

impl Del {
    /// DELs of the samples `x` over a window of `duration_s` seconds.
    pub fn of(x: &[f64], duration_s: f64) -> Self {
        let cycles = rainflow::count(x);
        let d = |m| rainflow::damage_equivalent_load(&cycles, m, duration_s);
        Self {
            m4: d(WOEHLER_EXPONENTS[0]),
            m8: d(WOEHLER_EXPONENTS[1]),
            m10: d(WOEHLER_EXPONENTS[2]),
        }
    }
}

/// The metrics of one window of one signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SignalMetrics {
    /// Mean, standard deviation, peak-to-peak.
    pub stats: Stats,
    /// Damage-equivalent loads (1 Hz equivalent over the window).
    pub del: Del,
    /// Largest spectral bin within ±[`MODE_BAND_HALF_WIDTH_HZ`] of the drivetrain mode
    /// (`None` when the window is too short to resolve the band).
    pub mode_peak: Option<BandPeak>,
}

impl SignalMetrics {
    /// Metrics of `x` sampled every `dt_s` seconds; `mode_hz` is the drivetrain's first
    /// eigenfrequency.
    pub fn of(x: &[f64], dt_s: f64, mode_hz: f64) -> Self {
        let duration_s = x.len() as f64 * dt_s;
        Self {
            stats: Stats::of(x),
            del: Del::of(x, duration_s),
            mode_peak: Spectrum::band_peak_of(
                x,
                dt_s,
                mode_hz - MODE_BAND_HALF_WIDTH_HZ,
                mode_hz + MODE_BAND_HALF_WIDTH_HZ,
            ),
        }
    }
}

/// A time window of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Window {
    /// Human-readable name, e.g. `"2.2 Hz"` or `"constant"`.
    pub label: String,
    /// Excitation frequency of the window, Hz (0 for constant wind).
    pub excitation_hz: f64,
    /// Window start, s.
    pub start_s: f64,
    /// Start of the steady part, s (`start_s <= steady_start_s <= end_s`).
    pub steady_start_s: f64,
    /// Window end, s.
    pub end_s: f64,
}

/// Metrics of one window: the whole window and its steady part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowMetrics {
    /// The window.
    pub window: Window,
    /// Metrics over the whole window (switch-on transients included).
    pub whole: SignalMetrics,
    /// Metrics over the steady part.
    pub steady: SignalMetrics,
}

/// The sweep's windows: the constant-wind lead-in, then one window per frequency step, each
/// with its last `steady_s` seconds as the steady part.
pub fn sweep_windows(
    constant_s: f64,
    start_hz: f64,
    end_hz: f64,
    step_hz: f64,
    step_s: f64,
    steady_s: f64,
) -> Vec<Window> {
    let mut out = Vec::new();
    if constant_s > 0.0 {
        out.push(Window {
            label: "constant".to_string(),
            excitation_hz: 0.0,
            start_s: 0.0,
            steady_start_s: (constant_s - steady_s).max(0.0),
            end_s: constant_s,
        });
    }
    if !(step_hz > 0.0 && step_s > 0.0) {
        return out;
    }
    let steps = ((end_hz - start_hz) / step_hz + 1e-9).floor() as usize + 1;
    for i in 0..steps {
        let f = start_hz + i as f64 * step_hz;
        let start_s = constant_s + i as f64 * step_s;
        let end_s = start_s + step_s;
        out.push(Window {
            label: format!("{f:.1} Hz"),
            excitation_hz: f,
            start_s,
            steady_start_s: (end_s - steady_s).max(start_s),
            end_s,
        });
    }
    out
}

/// Metrics of `x` (sampled every `dt_s` from `t0_s`) in each of `windows`. Windows are
/// clipped to the samples available.
pub fn window_metrics(
    x: &[f64],
    t0_s: f64,
    dt_s: f64,
    windows: &[Window],
    mode_hz: f64,
) -> Vec<WindowMetrics> {
    let index = |t: f64| (((t - t0_s) / dt_s).round().max(0.0) as usize).min(x.len());
    windows
        .iter()
        .map(|w| {
            let a = index(w.start_s);
            let s = index(w.steady_start_s).max(a);
            let b = index(w.end_s).max(s);
            let whole = SignalMetrics::of(&x[a..b], dt_s, mode_hz);
            // A window without a lead-in (steady part = whole window) is computed once.
            let steady = if s == a {
                whole
            } else {
                SignalMetrics::of(&x[s..b], dt_s, mode_hz)
            };
            WindowMetrics {
                window: w.clone(),
                whole,
                steady,
            }
        })
        .collect()
}
