//! Q formats of the periodic path.
//!
//! All signals are `i32` with [`SIGNAL_FRAC_BITS`] fractional bits (the bits of
//! [`fixed::types::I16F16`]): speeds in rad/s, accelerations in rad/s², torques in N·m
//! (generator side). Filter coefficients are `i32` with [`COEFF_FRAC_BITS`] fractional bits
//! (Q2.30, range [-2, 2)). Products are formed in `i64` (widening `i32 × i32 → i64`
//! multiply-accumulate, `SMLAL` on Cortex-M4) and shifted back.

/// Fractional bits of every signal (speed, acceleration, torque): Q16.16.
pub const SIGNAL_FRAC_BITS: u32 = 16;

/// The measurement's generator-speed range in Q16.16 rad/s: 2¹⁶ wire steps of 2⁻⁷ rad/s = 512 rad/s.
pub(crate) const MAX_GEN_SPEED_Q16: i32 = 1 << (32 - protocol::scale::GEN_SPEED_FRAC_BITS);

/// Fractional bits of filter coefficients: Q2.30.
pub const COEFF_FRAC_BITS: u32 = 30;

/// Rounds an `f64` to `frac_bits` fractional bits and checks it fits an `i32`.
/// Configuration time only.
pub(crate) fn f64_to_q(value: f64, frac_bits: u32) -> Option<i32> {
    let scaled = libm::round(value * f64::from(1u32 << frac_bits.min(31)));
    if scaled.is_finite() && scaled >= f64::from(i32::MIN) && scaled <= f64::from(i32::MAX) {
        #[allow(clippy::cast_possible_truncation)]
        Some(scaled as i32)
    } else {
        None
    }
}

/// Saturates an `i64` to `i32` (periodic path; no panic). Written as "truncate, check the
/// round trip" so the common in-range case is a compare of the high word on the M4.
#[inline(always)]
pub(crate) const fn sat_i32(v: i64) -> i32 {
    #[allow(clippy::cast_possible_truncation)]
    let t = v as i32;
    if t as i64 == v {
        t
    } else if v < 0 {
        i32::MIN
    } else {
        i32::MAX
    }
}

/// `(a · b) >> shift` with round-to-nearest, saturated to `i32` (periodic path).
#[inline(always)]
pub(crate) const fn mul_shift(a: i32, b: i32, shift: u32) -> i32 {
    let p = (a as i64) * (b as i64);
    sat_i32((p + (1i64 << (shift - 1))) >> shift)
}
