//! The plant's parameter set: loading, provenance and validation.
//!
//! # Provenance scheme
//!
//! Every number in a parameter file is an inline table
//! `{ value = 1.2e8, source = "calibrated", note = "why / how" }` (see [`Quantity`]).
//! `source` is one of `published`, `derived`, `assumed`, `calibrated` ([`Source`]) and `note`
//! must be non-empty: a bare number is rejected by the loader, so a file in which some number
//! lacks a tag does not load. Unknown fields are rejected everywhere.
//!
//! Validation happens once, in [`PlantParams::from_toml_str`] / [`PlantParams::from_toml_file`];
//! an invalid value yields a [`ParamsError`] naming the field path and the reason, e.g.
//! `drivetrain.lss.stiffness_nm_per_rad must be > 0, got -3`.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub use crate::quantity::{Quantity, Source};

/// A parameter file could not be loaded or holds an invalid value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    /// The file could not be read.
    #[error("cannot read parameter file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The text is not valid TOML or does not match the schema (unknown or missing field,
    /// a bare number without provenance, a wrong type). The message names the field.
    #[error("parameter file does not match the schema: {0}")]
    Schema(String),
    /// A value is out of its allowed range.
    #[error("{field} must be {requirement}, got {value}")]
    Invalid {
        /// Dotted field path, e.g. `drivetrain.lss.stiffness_nm_per_rad`.
        field: String,
        /// The requirement that failed, e.g. `> 0`.
        requirement: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A provenance note is missing.
    #[error("{field} has no provenance note (note must explain the {tag:?} value)")]
    MissingNote {
        /// Dotted field path.
        field: String,
        /// Its tag.
        tag: Source,
    },
    /// A value in the `[aero]` or `[generator]` section was rejected by its model (the
    /// message names the field).
    #[error("{0}")]
    Section(String),
    /// A model could not be built from valid-looking numbers (e.g. a calibration that
    /// does not bracket its target).
    #[error("{0}")]
    Model(String),
}

/// Turbine-level data.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TurbineParams {
    /// Rotor radius, m.
    pub rotor_radius_m: Quantity,
    /// Number of blades.
    pub blade_count: Quantity,
    /// Rated electrical power, W.
    pub rated_power_w: Quantity,
    /// Published first drivetrain eigenfrequency (calibration target), Hz.
    pub first_eigenfrequency_hz: Quantity,
    /// Published rotor speed of the 6P resonance crossing, rpm.
    pub resonance_6p_rotor_speed_rpm: Quantity,
}

/// Rotor (blades + hub) inertia inputs.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RotorParams {
    /// Mass of one blade, kg.
    pub blade_mass_kg: Quantity,
    /// Whole rotor mass (blades + hub), kg.
    pub rotor_mass_kg: Quantity,
    /// Hub radius (blade root radius), m.
    pub hub_radius_m: Quantity,
    /// Blade radius of gyration about its root, as a fraction of the blade length (-).
    pub blade_gyration_fraction: Quantity,
    /// Hub radius of gyration as a fraction of the hub radius (-).
    pub hub_gyration_fraction: Quantity,
}

/// A torsional shaft.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftParams {
    /// Torsional stiffness, N·m/rad.
    pub stiffness_nm_per_rad: Quantity,
}

/// The planetary stage.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetaryParams {
    /// Sun teeth.
    pub sun_teeth: Quantity,
    /// Planet teeth.
    pub planet_teeth: Quantity,
    /// Ring teeth.
    pub ring_teeth: Quantity,
    /// Number of planets (equally spaced).
    pub planet_count: Quantity,
    /// Normal module, m.
    pub normal_module_m: Quantity,
    /// Normal pressure angle, deg.
    pub normal_pressure_angle_deg: Quantity,
    /// Helix angle, deg.
    pub helix_angle_deg: Quantity,
    /// Face width of sun, planets and ring, m.
    pub face_width_m: Quantity,
    /// Mesh stiffness per unit face width along the normal line of action, N/m per m.
    pub mesh_stiffness_n_per_m_per_m: Quantity,
    /// Planet bore diameter as a fraction of its pitch diameter (-).
    pub planet_bore_fraction: Quantity,
    /// Radial thickness of the ring gear rim outside its pitch circle, m.
    pub ring_rim_thickness_m: Quantity,
    /// Carrier modelled as a steel disc: outer radius, m.
    pub carrier_radius_m: Quantity,
    /// Carrier modelled as a steel disc: axial thickness, m.
    pub carrier_thickness_m: Quantity,
    /// Torsional stiffness of the ring gear's flexible coupling to the housing, N·m/rad.
    pub ring_housing_stiffness_nm_per_rad: Quantity,
}

/// A parallel (helical) gear stage: the wheel drives the pinion.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParallelStageParams {
    /// Pinion (driven, output) teeth.
    pub pinion_teeth: Quantity,
    /// Wheel (driving, input) teeth.
    pub wheel_teeth: Quantity,
    /// Normal module, m.
    pub normal_module_m: Quantity,
    /// Normal pressure angle, deg.
    pub normal_pressure_angle_deg: Quantity,
    /// Helix angle, deg.
    pub helix_angle_deg: Quantity,
    /// Face width, m.
    pub face_width_m: Quantity,
    /// Mesh stiffness per unit face width along the normal line of action, N/m per m.
    pub mesh_stiffness_n_per_m_per_m: Quantity,
}

/// Generator rotor.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorInertiaParams {
    /// Generator rotor inertia, kg·m².
    pub inertia_kg_m2: Quantity,
}

/// Damping of the drivetrain.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DampingParams {
    /// Modal damping ratio applied to every elastic mode (-).
    pub modal_damping_ratio: Quantity,
}

/// Material data.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialParams {
    /// Density of gear steel, kg/m³.
    pub steel_density_kg_m3: Quantity,
}

/// Which drivetrain instance the plant uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DrivetrainKind {
    /// The GRC high-order torsional model (12 DOF).
    #[default]
    HighOrder,
    /// The FAST-style two-mass model derived from the high-order one.
    TwoMass,
}

/// The drivetrain parameter set.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DrivetrainParams {
    /// Which instance the plant uses (`high_order` or `two_mass`), default `high_order`.
    #[serde(default)]
    pub model: DrivetrainKind,
    /// Material data.
    pub material: MaterialParams,
    /// Rotor inertia inputs.
    pub rotor: RotorParams,
    /// Low-speed shaft (rotor hub to planet carrier).
    pub lss: ShaftParams,
    /// Planetary stage.
    pub planetary: PlanetaryParams,
    /// Sun shaft (sun gear to intermediate-stage wheel).
    pub sun_shaft: ShaftParams,
    /// Intermediate parallel stage (wheel on the sun shaft drives the IMS pinion).
    pub ims: ParallelStageParams,
    /// Intermediate shaft (IMS pinion to HSS wheel).
    pub ims_shaft: ShaftParams,
    /// High-speed parallel stage (wheel on the intermediate shaft drives the HSS pinion).
    pub hss: ParallelStageParams,
    /// High-speed shaft including the generator coupling (HSS pinion to generator).
    pub hss_shaft: ShaftParams,
    /// Generator rotor.
    pub generator: GeneratorInertiaParams,
    /// Damping.
    pub damping: DampingParams,
}

/// The whole plant parameter set (immutable once loaded).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlantParams {
    /// Turbine-level data.
    pub turbine: TurbineParams,
    /// Drivetrain.
    pub drivetrain: DrivetrainParams,
    /// Generator: DFIG or torque lag ([`crate::model::generator::GeneratorParams`]).
    pub generator: crate::model::generator::GeneratorParams,
    /// Rotor aerodynamics ([`crate::aero::AeroParams`]).
    pub aero: crate::aero::AeroParams,
}

/// The GRC parameter file shipped with the crate (`params/grc750.toml`).
pub const GRC750_TOML: &str = include_str!("../../params/grc750.toml");

impl PlantParams {
    /// Parse and validate a parameter set from TOML text.
    ///
    /// ```
    /// let p = plant_model::PlantParams::from_toml_str(plant_model::params::GRC750_TOML)?;
    /// assert!(p.turbine.rotor_radius_m.value > 20.0);
    /// # Ok::<(), plant_model::ParamsError>(())
    /// ```
    pub fn from_toml_str(text: &str) -> Result<Self, ParamsError> {
        let params: Self = toml::from_str(text).map_err(|e| ParamsError::Schema(e.to_string()))?;
        params.validate()?;
        Ok(params)
    }

    /// Read, parse and validate a parameter file.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Self, ParamsError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ParamsError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml_str(&text)
    }

    /// The shipped GRC 750 kW parameter set.
    pub fn grc750() -> Result<Self, ParamsError> {
        Self::from_toml_str(GRC750_TOML)
    }

    /// Check every value's range and provenance note.
    ///
    /// The `[aero]` and `[generator]` sections are checked by building their models, whose
    /// errors name the field (`aero.cp_max ...`, `generator.dfig.pole_pairs ...`).
    pub fn validate(&self) -> Result<(), ParamsError> {
        let mut v = Validator::default();
        self.visit(&mut v);
        v.result?;
        self.aero
            .try_build(self.turbine.rotor_radius_m.value)
            .map_err(|e| ParamsError::Section(e.to_string()))?;
        self.generator
            .dfig
            .try_build()
            .map_err(|e| ParamsError::Section(e.to_string()))?;
        self.generator
            .torque_lag
            .try_build()
            .map_err(|e| ParamsError::Section(e.to_string()))?;
        Ok(())
    }

    /// Every quantity with its dotted field path (for provenance summaries).
    pub fn quantities(&self) -> Vec<(String, Quantity)> {
        let mut c = Collector::default();
        self.visit(&mut c);
        let mut items = c.items;
        items.extend(
            self.aero
                .quantities()
                .into_iter()
                .map(|(f, q)| (format!("aero.{f}"), q.clone())),
        );
        items.extend(
            self.generator
                .quantities()
                .into_iter()
                .map(|(f, q)| (f, q.clone())),
        );
        items
    }

    /// Every quantity with its rule, in file order, then the checks across fields (the first
    /// failure is the one reported).
    fn visit(&self, v: &mut dyn Visit) {
        let t = &self.turbine;
        check_fields!(v, "turbine", t, {
            rotor_radius_m: Positive,
            blade_count: Count,
            rated_power_w: Positive,
            first_eigenfrequency_hz: Positive,
            resonance_6p_rotor_speed_rpm: Positive,
        });
        let d = &self.drivetrain;
        check_fields!(v, "drivetrain.material", d.material, { steel_density_kg_m3: Positive });
        let r = &d.rotor;
        check_fields!(v, "drivetrain.rotor", r, {
            blade_mass_kg: Positive,
            rotor_mass_kg: Positive,
            hub_radius_m: Positive,
            blade_gyration_fraction: Fraction,
            hub_gyration_fraction: Fraction,
        });
        if r.rotor_mass_kg.value < t.blade_count.value * r.blade_mass_kg.value {
            v.fail(
                "drivetrain.rotor.rotor_mass_kg",
                ">= blade_count * blade_mass_kg (it includes the blades)",
                r.rotor_mass_kg.value,
            );
        }
        if r.hub_radius_m.value >= t.rotor_radius_m.value {
            v.fail(
                "drivetrain.rotor.hub_radius_m",
                "< turbine.rotor_radius_m",
                r.hub_radius_m.value,
            );
        }
        for (name, s) in [
            ("lss", &d.lss),
            ("sun_shaft", &d.sun_shaft),
            ("ims_shaft", &d.ims_shaft),
            ("hss_shaft", &d.hss_shaft),
        ] {
            check_fields!(v, format!("drivetrain.{name}"), s, { stiffness_nm_per_rad: Positive });
        }
        let p = &d.planetary;
        let pre = "drivetrain.planetary";
        check_fields!(v, pre, p, {
            sun_teeth: Count,
            planet_teeth: Count,
            ring_teeth: Count,
            planet_count: Count,
            normal_module_m: Positive,
            normal_pressure_angle_deg: Angle,
            helix_angle_deg: HelixAngle,
            face_width_m: Positive,
            mesh_stiffness_n_per_m_per_m: Positive,
            planet_bore_fraction: OpenFraction,
            ring_rim_thickness_m: Positive,
            carrier_radius_m: Positive,
            carrier_thickness_m: Positive,
            ring_housing_stiffness_nm_per_rad: Positive,
        });
        // Tooth-count geometry: z_ring = z_sun + 2 z_planet (no profile shift) and the
        // planets must fit without touching each other.
        let (zs, zp, zr) = (p.sun_teeth.value, p.planet_teeth.value, p.ring_teeth.value);
        if (zr - (zs + 2.0 * zp)).abs() > 0.5 {
            v.fail(
                &format!("{pre}.ring_teeth"),
                "sun_teeth + 2 * planet_teeth (concentric planetary, no profile shift)",
                zr,
            );
        }
        let n = p.planet_count.value;
        if n >= 1.0 && n * (zp + 2.0) >= std::f64::consts::PI * (zs + zp) {
            v.fail(
                &format!("{pre}.planet_count"),
                "small enough that the planets do not overlap",
                n,
            );
        }
        for (name, s) in [("ims", &d.ims), ("hss", &d.hss)] {
            check_fields!(v, format!("drivetrain.{name}"), s, {
                pinion_teeth: Count,
                wheel_teeth: Count,
                normal_module_m: Positive,
                normal_pressure_angle_deg: Angle,
                helix_angle_deg: HelixAngle,
                face_width_m: Positive,
                mesh_stiffness_n_per_m_per_m: Positive,
            });
        }
        check_fields!(v, "drivetrain.generator", d.generator, { inertia_kg_m2: Positive });
        check_fields!(v, "drivetrain.damping", d.damping, { modal_damping_ratio: DampingRatio });
    }
}

/// `v.check("PREFIX.field", &section.field, Rule::RULE)` for each `field: RULE`: the field's
/// name is written once and is its dotted path in the file.
macro_rules! check_fields {
    ($v:expr, $prefix:expr, $section:expr, { $($field:ident: $rule:ident),+ $(,)? }) => {{
        let prefix = &$prefix;
        $(
            $v.check(
                &format!("{prefix}.{}", stringify!($field)),
                &$section.$field,
                Rule::$rule,
            );
        )+
    }};
}
use check_fields;

/// Range rules for quantities.
#[derive(Debug, Clone, Copy)]
enum Rule {
    Positive,
    Count,
    Fraction,
    OpenFraction,
    Angle,
    HelixAngle,
    DampingRatio,
}

impl Rule {
    fn requirement(self) -> &'static str {
        match self {
            Rule::Positive => "> 0",
            Rule::Count => "a whole number >= 1",
            Rule::Fraction => "in (0, 1]",
            Rule::OpenFraction => "in [0, 1)",
            Rule::Angle => "in (0, 45) deg",
            Rule::HelixAngle => "in [0, 45) deg",
            Rule::DampingRatio => "in [0, 1)",
        }
    }

    fn holds(self, x: f64) -> bool {
        if !x.is_finite() {
            return false;
        }
        match self {
            Rule::Positive => x > 0.0,
            Rule::Count => x >= 1.0 && x.fract() == 0.0 && x < 1e6,
            Rule::Fraction => x > 0.0 && x <= 1.0,
            Rule::OpenFraction => (0.0..1.0).contains(&x),
            Rule::Angle => x > 0.0 && x < 45.0,
            Rule::HelixAngle => (0.0..45.0).contains(&x),
            Rule::DampingRatio => (0.0..1.0).contains(&x),
        }
    }
}

trait Visit {
    fn check(&mut self, field: &str, q: &Quantity, rule: Rule);
    fn fail(&mut self, field: &str, requirement: &'static str, value: f64);
}

struct Validator {
    result: Result<(), ParamsError>,
}

impl Default for Validator {
    fn default() -> Self {
        Self { result: Ok(()) }
    }
}

impl Visit for Validator {
    fn check(&mut self, field: &str, q: &Quantity, rule: Rule) {
        if self.result.is_err() {
            return;
        }
        if !rule.holds(q.value) {
            self.fail(field, rule.requirement(), q.value);
        } else if q.note.trim().is_empty() {
            self.result = Err(ParamsError::MissingNote {
                field: field.to_owned(),
                tag: q.source,
            });
        }
    }

    fn fail(&mut self, field: &str, requirement: &'static str, value: f64) {
        if self.result.is_ok() {
            self.result = Err(ParamsError::Invalid {
                field: field.to_owned(),
                requirement,
                value,
            });
        }
    }
}

#[derive(Default)]
struct Collector {
    items: Vec<(String, Quantity)>,
}

impl Visit for Collector {
    fn check(&mut self, field: &str, q: &Quantity, _rule: Rule) {
        self.items.push((field.to_owned(), q.clone()));
    }

    fn fail(&mut self, _field: &str, _requirement: &'static str, _value: f64) {}
}
