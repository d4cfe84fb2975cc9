//! Closed-loop modal analysis (linearised; not the time-domain runner) of the drivetrain with a linearised generator-torque controller:
//! the `k_opt ω²` law, a first-order converter lag, and either the SDC band-pass damper or the
//! VIC virtual inertia (either sign, acceleration measured at the rotor or at the generator).
//!
//! # Linearised loop (deviations about an operating point `ω₀`)
//!
//! ```text
//! M ẍ + C ẋ + K x = −e_gen τ_em − e_rot c_aero ω_rot
//! T_c τ̇_em = τ_ref − τ_em                                  (converter / current-loop lag)
//! τ_ref = c_kopt ω_gen + τ_comp,  c_kopt = 2 k_opt ω₀ / N²   (linearised k_opt ω_rot² / N)
//! SDC:  τ_comp = G · 2ζω s / (s² + 2ζωs + ω²) · ω_meas      (ω_meas generator side: ω_gen or N ω_rot)
//! VIC:  τ_comp = ±J · s / (T_d s + 1) · B(s) · ω_meas       (ω_meas rotor side: ω_rot or ω_gen / N)
//!       B(s) = 1, or the unity band-pass 2ζ_b ω_b s / (s² + 2ζ_b ω_b s + ω_b²) of a
//!       band-limited virtual inertia ([`InertiaBand`])
//! ```
//!
//! `τ_em` and `τ_comp` are generator-side braking torques (N·m). [`VicSign::Negative`] is the
//! paper's printed (7), `τ_comp = −J dω_rot/dt`; [`VicSign::Positive`] is `+J dω_rot/dt`. By (6)
//! a positive sign adds `N·J` of inertia at the generator and lowers the first eigenfrequency;
//! the negative sign removes it. Which one the closed loop actually does — including the lag,
//! the filtered derivative and the sensor location — is what [`first_mode`] answers.
//!
//! # Tracking the first mode
//!
//! The loop matrix has the drivetrain modes plus the controller's own poles (the SDC band-pass
//! sits at the same frequency). [`first_mode`] starts from the loop with the compensator gain
//! at zero, picks the eigenvalue nearest the drivetrain's first mode, and follows it by
//! continuation while the gain (G or J) rises to its value in small steps.

use crate::{
    modal::{DampedMode, Modes},
    model::drivetrain::Drivetrain,
    params::ParamsError,
};
use nalgebra::{Complex, DMatrix};

/// Where the controller measures speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpeedSensor {
    /// At the hub (low-speed side).
    Rotor,
    /// At the generator (high-speed side).
    Generator,
}

/// Sign of the virtual-inertia torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VicSign {
    /// `τ_comp = −J dω_rot/dt` (Girsang et al. (7) as printed).
    Negative,
    /// `τ_comp = +J dω_rot/dt`.
    Positive,
}

/// The band-pass that limits a virtual inertia to the mode's acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertiaBand {
    /// Centre frequency, Hz (the first eigenfrequency).
    pub center_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
}

/// The compensating-torque controller in the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Compensator {
    /// No compensating torque (only the `k_opt ω²` law).
    None,
    /// Stress damper controller (band-pass on speed, Girsang et al. (5)).
    Sdc {
        /// Gain `G`, generator-side N·m per generator-side rad/s.
        gain_nm_s_per_rad: f64,
        /// Band-pass centre frequency, Hz (the first eigenfrequency).
        center_hz: f64,
        /// Band-pass damping ratio (0.25 in the paper).
        damping_ratio: f64,
        /// Where speed is measured.
        sensor: SpeedSensor,
    },
    /// Virtual inertia controller (Girsang et al. (7)).
    Vic {
        /// Virtual inertia `J`, kg·m² (generator torque per rotor acceleration).
        inertia_kg_m2: f64,
        /// Sign of the compensating torque.
        sign: VicSign,
        /// Where speed is measured (it is differentiated as rotor-side speed).
        sensor: SpeedSensor,
        /// Time constant of the derivative's first-order filter `s/(T_d s + 1)`, s.
        derivative_time_constant_s: f64,
        /// Band limit of the virtual inertia (`None`: the whole filtered acceleration).
        band: Option<InertiaBand>,
    },
}

/// The operating point and the parts of the loop common to all compensators.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopConfig {
    /// `k_opt` on the low-speed side, N·m·s²/rad².
    pub kopt_nm_s2: f64,
    /// Rotor speed of the linearisation, rad/s.
    pub rotor_speed_rad_s: f64,
    /// Converter (current-loop) time constant `T_c`, s (> 0).
    pub converter_time_constant_s: f64,
    /// Aerodynamic damping `−∂τ_aero/∂ω_rot` on the rotor, N·m·s/rad (0 to leave it out).
    pub aero_damping_nm_s_per_rad: f64,
}

fn invalid(field: &str, requirement: &'static str, value: f64) -> ParamsError {
    ParamsError::Invalid {
        field: field.to_owned(),
        requirement,
        value,
    }
}

/// The loop's state matrix for a compensator scaled by `scale` (0 = off, 1 = full gain).
fn loop_matrix(
    dt: &Drivetrain,
    modes: &Modes,
    cfg: &LoopConfig,
    comp: &Compensator,
    scale: f64,
) -> DMatrix<f64> {
    let n = dt.dof_count();
    let (r, g) = (dt.rotor_dof, dt.generator_dof);
    let ratio = modes.rigid_ratio(r, g);
    let k = dt.stiffness_matrix();
    let mut c = modes.damping_matrix(dt);
    c[(r, r)] += cfg.aero_damping_nm_s_per_rad;
    let extra = match comp {
        Compensator::None => 0,
        Compensator::Sdc { .. } => 2,
        Compensator::Vic { band: None, .. } => 1,
        Compensator::Vic { band: Some(_), .. } => 3,
    };
    let size = 2 * n + 1 + extra;
    let (tau, z0) = (2 * n, 2 * n + 1);
    let mut a = DMatrix::zeros(size, size);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        let mi = dt.dofs[i].inertia_kg_m2;
        for j in 0..n {
            a[(n + i, j)] = -k[(i, j)] / mi;
            a[(n + i, n + j)] = -c[(i, j)] / mi;
        }
    }
    a[(n + g, tau)] = -1.0 / dt.dofs[g].inertia_kg_m2;
    let tc = cfg.converter_time_constant_s;
    let c_kopt = 2.0 * cfg.kopt_nm_s2 * cfg.rotor_speed_rad_s / (ratio * ratio);
    // τ̇_em = (τ_ref − τ_em)/T_c; τ_ref = c_kopt ω_gen + τ_comp.
    a[(tau, tau)] = -1.0 / tc;
    a[(tau, n + g)] += c_kopt / tc;
    match *comp {
        Compensator::None => {}
        Compensator::Sdc {
            gain_nm_s_per_rad,
            center_hz,
            damping_ratio,
            sensor,
        } => {
            let w = 2.0 * core::f64::consts::PI * center_hz;
            // u = ω_meas, generator side.
            let (idx, gain) = match sensor {
                SpeedSensor::Generator => (n + g, 1.0),
                SpeedSensor::Rotor => (n + r, ratio),
            };
            a[(z0, z0 + 1)] = 1.0;
            a[(z0 + 1, z0)] = -w * w;
            a[(z0 + 1, z0 + 1)] = -2.0 * damping_ratio * w;
            a[(z0 + 1, idx)] += gain;
            a[(tau, z0 + 1)] += scale * gain_nm_s_per_rad * 2.0 * damping_ratio * w / tc;
        }
        Compensator::Vic {
            inertia_kg_m2,
            sign,
            sensor,
            derivative_time_constant_s: td,
            band,
        } => {
            let (idx, gain) = match sensor {
                SpeedSensor::Rotor => (n + r, 1.0),
                SpeedSensor::Generator => (n + g, 1.0 / ratio),
            };
            let s = match sign {
                VicSign::Negative => -1.0,
                VicSign::Positive => 1.0,
            };
            // ḋ = (u − d)/T_d, dω/dt ≈ (u − d)/T_d, u = gain·ω.
            a[(z0, z0)] = -1.0 / td;
            a[(z0, idx)] += gain / td;
            match band {
                None => {
                    let kj = scale * s * inertia_kg_m2 / (td * tc);
                    a[(tau, idx)] += kj * gain;
                    a[(tau, z0)] -= kj;
                }
                Some(InertiaBand {
                    center_hz,
                    damping_ratio,
                }) => {
                    // Band-pass on the filtered acceleration α = (u − d)/T_d:
                    // ż₁ = z₂, ż₂ = −ω_b² z₁ − 2ζ_b ω_b z₂ + α, output 2ζ_b ω_b z₂.
                    let w = 2.0 * core::f64::consts::PI * center_hz;
                    let (z1, z2) = (z0 + 1, z0 + 2);
                    a[(z1, z2)] = 1.0;
                    a[(z2, z1)] = -w * w;
                    a[(z2, z2)] = -2.0 * damping_ratio * w;
                    a[(z2, idx)] += gain / td;
                    a[(z2, z0)] -= 1.0 / td;
                    a[(tau, z2)] += scale * s * inertia_kg_m2 * 2.0 * damping_ratio * w / tc;
                }
            }
        }
    }
    a
}

fn validate(cfg: &LoopConfig, comp: &Compensator) -> Result<(), ParamsError> {
    if !(cfg.converter_time_constant_s.is_finite() && cfg.converter_time_constant_s > 0.0) {
        return Err(invalid(
            "loop.converter_time_constant_s",
            "> 0",
            cfg.converter_time_constant_s,
        ));
    }
    if !(cfg.kopt_nm_s2.is_finite() && cfg.kopt_nm_s2 >= 0.0) {
        return Err(invalid("loop.kopt_nm_s2", ">= 0", cfg.kopt_nm_s2));
    }
    if !(cfg.rotor_speed_rad_s.is_finite() && cfg.rotor_speed_rad_s >= 0.0) {
        return Err(invalid(
            "loop.rotor_speed_rad_s",
            ">= 0",
            cfg.rotor_speed_rad_s,
        ));
    }
    if !cfg.aero_damping_nm_s_per_rad.is_finite() {
        return Err(invalid(
            "loop.aero_damping_nm_s_per_rad",
            "finite",
            cfg.aero_damping_nm_s_per_rad,
        ));
    }
    match *comp {
        Compensator::None => Ok(()),
        Compensator::Sdc {
            gain_nm_s_per_rad,
            center_hz,
            damping_ratio,
            ..
        } => {
            if !gain_nm_s_per_rad.is_finite() {
                return Err(invalid(
                    "sdc.gain_nm_s_per_rad",
                    "finite",
                    gain_nm_s_per_rad,
                ));
            }
            if !(center_hz.is_finite() && center_hz > 0.0) {
                return Err(invalid("sdc.center_hz", "> 0", center_hz));
            }
            if !(damping_ratio.is_finite() && damping_ratio > 0.0) {
                return Err(invalid("sdc.damping_ratio", "> 0", damping_ratio));
            }
            Ok(())
        }
        Compensator::Vic {
            inertia_kg_m2,
            derivative_time_constant_s,
            band,
            ..
        } => {
            if let Some(b) = band
                && !(b.center_hz.is_finite()
                    && b.center_hz > 0.0
                    && b.damping_ratio.is_finite()
                    && b.damping_ratio > 0.0)
            {
                return Err(invalid(
                    "vic.inertia_band",
                    "centre and damping ratio > 0",
                    b.damping_ratio,
                ));
            }
            if !(inertia_kg_m2.is_finite() && inertia_kg_m2 >= 0.0) {
                return Err(invalid("vic.inertia_kg_m2", ">= 0", inertia_kg_m2));
            }
            if !(derivative_time_constant_s.is_finite() && derivative_time_constant_s > 0.0) {
                return Err(invalid(
                    "vic.derivative_time_constant_s",
                    "> 0",
                    derivative_time_constant_s,
                ));
            }
            Ok(())
        }
    }
}

/// All oscillatory closed-loop modes (drivetrain and controller poles together).
pub fn modes(
    dt: &Drivetrain,
    cfg: &LoopConfig,
    comp: &Compensator,
) -> Result<Vec<DampedMode>, ParamsError> {
    validate(cfg, comp)?;
    let m = Modes::of(dt)?;
    Ok(crate::modal::oscillatory(&loop_matrix(
        dt, &m, cfg, comp, 1.0,
    )))
}

/// Steps of the gain continuation in [`first_mode`].
const CONTINUATION_STEPS: usize = 64;

/// The closed-loop first drivetrain mode, tracked from the uncompensated loop (see the
/// module docs). An eigenvalue with positive real part gives a negative damping ratio; a
/// mode pushed onto the real axis reports a damped frequency of 0.
pub fn first_mode(
    dt: &Drivetrain,
    cfg: &LoopConfig,
    comp: &Compensator,
) -> Result<DampedMode, ParamsError> {
    validate(cfg, comp)?;
    let m = Modes::of(dt)?;
    let w1 = m.omega_rad_s[1];
    let zeta1 = m.damping_ratio[1];
    // Start: the eigenvalue of the uncompensated loop nearest the drivetrain's first mode.
    let mut target = Complex::new(-zeta1 * w1, w1 * (1.0 - zeta1 * zeta1).sqrt());
    for step in 0..=CONTINUATION_STEPS {
        let scale = step as f64 / CONTINUATION_STEPS as f64;
        let ev = loop_matrix(dt, &m, cfg, comp, scale).complex_eigenvalues();
        let mut best = None;
        let mut best_d = f64::INFINITY;
        for z in ev.iter() {
            // Compare in the upper half plane (conjugates are the same mode).
            let z = Complex::new(z.re, z.im.abs());
            let d = (z - target).norm();
            if d < best_d {
                best_d = d;
                best = Some(z);
            }
        }
        match best {
            Some(z) => target = z,
            None => {
                return Err(ParamsError::Model(
                    "closed loop has no eigenvalues".to_owned(),
                ));
            }
        }
    }
    Ok(DampedMode::from_eigenvalue(target.re, target.im))
}
