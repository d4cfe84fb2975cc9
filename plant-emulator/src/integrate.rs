//! Exact zero-order-hold (ZOH) discretisation of a modally damped linear second-order system.
//!
//! # Why this integrator
//!
//! The drivetrain is linear, `M ẍ + C ẋ + K x = B u`, with modal (proportional) damping. In
//! mass-normalised modal coordinates `x = Φ η` it decouples into independent oscillators
//! `η̈ᵢ + 2ζᵢωᵢ η̇ᵢ + ωᵢ² ηᵢ = bᵢᵀ u` with `bᵢ = Φᵀ B` row `i`. For an input held constant over
//! a tick of length `h` (ZOH) the exact update of each oscillator is
//!
//! ```text
//! [η; η̇]ₖ₊₁ = e^{Aᵢh} [η; η̇]ₖ + (∫₀ʰ e^{Aᵢs} ds) [0; 1] bᵢᵀ uₖ
//! ```
//!
//! evaluated here in closed form for `0 ≤ ζ < 1` (`σ = ζω`, `ω_d = ω√(1−ζ²)`):
//! `Φ₁₁ = e^{−σh}(cos ω_d h + σ/ω_d sin ω_d h)`, `Φ₁₂ = e^{−σh} sin(ω_d h)/ω_d`,
//! `Φ₂₁ = −ω² Φ₁₂`, `Φ₂₂ = e^{−σh}(cos ω_d h − σ/ω_d sin ω_d h)`, `Γ₁ = (1 − Φ₁₁)/ω²`, `Γ₂ = Φ₁₂`.
//! The update is exact (to rounding) at any step, so the kHz gear-mesh modes are neither
//! unstable nor inaccurate at the 10 kHz tick, and it costs a few multiply-adds per mode.
//!
//! # Rigid-body mode
//!
//! The rigid-body mode (`ω = 0`) is a double integrator; only its velocity is kept
//! (`η̇ ← η̇ + h bᵀu`), its position is not integrated (it is the unbounded absolute angle).
//! Every elastic modal coordinate is a combination of twists, so nothing grows without bound.
//!
//! This module knows nothing about turbines: it takes modal frequencies, damping ratios and
//! input gains.

use core::fmt;

/// Error building the integrator.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum IntegratorError {
    /// A parameter is out of range.
    Invalid {
        /// Which parameter.
        field: &'static str,
        /// Requirement.
        requirement: &'static str,
        /// Value given.
        value: f64,
    },
}

impl fmt::Display for IntegratorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Invalid {
                field,
                requirement,
                value,
            } => write!(f, "{field} must be {requirement}, got {value}"),
        }
    }
}

impl core::error::Error for IntegratorError {}

/// Per-mode update coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ModeCoef<const NU: usize> {
    a11: f64,
    a12: f64,
    a21: f64,
    a22: f64,
    /// Input gain to the displacement, `Γ₁ bᵢ`.
    g1: [f64; NU],
    /// Input gain to the velocity, `Γ₂ bᵢ`.
    g2: [f64; NU],
}

/// Exact ZOH update coefficients of `n` decoupled modes with `NU` inputs (built once).
///
/// Coefficients are stored per mode (array of structs) so the update loop runs without
/// bounds checks over `zip`ped slices.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalZoh<const NU: usize> {
    dt_s: f64,
    coef: Vec<ModeCoef<NU>>,
}

/// Linear outputs `y = Σᵢ cq[i] ηᵢ + cv[i] η̇ᵢ` evaluated inside the update loop
/// ([`ModalZoh::step_with_outputs`]); one `[f64; NY]` per mode for each of `cq`, `cv`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalOutputs<const NY: usize> {
    /// Output weights of the modal coordinates.
    pub cq: Vec<[f64; NY]>,
    /// Output weights of the modal velocities.
    pub cv: Vec<[f64; NY]>,
}

/// Modal state: coordinates `η` and velocities `η̇` (mode 0 may be a rigid-body mode whose
/// coordinate stays 0).
#[derive(Debug, Clone, PartialEq)]
pub struct ModalState {
    /// Modal coordinates.
    pub q: Vec<f64>,
    /// Modal velocities.
    pub v: Vec<f64>,
}

impl ModalState {
    /// The state at rest, for `n` modes.
    pub fn zeros(n: usize) -> Self {
        Self {
            q: vec![0.0; n],
            v: vec![0.0; n],
        }
    }
}

impl<const NU: usize> ModalZoh<NU> {
    /// Build the update for modes with natural frequencies `omega_rad_s` (a value of exactly 0
    /// marks a rigid-body mode), damping ratios `zeta` and input gains `b` (`bᵢᵀ u` is the
    /// modal force), at step `dt_s`.
    pub fn new(
        omega_rad_s: &[f64],
        zeta: &[f64],
        b: &[[f64; NU]],
        dt_s: f64,
    ) -> Result<Self, IntegratorError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(IntegratorError::Invalid {
                field: "dt_s",
                requirement: "> 0",
                value: dt_s,
            });
        }
        let n = omega_rad_s.len();
        if zeta.len() != n || b.len() != n {
            return Err(IntegratorError::Invalid {
                field: "zeta/b length",
                requirement: "equal to the number of modes",
                value: zeta.len().min(b.len()) as f64,
            });
        }
        let mut z = Self {
            dt_s,
            coef: Vec::with_capacity(n),
        };
        for i in 0..n {
            let (w, ze) = (omega_rad_s[i], zeta[i]);
            if !(w.is_finite() && w >= 0.0) {
                return Err(IntegratorError::Invalid {
                    field: "omega_rad_s",
                    requirement: ">= 0",
                    value: w,
                });
            }
            if !(0.0..1.0).contains(&ze) {
                return Err(IntegratorError::Invalid {
                    field: "zeta",
                    requirement: "in [0, 1)",
                    value: ze,
                });
            }
            let (a11, a12, a21, a22, gam1, gam2) = if w == 0.0 {
                // Rigid-body mode: keep the velocity only.
                (0.0, 0.0, 0.0, 1.0, 0.0, dt_s)
            } else {
                let sigma = ze * w;
                let wd = w * (1.0 - ze * ze).sqrt();
                let e = (-sigma * dt_s).exp();
                let (s, c) = (wd * dt_s).sin_cos();
                let p12 = e * s / wd;
                let p11 = e * (c + sigma / wd * s);
                let p22 = e * (c - sigma / wd * s);
                // 1 − p11 loses digits when w·dt is tiny; use the series there.
                let one_minus_p11 = if w * dt_s < 1e-4 {
                    let x = w * dt_s;
                    x * x / 2.0 - sigma * w * w * dt_s.powi(3) / 3.0
                } else {
                    1.0 - p11
                };
                (p11, p12, -w * w * p12, p22, one_minus_p11 / (w * w), p12)
            };
            z.coef.push(ModeCoef {
                a11,
                a12,
                a21,
                a22,
                g1: b[i].map(|x| x * gam1),
                g2: b[i].map(|x| x * gam2),
            });
        }
        Ok(z)
    }

    /// The step, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Number of modes.
    pub fn mode_count(&self) -> usize {
        self.coef.len()
    }

    /// Advance one step with the input `u` held (no allocation).
    #[inline]
    pub fn step(&self, s: &mut ModalState, u: &[f64; NU]) {
        for ((c, q), v) in self.coef.iter().zip(&mut s.q).zip(&mut s.v) {
            let (f1, f2) = forces(c, u);
            let (qi, vi) = (*q, *v);
            *q = c.a11 * qi + c.a12 * vi + f1;
            *v = c.a21 * qi + c.a22 * vi + f2;
        }
    }

    /// [`Self::step`] and the outputs `y` of the new state, in one pass over the modes.
    /// Modes beyond the lengths of `out.cq` / `out.cv` contribute nothing to `y`.
    #[inline]
    pub fn step_with_outputs<const NY: usize>(
        &self,
        s: &mut ModalState,
        u: &[f64; NU],
        out: &ModalOutputs<NY>,
    ) -> [f64; NY] {
        let mut y = [0.0; NY];
        let iter = self
            .coef
            .iter()
            .zip(&mut s.q)
            .zip(&mut s.v)
            .zip(&out.cq)
            .zip(&out.cv);
        for ((((c, q), v), cq), cv) in iter {
            let (f1, f2) = forces(c, u);
            let (qi, vi) = (*q, *v);
            let (qn, vn) = (c.a11 * qi + c.a12 * vi + f1, c.a21 * qi + c.a22 * vi + f2);
            *q = qn;
            *v = vn;
            for ((yk, a), b) in y.iter_mut().zip(cq).zip(cv) {
                *yk += a * qn + b * vn;
            }
        }
        y
    }
}

#[inline(always)]
fn forces<const NU: usize>(c: &ModeCoef<NU>, u: &[f64; NU]) -> (f64, f64) {
    let (mut f1, mut f2) = (0.0, 0.0);
    for ((g1, g2), uk) in c.g1.iter().zip(&c.g2).zip(u) {
        f1 += g1 * uk;
        f2 += g2 * uk;
    }
    (f1, f2)
}
