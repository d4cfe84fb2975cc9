//! Direct-form-I biquad with a 64-bit accumulator and first-order error feedback.
//!
//! # Filter architecture
//! `y[n] = b0·x[n] + b1·x[n-1] + b2·x[n-2] − a1·y[n-1] − a2·y[n-2]`, coefficients Q2.30
//! ([`crate::q::COEFF_FRAC_BITS`]), signals Q16.16. The five products are widened to `i64` and
//! summed exactly; the sum is shifted back to Q16.16 by flooring, and the discarded low 30 bits
//! (the quantisation residual) are added to the next sample's accumulator. This first-order error
//! feedback puts a zero at DC into the round-off noise transfer, `(1 − z⁻¹)/A(z)` instead of
//! `1/A(z)`; for the 2.24 Hz / ζ = 0.25 band-pass at 1 kHz, whose poles sit at |z| = 0.9965, that
//! cuts the round-off noise gain from about 600 to about 8 (rms, see the crate README).
//! Only the state is mutated per sample, so coefficients can be swapped bumplessly.

use crate::q::{COEFF_FRAC_BITS, f64_to_q, sat_i32};

/// Mask of the residual bits of a Q16.46 accumulator.
const RESIDUAL_MASK: u32 = (1 << COEFF_FRAC_BITS) - 1;

/// Splits a Q16.46 accumulator into the Q16.16 output (floored) and the residual `[0, 2³⁰)`
/// fed back into the next sample; an output outside `i32` saturates and drops the residual.
#[inline(always)]
pub(crate) fn split_accumulator(acc: i64) -> (i32, u32) {
    let y_wide = acc >> COEFF_FRAC_BITS;
    #[allow(clippy::cast_possible_truncation)]
    let y = y_wide as i32;
    if i64::from(y) == y_wide {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let residual = acc as u32 & RESIDUAL_MASK;
        (y, residual)
    } else {
        (sat_i32(y_wide), 0)
    }
}

/// Biquad coefficients `[b0, b1, b2, a1, a2]` in Q2.30 (`a0 = 1`; the `a` terms are subtracted).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Biquad {
    ba: [i32; 5],
}

/// Per-sample state of a [`Biquad`]: the last two inputs and outputs (Q16.16) and the
/// error-feedback residual (Q16.46, in `[0, 2^30)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BiquadState {
    pub(super) x: [i32; 2],
    pub(super) y: [i32; 2],
    pub(super) e: u32,
}

impl BiquadState {
    /// A state that is at rest for a constant input `x0` with constant output `y0`
    /// (used to prime a filter on the first sample, so that start-up is bumpless).
    pub const fn at_rest(x0: i32, y0: i32) -> Self {
        Self {
            x: [x0, x0],
            y: [y0, y0],
            e: 0,
        }
    }

    /// The last two outputs `[y(n), y(n−1)]`, Q16.16.
    #[inline(always)]
    pub const fn outputs(&self) -> [i32; 2] {
        self.y
    }

    /// The last output (Q16.16).
    pub const fn output(&self) -> i32 {
        self.y[0]
    }
}

impl Biquad {
    /// A filter that outputs zero.
    pub const ZERO: Self = Self { ba: [0; 5] };

    /// Quantises `[b0, b1, b2, a1, a2]` (with `a0 = 1`) to Q2.30 (configuration time only).
    /// Returns `None` when a coefficient lies outside [-2, 2).
    pub fn from_f64(ba: [f64; 5]) -> Option<Self> {
        let mut q = [0i32; 5];
        for (dst, &src) in q.iter_mut().zip(ba.iter()) {
            *dst = f64_to_q(src, COEFF_FRAC_BITS)?;
        }
        Some(Self { ba: q })
    }

    /// The quantised coefficients `[b0, b1, b2, a1, a2]` as `f64` (for analysis and tests).
    pub fn to_f64(&self) -> [f64; 5] {
        let s = f64::from(1u32 << COEFF_FRAC_BITS);
        self.ba.map(|c| f64::from(c) / s)
    }

    /// The raw Q2.30 coefficients `[b0, b1, b2, a1, a2]`.
    pub const fn raw(&self) -> [i32; 5] {
        self.ba
    }

    /// Filters one sample `x` (Q16.16) and returns the output (Q16.16).
    ///
    /// Headroom: the accumulator holds ≤ 5 · 2³¹ · |x|max; for inputs and outputs below 2²⁵
    /// (512 rad/s in Q16.16) it stays below 2⁵⁹. Wrapping arithmetic keeps the step
    /// panic-free for any input; the output saturates to `i32`.
    #[inline]
    pub fn step(&self, s: &mut BiquadState, x: i32) -> i32 {
        let [b0, b1, b2, a1, a2] = self.ba;
        let acc = i64::from(s.e)
            .wrapping_add(i64::from(b0) * i64::from(x))
            .wrapping_add(i64::from(b1) * i64::from(s.x[0]))
            .wrapping_add(i64::from(b2) * i64::from(s.x[1]))
            .wrapping_sub(i64::from(a1) * i64::from(s.y[0]))
            .wrapping_sub(i64::from(a2) * i64::from(s.y[1]));
        let (y, e) = split_accumulator(acc);
        s.e = e;
        s.x = [x, s.x[0]];
        s.y = [y, s.y[0]];
        y
    }
}
