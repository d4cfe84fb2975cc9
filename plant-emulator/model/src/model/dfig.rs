//! Doubly fed induction generator (DFIG): dq flux-linkage model in the synchronous frame with
//! an average-model rotor-side converter whose PI current controller tracks the torque
//! reference in stator-flux orientation.
//!
//! # Model
//!
//! Space vectors `x = x_d + j x_q` in a frame rotating at the grid angular frequency `ω_s`,
//! amplitude-invariant Park transform (peak phase values), motor sign convention for currents
//! (current into the machine is positive), rotor quantities referred to the stator:
//!
//! ```text
//! dψ_s/dt = v_s − R_s i_s − j ω_s ψ_s
//! dψ_r/dt = v_r − R_r i_r − j (ω_s − p ω_gen) ψ_r
//! ψ_s = L_s i_s + L_m i_r,   ψ_r = L_m i_s + L_r i_r,   L_s = L_ls + L_m,  L_r = L_lr + L_m
//! T_e = 1.5 p (ψ_sd i_sq − ψ_sq i_sd)        (motor convention; braking torque = −T_e)
//! ```
//!
//! Together with the rotor speed (an input from the drivetrain) this is the classic 5th-order
//! induction machine model; the four electrical states are the stator and rotor flux linkages.
//! The frame is aligned with the grid voltage on the q axis, `v_s = j V̂`, so that in steady
//! state at zero stator reactive power the stator flux lies exactly on the d axis.
//!
//! # Rotor-side converter (average model)
//!
//! The converter is an ideal controlled voltage source (switching averaged over a tick,
//! lossless, no voltage limit). Its controller is sampled once per [`DfigModel::step`] call
//! like converter firmware running at the PWM rate: it measures `ψ_s`, `ψ_r`, `i_r`, computes
//! the rotor-current reference and runs a PI current controller whose output voltage is held
//! over the tick.
//!
//! * Torque: the torque is the cross product `T_b = 1.5 p (L_m/L_s) (ψ_sd i_rq − ψ_sq i_rd)`,
//!   which is frame independent. Using the measured stator-flux vector directly is stator-flux
//!   orientation without forming the flux angle, so no trigonometric function is evaluated per
//!   tick. In steady state the flux sits on the d axis and the reference reduces to the usual
//!   `i_rq* = T* / (1.5 p (L_m/L_s) |ψ_s|)`.
//! * Reactive power: zero stator reactive power means `i_sd = 0` (grid voltage on q), i.e.
//!   `i_rd* = ψ_sd / L_m`: the machine is magnetised from the rotor side.
//! * PI with internal-model tuning: `K_p = σ L_r ω_c`, `K_i = R_r ω_c` (pole-zero cancellation
//!   of the rotor transient), plus the slip-voltage feed-forward `j ω_slip ψ_r`, which gives a
//!   first-order current loop of bandwidth `ω_c`.
//!
//! # Integration
//!
//! Over one tick the inputs (grid voltage, rotor voltage, speed) are constant and the four
//! flux states are integrated with classical RK4 (`substeps` per call). The stiffest eigenvalue
//! is the stator-flux mode at `−R_s/(σL_s) ± j ω_s` (|λ| ≈ 380 s⁻¹), so `|λ·dt| ≈ 0.04` at a
//! 10 kHz tick: RK4 is well inside its stability region and its local error is ~1e-8 relative
//! (see `tests/dfig.rs` for the comparison with 64 substeps). The derivative is the sparse
//! `A x + b` (12 multiply-adds), so one step costs about 120 flops, one division and one
//! square root, no allocation and no trigonometry.
//!
//! # Per-unit data and scaling
//!
//! Base quantities: `S_b` = rated power, `V_b` = rated line-to-line RMS voltage,
//! `Z_b = V_b²/S_b`, `ω_b = 2π f_grid`, `L_b = Z_b/ω_b`, peak phase voltage `V̂ = V_b √(2/3)`.
//! Scaling a machine to another rating at equal per-unit values keeps every per-unit
//! impedance, so `R = r_pu Z_b`, `L = l_pu L_b` with the new `S_b` (derived). The stand-in data
//! are Abad et al., *Doubly Fed Induction Machine* (Wiley 2011), ch. 3, 2 MW machine, scaled
//! to 750 kW (see `params/grc750.toml`, section `[generator]`).

use super::generator_outputs::GeneratorOutputs;
use crate::quantity::{InvalidParam, Quantity};
use serde::{Deserialize, Serialize};

/// Building a [`DfigModel`] from [`DfigParams`] failed: a field of `[generator.dfig]`.
pub type DfigError = InvalidParam;

/// The section of the DFIG's parameters in the parameter file.
pub(crate) const SECTION: &str = "generator.dfig";

/// Electrical data of the DFIG and its rotor-side converter (per-unit machine data, SI rest).
///
/// Every physical number is a [`Quantity`] with provenance (see [`crate::params`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DfigParams {
    /// Rated (base) apparent power, W. GRC: 750 000.
    pub rated_power_w: Quantity,
    /// Rated line-to-line RMS stator voltage, V. Abad 2 MW machine: 690.
    pub rated_voltage_v: Quantity,
    /// Grid frequency, Hz. 60 (1800 rpm synchronous speed with 2 pole pairs).
    pub grid_frequency_hz: Quantity,
    /// Number of pole pairs (a whole number). 2.
    pub pole_pairs: Quantity,
    /// Stator resistance, per unit of `Z_b`. 0.0109.
    pub stator_resistance_pu: Quantity,
    /// Stator leakage inductance, per unit of `L_b`. 0.115.
    pub stator_leakage_inductance_pu: Quantity,
    /// Magnetising inductance, per unit of `L_b`. 3.30.
    pub magnetizing_inductance_pu: Quantity,
    /// Rotor resistance referred to the stator, per unit. 0.0122.
    pub rotor_resistance_pu: Quantity,
    /// Rotor leakage inductance referred to the stator, per unit. 0.115.
    pub rotor_leakage_inductance_pu: Quantity,
    /// Stator-to-rotor turns ratio `N_s/N_r`, used only to report the physical rotor voltage.
    /// 1/3.
    pub turns_ratio: Quantity,
    /// Bandwidth of the rotor current loop, Hz. 200 (assumed).
    pub current_loop_bandwidth_hz: Quantity,
    /// RK4 substeps per `step` call (a numerical setting, not a physical number, so a bare
    /// integer). Default 1; `tests/dfig.rs` shows that 1 is accurate at a 10 kHz tick.
    #[serde(default = "default_substeps")]
    pub substeps: u32,
}

fn default_substeps() -> u32 {
    1
}

fn positive(field: &'static str, q: &Quantity) -> Result<f64, DfigError> {
    q.positive_in(SECTION, field)
}

impl DfigParams {
    /// Every quantity with its field name.
    pub fn quantities(&self) -> Vec<(&'static str, &Quantity)> {
        vec![
            ("rated_power_w", &self.rated_power_w),
            ("rated_voltage_v", &self.rated_voltage_v),
            ("grid_frequency_hz", &self.grid_frequency_hz),
            ("pole_pairs", &self.pole_pairs),
            ("stator_resistance_pu", &self.stator_resistance_pu),
            (
                "stator_leakage_inductance_pu",
                &self.stator_leakage_inductance_pu,
            ),
            ("magnetizing_inductance_pu", &self.magnetizing_inductance_pu),
            ("rotor_resistance_pu", &self.rotor_resistance_pu),
            (
                "rotor_leakage_inductance_pu",
                &self.rotor_leakage_inductance_pu,
            ),
            ("turns_ratio", &self.turns_ratio),
            ("current_loop_bandwidth_hz", &self.current_loop_bandwidth_hz),
        ]
    }

    /// Validates the data and computes the SI coefficients.
    ///
    /// ```
    /// let p = plant_model::PlantParams::grc750()?;
    /// let model = p.generator.dfig.try_build()?;
    /// assert!((model.synchronous_speed_rad_s() - 60.0 * std::f64::consts::PI).abs() < 1e-9);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn try_build(&self) -> Result<DfigModel, DfigError> {
        let s_b = positive("rated_power_w", &self.rated_power_w)?;
        let v_b = positive("rated_voltage_v", &self.rated_voltage_v)?;
        let f = positive("grid_frequency_hz", &self.grid_frequency_hz)?;
        let p = positive("pole_pairs", &self.pole_pairs)?;
        if p.fract() != 0.0 || p > 64.0 {
            return Err(InvalidParam {
                section: SECTION,
                field: "pole_pairs",
                reason: "must be a whole number in 1..=64",
                value: p,
            });
        }
        let rs_pu = positive("stator_resistance_pu", &self.stator_resistance_pu)?;
        let lls_pu = positive(
            "stator_leakage_inductance_pu",
            &self.stator_leakage_inductance_pu,
        )?;
        let lm_pu = positive("magnetizing_inductance_pu", &self.magnetizing_inductance_pu)?;
        let rr_pu = positive("rotor_resistance_pu", &self.rotor_resistance_pu)?;
        let llr_pu = positive(
            "rotor_leakage_inductance_pu",
            &self.rotor_leakage_inductance_pu,
        )?;
        let turns = positive("turns_ratio", &self.turns_ratio)?;
        let fc = positive("current_loop_bandwidth_hz", &self.current_loop_bandwidth_hz)?;
        if self.substeps == 0 || self.substeps > 1000 {
            return Err(InvalidParam {
                section: SECTION,
                field: "substeps",
                reason: "must be in 1..=1000",
                value: f64::from(self.substeps),
            });
        }
        let omega_s = 2.0 * core::f64::consts::PI * f;
        let z_b = v_b * v_b / s_b;
        let l_b = z_b / omega_s;
        let rs = rs_pu * z_b;
        let rr = rr_pu * z_b;
        let lm = lm_pu * l_b;
        let ls = (lls_pu + lm_pu) * l_b;
        let lr = (llr_pu + lm_pu) * l_b;
        let det = ls * lr - lm * lm;
        let sigma = det / (ls * lr);
        let omega_c = 2.0 * core::f64::consts::PI * fc;
        let v_peak = v_b * (2.0_f64 / 3.0).sqrt();
        let torque_coef = 1.5 * p * lm / ls;
        Ok(DfigModel {
            omega_s,
            pole_pairs: p,
            rs,
            rr,
            ls,
            lr,
            lm,
            inv_det: 1.0 / det,
            a_ss: -rs * lr / det,
            a_sr: rs * lm / det,
            a_rs: rr * lm / det,
            a_rr: -rr * ls / det,
            v_sq: v_peak,
            kp: sigma * lr * omega_c,
            ki: rr * omega_c,
            inv_torque_coef: 1.0 / torque_coef,
            psi_floor: 0.05 * v_peak / omega_s,
            turns_ratio: turns,
            substeps: self.substeps,
            inv_substeps: 1.0 / f64::from(self.substeps),
        })
    }
}

/// SI coefficients of the DFIG, built once by [`DfigParams::try_build`].
#[derive(Debug, Clone, PartialEq)]
pub struct DfigModel {
    omega_s: f64,
    pole_pairs: f64,
    rs: f64,
    rr: f64,
    ls: f64,
    lr: f64,
    lm: f64,
    inv_det: f64,
    /// `−R_s L_r / D`: stator flux self term of `A` (`D = L_s L_r − L_m²`).
    a_ss: f64,
    /// `R_s L_m / D`: rotor flux into the stator flux derivative.
    a_sr: f64,
    /// `R_r L_m / D`: stator flux into the rotor flux derivative.
    a_rs: f64,
    /// `−R_r L_s / D`: rotor flux self term.
    a_rr: f64,
    v_sq: f64,
    kp: f64,
    ki: f64,
    inv_torque_coef: f64,
    psi_floor: f64,
    turns_ratio: f64,
    substeps: u32,
    inv_substeps: f64,
}

/// Electrical state of the DFIG and its current controller (synchronous frame, peak values).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DfigState {
    /// Stator flux linkage `[d, q]`, Wb.
    pub psi_s_wb: [f64; 2],
    /// Rotor flux linkage referred to the stator `[d, q]`, Wb.
    pub psi_r_wb: [f64; 2],
    /// PI current-controller integrator `[d, q]` (rotor voltage referred to stator), V.
    pub integrator_v: [f64; 2],
}

/// Per-tick constant inputs of the flux ODE.
#[derive(Clone, Copy)]
struct Inputs {
    v_r: [f64; 2],
    omega_slip: f64,
}

impl DfigModel {
    /// Synchronous mechanical speed of the generator, rad/s (`ω_s / p`).
    pub fn synchronous_speed_rad_s(&self) -> f64 {
        self.omega_s / self.pole_pairs
    }

    /// Bandwidth of the closed current loop, rad/s.
    pub fn current_loop_bandwidth_rad_s(&self) -> f64 {
        self.ki / self.rr
    }

    /// Stator and rotor currents `([i_sd, i_sq], [i_rd, i_rq])`, A peak, from the fluxes.
    #[inline]
    pub fn currents_a(&self, state: &DfigState) -> ([f64; 2], [f64; 2]) {
        let [sd, sq] = state.psi_s_wb;
        let [rd, rq] = state.psi_r_wb;
        let k = self.inv_det;
        (
            [
                (self.lr * sd - self.lm * rd) * k,
                (self.lr * sq - self.lm * rq) * k,
            ],
            [
                (self.ls * rd - self.lm * sd) * k,
                (self.ls * rq - self.lm * sq) * k,
            ],
        )
    }

    /// Steady state at the given braking torque and generator speed with zero stator reactive
    /// power, controller integrator included, so a run can start without a start-up transient.
    /// The controller's slip feed-forward makes the state independent of the speed.
    pub fn steady_state(&self, torque_nm: f64) -> DfigState {
        // Steady state with i_sd = 0: ψ_sq = 0 and ω_s ψ_sd = V̂ − R_s i_sq with
        // i_sq = −T/(1.5 p ψ_sd): a quadratic in ψ_sd.
        let v = self.v_sq;
        let c = self.rs * torque_nm / (1.5 * self.pole_pairs);
        let disc = (v * v + 4.0 * self.omega_s * c).max(0.0);
        let psi_sd = (v + disc.sqrt()) / (2.0 * self.omega_s);
        let i_sq = -torque_nm / (1.5 * self.pole_pairs * psi_sd);
        let i_rd = psi_sd / self.lm;
        let i_rq = -self.ls * i_sq / self.lm;
        let psi_r = [self.lr * i_rd, self.lm * i_sq + self.lr * i_rq];
        DfigState {
            psi_s_wb: [psi_sd, 0.0],
            psi_r_wb: psi_r,
            // v_r = R_r i_r + j ω_slip ψ_r and the feed-forward supplies the slip part.
            integrator_v: [self.rr * i_rd, self.rr * i_rq],
        }
    }

    /// Flux derivative `A x + b` with `A` written out (12 non-zero entries, currents
    /// eliminated at build time).
    #[inline(always)]
    fn derivative(&self, x: &[f64; 4], u: &Inputs) -> [f64; 4] {
        [
            self.a_ss * x[0] + self.omega_s * x[1] + self.a_sr * x[2],
            self.v_sq - self.omega_s * x[0] + self.a_ss * x[1] + self.a_sr * x[3],
            u.v_r[0] + self.a_rs * x[0] + self.a_rr * x[2] + u.omega_slip * x[3],
            u.v_r[1] + self.a_rs * x[1] - u.omega_slip * x[2] + self.a_rr * x[3],
        ]
    }

    /// Advances the machine by `dt_s` and returns its outputs at the end of the step.
    ///
    /// `torque_ref_nm` is the braking torque reference on the generator shaft, N·m;
    /// `gen_speed_rad_s` the generator (high-speed shaft) speed. No allocation, no panic, no
    /// trigonometry; two divisions and one square root (rotor-voltage magnitude) per call.
    #[inline]
    pub fn step(
        &self,
        state: &mut DfigState,
        torque_ref_nm: f64,
        gen_speed_rad_s: f64,
        dt_s: f64,
    ) -> GeneratorOutputs {
        let omega_slip = self.slip_speed_rad_s(gen_speed_rad_s);
        let v_r = self.control(state, torque_ref_nm, omega_slip, dt_s);
        let u = Inputs { v_r, omega_slip };
        // --- machine: RK4 over the tick with held inputs
        let h = dt_s * self.inv_substeps;
        let mut x = [
            state.psi_s_wb[0],
            state.psi_s_wb[1],
            state.psi_r_wb[0],
            state.psi_r_wb[1],
        ];
        for _ in 0..self.substeps {
            let k1 = self.derivative(&x, &u);
            let x2 = core::array::from_fn(|i| x[i] + 0.5 * h * k1[i]);
            let k2 = self.derivative(&x2, &u);
            let x3 = core::array::from_fn(|i| x[i] + 0.5 * h * k2[i]);
            let k3 = self.derivative(&x3, &u);
            let x4 = core::array::from_fn(|i| x[i] + h * k3[i]);
            let k4 = self.derivative(&x4, &u);
            for i in 0..4 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
        }
        state.psi_s_wb = [x[0], x[1]];
        state.psi_r_wb = [x[2], x[3]];
        self.outputs(state, v_r, omega_slip)
    }

    /// Coefficients of the complex flux equations `dψ/dt = A(ω_slip) ψ + v` with
    /// `ψ = [ψ_s, ψ_r]` and `A = [[a_ss − j ω_s, a_sr], [a_rs, a_rr − j ω_slip]]`:
    /// `(a_ss, a_sr, a_rs, a_rr, ω_s, V̂)` (1/s, rad/s, V; `v_s = j V̂`).
    pub(crate) fn flux_coefficients(&self) -> (f64, f64, f64, f64, f64, f64) {
        (
            self.a_ss,
            self.a_sr,
            self.a_rs,
            self.a_rr,
            self.omega_s,
            self.v_sq,
        )
    }

    /// Electrical slip angular frequency `ω_s − p ω_gen` of the rotor flux in the synchronous
    /// frame, rad/s.
    #[inline(always)]
    pub(crate) fn slip_speed_rad_s(&self, gen_speed_rad_s: f64) -> f64 {
        self.omega_s - self.pole_pairs * gen_speed_rad_s
    }

    /// Rotor-side converter controller, sampled at the start of the tick: updates the PI
    /// integrators (tick `dt_s`) and returns the rotor voltage `[d, q]` held over the tick, V.
    #[inline(always)]
    pub(crate) fn control(
        &self,
        state: &mut DfigState,
        torque_ref_nm: f64,
        omega_slip: f64,
        dt_s: f64,
    ) -> [f64; 2] {
        let (_, i_r) = self.currents_a(state);
        let [psd, psq] = state.psi_s_wb;
        // Guard the flux divisor (only relevant far from normal operation, e.g. de-energised).
        let psd_c = if psd.abs() > self.psi_floor {
            psd
        } else {
            self.psi_floor
        };
        let i_rd_ref = psd / self.lm;
        // T* = c (ψ_sd i_rq − ψ_sq i_rd)  →  i_rq = (T*/c + ψ_sq i_rd*) / ψ_sd
        let i_rq_ref = (torque_ref_nm * self.inv_torque_coef + psq * i_rd_ref) / psd_c;
        let e = [i_rd_ref - i_r[0], i_rq_ref - i_r[1]];
        state.integrator_v[0] += self.ki * e[0] * dt_s;
        state.integrator_v[1] += self.ki * e[1] * dt_s;
        let [rd, rq] = state.psi_r_wb;
        [
            self.kp * e[0] + state.integrator_v[0] - omega_slip * rq,
            self.kp * e[1] + state.integrator_v[1] + omega_slip * rd,
        ]
    }

    /// Outputs for the given state and held rotor voltage.
    #[inline]
    pub(crate) fn outputs(
        &self,
        state: &DfigState,
        v_r: [f64; 2],
        omega_slip: f64,
    ) -> GeneratorOutputs {
        let (i_s, i_r) = self.currents_a(state);
        let [psd, psq] = state.psi_s_wb;
        let torque_em_nm = 1.5 * self.pole_pairs * (psq * i_s[0] - psd * i_s[1]);
        // Grid voltage is (0, V̂): generator-convention powers are minus the absorbed ones.
        let stator_power_w = -1.5 * self.v_sq * i_s[1];
        let stator_reactive_power_var = -1.5 * self.v_sq * i_s[0];
        let rotor_power_w = -1.5 * (v_r[0] * i_r[0] + v_r[1] * i_r[1]);
        let copper_loss_w = 1.5
            * (self.rs * (i_s[0] * i_s[0] + i_s[1] * i_s[1])
                + self.rr * (i_r[0] * i_r[0] + i_r[1] * i_r[1]));
        let v_r_mag2 = v_r[0] * v_r[0] + v_r[1] * v_r[1];
        GeneratorOutputs {
            torque_em_nm,
            stator_power_w,
            rotor_power_w,
            grid_power_w: stator_power_w + rotor_power_w,
            stator_reactive_power_var,
            copper_loss_w,
            slip: omega_slip / self.omega_s,
            rotor_voltage_v: v_r_mag2.sqrt() / self.turns_ratio,
        }
    }
}
