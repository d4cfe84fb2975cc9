//! First-order low-pass `y[n] = y[n-1] + k·(x[n] − y[n-1])` with exact error feedback.
//!
//! # Arithmetic
//! The state is the whole accumulator `acc = y·2³⁰ + r` (`i64`, Q16.46), where `y` is the
//! output (Q16.16) and `r ∈ [0, 2³⁰)` the residual that a plain Q16.16 state would discard.
//! One step is `acc += k·(x − ⌊acc/2³⁰⌋)`: one `SMLAL` on the M4. This is the first-order error
//! feedback of the biquads, bit-identical to storing `y` and `r` separately, without the
//! re-assembly. Bounds: `0 < k < 2³⁰` (k < 1), so `y_new = (1 − k)·y + k·x + r/2³⁰` lies between
//! `y` and `x` (floored): the output never leaves the range of the inputs seen and fits `i32`
//! for any input; the difference `x − y` saturates (only reachable for inputs 2¹⁵ rad/s
//! apart, where it slows the step down instead of wrapping); `|k·(x − y)| < 2⁶¹`.

use crate::q::{COEFF_FRAC_BITS, f64_to_q};

/// Coefficient of a first-order low-pass: `k = 1 − exp(−2π·fc/fs)` in Q2.30.
/// This is the exact discretisation (impulse invariance) of `ωc/(s + ωc)` for a step input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lowpass {
    k: i32,
}

/// State of a [`Lowpass`]: the accumulator `y·2³⁰ + residual` (Q16.46).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LowpassState {
    acc: i64,
}

impl LowpassState {
    /// A state at rest at output `y0` (Q16.16).
    pub const fn at_rest(y0: i32) -> Self {
        Self {
            acc: (y0 as i64) << COEFF_FRAC_BITS,
        }
    }

    /// The last output (Q16.16).
    #[inline]
    pub const fn output(&self) -> i32 {
        // Fits: the output stays inside the range of the inputs (module docs).
        #[allow(clippy::cast_possible_truncation)]
        let y = (self.acc >> COEFF_FRAC_BITS) as i32;
        y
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
        let d = x.saturating_sub(s.output());
        s.acc = s.acc.wrapping_add(i64::from(self.k) * i64::from(d));
        s.output()
    }
}
