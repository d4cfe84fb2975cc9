//! Scalings between wire integers and SI units.
//!
//! Every physical field is a binary fixed-point integer: `raw = round(value * 2^FRAC_BITS)`.
//! The controller works on the raw integers; these helpers are for the emulator, tools and
//! tests. SI -> raw conversions round to nearest, ties away from zero, then saturate at the
//! field's range: NaN -> 0, +inf -> the largest raw value, -inf -> the smallest (SPEC.md §3).

/// Fraction bits of the generator speed: rad/s x 2^7 in a `u16`, `0..=511.992` rad/s,
/// resolution 7.813e-3 rad/s (0.0746 rpm). The GRC's rated generator speed (30.6 rpm rotor,
/// about 261 rad/s) and its 1.2x overspeed limit (313 rad/s) fit with room to spare.
pub const GEN_SPEED_FRAC_BITS: u32 = 7;
/// Fraction bits of the rotor speed: rad/s x 2^13 in a `u16`, `0..=7.99988` rad/s (76.4 rpm,
/// twice the GRC's 1.2x overspeed limit), resolution 1.221e-4 rad/s (0.00117 rpm). The VIC
/// differentiates this speed, so its step sets the floor of the acceleration estimate's noise.
pub const ROTOR_SPEED_FRAC_BITS: u32 = 13;
/// Fraction bits of every torque (generator side): N·m x 2 in an `i16`, `-16384..=16383.5` N·m,
/// resolution 0.5 N·m.
pub const TORQUE_FRAC_BITS: u32 = 1;

/// `2^bits` as `f64` (exact for the small exponents used here).
const fn pow2(bits: u32) -> f64 {
    (1u32 << bits) as f64
}

/// Round half away from zero, without `std` (`f64::round` is not in `core`): the integer part
/// is split off exactly and the fraction compared with 0.5, so no sum rounds the value first
/// (adding 0.5 and truncating turns 0.49999999999999994 into 1). Values with `|x| >= 2^52`
/// are whole already; NaN and ±inf pass through unchanged for the saturating `as` cast that
/// follows (NaN -> 0, ±inf -> the range's ends).
fn round_half_away(x: f64) -> f64 {
    const WHOLE: f64 = 4_503_599_627_370_496.0; // 2^52: every f64 at or above is an integer
    if x.is_nan() || x.abs() >= WHOLE {
        return x;
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
    let whole = (x as i64) as f64; // truncation towards zero, exact below 2^52
    let frac = x - whole; // exact (Sterbenz): |frac| < 1
    // Selects rather than branches (the fraction of a measured value is noise: a branch on it
    // is mispredicted about every other time); every sum is of whole numbers, so exact.
    let up = f64::from(u8::from(frac >= 0.5));
    let down = f64::from(u8::from(frac <= -0.5));
    whole + up - down
}

/// Raw `u16` with `bits` fraction bits -> SI value.
#[must_use]
pub fn u16_to_si(raw: u16, bits: u32) -> f64 {
    f64::from(raw) / pow2(bits)
}

/// SI value -> raw `u16` with `bits` fraction bits (rounded, saturated, NaN -> 0).
#[must_use]
pub fn si_to_u16(value: f64, bits: u32) -> u16 {
    // Saturating float -> int cast (Rust semantics): below 0 -> 0, above max -> max.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let raw = round_half_away(value * pow2(bits)) as u16;
    raw
}

/// Raw `i16` with `bits` fraction bits -> SI value.
#[must_use]
pub fn i16_to_si(raw: i16, bits: u32) -> f64 {
    f64::from(raw) / pow2(bits)
}

/// SI value -> raw `i16` with `bits` fraction bits (rounded, saturated, NaN -> 0).
#[must_use]
pub fn si_to_i16(value: f64, bits: u32) -> i16 {
    #[allow(clippy::cast_possible_truncation)]
    let raw = round_half_away(value * pow2(bits)) as i16;
    raw
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest `f64` below one half, 0.49999999999999994 LSB, rounds to 0, not 1.
    #[test]
    fn just_below_half_an_lsb_rounds_down() {
        let below_half = 0.5_f64.next_down();
        assert_eq!(si_to_u16(below_half, 0), 0);
        assert_eq!(si_to_i16(below_half, 0), 0);
        assert_eq!(si_to_i16(-below_half, 0), 0);
        // One LSB of torque is 0.5 N·m: just below a quarter N·m is below half an LSB.
        assert_eq!(si_to_i16(below_half / 2.0, TORQUE_FRAC_BITS), 0);
        assert_eq!(si_to_u16(1.5_f64.next_down(), 0), 1);
        assert_eq!(si_to_u16(0.5, 0), 1);
        assert_eq!(si_to_i16(-0.5, 0), -1);
        assert_eq!(si_to_i16(-2.5, 0), -3);
    }

    #[test]
    fn conversions_round_and_saturate() {
        assert_eq!(si_to_u16(188.5, GEN_SPEED_FRAC_BITS), 24128);
        assert_eq!(si_to_u16(261.0, GEN_SPEED_FRAC_BITS), 33408);
        assert_eq!(si_to_u16(1000.0, GEN_SPEED_FRAC_BITS), u16::MAX);
        assert_eq!(si_to_u16(-1.0, GEN_SPEED_FRAC_BITS), 0);
        assert_eq!(si_to_u16(f64::NAN, GEN_SPEED_FRAC_BITS), 0);
        assert_eq!(si_to_i16(-3979.3, TORQUE_FRAC_BITS), -7959);
        assert_eq!(si_to_i16(1e9, TORQUE_FRAC_BITS), i16::MAX);
        assert_eq!(si_to_i16(-1e9, TORQUE_FRAC_BITS), i16::MIN);
        let back = i16_to_si(-7959, TORQUE_FRAC_BITS);
        assert!((back - -3979.5).abs() < 1e-12, "i16_to_si gave {back}");
        // Ties go away from zero; anything below a tie goes down, however close.
        assert_eq!(si_to_i16(0.25, TORQUE_FRAC_BITS), 1);
        assert_eq!(si_to_i16(-0.25, TORQUE_FRAC_BITS), -1);
        assert_eq!(si_to_i16(0.75, TORQUE_FRAC_BITS), 2);
        assert_eq!(si_to_u16(f64::INFINITY, GEN_SPEED_FRAC_BITS), u16::MAX);
        assert_eq!(si_to_u16(f64::NEG_INFINITY, GEN_SPEED_FRAC_BITS), 0);
        assert_eq!(si_to_i16(f64::INFINITY, TORQUE_FRAC_BITS), i16::MAX);
        assert_eq!(si_to_i16(f64::NEG_INFINITY, TORQUE_FRAC_BITS), i16::MIN);
        let back = u16_to_si(u16::MAX, ROTOR_SPEED_FRAC_BITS);
        assert!(
            (back - 7.999_877_929_687_5).abs() < 1e-12,
            "u16_to_si gave {back}"
        );
    }
}
