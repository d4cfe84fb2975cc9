//! Rotor aerodynamics: a Cp(λ, β) surface and blade-passing torque harmonics.
//!
//! # Cp surface
//!
//! The analytic fit of Heier (*Grid Integration of Wind Energy Conversion Systems*, Wiley
//! 1998), in the form used by MathWorks' wind-turbine block and many DFIG studies:
//!
//! ```text
//! Cp_H(λ, β) = c1 (c2/λi − c3 β − c4) e^(−c5/λi) + c6 λ,   1/λi = 1/(λ + c7 β) − c8/(β³ + 1)
//! ```
//!
//! with the published coefficients c1..c8 = 0.5176, 116, 0.4, 5, 21, 0.0068, 0.08, 0.035. Its
//! optimum (β = 0) is Cp ≈ 0.48 at λ ≈ 8.1. The GRC surface is not public, so the fit is
//! **rescaled** (calibrated, documented in `params/grc750.toml`): the pitch is measured from
//! the published fine pitch −3.5°, the tip-speed ratio is stretched so the optimum sits at the
//! chosen `lambda_opt`, and Cp is scaled so its maximum is the chosen `cp_max`:
//!
//! ```text
//! Cp(λ, β) = (cp_max / Cp_H,max) · Cp_H(λ · λ_H,opt / lambda_opt, max(β − β_fine, 0))
//! ```
//!
//! Pitch below the fine-pitch stop is clamped to it (the fit's `β³ + 1` is singular at
//! β = −1°, and region 2 never goes there).
//!
//! # Torque and blade-passing harmonics
//!
//! Mean torque `T = ½ ρ π R³ V² Cp(λ)/λ` (the `Cp/λ` form stays finite at standstill). On top
//! of it the rotor sees tower shadow and wind shear once per blade passage. Both are modelled
//! as torque harmonics of the rotor azimuth ψ (ψ = 0: blade 1 up; a blade points down, in
//! front of the tower, when 3ψ ≡ π):
//!
//! ```text
//! T(ψ) = T_mean · (1 + a3 cos 3ψ − a6 cos 6ψ)
//! ```
//!
//! The tower-shadow dip is a raised-cosine pulse of relative depth `d` and full angular width
//! `W` per blade passage (period `P` = 120°); its Fourier amplitudes are
//! `a_k = d·u·sinc(k u)/(1 − (k u)²)` with `u = W/P` ([`tower_shadow_harmonic`]). The 3P term
//! adds the (small, same-phase) shear contribution. The pulse's mean dip (`d·u/2`) is left out:
//! the Cp calibration already sets the mean power. Higher harmonics (9P…) are dropped: they
//! meet only the kHz gear-mesh modes.
//!
//! # Cost
//!
//! At fine pitch one `exp`, one division and one `cos` per call (6P from 3P by the
//! double-angle formula), no allocation; pitched, the general fit costs three more divisions.
//! [`AeroModel::aero_torque_at_nm`] takes `cos 3ψ` instead of ψ (the plant rotates a phasor
//! per tick instead of evaluating the `cos`).
//! Measured in `benches/elec_step.rs`.

use crate::quantity::{InvalidParam, Quantity};
use serde::{Deserialize, Serialize};

/// Building an [`AeroModel`] from [`AeroParams`] failed: a field of `[aero]`.
pub type AeroError = InvalidParam;

/// Coefficients of Heier's analytic Cp fit (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CpFitParams {
    /// c1, dimensionless. Heier: 0.5176.
    pub c1: Quantity,
    /// c2, dimensionless. Heier: 116.
    pub c2: Quantity,
    /// c3, per degree of pitch. Heier: 0.4.
    pub c3: Quantity,
    /// c4, dimensionless. Heier: 5.
    pub c4: Quantity,
    /// c5, dimensionless. Heier: 21.
    pub c5: Quantity,
    /// c6, dimensionless. Heier: 0.0068.
    pub c6: Quantity,
    /// c7, per degree, pitch term of 1/λi. Heier: 0.08.
    pub c7: Quantity,
    /// c8, dimensionless, second term of 1/λi. Heier: 0.035.
    pub c8: Quantity,
}

/// The `[aero]` section of a parameter file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroParams {
    /// Air density, kg/m³. 1.225 (ISA sea level).
    pub air_density_kg_m3: Quantity,
    /// Fine (region 2) pitch angle, degrees. Published: −3.5.
    pub fine_pitch_deg: Quantity,
    /// Optimum tip-speed ratio of the rescaled surface.
    pub lambda_opt: Quantity,
    /// Maximum power coefficient of the rescaled surface.
    pub cp_max: Quantity,
    /// Tower-shadow torque dip depth, fraction of the mean aerodynamic torque.
    pub tower_shadow_depth: Quantity,
    /// Full angular width of the tower-shadow dip, degrees of azimuth.
    pub tower_shadow_width_deg: Quantity,
    /// 3P torque amplitude from wind shear, fraction of the mean aerodynamic torque.
    pub shear_3p_amplitude: Quantity,
    /// Heier's fit.
    pub cp_fit: CpFitParams,
}

impl AeroParams {
    /// Every quantity with its dotted field path inside `[aero]`.
    pub fn quantities(&self) -> Vec<(&'static str, &Quantity)> {
        let f = &self.cp_fit;
        vec![
            ("air_density_kg_m3", &self.air_density_kg_m3),
            ("fine_pitch_deg", &self.fine_pitch_deg),
            ("lambda_opt", &self.lambda_opt),
            ("cp_max", &self.cp_max),
            ("tower_shadow_depth", &self.tower_shadow_depth),
            ("tower_shadow_width_deg", &self.tower_shadow_width_deg),
            ("shear_3p_amplitude", &self.shear_3p_amplitude),
            ("cp_fit.c1", &f.c1),
            ("cp_fit.c2", &f.c2),
            ("cp_fit.c3", &f.c3),
            ("cp_fit.c4", &f.c4),
            ("cp_fit.c5", &f.c5),
            ("cp_fit.c6", &f.c6),
            ("cp_fit.c7", &f.c7),
            ("cp_fit.c8", &f.c8),
        ]
    }

    /// Validates the data and builds the model for a rotor of radius `rotor_radius_m`
    /// (`turbine.rotor_radius_m`).
    ///
    /// ```
    /// let p = plant_model::PlantParams::grc750()?;
    /// let aero = p.aero.try_build(p.turbine.rotor_radius_m.value)?;
    /// assert!(aero.lambda_opt() > 6.4 && aero.cp_max() < 0.5);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn try_build(&self, rotor_radius_m: f64) -> Result<AeroModel, AeroError> {
        for (field, q) in self.quantities() {
            if !q.value.is_finite() {
                return Err(invalid(field, "must be finite", q.value));
            }
            if q.note.trim().is_empty() {
                return Err(invalid(field, "has an empty provenance note", q.value));
            }
        }
        if !(rotor_radius_m.is_finite() && rotor_radius_m > 0.0) {
            return Err(invalid(
                "rotor_radius_m (turbine)",
                "must be > 0",
                rotor_radius_m,
            ));
        }
        let rho = self.air_density_kg_m3.value;
        if rho <= 0.0 {
            return Err(invalid("air_density_kg_m3", "must be > 0", rho));
        }
        let fine = self.fine_pitch_deg.value;
        if !(-30.0..=30.0).contains(&fine) {
            return Err(invalid("fine_pitch_deg", "must be in [-30, 30] deg", fine));
        }
        let lambda_opt = self.lambda_opt.value;
        if !(1.0..=20.0).contains(&lambda_opt) {
            return Err(invalid("lambda_opt", "must be in [1, 20]", lambda_opt));
        }
        let cp_max = self.cp_max.value;
        if !(cp_max > 0.0 && cp_max < 16.0 / 27.0) {
            return Err(invalid(
                "cp_max",
                "must be in (0, 16/27) (Betz limit)",
                cp_max,
            ));
        }
        let depth = self.tower_shadow_depth.value;
        if !(0.0..0.5).contains(&depth) {
            return Err(invalid("tower_shadow_depth", "must be in [0, 0.5)", depth));
        }
        let width = self.tower_shadow_width_deg.value;
        if !(width > 0.0 && width <= 120.0) {
            return Err(invalid(
                "tower_shadow_width_deg",
                "must be in (0, 120] deg (one blade passage)",
                width,
            ));
        }
        let shear = self.shear_3p_amplitude.value;
        if !(0.0..0.5).contains(&shear) {
            return Err(invalid("shear_3p_amplitude", "must be in [0, 0.5)", shear));
        }
        let f = &self.cp_fit;
        let fit = HeierFit {
            c: [
                f.c1.value, f.c2.value, f.c3.value, f.c4.value, f.c5.value, f.c6.value, f.c7.value,
                f.c8.value,
            ],
        };
        for (i, c) in fit.c.iter().enumerate() {
            if *c < 0.0 {
                const NAMES: [&str; 8] = [
                    "cp_fit.c1",
                    "cp_fit.c2",
                    "cp_fit.c3",
                    "cp_fit.c4",
                    "cp_fit.c5",
                    "cp_fit.c6",
                    "cp_fit.c7",
                    "cp_fit.c8",
                ];
                return Err(invalid(NAMES[i], "must be >= 0", *c));
            }
        }
        let (lambda_h_opt, cp_h_max) = fit.optimum();
        if !(cp_h_max > 0.0 && lambda_h_opt > 0.0) {
            return Err(invalid(
                "cp_fit.c1",
                "gives a fit without a positive optimum",
                cp_h_max,
            ));
        }
        let width_fraction = width / 120.0;
        let a3 = tower_shadow_harmonic(depth, width_fraction, 1) + shear;
        let a6 = tower_shadow_harmonic(depth, width_fraction, 2);
        Ok(AeroModel {
            fit,
            rho,
            radius_m: rotor_radius_m,
            fine_pitch_deg: fine,
            lambda_opt,
            cp_max,
            lambda_scale: lambda_h_opt / lambda_opt,
            inv_lambda_scale: lambda_opt / lambda_h_opt,
            cp_scale: cp_max / cp_h_max,
            torque_coef: 0.5 * rho * core::f64::consts::PI * rotor_radius_m.powi(3),
            a3,
            a6,
        })
    }
}

fn invalid(field: &'static str, reason: &'static str, value: f64) -> AeroError {
    InvalidParam {
        section: "aero",
        field,
        reason,
        value,
    }
}

/// Amplitude of the `k`-th harmonic (k = 1: 3P, k = 2: 6P) of a periodic raised-cosine dip of
/// relative `depth` whose full width is `width_fraction` of the blade-passage period:
/// `a_k = d·u·sinc(k u)/(1 − (k u)²)`, `sinc(x) = sin(πx)/(πx)` (limit `d·u/2` at `k u = 1`).
///
/// ```
/// // 5 % dip, 40 deg wide (a third of the 120 deg passage): 3P 1.55 %, 6P 1.24 %.
/// let a3 = plant_model::aero::tower_shadow_harmonic(0.05, 1.0 / 3.0, 1);
/// assert!((a3 - 0.01551).abs() < 1e-5);
/// ```
pub fn tower_shadow_harmonic(depth: f64, width_fraction: f64, k: u32) -> f64 {
    let x = f64::from(k) * width_fraction;
    let denom = 1.0 - x * x;
    if denom.abs() < 1e-9 {
        return 0.5 * depth * width_fraction;
    }
    let px = core::f64::consts::PI * x;
    depth * width_fraction * (px.sin() / px) / denom
}

/// Heier's fit, raw coefficients c1..c8.
#[derive(Debug, Clone, PartialEq)]
struct HeierFit {
    c: [f64; 8],
}

impl HeierFit {
    /// `Cp_H(λ, β)` for β ≥ 0 (degrees), λ > 0.
    #[inline]
    fn cp(&self, lambda: f64, beta: f64) -> f64 {
        let c = &self.c;
        let inv_li = 1.0 / (lambda + c[6] * beta) - c[7] / (beta * beta * beta + 1.0);
        c[0] * (c[1] * inv_li - c[2] * beta - c[3]) * (-c[4] * inv_li).exp() + c[5] * lambda
    }

    /// `(λ_opt, Cp_max)` at β = 0 by golden-section search on [1, 20] (build time only).
    fn optimum(&self) -> (f64, f64) {
        let g = 0.5 * (5.0_f64.sqrt() - 1.0);
        let (mut a, mut b) = (1.0_f64, 20.0_f64);
        let mut x1 = b - g * (b - a);
        let mut x2 = a + g * (b - a);
        let (mut f1, mut f2) = (self.cp(x1, 0.0), self.cp(x2, 0.0));
        for _ in 0..100 {
            if f1 < f2 {
                a = x1;
                x1 = x2;
                f1 = f2;
                x2 = a + g * (b - a);
                f2 = self.cp(x2, 0.0);
            } else {
                b = x2;
                x2 = x1;
                f2 = f1;
                x1 = b - g * (b - a);
                f1 = self.cp(x1, 0.0);
            }
        }
        let l = 0.5 * (a + b);
        (l, self.cp(l, 0.0))
    }
}

/// Rescaled Cp surface and rotor torque model, built once by [`AeroParams::try_build`].
#[derive(Debug, Clone, PartialEq)]
pub struct AeroModel {
    fit: HeierFit,
    rho: f64,
    radius_m: f64,
    fine_pitch_deg: f64,
    lambda_opt: f64,
    cp_max: f64,
    lambda_scale: f64,
    inv_lambda_scale: f64,
    cp_scale: f64,
    torque_coef: f64,
    a3: f64,
    a6: f64,
}

/// Smallest tip-speed ratio evaluated; below it `Cp/λ` is taken at this value (standstill).
const LAMBDA_MIN: f64 = 1e-3;

impl AeroModel {
    /// Power coefficient at tip-speed ratio `lambda` and pitch `beta_deg`.
    #[inline]
    pub fn cp(&self, lambda: f64, beta_deg: f64) -> f64 {
        let lambda = lambda.max(LAMBDA_MIN);
        let beta = (beta_deg - self.fine_pitch_deg).max(0.0);
        self.cp_scale * self.fit.cp(lambda * self.lambda_scale, beta)
    }

    /// Optimum tip-speed ratio (at fine pitch).
    pub fn lambda_opt(&self) -> f64 {
        self.lambda_opt
    }

    /// Maximum power coefficient (at `lambda_opt` and fine pitch).
    pub fn cp_max(&self) -> f64 {
        self.cp_max
    }

    /// Fine (region 2) pitch, degrees.
    pub fn fine_pitch_deg(&self) -> f64 {
        self.fine_pitch_deg
    }

    /// Rotor radius, m.
    pub fn rotor_radius_m(&self) -> f64 {
        self.radius_m
    }

    /// Optimal-mode gain on the low-speed side, N·m/(rad/s)²:
    /// `k_opt = ½ ρ π R⁵ Cp_max / λ_opt³`, so `T = k_opt ω²` tracks `Cp_max`.
    pub fn k_opt(&self) -> f64 {
        self.torque_coef * self.radius_m * self.radius_m * self.cp_max
            / (self.lambda_opt * self.lambda_opt * self.lambda_opt)
    }

    /// Region-2 rotor speed at `wind_m_s`, rad/s: `λ_opt V / R` (paper eq. 1).
    pub fn optimal_rotor_speed_rad_s(&self, wind_m_s: f64) -> f64 {
        self.lambda_opt * wind_m_s / self.radius_m
    }

    /// Aerodynamic power at `Cp_max`, W: `½ ρ π R² V³ Cp_max`.
    pub fn max_power_w(&self, wind_m_s: f64) -> f64 {
        self.torque_coef / self.radius_m * wind_m_s.powi(3) * self.cp_max
    }

    /// Wind speed at which `max_power_w` equals `power_w`, m/s.
    pub fn wind_for_power_m_s(&self, power_w: f64) -> f64 {
        (power_w * self.radius_m / (self.torque_coef * self.cp_max)).cbrt()
    }

    /// 3P torque amplitude, fraction of the mean torque (tower shadow + shear).
    pub fn harmonic_3p(&self) -> f64 {
        self.a3
    }

    /// 6P torque amplitude, fraction of the mean torque (tower shadow).
    pub fn harmonic_6p(&self) -> f64 {
        self.a6
    }

    /// Azimuth-averaged aerodynamic torque on the rotor, N·m (LSS side, driving positive).
    ///
    /// At fine pitch (region 2, `β − β_fine ≤ 0`) the pitch terms of the fit vanish and the
    /// torque `½ρπR³V²·Cp/λ` is evaluated with one division (`1/λ`) and one `exp`:
    /// `Cp/λ = k_cp [c1 (c2 (1/(s λ) − c8) − c4) e^(−c5 (1/(s λ) − c8)) / λ + c6 s]`.
    #[inline]
    pub fn mean_torque_nm(&self, wind_m_s: f64, rotor_speed_rad_s: f64, pitch_deg: f64) -> f64 {
        if wind_m_s <= 0.0 {
            return 0.0;
        }
        let beta = pitch_deg - self.fine_pitch_deg;
        if beta > 0.0 {
            return self.pitched_torque_nm(wind_m_s, rotor_speed_rad_s, pitch_deg);
        }
        let c = &self.fit.c;
        let tip = (rotor_speed_rad_s * self.radius_m).max(LAMBDA_MIN * wind_m_s);
        let inv_lambda = wind_m_s / tip;
        let inv_li = inv_lambda * self.inv_lambda_scale - c[7];
        let cq = self.cp_scale
            * (c[0] * (c[1] * inv_li - c[3]) * (-c[4] * inv_li).exp() * inv_lambda
                + c[5] * self.lambda_scale);
        self.torque_coef * wind_m_s * wind_m_s * cq
    }

    /// [`Self::mean_torque_nm`] pitched beyond fine pitch (the whole fit), out of line so
    /// that the fine-pitch path stays small enough to inline into the physics tick.
    #[inline(never)]
    fn pitched_torque_nm(&self, wind_m_s: f64, rotor_speed_rad_s: f64, pitch_deg: f64) -> f64 {
        let lambda = (rotor_speed_rad_s * self.radius_m / wind_m_s).max(LAMBDA_MIN);
        self.torque_coef * wind_m_s * wind_m_s * self.cp(lambda, pitch_deg) / lambda
    }

    /// Aerodynamic torque on the rotor including the 3P and 6P blade-passing harmonics, N·m.
    /// `azimuth_rad` is the rotor azimuth (0: blade 1 up); any value is accepted.
    #[inline]
    pub fn aero_torque_nm(
        &self,
        wind_m_s: f64,
        rotor_speed_rad_s: f64,
        azimuth_rad: f64,
        pitch_deg: f64,
    ) -> f64 {
        self.aero_torque_at_nm(
            wind_m_s,
            rotor_speed_rad_s,
            (3.0 * azimuth_rad).cos(),
            pitch_deg,
        )
    }

    /// [`Self::aero_torque_nm`] with the azimuth given as `cos 3ψ` (e.g. from a phasor the
    /// caller rotates each tick, so no trigonometric function is evaluated here), N·m.
    #[inline]
    pub fn aero_torque_at_nm(
        &self,
        wind_m_s: f64,
        rotor_speed_rad_s: f64,
        cos_3_azimuth: f64,
        pitch_deg: f64,
    ) -> f64 {
        let mean = self.mean_torque_nm(wind_m_s, rotor_speed_rad_s, pitch_deg);
        let c3 = cos_3_azimuth;
        let c6 = 2.0 * c3 * c3 - 1.0;
        mean * (1.0 + self.a3 * c3 - self.a6 * c6)
    }
}
