//! Scenario files: what to run (wind, initial rotor speed, duration, plant model, generator
//! model, controller period, seed, metric windows), in TOML.
//!
//! Unknown fields are rejected and every bad value is a [`ScenarioError`] naming the field.
//! Shipped scenarios live in `plant-emulator/scenarios/` (the paper's three tests):
//!
//! ```toml
//! name = "const9"
//! description = "constant 9 m/s from 22.1 rpm through the 6P resonance"
//! duration_s = 60.0
//! seed = 1
//!
//! [wind]
//! kind = "constant"
//! speed_m_s = 9.0
//!
//! [initial]
//! rotor_speed_rpm = 22.1
//!
//! [plant]
//! model = "high_order"      # or "two_mass"
//! generator = "dfig"        # or "torque_lag"
//! physics_rate_hz = 10000
//!
//! [controller]
//! rate_hz = 1000
//! ```

use crate::{
    PlantParams,
    metrics::{Window, sweep_windows},
    model::generator::GeneratorKind,
    params::{DrivetrainKind, ParamsError},
    wind::{WindError, WindParams, WindSource},
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A rejected number as a user reads it: plain for ordinary magnitudes, in exponent form
/// when plain digits would run to hundreds of characters (`1e300`, `1e-30`).
fn shown(v: f64) -> String {
    if v != 0.0 && !(1e-6..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown field or a field of the wrong type (the message
    /// names the field and the line).
    #[error("scenario {path}: {message}")]
    Parse {
        /// The file (or `<string>`).
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A field has a value outside its range.
    #[error("scenario field `{field}` {reason}, got {}", shown(*.value))]
    Invalid {
        /// Dotted field path, e.g. `initial.rotor_speed_rpm`.
        field: &'static str,
        /// What is required.
        reason: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The name is not a safe file stem (it names the output files, so it must not be empty,
    /// contain a path separator, start with a dot or be longer than [`MAX_NAME_LEN`]).
    #[error("scenario field `name` {reason}, got {name:?}")]
    Name {
        /// The rejected name.
        name: String,
        /// What is required.
        reason: &'static str,
    },
    /// The wind section is invalid.
    #[error("scenario field `wind`: {0}")]
    Wind(#[from] WindError),
    /// The plant parameter file is invalid.
    #[error("plant parameters: {0}")]
    Params(#[from] ParamsError),
}

/// Initial conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Rotor speed at t = 0, rpm (the drivetrain starts at this speed with the torque law's
    /// torque on the generator and the wind's aerodynamic torque on the rotor, twisted at the
    /// quasi-static solution for the two: `PlantModel::quasi_static_state`).
    pub rotor_speed_rpm: f64,
}

/// Plant choices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// Parameter file, relative to the scenario file; default: the shipped `grc750.toml`.
    #[serde(default)]
    pub params: Option<PathBuf>,
    /// Drivetrain model; default: the parameter file's choice.
    #[serde(default)]
    pub model: Option<DrivetrainKind>,
    /// Generator model; default: the parameter file's choice.
    #[serde(default)]
    pub generator: Option<GeneratorKind>,
    /// Physics tick rate, Hz (default 10 000). Must be a whole multiple of the control rate.
    #[serde(default = "default_physics_rate_hz")]
    pub physics_rate_hz: u32,
}

impl Default for PlantSection {
    fn default() -> Self {
        Self {
            params: None,
            model: None,
            generator: None,
            physics_rate_hz: default_physics_rate_hz(),
        }
    }
}

fn default_physics_rate_hz() -> u32 {
    10_000
}

/// Controller choices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Control rate, Hz (default 1000; the controller accepts 100 – 10 000).
    #[serde(default = "default_control_rate_hz")]
    pub rate_hz: u32,
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            rate_hz: default_control_rate_hz(),
        }
    }
}

fn default_control_rate_hz() -> u32 {
    1000
}

/// One explicitly named metric window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowSpec {
    /// Name shown in tables.
    pub label: String,
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Start of the steady part, s (default: `start_s`).
    #[serde(default)]
    pub steady_start_s: Option<f64>,
}

/// Metric and output settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSection {
    /// Drivetrain mode for the spectral band, Hz (default 2.24, the paper's first
    /// eigenfrequency).
    #[serde(default = "default_mode_hz")]
    pub mode_hz: f64,
    /// Steady part of each sweep step: its last `steady_s` seconds (default 30).
    #[serde(default = "default_steady_s")]
    pub steady_s: f64,
    /// Extra windows (a sweep also gets one window per frequency step automatically).
    #[serde(default)]
    pub windows: Vec<WindowSpec>,
    /// CSV output rate, Hz (default 100; must divide the control rate).
    #[serde(default = "default_output_rate_hz")]
    pub output_rate_hz: u32,
}

impl Default for MetricsSection {
    fn default() -> Self {
        Self {
            mode_hz: default_mode_hz(),
            steady_s: default_steady_s(),
            windows: Vec::new(),
            output_rate_hz: default_output_rate_hz(),
        }
    }
}

fn default_mode_hz() -> f64 {
    2.24
}
fn default_steady_s() -> f64 {
    30.0
}
fn default_output_rate_hz() -> u32 {
    100
}

/// A scenario as written in its file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used for output file names).
    pub name: String,
    /// What the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Seed of every random element (turbulent wind); default 0.
    #[serde(default)]
    pub seed: u64,
    /// Wind input.
    pub wind: WindParams,
    /// Initial conditions.
    pub initial: Initial,
    /// Plant choices.
    #[serde(default)]
    pub plant: PlantSection,
    /// Controller choices.
    #[serde(default)]
    pub controller: ControllerSection,
    /// Metric windows and outputs.
    #[serde(default)]
    pub metrics: MetricsSection,
    /// Speed sensors between the plant and the measurement frame (default ideal).
    #[serde(default)]
    pub sensors: crate::sensors::SensorsParams,
    /// Directory the file was read from (relative paths start here); not part of the file.
    #[serde(skip)]
    pub base_dir: PathBuf,
}

/// Longest scenario name, bytes.
pub const MAX_NAME_LEN: usize = 64;

/// Longest simulated time, s: one hour (the paper's longest test, the sweep, is 570 s).
pub const MAX_DURATION_S: f64 = 3600.0;

/// Most control periods of one run (`duration_s × controller.rate_hz`): the trace is held in
/// memory, about 100 B per period, so this bounds a run at about 360 MB.
pub const MAX_PERIODS: f64 = 3_600_000.0;

/// Checks that `name` is a safe file stem: 1 ..= [`MAX_NAME_LEN`] bytes of ASCII letters,
/// digits, `_`, `-` and `.`, not starting with `.` (so no `..`, no hidden file, no path).
///
/// ```
/// use plant_emulator::scenario::check_name;
/// assert!(check_name("const9").is_ok());
/// assert!(check_name("../../x").is_err());
/// assert!(check_name("/tmp/x").is_err());
/// assert!(check_name("").is_err());
/// ```
///
/// # Errors
/// [`ScenarioError::Name`] saying what is wrong.
pub fn check_name(name: &str) -> Result<(), ScenarioError> {
    let fail = |reason| {
        Err(ScenarioError::Name {
            name: name.to_owned(),
            reason,
        })
    };
    if name.is_empty() {
        return fail("must not be empty");
    }
    if name.len() > MAX_NAME_LEN {
        return fail("must be at most 64 bytes");
    }
    if name.starts_with('.') {
        return fail("must not start with `.`");
    }
    if !name
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
    {
        return fail("may hold only ASCII letters, digits, `_`, `-` and `.` (it names files)");
    }
    Ok(())
}

fn invalid(field: &'static str, reason: &'static str, value: f64) -> ScenarioError {
    ScenarioError::Invalid {
        field,
        reason,
        value,
    }
}

fn require(
    ok: bool,
    field: &'static str,
    reason: &'static str,
    value: f64,
) -> Result<(), ScenarioError> {
    if ok {
        Ok(())
    } else {
        Err(invalid(field, reason, value))
    }
}

impl Scenario {
    /// Parse and validate scenario text; relative paths resolve against `base_dir`.
    pub fn from_toml_str(text: &str, base_dir: &Path) -> Result<Self, ScenarioError> {
        Self::parse(text, base_dir, Path::new("<string>"))
    }

    /// Read, parse and validate a scenario file.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_owned(),
            source,
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, base, path)
    }

    fn parse(text: &str, base_dir: &Path, path: &Path) -> Result<Self, ScenarioError> {
        let mut s: Self = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        s.base_dir = base_dir.to_owned();
        s.validate()?;
        Ok(s)
    }

    /// Check every field's range (also after a CLI override).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_name(&self.name)?;
        let d = self.duration_s;
        require(
            d.is_finite() && d > 0.0 && d <= MAX_DURATION_S,
            "duration_s",
            "must be in (0, 3600] s",
            d,
        )?;
        let w = self.initial.rotor_speed_rpm;
        require(
            w.is_finite() && w > 0.0 && w < 100.0,
            "initial.rotor_speed_rpm",
            "must be in (0, 100) rpm",
            w,
        )?;
        let c = self.controller.rate_hz;
        require(
            (100..=10_000).contains(&c),
            "controller.rate_hz",
            "must be 100..=10000 Hz",
            f64::from(c),
        )?;
        require(
            d * f64::from(c) <= MAX_PERIODS,
            "duration_s",
            "times controller.rate_hz must be at most 3 600 000 control periods",
            d,
        )?;
        let p = self.plant.physics_rate_hz;
        require(
            p >= c && p.is_multiple_of(c) && p <= 1_000_000,
            "plant.physics_rate_hz",
            "must be a whole multiple of controller.rate_hz, at most 1 MHz",
            f64::from(p),
        )?;
        let o = self.metrics.output_rate_hz;
        require(
            o > 0 && o <= c && c.is_multiple_of(o),
            "metrics.output_rate_hz",
            "must divide controller.rate_hz",
            f64::from(o),
        )?;
        let m = self.metrics.mode_hz;
        require(
            m.is_finite() && m > 0.0,
            "metrics.mode_hz",
            "must be > 0 Hz",
            m,
        )?;
        let st = self.metrics.steady_s;
        require(
            st.is_finite() && st >= 0.0,
            "metrics.steady_s",
            "must be >= 0 s",
            st,
        )?;
        for win in &self.metrics.windows {
            require(
                win.start_s.is_finite() && win.start_s >= 0.0 && win.start_s < d,
                "metrics.windows.start_s",
                "must be >= 0 s and before duration_s (a window after the run has no samples)",
                win.start_s,
            )?;
            require(
                win.end_s.is_finite() && win.end_s > win.start_s,
                "metrics.windows.end_s",
                "must be > start_s",
                win.end_s,
            )?;
            if let Some(ss) = win.steady_start_s {
                require(
                    ss >= win.start_s && ss <= win.end_s,
                    "metrics.windows.steady_start_s",
                    "must lie in [start_s, end_s]",
                    ss,
                )?;
            }
        }
        if let Err((field, reason, value)) = self.sensors.check() {
            return Err(invalid(field, reason, value));
        }
        // The wind's fields are checked without synthesising a turbulent record (a run
        // builds it once, in `wind_source`).
        WindSource::check_params(&self.wind, &self.base_dir)?;
        Ok(())
    }

    /// The wind input, built (a turbulent wind takes the scenario's seed).
    pub fn wind_source(&self) -> Result<WindSource, ScenarioError> {
        let mut w = self.wind.clone();
        if let WindParams::Kaimal(k) = &mut w {
            k.seed = self.seed;
        }
        Ok(WindSource::try_from_params(&w, &self.base_dir)?)
    }

    /// The plant parameters with the scenario's model and generator choices applied.
    pub fn plant_params(&self) -> Result<PlantParams, ScenarioError> {
        let mut p = match &self.plant.params {
            Some(path) => PlantParams::from_toml_file(self.base_dir.join(path))?,
            None => PlantParams::grc750()?,
        };
        if let Some(m) = self.plant.model {
            p.drivetrain.model = m;
        }
        if let Some(g) = self.plant.generator {
            p.generator.model = g;
        }
        Ok(p)
    }

    /// Metric windows: the whole run, one per sweep step (sweep wind), and the explicit ones.
    pub fn windows(&self) -> Vec<Window> {
        let mut out = vec![Window {
            label: "whole run".to_string(),
            excitation_hz: 0.0,
            start_s: 0.0,
            steady_start_s: 0.0,
            end_s: self.duration_s,
        }];
        if let WindParams::Sweep(s) = &self.wind {
            out.extend(
                sweep_windows(
                    s.hold_s,
                    s.start_hz,
                    s.stop_hz,
                    s.step_hz,
                    s.dwell_s,
                    self.metrics.steady_s,
                )
                .into_iter()
                .filter(|w| w.end_s <= self.duration_s + 1e-9),
            );
        }
        out.extend(self.metrics.windows.iter().map(|w| Window {
            label: w.label.clone(),
            excitation_hz: 0.0,
            start_s: w.start_s,
            steady_start_s: w.steady_start_s.unwrap_or(w.start_s),
            end_s: w.end_s.min(self.duration_s),
        }));
        out
    }
}
