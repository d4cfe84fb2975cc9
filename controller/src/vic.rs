//! Virtual inertia controller (6)–(7) with a frequency-selective detector.
//!
//! # Blocks
//! The detector (1–3) runs at the decimated rate `f_s/M` (`detector_decimation` M, a power of
//! two): the generator speed is averaged over M periods (boxcar anti-alias, zeros at multiples
//! of f_s/M), and the detector's five slices run in different periods (wide band-pass; wide
//! envelope; selective band-pass; selective envelope; gate, level and
//! J target) so that no single period pays for all of them. 4–5 run every period.
//! 1. Unity-gain band-pass (5) on generator speed (ζ = 0.25, centre = first eigenfrequency) and
//!    its envelope `A_w` (rad/s of generator speed) — the paper's detector.
//! 2. A second, narrower unity-gain band-pass (ζ_sel) at the same centre and its envelope `A_n`.
//!    For a sinusoid at frequency f the ratio `A_n/A_w = |H_sel(f)|/|H(f)|` is 1 at f₀ and falls
//!    off away from it (ζ_sel = 0.08: 0.98 at 2.2 Hz, 0.79 at 2.4 Hz, 0.63 at 2.0 Hz, 0.46 at
//!    1.8 Hz). The detector metric is `A_w` when `A_n ≥ min_selectivity · A_w`, else 0. So a
//!    low threshold can catch the small 6P resonance, which sits exactly on the mode, without
//!    engaging on large forced responses away from the mode, where moving the mode would make
//!    things worse. `min_selectivity = 0` reproduces the paper's plain magnitude logic.
//! 3. Hysteresis level selection ([`crate::hysteresis`]) → target J ∈ {0, J_high/3, J_high}.
//! 4. J ramps towards its target by at most J_high/ramp-periods per period (bumpless).
//! 5. Filtered acceleration `α = LPF(Δω·f_s)` of the selected speed, and
//!    `τ_comp = σ·J·α_rot` where σ is [`InertiaSign`].
//!
//! # Sign convention (decided by closed-loop modal analysis, see README)
//! τ_em is the braking torque on the generator. [`InertiaSign::Add`] (`τ_comp = +J·α_rot`)
//! adds N·J of inertia on the generator side: the first mode moves DOWN in frequency and,
//! with converter lag and the derivative filter, gains damping. The printed `−J·α` of (7)
//! ([`InertiaSign::Remove`]) removes inertia, moves the mode up and, with lag, loses damping.

use crate::{
    envelope::{Envelope, EnvelopeState},
    filter::{Bandpass, BiquadState, Lowpass, LowpassState},
    hysteresis::{Band, Level, Selector},
    q::{SIGNAL_FRAC_BITS, mul_shift, sat_i32},
};
use fixed::types::{I16F16, I32F32};

/// Which measured speed the acceleration estimate differentiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccelSource {
    /// Generator speed divided by N (fine resolution; the generator-side virtual inertia).
    Generator,
    /// Measured rotor (hub) speed.
    Rotor,
}

/// Sign σ of `τ_comp = σ·J·α_rot` (τ_em braking).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InertiaSign {
    /// `τ_comp = +J·α`: adds N·J of effective inertia (stable; lowers the first mode).
    Add,
    /// `τ_comp = −J·α`, (7) as printed: removes N·J of effective inertia.
    Remove,
}

/// VIC configuration (SI units; speeds are generator speed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VicConfig {
    /// Detector band-pass centre, Hz (first eigenfrequency 2.24 Hz).
    pub center_hz: I16F16,
    /// Detector band-pass damping ratio (paper: 0.25).
    pub zeta: I16F16,
    /// Damping ratio of the selectivity band-pass (narrower than `zeta`).
    pub selectivity_zeta: I16F16,
    /// Minimum ratio of narrow to wide envelope for the detector to count (0 disables, < 1).
    pub min_selectivity: I16F16,
    /// Envelope smoothing corner, Hz.
    pub envelope_corner_hz: I16F16,
    /// Zero → medium threshold on the band-pass amplitude, rad/s (generator speed).
    pub medium_on_rad_s: I16F16,
    /// Medium → zero threshold, rad/s.
    pub medium_off_rad_s: I16F16,
    /// → high threshold, rad/s.
    pub high_on_rad_s: I16F16,
    /// High → medium threshold, rad/s.
    pub high_off_rad_s: I16F16,
    /// Minimum time in a level before stepping up, s.
    pub dwell_up_s: I16F16,
    /// Minimum time in a level before stepping down, s.
    pub dwell_down_s: I16F16,
    /// J_high in kg·m²: generator-side torque per rotor acceleration (J_medium = J_high/3).
    pub j_high_kg_m2: I32F32,
    /// Time for J to ramp from 0 to J_high, s (bumpless level changes).
    pub j_ramp_s: I16F16,
    /// Source of the acceleration estimate.
    pub accel_source: AccelSource,
    /// Corner of the acceleration low-pass, Hz.
    pub accel_corner_hz: I16F16,
    /// Sign convention.
    pub sign: InertiaSign,
    /// Detector decimation M (1, 2, 4, 8, 16 or 32): the detector runs at `control_rate/M`,
    /// which must be at least 20·`center_hz`. GRC default 8 (125 Hz at 1 kHz).
    pub detector_decimation: u32,
}

/// VIC coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Vic {
    /// Detector band-pass (at the decimated rate).
    pub(crate) bpf: Bandpass,
    /// Selectivity band-pass (at the decimated rate).
    pub(crate) bpf_sel: Bandpass,
    pub(crate) envelope: Envelope,
    pub(crate) min_sel_q16: i32,
    pub(crate) band: Band,
    /// J_high per unit of the measured acceleration (Q16.16 N·m per rad/s²).
    pub(crate) j_high_q16: i32,
    /// J_high / 3 (precomputed: no division in the step).
    pub(crate) j_medium_q16: i32,
    pub(crate) j_step_q16: i32,
    pub(crate) accel_source: AccelSource,
    pub(crate) accel_lp: Lowpass,
    pub(crate) sample_rate_hz: i32,
    pub(crate) negate: bool,
    /// log2 of the detector decimation.
    pub(crate) decimation_log2: u32,
    /// Phase mask (M − 1).
    pub(crate) phase_mask: u8,
    /// Periods (mod M) of the detector slices: wide band-pass, wide envelope, selective
    /// band-pass, selective envelope, gate + level logic (`min(k, M − 1)`).
    pub(crate) phases: [u8; 5],
}

/// VIC state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VicState {
    pub(crate) bpf: BiquadState,
    pub(crate) bpf_sel: BiquadState,
    pub(crate) env: EnvelopeState,
    pub(crate) env_sel: EnvelopeState,
    pub(crate) selector: Selector,
    pub(crate) j_q16: i32,
    pub(crate) last_accel_speed_q16: i32,
    pub(crate) accel: LowpassState,
    pub(crate) metric_q16: i32,
    pub(crate) env_w_q16: i32,
    pub(crate) env_n_q16: i32,
    pub(crate) y_w_q16: i32,
    pub(crate) y_n_q16: i32,
    pub(crate) j_target_q16: i32,
    pub(crate) dec_sum: i64,
    pub(crate) dec_sample: i32,
    pub(crate) phase: u8,
}

impl VicState {
    /// Primed for constant speeds (Q16.16): filters at rest, level zero, J = 0. Prefer
    /// [`Vic::rest_state`], which also fills the decimation accumulator.
    pub const fn at_rest(gen_speed_q16: i32, accel_speed_q16: i32) -> Self {
        Self {
            bpf: BiquadState::at_rest(gen_speed_q16, 0),
            bpf_sel: BiquadState::at_rest(gen_speed_q16, 0),
            env: EnvelopeState {
                lowpass: LowpassState::at_rest(0),
            },
            env_sel: EnvelopeState {
                lowpass: LowpassState::at_rest(0),
            },
            selector: Selector {
                level: Level::Zero,
                periods_in_level: 0,
            },
            j_q16: 0,
            last_accel_speed_q16: accel_speed_q16,
            accel: LowpassState::at_rest(0),
            metric_q16: 0,
            env_w_q16: 0,
            env_n_q16: 0,
            y_w_q16: 0,
            y_n_q16: 0,
            j_target_q16: 0,
            dec_sum: 0,
            dec_sample: gen_speed_q16,
            phase: 0,
        }
    }

    /// Current level.
    pub const fn level(&self) -> Level {
        self.selector.level
    }

    /// Current (ramped) virtual inertia per unit measured acceleration (Q16.16).
    pub const fn j_q16(&self) -> i32 {
        self.j_q16
    }

    /// The detector metric of the last period (Q16.16 rad/s; 0 when the selectivity gate
    /// rejected it).
    pub const fn metric_q16(&self) -> i32 {
        self.metric_q16
    }

    /// Filtered acceleration of the last period (Q16.16 rad/s² of the measured speed).
    pub const fn accel_q16(&self) -> i32 {
        self.accel.output()
    }
}

impl Vic {
    /// A state at rest for constant speeds (Q16.16), with the decimation accumulator filled
    /// with M copies of the generator speed so the first average is that speed.
    pub fn rest_state(&self, gen_speed_q16: i32, accel_speed_q16: i32) -> VicState {
        let mut s = VicState::at_rest(gen_speed_q16, accel_speed_q16);
        s.dec_sum = i64::from(gen_speed_q16) << self.decimation_log2;
        s
    }

    /// The speed (Q16.16) the acceleration estimate uses, from generator and rotor speed.
    #[inline]
    pub const fn accel_speed(&self, gen_speed_q16: i32, rotor_speed_q16: i32) -> i32 {
        match self.accel_source {
            AccelSource::Generator => gen_speed_q16,
            AccelSource::Rotor => rotor_speed_q16,
        }
    }

    /// Detector and level logic (one slice per period, see the module docs) and the J ramp
    /// (every period); returns the level.
    #[inline]
    pub fn detect(&self, s: &mut VicState, gen_speed_q16: i32) -> Level {
        let p = s.phase;
        let [p_bpf, p_env, p_bpf_sel, p_env_sel, p_gate] = self.phases;
        if p == p_bpf {
            // Boxcar average of the last M speeds (power of two: a shift).
            s.dec_sample = sat_i32(s.dec_sum >> self.decimation_log2);
            s.dec_sum = 0;
            s.y_w_q16 = self.bpf.step(&mut s.bpf, s.dec_sample);
        }
        s.dec_sum = s.dec_sum.wrapping_add(i64::from(gen_speed_q16));
        if p == p_env {
            s.env_w_q16 = self.envelope.step_mean_abs(&mut s.env, s.y_w_q16);
        }
        if p == p_bpf_sel {
            s.y_n_q16 = self.bpf_sel.step(&mut s.bpf_sel, s.dec_sample);
        }
        if p == p_env_sel {
            s.env_n_q16 = self.envelope.step_mean_abs(&mut s.env_sel, s.y_n_q16);
        }
        if p == p_gate {
            let (a_w, a_n) = (s.env_w_q16, s.env_n_q16);
            let selective = (i64::from(a_n) << SIGNAL_FRAC_BITS)
                >= i64::from(self.min_sel_q16) * i64::from(a_w);
            s.metric_q16 = if selective {
                Envelope::amplitude(a_w)
            } else {
                0
            };
            s.selector = s.selector.next(&self.band, s.metric_q16);
            s.j_target_q16 = match s.selector.level {
                Level::Zero => 0,
                Level::Medium => self.j_medium_q16,
                Level::High => self.j_high_q16,
            };
        }
        s.phase = (p + 1) & self.phase_mask;
        // max/min instead of `clamp` (no panic path).
        let lo = s.j_q16.saturating_sub(self.j_step_q16);
        let hi = s.j_q16.saturating_add(self.j_step_q16);
        s.j_q16 = s.j_target_q16.max(lo).min(hi);
        s.selector.level
    }

    /// Filtered acceleration estimate (Q16.16 rad/s²) of `speed_q16`.
    #[inline]
    pub fn accel(&self, s: &mut VicState, speed_q16: i32) -> i32 {
        let diff = i64::from(speed_q16) - i64::from(s.last_accel_speed_q16);
        s.last_accel_speed_q16 = speed_q16;
        let raw = sat_i32(diff * i64::from(self.sample_rate_hz));
        self.accel_lp.step(&mut s.accel, raw)
    }

    /// One VIC step; returns τ_comp (Q16.16 N·m, generator side).
    #[inline]
    pub fn step(&self, s: &mut VicState, gen_speed_q16: i32, rotor_speed_q16: i32) -> i32 {
        self.detect(s, gen_speed_q16);
        let a = self.accel(s, self.accel_speed(gen_speed_q16, rotor_speed_q16));
        let t = mul_shift(s.j_q16, a, SIGNAL_FRAC_BITS);
        if self.negate { t.saturating_neg() } else { t }
    }
}
