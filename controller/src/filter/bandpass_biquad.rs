//! The band-pass (5) as a three-multiply biquad.
//!
//! A bilinear band-pass has `b1 = 0` and `b2 = −b0`, so
//! `y[n] = b0·(x[n] − x[n-2]) − a1·y[n-1] − a2·y[n-2]`: three `i32×i32→i64` MACs instead of
//! five, same Q formats, same first-order error feedback as [`super::Biquad`]. The difference
//! `x − x[n-2]` is formed in `i64`, so any input is safe.

use super::BiquadState;
use crate::q::{COEFF_FRAC_BITS, f64_to_q, sat_i32};

/// Coefficients `b0, a1, a2` (Q2.30) of the unity-gain band-pass (5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bandpass {
    b0: i32,
    a1: i32,
    a2: i32,
}

impl Bandpass {
    /// Designs and quantises the unity-gain band-pass (configuration time). `None` when the
    /// design is invalid (see [`super::bandpass_f64`]).
    pub fn new(center_hz: f64, zeta: f64, sample_rate_hz: f64) -> Option<Self> {
        let [b0, _, _, a1, a2] = super::bandpass_f64(center_hz, zeta, sample_rate_hz)?;
        Some(Self {
            b0: f64_to_q(b0, COEFF_FRAC_BITS)?,
            a1: f64_to_q(a1, COEFF_FRAC_BITS)?,
            a2: f64_to_q(a2, COEFF_FRAC_BITS)?,
        })
    }

    /// The quantised coefficients as `[b0, 0, −b0, a1, a2]` in `f64`.
    pub fn to_f64(&self) -> [f64; 5] {
        let s = f64::from(1u32 << COEFF_FRAC_BITS);
        let b0 = f64::from(self.b0) / s;
        [b0, 0.0, -b0, f64::from(self.a1) / s, f64::from(self.a2) / s]
    }

    /// Filters one sample (Q16.16 in and out). Panic-free for any input.
    #[inline]
    pub fn step(&self, s: &mut BiquadState, x: i32) -> i32 {
        let (x1, y1, y2) = (s.x[0], s.y[0], s.y[1]);
        let acc =
            s.e.wrapping_add(i64::from(self.b0).wrapping_mul(i64::from(x) - i64::from(s.x[1])))
                .wrapping_sub(i64::from(self.a1) * i64::from(y1))
                .wrapping_sub(i64::from(self.a2) * i64::from(y2));
        let y_wide = acc >> COEFF_FRAC_BITS;
        let y = sat_i32(y_wide);
        s.e = if i64::from(y) == y_wide {
            acc - (y_wide << COEFF_FRAC_BITS)
        } else {
            0
        };
        s.x = [x, x1];
        s.y = [y, y1];
        y
    }
}
