//! Virtual inertia controller (6)–(7): engaged only when the drivetrain is excited at its
//! first mode, and then a shift of that mode, not of the rigid body.
//!
//! # Blocks
//! The detector (1–4) runs at the decimated rate `f_s/M` (`detector_decimation` M, a power of
//! two): the generator speed is averaged over M periods (boxcar anti-alias, zeros at multiples
//! of f_s/M), and the detector's slices run in different periods (wide band-pass; wide
//! envelope; selective band-pass; selective envelope and gates; level and J target; J ramp) so
//! that no single period pays for all of them. 5–6 run every period.
//! 1. Unity-gain band-pass (5) on generator speed (ζ = 0.25, centre = first eigenfrequency) and
//!    its envelope `A_w` (rad/s of generator speed) — the paper's detector.
//! 2. Selectivity gate: a second, narrower unity-gain band-pass (`selectivity_zeta`, GRC 0.1)
//!    at the same centre and its envelope `A_n`. For a sinusoid at f the ratio `A_n/A_w =
//!    |H_sel(f)|/|H(f)|` is 1 at f₀ and falls off away from it; the gate passes while it is at
//!    least `min_selectivity` (0 disables the gate).
//! 3. Campbell gate: the measured rotor speed times one of the modelled excitation orders
//!    (`excitation_orders`, GRC 3P and 6P) lies within ±`campbell_half_width` of the mode
//!    (0 disables the gate). The rotor-speed bands are computed once at
//!    [`VicConfig::try_build`]; the step compares. Away from the resonance speeds the VIC
//!    cannot engage, whatever ringing the drivetrain carries, and an engaged VIC is released
//!    as soon as the rotor speed leaves them (the paper: "beyond the characteristic resonant
//!    region, there is no compensating torque required").
//! 4. Hysteresis level selection ([`crate::hysteresis`]) on `A_w` when both gates pass (else
//!    0) → target J ∈ {0, J_high/3, J_high}; Zero without dwell while the Campbell gate is
//!    closed; and the J ramp (bumpless).
//! 5. Filtered acceleration `α = LPF(Δω·f_s)` of the selected speed, then (when
//!    `inertia_band_zeta` > 0) a unity band-pass at the mode: the virtual inertia acts on the
//!    mode's acceleration only, so the rigid-body acceleration (the rotor tracking its optimum,
//!    a sub-hertz wind swing) sees none of it. The band-pass runs at the detector rate, in the
//!    detector's last slice (the J ramp's, the lightest), on the previous period's filtered
//!    acceleration, and its output is held for M periods: at M = 8 and 1 kHz that is a 125 Hz
//!    band-pass (≥ 50 samples per period of the mode) whose hold adds about 4.5 ms of delay
//!    (3.6° at 2.24 Hz), and the period pays one band-pass every eight periods instead of every
//!    period (the firmware's 400-instruction budget).
//! 6. `τ_comp = σ·J·α_rot` where σ is [`InertiaSign`].
//!
//! # Sign convention (decided by closed-loop modal analysis, see the crate README)
//! τ_em is the braking torque on the generator. With the hub (rotor) acceleration the paper's
//! printed `−J·α_rot` ([`InertiaSign::Remove`]) is stable, moves the first mode down and raises
//! its damping: in the first mode hub and generator swing in antiphase. With the generator
//! acceleration taken as the rigid-body `α_gen/N` the same sign removes inertia and is
//! unstable; [`VicConfig::rotor_per_generator`] names which relation the estimate uses.

use crate::{
    ConfigError,
    envelope::{Envelope, EnvelopeState},
    error::{inconsistent, range},
    filter::{Bandpass, BiquadState, Lowpass, LowpassState},
    grc,
    hysteresis::{Band, Level, Selector},
    q::{SIGNAL_FRAC_BITS, f64_to_q, mul_shift, sat_i32},
    validate::{check_filter, q16, seconds_to_periods},
};
use fixed::types::{I16F16, I32F32};

/// Which measured speed the acceleration estimate differentiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccelSource {
    /// Generator speed, as a rotor acceleration `rotor_per_generator · α_gen / N` (128× finer
    /// on the wire than the rotor speed, [`VicConfig::rotor_per_generator`]).
    Generator,
    /// Measured rotor (hub) speed.
    Rotor,
}

/// Sign σ of `τ_comp = σ·J·α_rot` (τ_em braking).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InertiaSign {
    /// `τ_comp = +J·α`: adds N·J of effective inertia. Where the first mode moves depends on
    /// the acceleration source (README, "Sign convention": with the generator acceleration it
    /// moves down, with the rotor acceleration up).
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
    /// With [`AccelSource::Generator`]: the rotor acceleration per generator acceleration / N
    /// the estimate assumes. `+1` is the rigid body (`α_rot = α_gen/N`); in the first mode hub
    /// and generator swing in antiphase, `α_rot = −(N²·J_gen/J_rot)·α_gen/N` in the two-mass
    /// picture (GRC: [`grc::FIRST_MODE_ROTOR_PER_GENERATOR`]), which is the relation that holds
    /// for the mode's band-passed acceleration (`inertia_band_zeta` > 0). Range [−4, 4];
    /// ignored with [`AccelSource::Rotor`].
    pub rotor_per_generator: I16F16,
    /// Corner of the acceleration low-pass, Hz.
    pub accel_corner_hz: I16F16,
    /// Damping ratio of the unity band-pass at `center_hz` that limits the virtual inertia to
    /// the mode's acceleration (0: the whole filtered acceleration, no band limit).
    pub inertia_band_zeta: I16F16,
    /// Per-revolution orders of the modelled excitation for the Campbell gate (GRC: 3P and
    /// 6P, the blade-passing harmonics i·m of (3) with m = 3 blades); 0 = unused.
    pub excitation_orders: [u8; 2],
    /// Relative half-width of the Campbell gate: the detector counts only while
    /// `order · f_rot` is within `center_hz · (1 ± campbell_half_width)` for one of the
    /// orders (0 disables the gate; below 0.5).
    pub campbell_half_width: I16F16,
    /// Sign convention.
    pub sign: InertiaSign,
    /// Detector decimation M (1, 2, 4, 8, 16 or 32): the detector runs at `control_rate/M`,
    /// which must be at least 20·`center_hz`. GRC default 8 (125 Hz at 1 kHz).
    pub detector_decimation: u32,
}

impl VicConfig {
    /// Validates every field and builds the integer coefficients at the control rate
    /// `rate_hz` (configuration time, `f64` allowed). Any value outside its range is an error
    /// naming the field (`"vic.…"`).
    pub fn try_build(&self, rate_hz: u32) -> Result<Vic, ConfigError> {
        let c = self;
        let fs = f64::from(rate_hz);
        let m = c.detector_decimation;
        if !(m.is_power_of_two() && m <= 32) {
            return Err(range(
                "vic.detector_decimation",
                "must be 1, 2, 4, 8, 16 or 32",
            ));
        }
        let fs_det = fs / f64::from(m);
        let f0 = c.center_hz.to_num::<f64>();
        let zeta = c.zeta.to_num::<f64>();
        check_filter(f0, zeta, fs, "vic.center_hz", "vic.zeta")?;
        if f0 * 20.0 > fs_det {
            return Err(inconsistent(
                "vic.detector_decimation",
                "detector rate control_rate_hz/M must be >= 20·vic.center_hz",
            ));
        }
        check_filter(f0, zeta, fs_det, "vic.center_hz", "vic.zeta")?;
        let zeta_sel = c.selectivity_zeta.to_num::<f64>();
        if !(0.01..=zeta).contains(&zeta_sel) {
            return Err(range("vic.selectivity_zeta", "must be in [0.01, vic.zeta]"));
        }
        let min_sel = c.min_selectivity.to_num::<f64>();
        if !(0.0..1.0).contains(&min_sel) {
            return Err(range("vic.min_selectivity", "must be in [0, 1)"));
        }
        let env_fc = c.envelope_corner_hz.to_num::<f64>();
        if !(env_fc > 0.0 && env_fc < f0) {
            return Err(range(
                "vic.envelope_corner_hz",
                "must be in (0, vic.center_hz)",
            ));
        }
        let band = c.band(f0, fs_det)?;
        let j = c.j_high_kg_m2.to_num::<f64>();
        if !(0.0..=1.0e6).contains(&j) {
            return Err(range("vic.j_high_kg_m2", "must be in [0, 1e6] kg·m²"));
        }
        let ratio = c.rotor_per_generator.to_num::<f64>();
        if !(-4.0..=4.0).contains(&ratio) {
            return Err(range("vic.rotor_per_generator", "must be in [-4, 4]"));
        }
        let j_per_measured = match c.accel_source {
            AccelSource::Generator => j * ratio / grc::GEAR_RATIO,
            AccelSource::Rotor => j,
        };
        let ramp = c.j_ramp_s.to_num::<f64>();
        if !(ramp > 0.0 && ramp <= 60.0) {
            return Err(range("vic.j_ramp_s", "must be in (0, 60] s"));
        }
        let accel_fc = c.accel_corner_hz.to_num::<f64>();
        let accel_lp = Lowpass::new(accel_fc, fs).ok_or(range(
            "vic.accel_corner_hz",
            "must be in (0, control_rate_hz/2)",
        ))?;
        let band_zeta = c.inertia_band_zeta.to_num::<f64>();
        let inertia_band = if band_zeta == 0.0 {
            None
        } else {
            if !(0.05..=2.0).contains(&band_zeta) {
                return Err(range(
                    "vic.inertia_band_zeta",
                    "must be 0 (no band limit) or in [0.05, 2]",
                ));
            }
            // At the detector rate: it runs in the detector's last slice.
            Some(
                Bandpass::new(f0, band_zeta, fs_det).ok_or(ConfigError::CoefficientRange {
                    field: "vic.inertia_band_zeta",
                })?,
            )
        };
        // τ_comp = J·a with a = k·f_s·(ω − z) (`Vic::accel`): J is kept as J·k·f_s in Q24.8,
        // from the quantised k so the product is exactly the low-passed difference quotient.
        let accel_gain = accel_lp.k_f64() * fs;
        let j_gain = j_per_measured * accel_gain;
        let j_high_q8 = f64_to_q(j_gain, 8).ok_or(ConfigError::CoefficientRange {
            field: "vic.j_high_kg_m2",
        })?;
        // The ramp runs once per detector period (slice 7 of `Vic::detect`).
        let j_step_q8 = f64_to_q(libm::fabs(j_gain) / (ramp * fs_det), 8)
            .ok_or(ConfigError::CoefficientRange {
                field: "vic.j_ramp_s",
            })?
            .max(i32::from(j_high_q8 != 0));
        let accel_gain_q16 = q16(accel_gain, "vic.accel_corner_hz")?;
        // The sign σ is folded into J (σ·J; the ramp and the levels are symmetric in it).
        let j_high_q8 = match c.sign {
            InertiaSign::Add => j_high_q8,
            InertiaSign::Remove => -j_high_q8,
        };
        // The envelopes run at the detector rate.
        let envelope = Envelope::new(env_fc, fs_det)
            .ok_or(range("vic.envelope_corner_hz", "below resolution"))?;
        let units = Vic::detector_units_per_rad_s(f0, fs_det);
        Ok(Vic {
            bpf: Bandpass::new(f0, zeta, fs_det).ok_or(ConfigError::CoefficientRange {
                field: "vic.center_hz",
            })?,
            bpf_sel: Bandpass::new(f0, zeta_sel, fs_det).ok_or(ConfigError::CoefficientRange {
                field: "vic.selectivity_zeta",
            })?,
            envelope,
            min_sel_q16: c.min_selectivity.to_bits(),
            band,
            metric_to_rad_s_q16: q16(1.0 / units, "vic.center_hz")?,
            j_high_q8,
            j_medium_q8: j_high_q8 / 3,
            j_step_q8,
            accel_source: c.accel_source,
            accel_lp,
            accel_gain_q16,
            negate: matches!(c.sign, InertiaSign::Remove),
            inertia_band,
            campbell_q16: c.campbell_bands(f0)?,
            decimation_log2: m.trailing_zeros(),
            #[allow(clippy::cast_possible_truncation)]
            phase_mask: (m - 1) as u8,
        })
    }

    /// The hysteresis thresholds (amplitude of generator speed at the mode, rad/s) in detector
    /// units (mean |Δy| of the differenced band-pass output, see
    /// `Vic::detector_units_per_rad_s`) and the dwell times in detector periods.
    fn band(&self, f0: f64, fs_det: f64) -> Result<Band, ConfigError> {
        let (m_on, m_off, h_on, h_off) = (
            self.medium_on_rad_s,
            self.medium_off_rad_s,
            self.high_on_rad_s,
            self.high_off_rad_s,
        );
        if m_off < I16F16::ZERO {
            return Err(range("vic.medium_off_rad_s", "must be >= 0"));
        }
        if m_off >= m_on {
            return Err(inconsistent(
                "vic.medium_off_rad_s",
                "must be below vic.medium_on_rad_s (hysteresis)",
            ));
        }
        if h_off >= h_on {
            return Err(inconsistent(
                "vic.high_off_rad_s",
                "must be below vic.high_on_rad_s (hysteresis)",
            ));
        }
        if m_on > h_on {
            return Err(inconsistent(
                "vic.high_on_rad_s",
                "must be >= vic.medium_on_rad_s",
            ));
        }
        if m_off > h_off {
            return Err(inconsistent(
                "vic.high_off_rad_s",
                "must be >= vic.medium_off_rad_s",
            ));
        }
        let units = Vic::detector_units_per_rad_s(f0, fs_det);
        let to_units = |v: I16F16, field: &'static str| q16(v.to_num::<f64>() * units, field);
        Ok(Band {
            medium_on: to_units(m_on, "vic.medium_on_rad_s")?,
            medium_off: to_units(m_off, "vic.medium_off_rad_s")?,
            high_on: to_units(h_on, "vic.high_on_rad_s")?,
            high_off: to_units(h_off, "vic.high_off_rad_s")?,
            dwell_up_periods: seconds_to_periods(self.dwell_up_s, fs_det, "vic.dwell_up_s")?,
            dwell_down_periods: seconds_to_periods(self.dwell_down_s, fs_det, "vic.dwell_down_s")?,
        })
    }

    /// The Campbell gate's rotor-speed bands (Q16.16 rad/s): order `k` meets the mode `f0`
    /// within ±h at `ω_rot ∈ 2π·f0·[1 − h, 1 + h]/k`.
    fn campbell_bands(&self, f0: f64) -> Result<[[i32; 2]; 2], ConfigError> {
        let h = self.campbell_half_width.to_num::<f64>();
        if !(0.0..0.5).contains(&h) {
            return Err(range("vic.campbell_half_width", "must be in [0, 0.5)"));
        }
        if h == 0.0 {
            return Ok([[0, i32::MAX]; 2]);
        }
        if self.excitation_orders.iter().all(|&k| k == 0) {
            return Err(inconsistent(
                "vic.excitation_orders",
                "at least one order must be > 0 while vic.campbell_half_width > 0",
            ));
        }
        let w0 = 2.0 * core::f64::consts::PI * f0;
        let mut out = [[1, 0]; 2];
        for (b, &k) in out.iter_mut().zip(&self.excitation_orders) {
            if k > 0 {
                let k = f64::from(k);
                *b = [
                    q16(w0 * (1.0 - h) / k, "vic.excitation_orders")?,
                    q16(w0 * (1.0 + h) / k, "vic.excitation_orders")?,
                ];
            }
        }
        Ok(out)
    }
}

/// VIC coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Vic {
    /// Detector band-pass (at the decimated rate).
    bpf: Bandpass,
    /// Selectivity band-pass (at the decimated rate).
    bpf_sel: Bandpass,
    envelope: Envelope,
    min_sel_q16: i32,
    /// Thresholds in detector units: mean |Δy| (Q16.16) of the differenced band-pass output
    /// (see [`Vic::detector_units_per_rad_s`]).
    band: Band,
    /// Detector units → rad/s amplitude at the mode, Q16.16 (`π / (2·|1 − e^{−jω₀T_d}|)`),
    /// for [`VicState::metric_q16`] only (not on the periodic path).
    metric_to_rad_s_q16: i32,
    /// J_high as torque per rad/s of `speed − low-passed speed`: `J·k·f_s` (Q24.8 N·m per
    /// rad/s; see [`Vic::accel`]).
    j_high_q8: i32,
    /// J_high / 3 in the same unit (precomputed: no division in the step).
    j_medium_q8: i32,
    /// Largest J change per detector period (same unit; the ramp is slice 7).
    j_step_q8: i32,
    accel_source: AccelSource,
    /// Low-pass of the speed whose difference to the speed is the filtered acceleration.
    accel_lp: Lowpass,
    /// `k·f_s` in Q16.16 (1/s): the acceleration per rad/s of `speed − low-passed speed`, for
    /// the accessors only.
    accel_gain_q16: i32,
    /// σ = −1 ([`InertiaSign::Remove`]): the J values above are stored negated (σ·J), so the
    /// step has no sign branch; the accessors report |J|.
    negate: bool,
    /// Band-pass at the mode on the filtered acceleration, at the detector rate (`None`: no
    /// band limit).
    inertia_band: Option<Bandpass>,
    /// Campbell gate: rotor-speed bands `[lo, hi]` (Q16.16 rad/s) in which an excitation order
    /// meets the mode; an unused order is `[1, 0]` (empty). Both `[0, i32::MAX]` when the gate
    /// is disabled.
    campbell_q16: [[i32; 2]; 2],
    /// log2 of the detector decimation.
    decimation_log2: u32,
    /// Phase mask (M − 1).
    phase_mask: u8,
}

/// VIC state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VicState {
    bpf: BiquadState,
    bpf_sel: BiquadState,
    env: EnvelopeState,
    env_sel: EnvelopeState,
    selector: Selector,
    /// Ramped J (Q24.8, see [`Vic`]).
    j_q8: i32,
    j_target_q8: i32,
    /// The next ramped J (Q24.8), computed in the level slice and taken over in the last slice:
    /// the ramp's arithmetic stays out of the heaviest slice, its timing is unchanged.
    j_next_q8: i32,
    /// Low-pass of the acceleration source speed (Q12.20).
    accel: LowpassState,
    /// Band-pass of the acceleration at the mode (Q12.20 rad/s like `accel_diff_q20`).
    inertia_band: BiquadState,
    /// Its last output (Q12.20), held between detector periods.
    inertia_y: i32,
    /// `speed − low-passed speed` of the last period (Q12.20 rad/s), for the accessor.
    accel_diff_q20: i32,
    /// Detector metric of the last gate slice (detector units; 0 when the gate rejected it).
    metric: i32,
    dec_sum: i32,
    dec_sample: i32,
    /// A band-pass sample in progress (first half, see [`Bandpass::step_start`]).
    partial: i64,
    phase: u8,
}

/// Index of the last detector slice (the J ramp).
const LAST_SLICE: u8 = 7;

/// Largest speed (Q16.16) the VIC's integer paths take: inputs are limited to `[0, 2²⁶)`
/// (the wire carries `[0, 2²⁵)`), so sums of up to 32 speeds fit `i32`.
const SPEED_LIMIT_Q16: i32 = (1 << 26) - 1;

/// A speed limited to `[0, SPEED_LIMIT_Q16]` (one `USAT` on the M4).
#[inline(always)]
const fn limit_speed(speed_q16: i32) -> i32 {
    if speed_q16 < 0 {
        0
    } else if speed_q16 > SPEED_LIMIT_Q16 {
        SPEED_LIMIT_Q16
    } else {
        speed_q16
    }
}

/// What a detector envelope sees of its band-pass: the first difference of its output
/// (Q16.16 rad/s per detector period). A speed ramp (the rotor accelerating through the
/// resonance) leaves a constant offset 2ζa/ω₀ in the band-pass output, different for the wide
/// and the selective band-pass, which would tilt the selectivity ratio; the difference removes
/// it (a second zero at DC) and scales a sinusoid at f by |1 − e^{−j2πf·T_d}|, the same for both
/// band-passes, so the ratio of the envelopes stays |H_sel(f)|/|H(f)|.
#[inline(always)]
const fn detector_input(bpf: &BiquadState) -> i32 {
    let [y0, y1] = bpf.outputs();
    y0.saturating_sub(y1)
}

impl VicState {
    /// Primed for constant speeds (Q16.16): filters at rest, level zero, J = 0. Prefer
    /// [`Vic::rest_state`], which also fills the decimation accumulator.
    pub const fn at_rest(gen_speed_q16: i32, accel_speed_q16: i32) -> Self {
        let w = limit_speed(gen_speed_q16);
        Self {
            bpf: BiquadState::at_rest(w, 0),
            bpf_sel: BiquadState::at_rest(w, 0),
            env: EnvelopeState::at_rest(),
            env_sel: EnvelopeState::at_rest(),
            selector: Selector {
                level: Level::Zero,
                periods_in_level: 0,
            },
            j_q8: 0,
            j_target_q8: 0,
            j_next_q8: 0,
            accel: LowpassState::at_rest(limit_speed(accel_speed_q16) << 4),
            inertia_band: BiquadState::at_rest(0, 0),
            inertia_y: 0,
            accel_diff_q20: 0,
            metric: 0,
            dec_sum: 0,
            dec_sample: w,
            partial: 0,
            phase: 0,
        }
    }

    /// Current level.
    pub const fn level(&self) -> Level {
        self.selector.level
    }
}

impl Vic {
    /// Detector units (mean |input| of the envelopes) per rad/s of generator-speed amplitude at
    /// the mode `center_hz`, detector rate `detector_rate_hz`: a sinusoid of amplitude A at f₀
    /// through the unity band-pass and the first difference has amplitude
    /// `A·2·sin(π·f₀/f_d)` and mean |·| = 2/π of that.
    pub(crate) fn detector_units_per_rad_s(center_hz: f64, detector_rate_hz: f64) -> f64 {
        let pi = core::f64::consts::PI;
        2.0 / pi * 2.0 * libm::sin(pi * center_hz / detector_rate_hz)
    }

    /// A state at rest for constant speeds (Q16.16), with the decimation accumulator filled
    /// with M copies of the generator speed so the first average is that speed.
    pub fn rest_state(&self, gen_speed_q16: i32, accel_speed_q16: i32) -> VicState {
        let mut s = VicState::default();
        self.prime(&mut s, gen_speed_q16, accel_speed_q16);
        s
    }

    /// Puts `s` at rest for constant speeds (Q16.16), in place (the same state as
    /// [`Vic::rest_state`], written field by field: no copy of a whole state on the periodic
    /// path's prime period).
    #[inline]
    pub fn prime(&self, s: &mut VicState, gen_speed_q16: i32, accel_speed_q16: i32) {
        let w = limit_speed(gen_speed_q16);
        s.bpf = BiquadState::at_rest(w, 0);
        s.bpf_sel = BiquadState::at_rest(w, 0);
        s.env = EnvelopeState::at_rest();
        s.env_sel = EnvelopeState::at_rest();
        s.selector = Selector {
            level: Level::Zero,
            periods_in_level: 0,
        };
        s.j_q8 = 0;
        s.j_target_q8 = 0;
        s.j_next_q8 = 0;
        s.accel = LowpassState::at_rest(limit_speed(accel_speed_q16) << 4);
        s.inertia_band = BiquadState::at_rest(0, 0);
        s.inertia_y = 0;
        s.accel_diff_q20 = 0;
        s.metric = 0;
        s.dec_sum = w << self.decimation_log2;
        s.dec_sample = w;
        s.partial = 0;
        s.phase = 0;
    }

    /// Current (ramped) virtual inertia per unit measured acceleration (Q16.16 N·m per rad/s²),
    /// from the state's J in the step's unit (`J·k·f_s`, Q24.8). Not on the periodic path.
    pub fn j_q16(&self, s: &VicState) -> i32 {
        let g = i64::from(self.accel_gain_q16).max(1);
        sat_i32((i64::from(s.j_q8).abs() << 24) / g)
    }

    /// The filtered acceleration of the last period (Q16.16 rad/s² of the measured speed):
    /// `k·f_s·(speed − low-passed speed)`. Not on the periodic path.
    pub fn accel_q16(&self, s: &VicState) -> i32 {
        mul_shift(s.accel_diff_q20, self.accel_gain_q16, 20)
    }

    /// The detector metric of the last gate slice as an amplitude of generator speed at the
    /// mode (Q16.16 rad/s; 0 when the selectivity gate rejected it). Not on the periodic path.
    pub fn metric_q16(&self, s: &VicState) -> i32 {
        mul_shift(s.metric, self.metric_to_rad_s_q16, SIGNAL_FRAC_BITS)
    }

    /// The speed (Q16.16) the acceleration estimate uses, from generator and rotor speed.
    #[inline]
    pub const fn accel_speed(&self, gen_speed_q16: i32, rotor_speed_q16: i32) -> i32 {
        match self.accel_source {
            AccelSource::Generator => gen_speed_q16,
            AccelSource::Rotor => rotor_speed_q16,
        }
    }

    /// Detector, level logic and J ramp, one slice per period (see the module docs); returns
    /// the level.
    ///
    /// Period `p` (mod M) runs slice `p`: 0 and 1 the wide band-pass in two halves (on the
    /// boxcar mean of the last M speeds), 2 the wide envelope, 3 and 4 the selective band-pass,
    /// 5 the selective envelope and both gates (the Campbell gate on this period's rotor
    /// speed), 6 level selection and the J ramp's next value, 7 the J ramp's step and the
    /// inertia band-pass; periods 8 … M − 1
    /// run none. With M < 8 the last period (M − 1) runs the remaining slices too, so every
    /// slice runs exactly once per M periods.
    #[inline]
    pub fn detect(&self, s: &mut VicState, gen_speed_q16: i32, rotor_speed_q16: i32) -> Level {
        let p = s.phase;
        let last = self.phase_mask;
        if p != last || last >= LAST_SLICE {
            self.slice(s, p, rotor_speed_q16);
        } else {
            self.slices_from(s, p, rotor_speed_q16);
        }
        s.dec_sum = s.dec_sum.wrapping_add(limit_speed(gen_speed_q16));
        s.phase = (p + 1) & last;
        s.selector.level
    }

    /// Slices `first ..= LAST_SLICE` (the last period of a decimation M < 8).
    #[cold]
    #[inline(never)]
    fn slices_from(&self, s: &mut VicState, first: u8, rotor_speed_q16: i32) {
        for k in first..=LAST_SLICE {
            self.slice(s, k, rotor_speed_q16);
        }
    }

    /// The Campbell gate: the rotor speed (Q16.16) lies in one of the bands where an
    /// excitation order meets the mode (four compares).
    #[inline(always)]
    const fn campbell_open(&self, rotor_speed_q16: i32) -> bool {
        let [[a0, b0], [a1, b1]] = self.campbell_q16;
        let w = rotor_speed_q16;
        (w >= a0 && w <= b0) || (w >= a1 && w <= b1)
    }

    /// One detector slice (see [`Vic::detect`]).
    #[inline(always)]
    fn slice(&self, s: &mut VicState, k: u8, rotor_speed_q16: i32) {
        match k {
            0 => {
                // Boxcar average of the last M speeds (power of two: a shift; each speed is
                // below 2²⁶ and M ≤ 32, so the sum fits i32).
                s.dec_sample = s.dec_sum >> self.decimation_log2;
                s.dec_sum = 0;
                s.partial = self.bpf.step_start(&s.bpf, s.dec_sample);
            }
            1 => {
                self.bpf.step_finish(&mut s.bpf, s.dec_sample, s.partial);
            }
            2 => {
                self.envelope
                    .step_mean_abs(&mut s.env, detector_input(&s.bpf));
            }
            3 => {
                s.partial = self.bpf_sel.step_start(&s.bpf_sel, s.dec_sample);
            }
            4 => {
                self.bpf_sel
                    .step_finish(&mut s.bpf_sel, s.dec_sample, s.partial);
            }
            5 => {
                let a_n = self
                    .envelope
                    .step_mean_abs(&mut s.env_sel, detector_input(&s.bpf_sel));
                let a_w = s.env.output();
                let selective = (i64::from(a_n) << SIGNAL_FRAC_BITS)
                    >= i64::from(self.min_sel_q16) * i64::from(a_w);
                let resonant = self.campbell_open(rotor_speed_q16);
                s.metric = if selective && resonant { a_w } else { 0 };
                if !resonant {
                    // Outside the resonance speeds the level drops at once (the J ramp keeps
                    // it bumpless); the level slice then holds Zero on the metric 0.
                    s.selector = s.selector.released();
                }
            }
            6 => {
                s.selector = s.selector.next(&self.band, s.metric);
                s.j_target_q8 = match s.selector.level {
                    Level::Zero => 0,
                    Level::Medium => self.j_medium_q8,
                    Level::High => self.j_high_q8,
                };
                // The J ramp's next value, applied in the last slice (which carries the inertia
                // band-pass, the heaviest slice: the ramp's arithmetic is moved out of it, its
                // effect stays where it was). max/min instead of `clamp` (no panic path).
                let lo = s.j_q8.saturating_sub(self.j_step_q8);
                let hi = s.j_q8.saturating_add(self.j_step_q8);
                s.j_next_q8 = s.j_target_q8.max(lo).min(hi);
            }
            LAST_SLICE => {
                s.j_q8 = s.j_next_q8;
                // The band limit of the inertia, on the last period's filtered acceleration
                // (Q12.20 in and out; |d| < 2³⁰, the difference inside saturates).
                if let Some(bp) = &self.inertia_band {
                    s.inertia_y = bp.step(&mut s.inertia_band, s.accel_diff_q20);
                }
            }
            _ => {}
        }
    }

    /// Filtered acceleration, as `speed − low-passed speed` (Q12.20 rad/s); the acceleration
    /// is `k·f_s` times it.
    ///
    /// With `z[n] = z[n−1] + k·(ω[n] − z[n−1])`, `a[n] = k·f_s·(ω[n] − z[n−1])` obeys
    /// `a[n] = a[n−1] + k·(f_s·(ω[n] − ω[n−1]) − a[n−1])`: exactly the low-passed difference
    /// quotient, without the `× f_s` of a raw derivative (`k·f_s` is folded into J). The speed
    /// is limited to `[0, 2²⁶)` (Q16.16, below 2¹⁰ rad/s) and filtered in Q12.20 (the filter is
    /// linear in any Q format; below 2³⁰, so the difference is exact in `i32`). The low-pass's
    /// floor in the difference (one Q20 LSB, 9.5e-7 rad/s) times `J·k·f_s` bounds the error of
    /// τ_comp: 0.21 N·m with the hub speed and J_high at 1 kHz (16× less than in Q16.16).
    #[inline]
    pub fn accel(&self, s: &mut VicState, speed_q16: i32) -> i32 {
        let w = limit_speed(speed_q16) << 4;
        let d = w - s.accel.output();
        self.accel_lp.step(&mut s.accel, w);
        s.accel_diff_q20 = d;
        d
    }

    /// One VIC step; returns τ_comp (Q16.16 N·m, generator side).
    #[inline]
    pub fn step(&self, s: &mut VicState, gen_speed_q16: i32, rotor_speed_q16: i32) -> i32 {
        self.detect(s, gen_speed_q16, rotor_speed_q16);
        let d = self.accel(s, self.accel_speed(gen_speed_q16, rotor_speed_q16));
        // The mode's part of the acceleration (the band-pass of the detector's last slice,
        // held), or the whole filtered acceleration without a band limit.
        let a = if self.inertia_band.is_some() {
            s.inertia_y
        } else {
            d
        };
        // Q24.8 · Q12.20 → Q16.16 (`>> 12`, rounded); |J| < 2³¹, |a| < 2³¹: below 2⁶². σ is
        // in J (stored as σ·J).
        mul_shift(s.j_q8, a, 12)
    }
}
