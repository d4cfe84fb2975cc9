//! Validated controller configuration and the `const` GRC default.

use crate::strategy::Strategy;
use crate::{
    ConfigError,
    envelope::Envelope,
    error::{inconsistent, range},
    filter::{Bandpass, Lowpass},
    grc,
    hysteresis::Band,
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
            gain_nm_s_per_rad: I16F16::lit("151.6"),
        },
        vic: VicConfig {
            center_hz: I16F16::lit("2.24"),
            zeta: I16F16::lit("0.25"),
            // Closed-loop tuning (`cargo test --release -p plant-emulator --test
            // closed_loop_acceptance -- --nocapture`): the paper's (7) as printed, τ_comp =
            // −J·α_rot with the hub (rotor) acceleration, J_high = 0.15 % of J_tot. With this
            // convention the VIC damps the mode (stable, mode 2.24 → 2.10 Hz at J_high, ζ up,
            // controller README) and engaging it off the mode does not raise the load, so the
            // selectivity gate only needs to reject far-off excitation (ζ_sel = 0.2) and the
            // detector may engage early: 1 Hz envelope (at the detector rate), 1 s J ramp.
            // Thresholds: on 0.06 rad/s, off 0.005 / 0.012 rad/s, 45 s down dwell.
            selectivity_zeta: I16F16::lit("0.2"),
            min_selectivity: I16F16::lit("0.85"),
            envelope_corner_hz: I16F16::lit("1.0"),
            medium_on_rad_s: I16F16::lit("0.06"),
            medium_off_rad_s: I16F16::lit("0.005"),
            high_on_rad_s: I16F16::lit("0.06"),
            high_off_rad_s: I16F16::lit("0.012"),
            dwell_up_s: I16F16::lit("0.2"),
            dwell_down_s: I16F16::lit("45.0"),
            j_high_kg_m2: q32(GRC_J_HIGH_KG_M2),
            j_ramp_s: I16F16::lit("1.0"),
            accel_source: AccelSource::Rotor,
            accel_corner_hz: I16F16::lit("20"),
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
            vic: build_vic(&self.vic, self.control_rate_hz)?,
            supervisor: self.supervisor.try_build()?,
        })
    }
}

fn q16(v: f64, field: &'static str) -> Result<i32, ConfigError> {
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

fn check_filter(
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

fn seconds_to_periods(s: I16F16, rate_hz: f64, field: &'static str) -> Result<u32, ConfigError> {
    let v = s.to_num::<f64>();
    if !(0.0..=3600.0).contains(&v) {
        return Err(range(field, "must be in [0, 3600] s"));
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Ok(libm::round(v * rate_hz) as u32)
}

fn build_vic(c: &VicConfig, rate_hz: u32) -> Result<Vic, ConfigError> {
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
    let (m_on, m_off, h_on, h_off) = (
        c.medium_on_rad_s,
        c.medium_off_rad_s,
        c.high_on_rad_s,
        c.high_off_rad_s,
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
    // Thresholds (amplitude of generator speed at the mode, rad/s) in detector units (mean |Δy|
    // of the differenced band-pass output, see `Vic::detector_units_per_rad_s`).
    let units = Vic::detector_units_per_rad_s(f0, fs_det);
    let to_units = |v: I16F16, field: &'static str| q16(v.to_num::<f64>() * units, field);
    let band = Band {
        medium_on: to_units(m_on, "vic.medium_on_rad_s")?,
        medium_off: to_units(m_off, "vic.medium_off_rad_s")?,
        high_on: to_units(h_on, "vic.high_on_rad_s")?,
        high_off: to_units(h_off, "vic.high_off_rad_s")?,
        dwell_up_periods: seconds_to_periods(c.dwell_up_s, fs_det, "vic.dwell_up_s")?,
        dwell_down_periods: seconds_to_periods(c.dwell_down_s, fs_det, "vic.dwell_down_s")?,
    };
    let j = c.j_high_kg_m2.to_num::<f64>();
    if !(0.0..=1.0e6).contains(&j) {
        return Err(range("vic.j_high_kg_m2", "must be in [0, 1e6] kg·m²"));
    }
    let j_per_measured = match c.accel_source {
        AccelSource::Generator => j / grc::GEAR_RATIO,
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
    // τ_comp = J·a with a = k·f_s·(ω − z) (`Vic::accel`): J is kept as J·k·f_s in Q24.8, from
    // the quantised k so the product is exactly the low-passed difference quotient.
    let accel_gain = accel_lp.k_f64() * fs;
    let j_gain = j_per_measured * accel_gain;
    let j_high_q8 = f64_to_q(j_gain, 8).ok_or(ConfigError::CoefficientRange {
        field: "vic.j_high_kg_m2",
    })?;
    // The ramp runs once per detector period (slice 7 of `Vic::detect`).
    let j_step_q8 = f64_to_q(j_gain / (ramp * fs_det), 8)
        .ok_or(ConfigError::CoefficientRange {
            field: "vic.j_ramp_s",
        })?
        .max(i32::from(j_high_q8 > 0));
    let accel_gain_q16 = q16(accel_gain, "vic.accel_corner_hz")?;
    // The sign σ is folded into J (σ·J; the ramp and the levels are symmetric in it).
    let (j_high_q8, j_step_q8) = match c.sign {
        InertiaSign::Add => (j_high_q8, j_step_q8),
        InertiaSign::Remove => (-j_high_q8, j_step_q8),
    };
    // The envelopes run at the detector rate.
    let envelope =
        Envelope::new(env_fc, fs_det).ok_or(range("vic.envelope_corner_hz", "below resolution"))?;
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
        decimation_log2: m.trailing_zeros(),
        #[allow(clippy::cast_possible_truncation)]
        phase_mask: (m - 1) as u8,
    })
}
