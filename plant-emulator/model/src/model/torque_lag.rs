//! Reduced generator model: the electromagnetic torque follows its reference through a
//! first-order lag, for fast runs where the DFIG's electrical dynamics do not matter.
//!
//! `τ dT/dt = T* − T`, discretised exactly for a reference held over the tick:
//! `T ← T + (T* − T)(1 − e^(−dt/τ))`. The factor is cached for the most recent `dt` so the
//! periodic path normally costs two multiply-adds; a different `dt` recomputes it (one `exp`).
//!
//! Powers are those of a lossless DFIG in steady state at the same torque and speed:
//! air-gap (stator) power `T·ω_sync`, rotor power `T·(ω_gen − ω_sync)` (delivered to the grid
//! above synchronous speed), grid power `T·ω_gen`. The time constant that makes this lag
//! match the full DFIG with its current controller is measured in `tests/dfig_vs_lag.rs`.

use super::generator_outputs::GeneratorOutputs;
use crate::quantity::{InvalidParam, Quantity};
use serde::{Deserialize, Serialize};

/// Building a [`TorqueLag`] from [`TorqueLagParams`] failed: a field of
/// `[generator.torque_lag]`.
pub type TorqueLagError = InvalidParam;

/// Parameters of the first-order torque lag (each a [`Quantity`] with provenance).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueLagParams {
    /// Time constant, s (calibrated against the DFIG's current loop).
    pub time_constant_s: Quantity,
    /// Synchronous generator speed used for the stator/rotor power split, rad/s
    /// (60 Hz, 2 pole pairs: 188.5).
    pub synchronous_speed_rad_s: Quantity,
}

impl TorqueLagParams {
    /// Every quantity with its field name.
    pub fn quantities(&self) -> Vec<(&'static str, &Quantity)> {
        vec![
            ("time_constant_s", &self.time_constant_s),
            ("synchronous_speed_rad_s", &self.synchronous_speed_rad_s),
        ]
    }

    /// Validates the parameters.
    ///
    /// ```
    /// let p = plant_model::PlantParams::grc750()?;
    /// let lag = p.generator.torque_lag.try_build()?;
    /// assert!(lag.time_constant_s() > 0.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn try_build(&self) -> Result<TorqueLag, TorqueLagError> {
        for (field, q) in self.quantities() {
            q.positive_in("generator.torque_lag", field)?;
        }
        Ok(TorqueLag {
            time_constant_s: self.time_constant_s.value,
            synchronous_speed_rad_s: self.synchronous_speed_rad_s.value,
        })
    }
}

/// First-order torque lag coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueLag {
    time_constant_s: f64,
    synchronous_speed_rad_s: f64,
}

/// State of the torque lag.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TorqueLagState {
    /// Current electromagnetic (braking) torque, N·m.
    pub torque_nm: f64,
    /// `dt` (as bits) the cached factor belongs to; 0 = none.
    cached_dt_bits: u64,
    /// Cached `1 − e^(−dt/τ)`.
    cached_alpha: f64,
}

impl TorqueLagState {
    /// State holding `torque_nm` (steady state at that torque).
    pub fn at_torque(torque_nm: f64) -> Self {
        Self {
            torque_nm,
            ..Self::default()
        }
    }
}

impl TorqueLag {
    /// Synchronous generator speed, rad/s (for the stator/rotor power split and the slip).
    pub fn synchronous_speed_rad_s(&self) -> f64 {
        self.synchronous_speed_rad_s
    }

    /// Time constant, s.
    pub fn time_constant_s(&self) -> f64 {
        self.time_constant_s
    }

    /// Advances the lag by `dt_s` with the reference held; same signature as
    /// [`super::dfig::DfigModel::step`].
    #[inline]
    pub fn step(
        &self,
        state: &mut TorqueLagState,
        torque_ref_nm: f64,
        gen_speed_rad_s: f64,
        dt_s: f64,
    ) -> GeneratorOutputs {
        let bits = dt_s.to_bits();
        if bits != state.cached_dt_bits {
            state.cached_alpha = -(-dt_s / self.time_constant_s).exp_m1();
            state.cached_dt_bits = bits;
        }
        state.torque_nm += (torque_ref_nm - state.torque_nm) * state.cached_alpha;
        let t = state.torque_nm;
        let stator_power_w = t * self.synchronous_speed_rad_s;
        let grid_power_w = t * gen_speed_rad_s;
        GeneratorOutputs {
            torque_em_nm: t,
            stator_power_w,
            rotor_power_w: grid_power_w - stator_power_w,
            grid_power_w,
            stator_reactive_power_var: 0.0,
            copper_loss_w: 0.0,
            slip: 1.0 - gen_speed_rad_s / self.synchronous_speed_rad_s,
            rotor_voltage_v: 0.0,
        }
    }
}
