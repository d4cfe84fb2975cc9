//! The DFIG's flux equations discretised exactly for a fixed tick (zero-order hold), with the
//! slip-speed dependence tabulated and interpolated linearly.
//!
//! # Why
//!
//! For a held rotor voltage and a held generator speed the four flux equations of
//! [`DfigModel`] are linear with constant coefficients. In complex form (`ψ = [ψ_s, ψ_r]`,
//! synchronous frame, see [`super::dfig`]):
//!
//! ```text
//! dψ/dt = A(ω_slip) ψ + [v_s; v_r],   A = [[a_ss − j ω_s, a_sr], [a_rs, a_rr − j ω_slip]]
//! ```
//!
//! so one tick `h` is exactly `ψ⁺ = Φ ψ + Γ [v_s; v_r]` with `Φ = e^{A h}` and
//! `Γ = ∫₀ʰ e^{A s} ds` (both 2×2 complex, from one 4×4 complex matrix exponential of
//! `[[A h, I h], [0, 0]]`). The grid voltage `v_s = j V̂` is constant, so `Γ [v_s; 0]` is a
//! constant vector. Applying `Φ` and `Γ` costs 6 complex multiply-adds, against four
//! evaluations of the derivative (and their serial dependency) for one RK4 step.
//!
//! # Speed dependence
//!
//! Only `A`'s rotor entry depends on the speed, through `ω_slip = ω_s − p ω_gen`. `Φ` and `Γ`
//! are computed at build time at nodes spaced [`SLIP_NODE_SPACING_RAD_S`] apart over
//! `ω_slip ∈ [−ω_s, ω_s]` (generator speed 0 … 2× synchronous) and interpolated linearly in
//! `ω_slip` (a first-order-in-speed correction between nodes, continuous across them). The
//! interpolation error is at most `Δ²/8 · max‖∂²Φ/∂ω_slip²‖ ≈ Δ² h² / 8` relative to the flux
//! (`∂²Φ/∂ω² ≈ −h² E²` for small `h`, `E` the unit rotor rotation), i.e. ≈ 3e-10 per tick at
//! `Δ = 0.5 rad/s`, `h = 100 µs`, below RK4's local error at this tick (measured over a torque
//! step with a speed ramp: torque within 5e-6 N·m of RK4 with 64 substeps, against 2e-5 N·m
//! for one RK4 step per tick). The
//! `tests/dfig_zoh.rs` tests check the interpolation against the exact exponential between
//! every pair of nodes and a whole trajectory against RK4 with 64 substeps.
//!
//! Outside the table (a generator speed below 0 or above twice synchronous, or not finite)
//! the step falls back to [`DfigModel::step`] (RK4), so any input is handled.
//!
//! The rotor-side converter controller is [`DfigModel`]'s, sampled at the start of the tick,
//! so the two integrators differ only in how the held-input flux equations are advanced.

use super::{
    dfig::{DfigError, DfigModel, DfigState},
    generator_outputs::GeneratorOutputs,
};
use nalgebra::{Complex, Matrix4};

/// Spacing of the slip-speed nodes of [`DfigZoh`]'s table, rad/s (electrical; 0.25 rad/s of
/// generator speed with 2 pole pairs).
pub const SLIP_NODE_SPACING_RAD_S: f64 = 0.5;

/// Coefficients at one node and their increments to the next node, each 16 reals: `Φ_ss`,
/// `Φ_sr`, `Φ_rs`, `Φ_rr`, `g_s`, `g_r` (rotor-voltage columns of `Γ`), `c_s`, `c_r` (the
/// grid-voltage response), every complex number as `(re, im)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
struct Interval {
    at: [f64; 16],
    slope: [f64; 16],
}

/// A [`DfigModel`] discretised exactly for one tick, built once by [`DfigZoh::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct DfigZoh {
    model: DfigModel,
    dt_s: f64,
    slip_min_rad_s: f64,
    inv_spacing: f64,
    intervals: Vec<Interval>,
}

/// `Φ`, `Γ` columns and the grid-voltage response at slip speed `w`, as 16 reals.
fn coefficients_at(model: &DfigModel, dt_s: f64, w: f64) -> [f64; 16] {
    let (a_ss, a_sr, a_rs, a_rr, omega_s, v_sq) = model.flux_coefficients();
    let c = |re: f64, im: f64| Complex::new(re * dt_s, im * dt_s);
    let z = Complex::new(0.0, 0.0);
    let m = Matrix4::new(
        c(a_ss, -omega_s),
        c(a_sr, 0.0),
        c(1.0, 0.0),
        z,
        c(a_rs, 0.0),
        c(a_rr, -w),
        z,
        c(1.0, 0.0),
        z,
        z,
        z,
        z,
        z,
        z,
        z,
        z,
    );
    let e = m.exp();
    let v_s = Complex::new(0.0, v_sq);
    let vals = [
        e[(0, 0)],
        e[(0, 1)],
        e[(1, 0)],
        e[(1, 1)],
        e[(0, 3)],
        e[(1, 3)],
        e[(0, 2)] * v_s,
        e[(1, 2)] * v_s,
    ];
    let mut out = [0.0; 16];
    for (o, v) in out.chunks_exact_mut(2).zip(vals) {
        o[0] = v.re;
        o[1] = v.im;
    }
    out
}

impl DfigZoh {
    /// Discretise `model` for the tick `dt_s` (builds the slip-speed table: about 1500
    /// 4×4 complex matrix exponentials, 390 KB).
    ///
    /// ```
    /// use plant_model::model::dfig_zoh::DfigZoh;
    /// let m = plant_model::PlantParams::grc750()?.generator.dfig.try_build()?;
    /// let z = DfigZoh::new(&m, 1e-4)?;
    /// let mut s = m.steady_state(2000.0);
    /// let out = z.step(&mut s, 2000.0, 190.0);
    /// assert!((out.torque_em_nm - 2000.0).abs() < 1e-6);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(model: &DfigModel, dt_s: f64) -> Result<Self, DfigError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(DfigError {
                section: super::dfig::SECTION,
                field: "dt_s",
                reason: "(the physics tick) must be finite and > 0",
                value: dt_s,
            });
        }
        let (_, _, _, _, omega_s, _) = model.flux_coefficients();
        let count = (2.0 * omega_s / SLIP_NODE_SPACING_RAD_S).ceil().max(1.0) as usize;
        let spacing = 2.0 * omega_s / count as f64;
        let slip_min_rad_s = -omega_s;
        let nodes: Vec<[f64; 16]> = (0..=count)
            .map(|i| coefficients_at(model, dt_s, slip_min_rad_s + i as f64 * spacing))
            .collect();
        let intervals = nodes
            .windows(2)
            .map(|w| Interval {
                at: w[0],
                slope: core::array::from_fn(|j| w[1][j] - w[0][j]),
            })
            .collect();
        Ok(Self {
            model: model.clone(),
            dt_s,
            slip_min_rad_s,
            inv_spacing: 1.0 / spacing,
            intervals,
        })
    }

    /// The tick this discretisation is for, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The continuous model.
    pub fn model(&self) -> &DfigModel {
        &self.model
    }

    /// Number of slip-speed intervals in the table.
    pub fn interval_count(&self) -> usize {
        self.intervals.len()
    }

    /// The interpolated `(Φ, Γ_r, Γ v_s)` coefficients at slip speed `slip_rad_s` as 16 reals
    /// (order in the module docs), or `None` outside the table. For tests and analysis.
    pub fn coefficients(&self, slip_rad_s: f64) -> Option<[f64; 16]> {
        self.interpolate(slip_rad_s)
    }

    #[inline(always)]
    fn interpolate(&self, slip_rad_s: f64) -> Option<[f64; 16]> {
        let t = (slip_rad_s - self.slip_min_rad_s) * self.inv_spacing;
        if t.is_nan() || t < 0.0 {
            return None;
        }
        let i = t as usize;
        let iv = self.intervals.get(i)?;
        let f = t - i as f64;
        Some(core::array::from_fn(|j| iv.at[j] + f * iv.slope[j]))
    }

    /// The exact (not interpolated) coefficients at `slip_rad_s`, from a matrix exponential.
    /// For tests and analysis.
    pub fn exact_coefficients(&self, slip_rad_s: f64) -> [f64; 16] {
        coefficients_at(&self.model, self.dt_s, slip_rad_s)
    }

    // The signature of `DfigModel::step` without `dt_s`, which this model fixes when it is
    // built: `Plant::step` calls this one when the table exists, else the model's own.
    /// Advance one tick: the converter controller of [`DfigModel`] sampled at the start of
    /// the tick, then the exact held-input flux update. Same arguments and outputs as
    /// [`DfigModel::step`] at `dt_s = self.dt_s()`. No allocation, no panic, no
    /// trigonometry.
    #[inline]
    pub fn step(
        &self,
        state: &mut DfigState,
        torque_ref_nm: f64,
        gen_speed_rad_s: f64,
    ) -> GeneratorOutputs {
        let w = self.model.slip_speed_rad_s(gen_speed_rad_s);
        let Some(k) = self.interpolate(w) else {
            return self
                .model
                .step(state, torque_ref_nm, gen_speed_rad_s, self.dt_s);
        };
        let v = self.model.control(state, torque_ref_nm, w, self.dt_s);
        let [sd, sq] = state.psi_s_wb;
        let [rd, rq] = state.psi_r_wb;
        // (a + jb)(x + jy) = (ax − by) + j(ay + bx), summed over ψ_s, ψ_r, v_r; plus c.
        state.psi_s_wb = [
            k[0] * sd - k[1] * sq + k[2] * rd - k[3] * rq + k[8] * v[0] - k[9] * v[1] + k[12],
            k[0] * sq + k[1] * sd + k[2] * rq + k[3] * rd + k[8] * v[1] + k[9] * v[0] + k[13],
        ];
        state.psi_r_wb = [
            k[4] * sd - k[5] * sq + k[6] * rd - k[7] * rq + k[10] * v[0] - k[11] * v[1] + k[14],
            k[4] * sq + k[5] * sd + k[6] * rq + k[7] * rd + k[10] * v[1] + k[11] * v[0] + k[15],
        ];
        self.model.outputs(state, v, w)
    }
}
