//! First-order low-pass `y[n] = y[n-1] + k·(x[n] − y[n-1])` with error feedback.

use crate::q::{COEFF_FRAC_BITS, f64_to_q, sat_i32};

/// Coefficient of a first-order low-pass: `k = 1 − exp(−2π·fc/fs)` in Q2.30.
/// This is the exact discretisation (impulse invariance) of `ωc/(s + ωc)` for a step input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lowpass {
    k: i32,
}

/// State of a [`Lowpass`]: output (Q16.16) and error-feedback residual.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LowpassState {
    y: i32,
    e: i64,
}

impl LowpassState {
    /// A state at rest at output `y0` (Q16.16).
    pub const fn at_rest(y0: i32) -> Self {
        Self { y: y0, e: 0 }
    }

    /// The last output (Q16.16).
    pub const fn output(&self) -> i32 {
        self.y
    }
}

impl Lowpass {
    /// Designs the filter (configuration time). `None` unless `0 < corner_hz < sample_rate_hz/2`
    /// and the coefficient is at least one LSB.
    pub fn new(corner_hz: f64, sample_rate_hz: f64) -> Option<Self> {
        if !(corner_hz > 0.0 && corner_hz < 0.5 * sample_rate_hz) {
            return None;
        }
        let k = 1.0 - libm::exp(-2.0 * core::f64::consts::PI * corner_hz / sample_rate_hz);
        let k = f64_to_q(k, COEFF_FRAC_BITS)?;
        (k > 0).then_some(Self { k })
    }

    /// The quantised coefficient as `f64`.
    pub fn k_f64(&self) -> f64 {
        f64::from(self.k) / f64::from(1u32 << COEFF_FRAC_BITS)
    }

    /// Filters one sample (Q16.16 in and out). Panic-free for any input.
    #[inline]
    pub fn step(&self, s: &mut LowpassState, x: i32) -> i32 {
        let acc = (i64::from(s.y) << COEFF_FRAC_BITS)
            .wrapping_add(s.e)
            .wrapping_add(i64::from(self.k) * (i64::from(x) - i64::from(s.y)));
        let y_wide = acc >> COEFF_FRAC_BITS;
        let y = sat_i32(y_wide);
        s.e = if i64::from(y) == y_wide {
            acc - (y_wide << COEFF_FRAC_BITS)
        } else {
            0
        };
        s.y = y;
        y
    }
}
