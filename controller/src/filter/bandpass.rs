//! Design of the band-pass filter (5) of the paper by the bilinear transform with prewarping.
//!
//! `H(s) = G · 2ζω₀s / (s² + 2ζω₀s + ω₀²)`. With `K = ω₀ / tan(ω₀T/2)` (prewarping, so the
//! digital centre frequency is exactly ω₀) and `D = K² + 2ζω₀K + ω₀²`:
//! `b0 = G·2ζω₀K/D, b1 = 0, b2 = −b0, a1 = 2(ω₀² − K²)/D, a2 = (K² − 2ζω₀K + ω₀²)/D`.
//! Here the gain is always 1 (unity at ω₀); gains are applied after the filter.

use super::Biquad;

/// `f64` coefficients `[b0, b1, b2, a1, a2]` of the unity-gain band-pass (configuration time).
/// `None` unless `0 < f0 < fs/2` and `zeta > 0`.
pub fn bandpass_f64(center_hz: f64, zeta: f64, sample_rate_hz: f64) -> Option<[f64; 5]> {
    if !(center_hz > 0.0 && center_hz < 0.5 * sample_rate_hz && zeta > 0.0 && zeta.is_finite()) {
        return None;
    }
    let w0 = 2.0 * core::f64::consts::PI * center_hz;
    let t = 1.0 / sample_rate_hz;
    let k = w0 / libm::tan(0.5 * w0 * t);
    let d = k * k + 2.0 * zeta * w0 * k + w0 * w0;
    let b0 = 2.0 * zeta * w0 * k / d;
    Some([
        b0,
        0.0,
        -b0,
        2.0 * (w0 * w0 - k * k) / d,
        (k * k - 2.0 * zeta * w0 * k + w0 * w0) / d,
    ])
}

/// Quantised unity-gain band-pass (5) (configuration time).
pub fn bandpass(center_hz: f64, zeta: f64, sample_rate_hz: f64) -> Option<Biquad> {
    Biquad::from_f64(bandpass_f64(center_hz, zeta, sample_rate_hz)?)
}
