//! Numbers of the NREL GRC 750 kW turbine that the controller's default configuration uses.
//!
//! ONE place for turbine numbers. Each constant carries its provenance:
//! **published** (paper / GRC documents), **derived** (computed from published numbers),
//! **assumed** (engineering estimate, reasoning given) or **calibrated**.
//!
//! The plant's documented parameter set is `plant-emulator/params/grc750.toml`; each number
//! taken from it names its field. They are copied, not parsed at run time (the controller is
//! `no_std` firmware); `plant-emulator/tests/grc_numbers.rs` checks every copied number against
//! that file, every "≈" figure below against its constant, and these constants against
//! [`crate::Config::GRC`].

/// Overall gearbox ratio N (generator speed / rotor speed). **Derived** from the tooth counts
/// (99/21 + 1) · 82/23 · 88/22 = 81.4907 (published: 81.491).
pub const GEAR_RATIO: f64 = 81.4907;

/// First drivetrain eigenfrequency in Hz. **Published** (paper, Section III / Table III).
pub const FIRST_EIGENFREQUENCY_HZ: f64 = 2.24;

/// Rotor radius in m. **Published** (rotor diameter 48.2 m).
pub const ROTOR_RADIUS_M: f64 = 24.1;

/// Air density in kg/m³. **Assumed** (ISA sea level, the usual reference value).
pub const AIR_DENSITY_KG_M3: f64 = 1.225;

/// Optimum tip-speed ratio. **Assumed** by the plant (`[aero] lambda_opt = 6.6` in
/// `plant-emulator/params/grc750.toml`): the 9 m/s optimum is 23.5 rpm, above the 22.4 rpm 6P
/// resonance.
pub const LAMBDA_OPT: f64 = 6.6;

/// Maximum power coefficient. **Calibrated** by the plant (`[aero] cp_max = 0.425`: region-2
/// power reaches 750 kW at the published 11.7 m/s).
pub const CP_MAX: f64 = 0.425;

/// Region-2 gain on the low-speed side, N·m/(rad/s)²: k_opt = ½·ρ·π·R⁵·Cp_max/λ_opt³.
/// **Derived** from the constants above (≈ 2.31e4).
pub const K_OPT_LSS: f64 = 0.5
    * AIR_DENSITY_KG_M3
    * core::f64::consts::PI
    * (ROTOR_RADIUS_M * ROTOR_RADIUS_M * ROTOR_RADIUS_M * ROTOR_RADIUS_M * ROTOR_RADIUS_M)
    * CP_MAX
    / (LAMBDA_OPT * LAMBDA_OPT * LAMBDA_OPT);

/// Region-2 gain referred to the generator: τ_gen = k·ω_gen², k = k_opt/N³ (≈ 0.0427).
/// **Derived**.
pub const K_OPT_GEN: f64 = K_OPT_LSS / (GEAR_RATIO * GEAR_RATIO * GEAR_RATIO);

/// Rated electrical power in W. **Published**.
pub const RATED_POWER_W: f64 = 750.0e3;

/// Rated generator torque in N·m (generator side). **Derived**: k·ω_gen² at the rated 11.7 m/s
/// (30.6 rpm rotor, 261 rad/s generator) is 2913 N·m; rounded up to 3000 N·m so the limit is
/// not met inside region 2.
pub const RATED_TORQUE_GEN_NM: f64 = 3000.0;

/// Rotor (hub + blades) inertia in kg·m². **Derived** from the plant's `[drivetrain.rotor]`:
/// per blade m·(L²/6 + 2·r_h·L/3 + r_h²) with m = 3400 kg, L = 22.6 m, r_h = 1.5 m
/// (tapered-blade gyration 0.408·L, assumed there), plus the 3000 kg hub as a disc.
pub const ROTOR_INERTIA_KG_M2: f64 =
    3.0 * 3400.0 * (22.6 * 22.6 / 6.0 + 2.0 * 1.5 * 22.6 / 3.0 + 1.5 * 1.5)
        + 0.5 * 3000.0 * 1.5 * 1.5;

/// Generator rotor inertia in kg·m² (high-speed side). **Assumed** by the plant
/// (`[drivetrain.generator] inertia_kg_m2 = 20`). Gear inertias are not included here.
pub const GENERATOR_INERTIA_KG_M2: f64 = 20.0;

/// Converter torque lag (first order), s. **Calibrated** by the plant
/// (`[generator.torque_lag] time_constant_s = 0.76e-3`: a first-order fit to the DFIG's torque
/// step).
pub const CONVERTER_LAG_S: f64 = 0.76e-3;

/// Total effective drivetrain inertia on the low-speed side, J_tot = J_rot + N²·J_gen
/// (gear inertias neglected). **Derived** (≈ 1.26e6 kg·m²).
pub const TOTAL_INERTIA_LSS_KG_M2: f64 =
    ROTOR_INERTIA_KG_M2 + GEAR_RATIO * GEAR_RATIO * GENERATOR_INERTIA_KG_M2;

/// Rotor (hub) acceleration per generator acceleration / N in the first drivetrain mode, the
/// two-mass picture: hub and generator swing in antiphase with amplitudes in the inverse ratio
/// of their inertias on the low-speed side, `−N²·J_gen / J_rot` (≈ −0.118). **Derived** from the
/// constants above; the plant's 12-DOF first mode shape gives the value its test checks
/// (`plant-emulator` `tests/loop_analysis.rs`).
pub const FIRST_MODE_ROTOR_PER_GENERATOR: f64 =
    -GEAR_RATIO * GEAR_RATIO * GENERATOR_INERTIA_KG_M2 / ROTOR_INERTIA_KG_M2;
