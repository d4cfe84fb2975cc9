//! The controller configuration as a TOML file ([`ConfigFile`]).

use crate::{
    ConfigFileError,
    number::{WideNumber, narrow_from_file, narrow_to_file, wide_from_file, wide_to_file},
};
use controller::{
    Config, Strategy,
    supervisor::CommLossAction,
    vic::{AccelSource, InertiaSign},
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The controller configuration file: every field of [`controller::Config`] with the same names
/// (units in the names), as TOML. Numbers are physical values; they convert to and from the
/// controller's fixed-point types exactly (see [`crate::number`]), so
/// `Config -> file -> Config` is `==`. Every key is required and unknown keys are errors.
///
/// ```
/// use controller::Config;
/// use controller_config::ConfigFile;
/// let text = ConfigFile::from_config(&Config::GRC).to_toml_string();
/// assert_eq!(ConfigFile::parse(&text).unwrap(), Config::GRC);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigFile {
    /// Control rate, Hz (100 – 10 000). Sets the node's period.
    pub control_rate_hz: u32,
    /// Active compensating controller.
    pub strategy: Strategy,
    /// Torque law.
    pub torque: TorqueSection,
    /// Stress damper controller.
    pub sdc: SdcSection,
    /// Virtual inertia controller.
    pub vic: VicSection,
    /// Supervisor.
    pub supervisor: SupervisorSection,
}

/// [`AccelSource`] in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AccelSourceName {
    /// Generator speed divided by the gear ratio.
    Generator,
    /// Measured rotor speed.
    Rotor,
}

/// [`InertiaSign`] in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InertiaSignName {
    /// `τ_comp = +J·α`.
    Add,
    /// `τ_comp = −J·α`.
    Remove,
}

/// [`CommLossAction`] in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CommLossActionName {
    /// Hold the last region-2 torque.
    Hold,
    /// Ramp to zero at the torque rate limit.
    RampToZero,
}

/// `[torque]`: [`controller::torque::TorqueLawConfig`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueSection {
    /// Cut-in generator speed, rad/s.
    pub cut_in_speed_rad_s: f64,
    /// k_opt, N·m·s²/rad² (generator side).
    pub k_opt_nm_s2_per_rad2: WideNumber,
    /// Rated torque, N·m.
    pub rated_torque_nm: f64,
    /// Lowest torque reference, N·m.
    pub min_torque_nm: f64,
    /// Highest torque reference, N·m.
    pub max_torque_nm: f64,
    /// Torque reference rate limit, N·m/s.
    pub max_rate_nm_per_s: WideNumber,
}

/// `[sdc]`: [`controller::sdc::SdcConfig`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SdcSection {
    /// Band-pass centre, Hz.
    pub center_hz: f64,
    /// Band-pass damping ratio.
    pub zeta: f64,
    /// Gain, N·m·s/rad.
    pub gain_nm_s_per_rad: f64,
}

/// `[vic]`: [`controller::vic::VicConfig`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VicSection {
    /// Detector band-pass centre, Hz.
    pub center_hz: f64,
    /// Detector band-pass damping ratio.
    pub zeta: f64,
    /// Selectivity band-pass damping ratio.
    pub selectivity_zeta: f64,
    /// Minimum selectivity ratio (0 – 1).
    pub min_selectivity: f64,
    /// Envelope low-pass corner, Hz.
    pub envelope_corner_hz: f64,
    /// Medium level on threshold, rad/s.
    pub medium_on_rad_s: f64,
    /// Medium level off threshold, rad/s.
    pub medium_off_rad_s: f64,
    /// High level on threshold, rad/s.
    pub high_on_rad_s: f64,
    /// High level off threshold, rad/s.
    pub high_off_rad_s: f64,
    /// Dwell before stepping up, s.
    pub dwell_up_s: f64,
    /// Dwell before stepping down, s.
    pub dwell_down_s: f64,
    /// J_high, kg·m².
    pub j_high_kg_m2: WideNumber,
    /// J ramp time, s.
    pub j_ramp_s: f64,
    /// Acceleration source.
    pub accel_source: AccelSourceName,
    /// With the generator source: rotor per generator acceleration / N (+1 rigid body).
    pub rotor_per_generator: f64,
    /// Acceleration low-pass corner, Hz.
    pub accel_corner_hz: f64,
    /// Damping ratio of the band-pass limiting the virtual inertia to the mode (0: none).
    pub inertia_band_zeta: f64,
    /// Per-revolution excitation orders of the Campbell gate (0 = unused).
    pub excitation_orders: [u8; 2],
    /// Relative half-width of the Campbell gate (0 disables it).
    pub campbell_half_width: f64,
    /// Sign of the virtual inertia.
    pub sign: InertiaSignName,
    /// Detector decimation M (1, 2, 4, … 32).
    pub detector_decimation: u32,
}

/// `[supervisor]`: [`controller::supervisor::SupervisorConfig`] (times in control periods).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupervisorSection {
    /// Valid measurements after (re)start before compensation is enabled, periods.
    pub startup_periods: u32,
    /// Periods without a valid measurement that declare communication loss.
    pub comm_loss_periods: u32,
    /// What the torque does during communication loss.
    pub comm_loss_action: CommLossActionName,
    /// Periods of communication loss that latch a fault (0: never).
    pub comm_loss_fault_periods: u32,
    /// Valid periods that end communication loss, periods.
    pub recovery_periods: u32,
    /// Overspeed trip, rad/s (generator).
    pub overspeed_rad_s: f64,
}

const HEADER: &str = "\
# Controller configuration (controller_config::ConfigFile): every field of controller::Config,
# physical units in the names. Numbers round to the nearest fixed-point step (Q16.16: 2^-16,
# Q32.32: 2^-32); the values written here convert back exactly.
";

impl ConfigFile {
    /// The file of a configuration (no validation; every value is written exactly).
    #[must_use]
    pub fn from_config(c: &Config) -> Self {
        let t = &c.torque;
        let s = &c.sdc;
        let v = &c.vic;
        let u = &c.supervisor;
        Self {
            control_rate_hz: c.control_rate_hz,
            strategy: c.strategy,
            torque: TorqueSection {
                cut_in_speed_rad_s: narrow_to_file(t.cut_in_speed_rad_s),
                k_opt_nm_s2_per_rad2: wide_to_file(t.k_opt_nm_s2_per_rad2),
                rated_torque_nm: narrow_to_file(t.rated_torque_nm),
                min_torque_nm: narrow_to_file(t.min_torque_nm),
                max_torque_nm: narrow_to_file(t.max_torque_nm),
                max_rate_nm_per_s: wide_to_file(t.max_rate_nm_per_s),
            },
            sdc: SdcSection {
                center_hz: narrow_to_file(s.center_hz),
                zeta: narrow_to_file(s.zeta),
                gain_nm_s_per_rad: narrow_to_file(s.gain_nm_s_per_rad),
            },
            vic: VicSection {
                center_hz: narrow_to_file(v.center_hz),
                zeta: narrow_to_file(v.zeta),
                selectivity_zeta: narrow_to_file(v.selectivity_zeta),
                min_selectivity: narrow_to_file(v.min_selectivity),
                envelope_corner_hz: narrow_to_file(v.envelope_corner_hz),
                medium_on_rad_s: narrow_to_file(v.medium_on_rad_s),
                medium_off_rad_s: narrow_to_file(v.medium_off_rad_s),
                high_on_rad_s: narrow_to_file(v.high_on_rad_s),
                high_off_rad_s: narrow_to_file(v.high_off_rad_s),
                dwell_up_s: narrow_to_file(v.dwell_up_s),
                dwell_down_s: narrow_to_file(v.dwell_down_s),
                j_high_kg_m2: wide_to_file(v.j_high_kg_m2),
                j_ramp_s: narrow_to_file(v.j_ramp_s),
                accel_source: match v.accel_source {
                    AccelSource::Generator => AccelSourceName::Generator,
                    AccelSource::Rotor => AccelSourceName::Rotor,
                },
                rotor_per_generator: narrow_to_file(v.rotor_per_generator),
                accel_corner_hz: narrow_to_file(v.accel_corner_hz),
                inertia_band_zeta: narrow_to_file(v.inertia_band_zeta),
                excitation_orders: v.excitation_orders,
                campbell_half_width: narrow_to_file(v.campbell_half_width),
                sign: match v.sign {
                    InertiaSign::Add => InertiaSignName::Add,
                    InertiaSign::Remove => InertiaSignName::Remove,
                },
                detector_decimation: v.detector_decimation,
            },
            supervisor: SupervisorSection {
                startup_periods: u.startup_periods,
                comm_loss_periods: u.comm_loss_periods,
                comm_loss_action: match u.comm_loss_action {
                    CommLossAction::Hold => CommLossActionName::Hold,
                    CommLossAction::RampToZero => CommLossActionName::RampToZero,
                },
                comm_loss_fault_periods: u.comm_loss_fault_periods,
                recovery_periods: u.recovery_periods,
                overspeed_rad_s: narrow_to_file(u.overspeed_rad_s),
            },
        }
    }

    /// The file's text: a comment header, then the TOML.
    #[must_use]
    pub fn to_toml_string(&self) -> String {
        // Serialising plain structs of numbers, strings and tables cannot fail in `toml`; the
        // fallback keeps this function total anyway.
        let body = toml::to_string(self).unwrap_or_else(|e| format!("# not serialisable: {e}\n"));
        format!("{HEADER}\n{body}")
    }

    /// The configuration this file describes, converted but not yet validated.
    ///
    /// Fields of [`Config`] that the file does not carry (none today) keep their
    /// [`Config::GRC`] values.
    ///
    /// # Errors
    /// [`ConfigFileError::Value`] naming the field when a number does not fit its type.
    pub fn to_config(&self) -> Result<Config, ConfigFileError> {
        let mut c = Config::GRC;
        c.control_rate_hz = self.control_rate_hz;
        c.strategy = self.strategy;
        let t = &self.torque;
        c.torque.cut_in_speed_rad_s =
            narrow_from_file(t.cut_in_speed_rad_s, "torque.cut_in_speed_rad_s")?;
        c.torque.k_opt_nm_s2_per_rad2 =
            wide_from_file(&t.k_opt_nm_s2_per_rad2, "torque.k_opt_nm_s2_per_rad2")?;
        c.torque.rated_torque_nm = narrow_from_file(t.rated_torque_nm, "torque.rated_torque_nm")?;
        c.torque.min_torque_nm = narrow_from_file(t.min_torque_nm, "torque.min_torque_nm")?;
        c.torque.max_torque_nm = narrow_from_file(t.max_torque_nm, "torque.max_torque_nm")?;
        c.torque.max_rate_nm_per_s =
            wide_from_file(&t.max_rate_nm_per_s, "torque.max_rate_nm_per_s")?;
        let s = &self.sdc;
        c.sdc.center_hz = narrow_from_file(s.center_hz, "sdc.center_hz")?;
        c.sdc.zeta = narrow_from_file(s.zeta, "sdc.zeta")?;
        c.sdc.gain_nm_s_per_rad = narrow_from_file(s.gain_nm_s_per_rad, "sdc.gain_nm_s_per_rad")?;
        let v = &self.vic;
        c.vic.center_hz = narrow_from_file(v.center_hz, "vic.center_hz")?;
        c.vic.zeta = narrow_from_file(v.zeta, "vic.zeta")?;
        c.vic.selectivity_zeta = narrow_from_file(v.selectivity_zeta, "vic.selectivity_zeta")?;
        c.vic.min_selectivity = narrow_from_file(v.min_selectivity, "vic.min_selectivity")?;
        c.vic.envelope_corner_hz =
            narrow_from_file(v.envelope_corner_hz, "vic.envelope_corner_hz")?;
        c.vic.medium_on_rad_s = narrow_from_file(v.medium_on_rad_s, "vic.medium_on_rad_s")?;
        c.vic.medium_off_rad_s = narrow_from_file(v.medium_off_rad_s, "vic.medium_off_rad_s")?;
        c.vic.high_on_rad_s = narrow_from_file(v.high_on_rad_s, "vic.high_on_rad_s")?;
        c.vic.high_off_rad_s = narrow_from_file(v.high_off_rad_s, "vic.high_off_rad_s")?;
        c.vic.dwell_up_s = narrow_from_file(v.dwell_up_s, "vic.dwell_up_s")?;
        c.vic.dwell_down_s = narrow_from_file(v.dwell_down_s, "vic.dwell_down_s")?;
        c.vic.j_high_kg_m2 = wide_from_file(&v.j_high_kg_m2, "vic.j_high_kg_m2")?;
        c.vic.j_ramp_s = narrow_from_file(v.j_ramp_s, "vic.j_ramp_s")?;
        c.vic.accel_source = match v.accel_source {
            AccelSourceName::Generator => AccelSource::Generator,
            AccelSourceName::Rotor => AccelSource::Rotor,
        };
        c.vic.rotor_per_generator =
            narrow_from_file(v.rotor_per_generator, "vic.rotor_per_generator")?;
        c.vic.accel_corner_hz = narrow_from_file(v.accel_corner_hz, "vic.accel_corner_hz")?;
        c.vic.inertia_band_zeta = narrow_from_file(v.inertia_band_zeta, "vic.inertia_band_zeta")?;
        c.vic.excitation_orders = v.excitation_orders;
        c.vic.campbell_half_width =
            narrow_from_file(v.campbell_half_width, "vic.campbell_half_width")?;
        c.vic.sign = match v.sign {
            InertiaSignName::Add => InertiaSign::Add,
            InertiaSignName::Remove => InertiaSign::Remove,
        };
        c.vic.detector_decimation = v.detector_decimation;
        let u = &self.supervisor;
        c.supervisor.startup_periods = u.startup_periods;
        c.supervisor.comm_loss_periods = u.comm_loss_periods;
        c.supervisor.comm_loss_action = match u.comm_loss_action {
            CommLossActionName::Hold => CommLossAction::Hold,
            CommLossActionName::RampToZero => CommLossAction::RampToZero,
        };
        c.supervisor.comm_loss_fault_periods = u.comm_loss_fault_periods;
        c.supervisor.recovery_periods = u.recovery_periods;
        c.supervisor.overspeed_rad_s =
            narrow_from_file(u.overspeed_rad_s, "supervisor.overspeed_rad_s")?;
        Ok(c)
    }

    /// Parses and validates a configuration file's text.
    ///
    /// # Errors
    /// [`ConfigFileError::Syntax`] (bad TOML, unknown/missing key, wrong type: names the key),
    /// [`ConfigFileError::Value`] (number outside its fixed-point type) or
    /// [`ConfigFileError::Invalid`] (the controller's own validation, naming the field).
    pub fn parse(text: &str) -> Result<Config, ConfigFileError> {
        let file: Self =
            toml::from_str(text).map_err(|e| ConfigFileError::Syntax(e.to_string()))?;
        let config = file.to_config()?;
        config.try_build()?;
        Ok(config)
    }

    /// Reads, parses and validates a configuration file.
    ///
    /// # Errors
    /// [`ConfigFileError::Io`] when the file cannot be read, else as [`ConfigFile::parse`].
    pub fn load(path: &Path) -> Result<Config, ConfigFileError> {
        let text = std::fs::read_to_string(path).map_err(|error| ConfigFileError::Io {
            path: path.to_owned(),
            error,
        })?;
        Self::parse(&text)
    }
}
