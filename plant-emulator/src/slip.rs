//! DFIG slip sanity: does a run stay inside the speed range a DFIG's converter is rated for?
//!
//! A doubly-fed induction generator's rotor-side converter carries the slip power, about
//! `s × P_stator`, so it is sized for a slip range of roughly ±30 % around synchronous speed
//! (`slip = 1 − ω_gen / ω_sync`). This model keeps the GRC's published gear (81.49) and the
//! 4-pole, 60 Hz synchronous 1800 rpm, whose calibration the results rely on; at rated wind the
//! generator then turns at about 2494 rpm (slip −0.385) and at 3 m/s at about 640 rpm
//! (+0.645). Instead of changing either, every run reports its slip range and is flagged when
//! it leaves ±30 % (README, "DFIG slip").

use crate::trace::Trace;
use serde::Serialize;

/// Slip range a DFIG's converter is rated for, ±. **Assumed**: the usual rating of a DFIG's
/// rotor-side converter (about 30 % of the machine's power).
pub const CONVERTER_SLIP_LIMIT: f64 = 0.30;

/// The slip range of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SlipRange {
    /// Synchronous generator speed, rpm.
    pub synchronous_rpm: f64,
    /// Smallest slip of the run (the fastest generator speed), 1.
    pub min: f64,
    /// Largest slip of the run (the slowest generator speed), 1.
    pub max: f64,
    /// The converter's range, ± (see [`CONVERTER_SLIP_LIMIT`]).
    pub limit: f64,
    /// Whether every sample stayed within `±limit`.
    pub within_converter_range: bool,
}

impl SlipRange {
    /// The slip range of `trace` against the synchronous speed `synchronous_rad_s`; an empty
    /// trace counts as within range (slip 0).
    ///
    /// ```
    /// use plant_emulator::{slip::SlipRange, trace::Trace};
    /// let trace = Trace { gen_speed_rpm: vec![1800.0, 2494.0], ..Trace::default() };
    /// let s = SlipRange::of(&trace, 1800.0 * std::f64::consts::PI / 30.0);
    /// assert!((s.min - -0.3856).abs() < 1e-3 && s.max.abs() < 1e-12);
    /// assert!(!s.within_converter_range);
    /// ```
    pub fn of(trace: &Trace, synchronous_rad_s: f64) -> Self {
        let sync_rpm = synchronous_rad_s * 30.0 / core::f64::consts::PI;
        let (lo, hi) = trace
            .gen_speed_rpm
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &n| {
                (lo.min(n), hi.max(n))
            });
        let (min, max) = if lo.is_finite() {
            (1.0 - hi / sync_rpm, 1.0 - lo / sync_rpm)
        } else {
            (0.0, 0.0)
        };
        Self {
            synchronous_rpm: sync_rpm,
            min,
            max,
            limit: CONVERTER_SLIP_LIMIT,
            within_converter_range: min >= -CONVERTER_SLIP_LIMIT && max <= CONVERTER_SLIP_LIMIT,
        }
    }
}

impl core::fmt::Display for SlipRange {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "DFIG slip {:+.3} .. {:+.3} (synchronous {:.0} rpm): {}",
            self.min,
            self.max,
            self.synchronous_rpm,
            if self.within_converter_range {
                "within the ±30 % converter range"
            } else {
                "OUTSIDE the ±30 % a DFIG converter is rated for (README, \"DFIG slip\")"
            }
        )
    }
}
