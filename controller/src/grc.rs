//! Numbers of the NREL GRC 750 kW turbine that the controller's default configuration uses.
//!
//! ONE place for turbine numbers. Each constant carries its provenance:
//! **published** (paper / GRC documents), **derived** (computed from published numbers),
//! **assumed** (engineering estimate, reasoning given) or **calibrated**.
//!
//! PROVISIONAL: the plant's documented parameter set (`plant-emulator/params/grc750.toml`) is
//! being written in parallel. The assumed numbers below are placeholders to be replaced by the
//! fields named in each comment once that file exists. They are read by a person, not parsed at
//! run time: the controller is `no_std` firmware.

/// Overall gearbox ratio N (generator speed / rotor speed). **Derived** from the tooth counts
/// (99/21 + 1) · 82/23 · 88/22 = 81.4907 (published: 81.491).
pub const GEAR_RATIO: f64 = 81.4907;

/// First drivetrain eigenfrequency in Hz. **Published** (paper, Section III / Table III).
pub const FIRST_EIGENFREQUENCY_HZ: f64 = 2.24;

/// Rotor radius in m. **Published** (rotor diameter 48.2 m).
pub const ROTOR_RADIUS_M: f64 = 24.1;

/// Air density in kg/m³. **Assumed** (ISA sea level, the usual reference value).
pub const AIR_DENSITY_KG_M3: f64 = 1.225;

/// Optimum tip-speed ratio. **Assumed** (provisional; plant `[aero] lambda_opt`): must put the
/// 9 m/s optimum above 22.5 rpm (λ > 6.31); 7.0 gives 24.96 rpm.
pub const LAMBDA_OPT: f64 = 7.0;

/// Maximum power coefficient. **Assumed** (provisional; plant `[aero] cp_max`).
pub const CP_MAX: f64 = 0.45;

/// Region-2 gain on the low-speed side, N·m/(rad/s)²: k_opt = ½·ρ·π·R⁵·Cp_max/λ_opt³.
/// **Derived** from the constants above (≈ 2.05e4).
pub const K_OPT_LSS: f64 = 0.5
    * AIR_DENSITY_KG_M3
    * core::f64::consts::PI
    * (ROTOR_RADIUS_M * ROTOR_RADIUS_M * ROTOR_RADIUS_M * ROTOR_RADIUS_M * ROTOR_RADIUS_M)
    * CP_MAX
    / (LAMBDA_OPT * LAMBDA_OPT * LAMBDA_OPT);

/// Region-2 gain referred to the generator: τ_gen = k·ω_gen², k = k_opt/N³ (≈ 0.0379).
/// **Derived**.
pub const K_OPT_GEN: f64 = K_OPT_LSS / (GEAR_RATIO * GEAR_RATIO * GEAR_RATIO);

/// Rated electrical power in W. **Published**.
pub const RATED_POWER_W: f64 = 750.0e3;

/// Rated generator torque in N·m (generator side). **Assumed** (provisional): 750 kW at
/// 1790 rpm (187.5 rad/s, rated slip of the 1800 rpm DFIG) ≈ 4000 N·m.
pub const RATED_TORQUE_GEN_NM: f64 = 4000.0;

/// Rotor (hub + blades) inertia in kg·m². **Assumed** (provisional; plant `[turbine]`):
/// 3 blades × 3400 kg at a radius of gyration ≈ 9.4 m → 9.0e5.
pub const ROTOR_INERTIA_KG_M2: f64 = 9.0e5;

/// Generator rotor inertia in kg·m² (high-speed side). **Assumed** (provisional; plant
/// `[generator]`): typical of 750 kW four-pole machines.
pub const GENERATOR_INERTIA_KG_M2: f64 = 30.0;

/// Total effective drivetrain inertia on the low-speed side, J_tot = J_rot + N²·J_gen
/// (gear inertias neglected). **Derived** (≈ 1.10e6 kg·m²).
pub const TOTAL_INERTIA_LSS_KG_M2: f64 =
    ROTOR_INERTIA_KG_M2 + GEAR_RATIO * GEAR_RATIO * GENERATOR_INERTIA_KG_M2;
