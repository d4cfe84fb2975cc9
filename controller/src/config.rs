//! Validated controller configuration and the `const` GRC default.

use crate::strategy::Strategy;
use crate::{
    ConfigError,
    error::{inconsistent, range},
    filter::Bandpass,
    grc,
    q::{MAX_GEN_SPEED_Q16, SIGNAL_FRAC_BITS, f64_to_q},
    sdc::{Sdc, SdcConfig},
    supervisor::{CommLossAction, SupervisorConfig, SupervisorSettings},
    torque::{TorqueLaw, TorqueLawConfig},
    vic::{AccelSource, InertiaSign, Vic, VicConfig},
};
use fixed::types::{I16F16, I32F32};

/// Lowest allowed control rate, Hz.
pub const MIN_CONTROL_RATE_HZ: u32 = 100;
/// Highest allowed control rate, Hz.
pub const MAX_CONTROL_RATE_HZ: u32 = 10_000;
/// Largest torque magnitude the protocol carries (i16 at 0.5 N·m), N·m.
pub const PROTOCOL_TORQUE_LIMIT_NM: f64 = 16_383.5;

/// Complete controller configuration (SI units, `fixed` types). Validate with
/// [`Config::try_build`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// Control rate, Hz (100 – 10 000; default 1000).
    pub control_rate_hz: u32,
    /// Active compensating controller.
    pub strategy: Strategy,
    /// Torque law.
    pub torque: TorqueLawConfig,
    /// SDC.
    pub sdc: SdcConfig,
    /// VIC.
    pub vic: VicConfig,
    /// Supervisor.
    pub supervisor: SupervisorConfig,
}

/// Validated integer coefficients of every block, built once from a [`Config`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Coefficients {
    /// Control rate, Hz.
    pub control_rate_hz: u32,
    /// Active strategy.
    pub strategy: Strategy,
    /// Torque law.
    pub torque: TorqueLaw,
    /// SDC.
    pub sdc: Sdc,
    /// VIC.
    pub vic: Vic,
    /// Supervisor settings (already integer).
    pub supervisor: SupervisorSettings,
}

const fn q32(v: f64) -> I32F32 {
    #[allow(clippy::cast_possible_truncation)]
    I32F32::from_bits((v * 4_294_967_296.0) as i64)
}

/// J_high: 0.15 % of the total effective inertia (paper), kg·m², generator-side torque per rotor
/// acceleration. **Published** ratio × **derived/assumed** J_tot (see [`grc`]).
pub const GRC_J_HIGH_KG_M2: f64 = 0.0015 * grc::TOTAL_INERTIA_LSS_KG_M2;

impl Config {
    /// The GRC 750 kW default: 1 kHz, VIC, numbers from [`grc`] and the tuning note in the
    /// crate README.
    ///
    /// ```
    /// let c = controller::Config::GRC.try_build().unwrap();
    /// assert_eq!(c.control_rate_hz, 1000);
    /// ```
    pub const GRC: Self = Self {
        control_rate_hz: 1000,
        strategy: Strategy::Vic,
        torque: TorqueLawConfig {
            cut_in_speed_rad_s: I16F16::lit("60"),
            k_opt_nm_s2_per_rad2: q32(grc::K_OPT_GEN),
            rated_torque_nm: I16F16::lit("3000"),
            min_torque_nm: I16F16::lit("-300"),
            max_torque_nm: I16F16::lit("3300"),
            max_rate_nm_per_s: I32F32::lit("30000"),
        },
        sdc: SdcConfig {
            center_hz: I16F16::lit("2.24"),
            zeta: I16F16::lit("0.25"),
            // Tuned equal to the shipped VIC on the sweep's 2.2 Hz step (Fig. 15c: both cut
            // its steady peak-to-peak by the same 76–77 %), by
            // `plant_emulator::tuning::sdc_gain_equal_to_vic`; the acceptance test
            // `sdc_gain_is_tuned_equal_to_the_vic` re-runs it and fails when this is stale.
            gain_nm_s_per_rad: I16F16::lit("107.5"),
        },
        vic: VicConfig {
            center_hz: I16F16::lit("2.24"),
            zeta: I16F16::lit("0.25"),
            // The paper's (7) as printed, τ_comp = −J·α_rot with the hub (rotor) acceleration,
            // J_high = 0.15 % of J_tot (controller README: stable, first mode down, damping
            // up), acting only on the mode's part of the acceleration (unity band-pass at the
            // mode, ζ 0.6, at the detector rate, after a 5.5 Hz low-pass): the rigid body and
            // the hub-speed wire steps see almost none of it. The detector counts only while
            // 3P or 6P of the measured rotor speed is within ±8 % of the mode (Campbell gate)
            // and the narrow envelope (ζ_sel 0.1) is at least 0.85 of the wide one, with a
            // 0.4 s dwell before stepping up. On at 0.09 rad/s of generator speed at the mode:
            // above the 6P response alone (≤ 0.068 rad/s at 23.5 rpm), below the resonant
            // levels (0.10 dwell, 0.117 const9 crossing). Figures: `cargo run --profile test
            // -p plant-emulator --example vic_explore` (crate README, "VIC detector").
            selectivity_zeta: I16F16::lit("0.1"),
            min_selectivity: I16F16::lit("0.85"),
            envelope_corner_hz: I16F16::lit("1.0"),
            medium_on_rad_s: I16F16::lit("0.09"),
            medium_off_rad_s: I16F16::lit("0.03"),
            high_on_rad_s: I16F16::lit("0.09"),
            high_off_rad_s: I16F16::lit("0.04"),
            dwell_up_s: I16F16::lit("0.4"),
            dwell_down_s: I16F16::lit("10.0"),
            j_high_kg_m2: q32(GRC_J_HIGH_KG_M2),
            j_ramp_s: I16F16::lit("1.0"),
            accel_source: AccelSource::Rotor,
            rotor_per_generator: I16F16::lit("1"),
            accel_corner_hz: I16F16::lit("5.5"),
            inertia_band_zeta: I16F16::lit("0.6"),
            excitation_orders: [3, 6],
            campbell_half_width: I16F16::lit("0.08"),
            sign: InertiaSign::Remove,
            detector_decimation: 8,
        },
        supervisor: SupervisorConfig {
            startup_periods: 2000,
            comm_loss_periods: 10,
            comm_loss_action: CommLossAction::Hold,
            comm_loss_fault_periods: 2000,
            recovery_periods: 10,
            // 1.2 × the rated generator speed (30.6 rpm × 81.4907 ≈ 261 rad/s): derived.
            overspeed_rad_s: I16F16::lit("313"),
        },
    };

    /// This configuration at another control rate, with the VIC detector decimation set to the
    /// largest of 8, 4, 2, 1 that keeps the detector rate at or above 20·`vic.center_hz`
    /// (an explicit choice made here, not by validation; `try_build` still checks everything).
    ///
    /// ```
    /// let c = controller::Config::GRC.at_rate(250);
    /// assert_eq!((c.control_rate_hz, c.vic.detector_decimation), (250, 4));
    /// assert!(c.try_build().is_ok());
    /// ```
    #[must_use]
    pub fn at_rate(mut self, control_rate_hz: u32) -> Self {
        self.control_rate_hz = control_rate_hz;
        let min_rate = 20.0 * self.vic.center_hz.to_num::<f64>();
        let mut m = 8;
        while m > 1 && f64::from(control_rate_hz) / f64::from(m) < min_rate {
            m /= 2;
        }
        self.vic.detector_decimation = m;
        self
    }

    /// Validates every field and builds the integer coefficients. Never clamps silently: any
    /// value outside its range is an error naming the field.
    pub fn try_build(&self) -> Result<Coefficients, ConfigError> {
        if !(MIN_CONTROL_RATE_HZ..=MAX_CONTROL_RATE_HZ).contains(&self.control_rate_hz) {
            return Err(range("control_rate_hz", "must be 100..=10000 Hz"));
        }
        let fs = f64::from(self.control_rate_hz);
        Ok(Coefficients {
            control_rate_hz: self.control_rate_hz,
            strategy: self.strategy,
            torque: build_torque(&self.torque, fs)?,
            sdc: build_sdc(&self.sdc, fs)?,
            vic: self.vic.try_build(self.control_rate_hz)?,
            supervisor: self.supervisor.try_build()?,
        })
    }
}

pub(crate) fn q16(v: f64, field: &'static str) -> Result<i32, ConfigError> {
    f64_to_q(v, SIGNAL_FRAC_BITS).ok_or(ConfigError::CoefficientRange { field })
}

fn build_torque(c: &TorqueLawConfig, fs: f64) -> Result<TorqueLaw, ConfigError> {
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

pub(crate) fn check_filter(
    center: f64,
    zeta: f64,
    fs: f64,
    f_center: &'static str,
    f_zeta: &'static str,
) -> Result<(), ConfigError> {
    if !(0.1..=fs / 20.0).contains(&center) {
        return Err(range(f_center, "must be in [0.1 Hz, control_rate_hz/20]"));
    }
    if !(0.01..=2.0).contains(&zeta) {
        return Err(range(f_zeta, "must be in [0.01, 2]"));
    }
    Ok(())
}

fn build_sdc(c: &SdcConfig, fs: f64) -> Result<Sdc, ConfigError> {
    let f0 = c.center_hz.to_num::<f64>();
    let zeta = c.zeta.to_num::<f64>();
    check_filter(f0, zeta, fs, "sdc.center_hz", "sdc.zeta")?;
    let bpf = Bandpass::new(f0, zeta, fs).ok_or(ConfigError::CoefficientRange {
        field: "sdc.center_hz",
    })?;
    Ok(Sdc {
        bpf,
        gain_q16: c.gain_nm_s_per_rad.to_bits(),
    })
}

pub(crate) fn seconds_to_periods(
    s: I16F16,
    rate_hz: f64,
    field: &'static str,
) -> Result<u32, ConfigError> {
    let v = s.to_num::<f64>();
    if !(0.0..=3600.0).contains(&v) {
        return Err(range(field, "must be in [0, 3600] s"));
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Ok(libm::round(v * rate_hz) as u32)
}
