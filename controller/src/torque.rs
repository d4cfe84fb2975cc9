//! Torque law (4): `τ_ref = k_opt·ω² + τ_comp` with cut-in, rated-torque limit, output
//! saturation and a rate limit, all on the generator side.

use crate::{
    ConfigError,
    error::{inconsistent, range},
    q::{MAX_GEN_SPEED_Q16, SIGNAL_FRAC_BITS},
    validate::q16,
};
use fixed::types::{I16F16, I32F32};

/// Largest torque magnitude the protocol carries (i16 at 0.5 N·m), N·m.
pub const PROTOCOL_TORQUE_LIMIT_NM: f64 = 16_383.5;

/// Torque-law configuration (generator side, SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueLawConfig {
    /// Generator speed below which the region-2 torque is zero, rad/s. GRC default 60 rad/s (3 m/s cut-in wind at λ_opt = 6.6).
    pub cut_in_speed_rad_s: I16F16,
    /// Region-2 gain k = k_opt/N³ on the generator side, N·m/(rad/s)². GRC default ≈ 0.0379.
    pub k_opt_nm_s2_per_rad2: I32F32,
    /// Rated-torque limit of the region-2 term, N·m. GRC default 3000 N·m (`grc::RATED_TORQUE_GEN_NM`).
    pub rated_torque_nm: I16F16,
    /// Lowest torque reference sent (output saturation), N·m. GRC default −300 N·m (room for τ_comp at low speed).
    pub min_torque_nm: I16F16,
    /// Highest torque reference sent (output saturation), N·m. GRC default 3300 N·m.
    pub max_torque_nm: I16F16,
    /// Largest rate of change of the torque reference, N·m/s (bounds every step, including
    /// start-up and J changes). GRC default 30 000 N·m/s (10·rated per second; 30 N·m per period at 1 kHz).
    pub max_rate_nm_per_s: I32F32,
}

impl TorqueLawConfig {
    /// Validates every field and builds the integer coefficients at the control rate
    /// `control_rate_hz` (configuration time). Any value outside its range is an error naming
    /// the field (`"torque.…"`).
    pub fn try_build(&self, control_rate_hz: u32) -> Result<TorqueLaw, ConfigError> {
        let c = self;
        let fs = f64::from(control_rate_hz);
        let cut_in = c.cut_in_speed_rad_s.to_num::<f64>();
        let k = c.k_opt_nm_s2_per_rad2.to_num::<f64>();
        let rated = c.rated_torque_nm.to_num::<f64>();
        let min = c.min_torque_nm.to_num::<f64>();
        let max = c.max_torque_nm.to_num::<f64>();
        let rate = c.max_rate_nm_per_s.to_num::<f64>();
        if cut_in < 0.0 {
            return Err(range("torque.cut_in_speed_rad_s", "must be >= 0"));
        }
        if !(k > 0.0 && k < 64.0) {
            return Err(range("torque.k_opt_nm_s2_per_rad2", "must be in (0, 64)"));
        }
        if !(min >= -PROTOCOL_TORQUE_LIMIT_NM && min < max && max <= PROTOCOL_TORQUE_LIMIT_NM) {
            return Err(inconsistent(
                "torque.max_torque_nm",
                "need -16383.5 <= min_torque_nm < max_torque_nm <= 16383.5",
            ));
        }
        if !(rated > 0.0 && rated <= max) {
            return Err(range(
                "torque.rated_torque_nm",
                "must be in (0, max_torque_nm]",
            ));
        }
        let step = q16(rate / fs, "torque.max_rate_nm_per_s")?;
        if step < 1 {
            return Err(range(
                "torque.max_rate_nm_per_s",
                "less than one LSB (2^-16 N·m) per period",
            ));
        }
        let k_q24 = libm::round(k * f64::from(1u32 << 24));
        if k_q24 < 1.0 {
            return Err(range(
                "torque.k_opt_nm_s2_per_rad2",
                "below the Q8.24 resolution",
            ));
        }
        // k < 64, so k·2²⁴ < 2³⁰ fits u32.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let k_q24 = k_q24 as u32;
        // The speed (Q16.16) from which k·ω² ≥ rated, from the quantised k; at most 2²⁵ (512 rad/s,
        // the wire's range and the bound of `TorqueLaw::base_q16`'s u32 arithmetic).
        let k_quantised = f64::from(k_q24) / f64::from(1u32 << 24);
        #[allow(clippy::cast_possible_truncation)]
        let speed_sat_q16 = libm::ceil(libm::sqrt(rated / k_quantised) * 65_536.0)
            .min(f64::from(MAX_GEN_SPEED_Q16)) as i32;
        Ok(TorqueLaw {
            cut_in_q16: c.cut_in_speed_rad_s.to_bits(),
            k_q24,
            speed_sat_q16,
            rated_q16: c.rated_torque_nm.to_bits(),
            min_q16: c.min_torque_nm.to_bits(),
            max_q16: c.max_torque_nm.to_bits(),
            max_step_q16: step,
        })
    }
}

/// Integer coefficients of the torque law, built by [`TorqueLawConfig::try_build`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TorqueLaw {
    cut_in_q16: i32,
    /// k in Q8.24 (N·m per (rad/s)²), below 2³⁰ (k < 64).
    k_q24: u32,
    /// Generator speed (Q16.16, at most 2²⁵ = 512 rad/s) from which the region-2 term is the
    /// rated torque: `min(⌈√(rated/k)⌉, 2²⁵)`.
    speed_sat_q16: i32,
    rated_q16: i32,
    min_q16: i32,
    max_q16: i32,
    max_step_q16: i32,
}

/// State of the torque law: the last torque reference sent (Q16.16 N·m).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TorqueLawState {
    last_q16: i32,
}

impl TorqueLawState {
    /// A state whose last reference is `torque_q16` (Q16.16 N·m): the rate limit's next step
    /// starts from there.
    pub const fn starting_at(torque_q16: i32) -> Self {
        Self {
            last_q16: torque_q16,
        }
    }

    /// The last torque reference sent, Q16.16 N·m.
    #[inline(always)]
    pub const fn last_q16(&self) -> i32 {
        self.last_q16
    }

    /// The last torque reference (N·m).
    pub const fn last_torque_nm(&self) -> I16F16 {
        I16F16::from_bits(self.last_q16)
    }
}

/// Result of one torque-law evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TorqueOutput {
    /// Torque reference (Q16.16 N·m).
    pub torque_q16: i32,
    /// The output limits or the rate limit were active.
    pub saturated: bool,
}

impl TorqueLaw {
    /// The region-2 term `min(k·ω², rated)`, zero below cut-in (Q16.16 in and out).
    ///
    /// Unsigned 32-bit arithmetic with the bounds shown: below `speed_sat` (≤ 2²⁵) the speed is
    /// `0 ≤ ω < 2²⁵`, so `ω²` (Q32, one `UMULL`) is below 2⁵⁰ and `ω² >> 18` (Q14) below 2³²:
    /// a `u32`, exact for the wire's speeds (Q9.7 shifted left by 9, so `ω²` has 18 zero low
    /// bits). `k·ω²` is Q14 · Q24 = Q38 in `u64` (one `UMULL`), rounded to Q16 by `>> 22`;
    /// below `speed_sat` it is at most rated + ½ LSB.
    #[inline]
    pub fn base_q16(&self, speed_q16: i32) -> i32 {
        if speed_q16 < self.cut_in_q16 {
            return 0;
        }
        if speed_q16 >= self.speed_sat_q16 {
            return self.rated_q16;
        }
        #[allow(clippy::cast_sign_loss)]
        let w = u64::from(speed_q16 as u32);
        #[allow(clippy::cast_possible_truncation)]
        let w2_q14 = ((w * w) >> 18) as u32;
        let t = (u64::from(w2_q14) * u64::from(self.k_q24) + (1 << 21)) >> 22;
        #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
        let t = t as i32;
        t.min(self.rated_q16)
    }

    /// One step towards `target_q16`: output saturation, then the rate limit relative to the
    /// last reference. Returns the new reference and updates the state.
    #[inline]
    pub fn limit(&self, s: &mut TorqueLawState, target_q16: i32) -> TorqueOutput {
        // max/min instead of `clamp`: `clamp` has a panic path (bounds crossing).
        let clamped = target_q16.max(self.min_q16).min(self.max_q16);
        let lo = s.last_q16.saturating_sub(self.max_step_q16);
        let hi = s.last_q16.saturating_add(self.max_step_q16);
        let out = clamped.max(lo).min(hi);
        s.last_q16 = out;
        TorqueOutput {
            torque_q16: out,
            saturated: out != target_q16,
        }
    }

    /// Torque law (4): `limit(base(ω) + τ_comp)`.
    #[inline]
    pub fn step(&self, s: &mut TorqueLawState, speed_q16: i32, comp_q16: i32) -> TorqueOutput {
        self.limit(s, self.base_q16(speed_q16).saturating_add(comp_q16))
    }

    /// The rate limiter's starting point for a (re)start on a measured electromagnetic torque
    /// `torque_em_raw` (protocol scaling, N·m × 2): that torque in Q16.16, inside the output
    /// saturation `[min, max]` (the saturation is never exceeded; a measured torque outside it
    /// starts from the nearer limit).
    #[inline]
    pub fn start_q16(&self, torque_em_raw: i16) -> i32 {
        // N·m × 2 → Q16.16: × 2¹⁵; |raw| ≤ 2¹⁵ so the product fits i32 with room.
        (i32::from(torque_em_raw) << (SIGNAL_FRAC_BITS - 1))
            .max(self.min_q16)
            .min(self.max_q16)
    }

    /// The largest torque change per period (Q16.16 N·m).
    pub const fn max_step_q16(&self) -> i32 {
        self.max_step_q16
    }
}
