//! Why a DISCON call failed: every variant names the avrSWAP record or file at fault.

use controller_config::ConfigFileError;
use std::fmt;

/// A rejected DISCON call. The library returns it as `aviFAIL = -1` with this message in
/// `avcMSG`, and writes a finite torque demand (the last one) all the same.
#[derive(Debug)]
#[non_exhaustive]
pub enum DisconError {
    /// `accINFILE` is empty or not UTF-8.
    InfileName,
    /// The controller configuration file named by `accINFILE` could not be read, parsed or
    /// validated (the message names the path, the key or the field).
    Infile {
        /// The path as given.
        path: String,
        /// Why.
        error: ConfigFileError,
    },
    /// A time step (status 1) or final call before a successful first call (status 0).
    NotInitialised {
        /// avrSWAP(1).
        status: f32,
    },
    /// avrSWAP(1) is not a status this library handles.
    Status {
        /// avrSWAP(1).
        status: f32,
    },
    /// avrSWAP(3), the call period, differs from the configured control period.
    CommInterval {
        /// avrSWAP(3), s.
        got_s: f32,
        /// `1 / control_rate_hz` of the configuration, s.
        expected_s: f64,
        /// `control_rate_hz` of the configuration.
        control_rate_hz: u32,
    },
    /// avrSWAP(2) does not advance by one control period per time step.
    Time {
        /// avrSWAP(2), s.
        got_s: f32,
        /// Time of the first time step plus one period per call since, s.
        expected_s: f64,
        /// The control period, s.
        period_s: f64,
    },
    /// A measurement is NaN, infinite or outside the range the protocol carries.
    Measurement {
        /// Record number.
        record: usize,
        /// What it is (`generator speed`).
        name: &'static str,
        /// The value.
        value: f32,
        /// Lowest accepted value.
        min: f64,
        /// Highest accepted value.
        max: f64,
        /// Unit of the value.
        unit: &'static str,
    },
    /// A panic inside the library, caught at the FFI boundary (a defect: please report it).
    Panic(String),
}

impl fmt::Display for DisconError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InfileName => write!(
                f,
                "accINFILE is empty or not UTF-8: name the controller config file (TOML) there \
                 (ServoDyn: DLL_InFile)"
            ),
            Self::Infile { path, error } => write!(f, "accINFILE `{path}`: {error}"),
            Self::NotInitialised { status } => write!(
                f,
                "avrSWAP(1) = {status} before a successful first call (avrSWAP(1) = 0)"
            ),
            Self::Status { status } => write!(
                f,
                "avrSWAP(1) = {status}: status not supported (0 first call, 1 time step, \
                 -1 final call)"
            ),
            Self::CommInterval {
                got_s,
                expected_s,
                control_rate_hz,
            } => write!(
                f,
                "avrSWAP(3) communication interval = {got_s} s, but the config's \
                 control_rate_hz = {control_rate_hz} needs {expected_s} s: call the library at \
                 the configured control rate (ServoDyn: DLL_DT) or change control_rate_hz"
            ),
            Self::Time {
                got_s,
                expected_s,
                period_s,
            } => write!(
                f,
                "avrSWAP(2) time = {got_s} s, expected {expected_s} s (one call per control \
                 period of {period_s} s)"
            ),
            Self::Measurement {
                record,
                name,
                value,
                min,
                max,
                unit,
            } => write!(
                f,
                "avrSWAP({record}) {name} = {value} {unit}: must be a finite value in \
                 {min}..={max} {unit}"
            ),
            Self::Panic(what) => write!(f, "internal error (panic caught): {what}"),
        }
    }
}

impl std::error::Error for DisconError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Infile { error, .. } => Some(error),
            _ => None,
        }
    }
}
