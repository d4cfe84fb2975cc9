//! Magnitude (envelope) detector: full-wave rectifier followed by a first-order low-pass,
//! scaled by π/2 so that a steady sinusoid of amplitude A reads A (the mean of |A·sin| is 2A/π).
//! The ripple at twice the signal frequency is ±(2/3)·(fc/2f)·A-ish: with fc = 0.5 Hz and a
//! 2.24 Hz input it is ≈ ±5 % of A; the hysteresis bands are wider than that.

use crate::filter::{Lowpass, LowpassState};

/// π/2 in Q2.30.
const HALF_PI_Q30: i64 = 1_686_629_713;

/// Envelope detector coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Envelope {
    lowpass: Lowpass,
}

/// Envelope detector state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EnvelopeState {
    lowpass: LowpassState,
}

impl EnvelopeState {
    /// A detector at rest with amplitude zero.
    pub const fn at_rest() -> Self {
        Self {
            lowpass: LowpassState::at_rest(0),
        }
    }

    /// The current amplitude estimate, Q16.16.
    #[inline(always)]
    pub fn output(&self) -> i32 {
        self.lowpass.output()
    }
}

impl Envelope {
    /// An envelope detector with smoothing corner `corner_hz` (configuration time).
    pub fn new(corner_hz: f64, sample_rate_hz: f64) -> Option<Self> {
        Some(Self {
            lowpass: Lowpass::new(corner_hz, sample_rate_hz)?,
        })
    }

    /// One step: band-pass output (Q16.16) → amplitude estimate (Q16.16, ≥ 0).
    #[inline]
    pub fn step(&self, s: &mut EnvelopeState, x_q16: i32) -> i32 {
        Self::amplitude(self.step_mean_abs(s, x_q16))
    }

    /// One step returning the smoothed mean of |x| (Q16.16) without the π/2 scaling (cheaper
    /// when only ratios are needed; see [`Envelope::amplitude`]).
    #[inline]
    pub fn step_mean_abs(&self, s: &mut EnvelopeState, x_q16: i32) -> i32 {
        self.lowpass.step(&mut s.lowpass, x_q16.saturating_abs())
    }

    /// Mean of |x| → amplitude of the equivalent sinusoid (× π/2).
    #[inline]
    pub const fn amplitude(mean_abs_q16: i32) -> i32 {
        crate::q::sat_i32(((mean_abs_q16 as i64) * HALF_PI_Q30) >> 30)
    }
}
