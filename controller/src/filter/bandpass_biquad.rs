//! The band-pass (5) as a three-multiply biquad.
//!
//! A bilinear band-pass has `b1 = 0` and `b2 = −b0`, so
//! `y[n] = b0·(x[n] − x[n-2]) − a1·y[n-1] − a2·y[n-2]`: three `i32×i32→i64` MACs instead of
//! five, same Q formats, same first-order error feedback as [`super::Biquad`] (bit-identical to
//! it with these coefficients). The `a` coefficients are stored negated, so every product is a
//! plain `SMLAL` on the M4. The difference `x − x[n-2]` saturates in `i32`: exact for any two
//! inputs less than 2¹⁵ rad/s apart (the measured speeds are below 2⁹ rad/s), never wrapping.

use super::{BiquadState, biquad::split_accumulator};
use crate::q::{COEFF_FRAC_BITS, f64_to_q};

/// Coefficients `b0, −a1, −a2` (Q2.30) of the unity-gain band-pass (5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bandpass {
    b0: i32,
    neg_a1: i32,
    neg_a2: i32,
}

impl Bandpass {
    /// Designs and quantises the unity-gain band-pass (configuration time). `None` when the
    /// design is invalid (see [`super::bandpass_f64`]).
    pub fn new(center_hz: f64, zeta: f64, sample_rate_hz: f64) -> Option<Self> {
        let [b0, _, _, a1, a2] = super::bandpass_f64(center_hz, zeta, sample_rate_hz)?;
        Some(Self {
            b0: f64_to_q(b0, COEFF_FRAC_BITS)?,
            neg_a1: f64_to_q(-a1, COEFF_FRAC_BITS)?,
            neg_a2: f64_to_q(-a2, COEFF_FRAC_BITS)?,
        })
    }

    /// The quantised coefficients as `[b0, 0, −b0, a1, a2]` in `f64`.
    pub fn to_f64(&self) -> [f64; 5] {
        let s = f64::from(1u32 << COEFF_FRAC_BITS);
        let b0 = f64::from(self.b0) / s;
        [
            b0,
            0.0,
            -b0,
            -f64::from(self.neg_a1) / s,
            -f64::from(self.neg_a2) / s,
        ]
    }

    /// First half of [`Bandpass::step`] on input `x`: `r + b0·(x − x[n-2]) − a2·y[n-2]` (the
    /// residual and two of the three products), without changing the state. Finish with
    /// [`Bandpass::step_finish`] on the same `x`; the pair is bit-identical to `step` (the sum of
    /// exact integer products does not depend on the order). Lets a caller spread one sample
    /// over two periods.
    #[inline]
    pub fn step_start(&self, s: &BiquadState, x: i32) -> i64 {
        i64::from(s.e)
            .wrapping_add(i64::from(self.b0) * i64::from(x.saturating_sub(s.x[1])))
            .wrapping_add(i64::from(self.neg_a2) * i64::from(s.y[1]))
    }

    /// Second half of [`Bandpass::step`]: adds `−a1·y[n-1]` to `partial` (from
    /// [`Bandpass::step_start`] on the same state and `x`), updates the state and returns the
    /// output (Q16.16).
    #[inline]
    pub fn step_finish(&self, s: &mut BiquadState, x: i32, partial: i64) -> i32 {
        let y1 = s.y[0];
        let acc = partial.wrapping_add(i64::from(self.neg_a1) * i64::from(y1));
        let (y, e) = split_accumulator(acc);
        s.e = e;
        s.x = [x, s.x[0]];
        s.y = [y, y1];
        y
    }

    /// Filters one sample (Q16.16 in and out). Panic-free for any input.
    #[inline]
    pub fn step(&self, s: &mut BiquadState, x: i32) -> i32 {
        let (x1, y1, y2) = (s.x[0], s.y[0], s.y[1]);
        let acc = i64::from(s.e)
            .wrapping_add(i64::from(self.b0) * i64::from(x.saturating_sub(s.x[1])))
            .wrapping_add(i64::from(self.neg_a1) * i64::from(y1))
            .wrapping_add(i64::from(self.neg_a2) * i64::from(y2));
        let (y, e) = split_accumulator(acc);
        s.e = e;
        s.x = [x, x1];
        s.y = [y, y1];
        y
    }
}
