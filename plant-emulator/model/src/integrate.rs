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

/// Modes per block of a [`FusedModalZoh`] (structure of arrays, so the update vectorises:
/// one 128-bit register holds a block's coefficient, available on every x86-64 CPU).
const LANES: usize = 2;

/// One mode of a [`FusedModalZoh`] outside the whole blocks: its update and its share of the
/// outputs, the latter expressed in the state at the *start* of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FusedMode<const NU: usize, const NY: usize> {
    c: ModeCoef<NU>,
    /// `cq a11 + cv a21`: weight of `ηᵢ` (start of step) in the outputs after the step.
    yq: [f64; NY],
    /// `cq a12 + cv a22`: weight of `η̇ᵢ` (start of step).
    yv: [f64; NY],
}

/// [`LANES`] consecutive modes of a [`FusedModalZoh`], one array per coefficient (aligned
/// to 16 bytes so packed loads need no unaligned moves).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(16))]
struct FusedBlock<const NU: usize, const NY: usize> {
    a11: [f64; LANES],
    a12: [f64; LANES],
    a21: [f64; LANES],
    a22: [f64; LANES],
    g1: [[f64; LANES]; NU],
    g2: [[f64; LANES]; NU],
    yq: [[f64; LANES]; NY],
    yv: [[f64; LANES]; NY],
}

/// [`ModalZoh`] with linear outputs of the updated state ([`ModalOutputs`]) rewritten as an
/// affine function of the state at the start of the step and the held input:
///
/// ```text
/// y⁺ = Σᵢ cqᵢ ηᵢ⁺ + cvᵢ η̇ᵢ⁺ = Σᵢ (cqᵢ a11ᵢ + cvᵢ a21ᵢ) ηᵢ + (cqᵢ a12ᵢ + cvᵢ a22ᵢ) η̇ᵢ + D u,
/// D = Σᵢ cqᵢ Γ₁ᵢ bᵢᵀ + cvᵢ Γ₂ᵢ bᵢᵀ
/// ```
///
/// The same numbers as [`ModalZoh::step_with_outputs`] up to rounding, but the sum over the
/// modes no longer waits for the input: in a plant loop, where the input (aero and generator
/// torque) depends on the previous outputs, only `D u` (`NY·NU` multiply-adds) lies between
/// the input and the outputs. The coefficients are stored in blocks of four modes (structure
/// of arrays) so the compiler vectorises the update; each mode's update is the same sequence
/// of operations as [`ModalZoh::step`], and the output sums run in a fixed order, so results
/// are deterministic.
#[derive(Debug, Clone, PartialEq)]
pub struct FusedModalZoh<const NU: usize, const NY: usize> {
    dt_s: f64,
    blocks: Vec<FusedBlock<NU, NY>>,
    tail: Vec<FusedMode<NU, NY>>,
    feedthrough: [[f64; NU]; NY],
}

impl<const NU: usize> ModalZoh<NU> {
    /// Fuse the outputs `out` into the update (see [`FusedModalZoh`]). Modes beyond the
    /// lengths of `out.cq` / `out.cv` contribute nothing to the outputs.
    pub fn fuse<const NY: usize>(&self, out: &ModalOutputs<NY>) -> FusedModalZoh<NU, NY> {
        let zero = [0.0; NY];
        let mut feedthrough = [[0.0; NU]; NY];
        let modes: Vec<FusedMode<NU, NY>> = self
            .coef
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let (cq, cv) = match (out.cq.get(i), out.cv.get(i)) {
                    (Some(cq), Some(cv)) => (cq, cv),
                    _ => (&zero, &zero),
                };
                for (k, row) in feedthrough.iter_mut().enumerate() {
                    for (j, d) in row.iter_mut().enumerate() {
                        *d += cq[k] * c.g1[j] + cv[k] * c.g2[j];
                    }
                }
                FusedMode {
                    c: *c,
                    yq: core::array::from_fn(|k| cq[k] * c.a11 + cv[k] * c.a21),
                    yv: core::array::from_fn(|k| cq[k] * c.a12 + cv[k] * c.a22),
                }
            })
            .collect();
        let (whole, tail) = modes.as_chunks::<LANES>();
        let blocks = whole
            .iter()
            .map(|m| FusedBlock {
                a11: m.map(|x| x.c.a11),
                a12: m.map(|x| x.c.a12),
                a21: m.map(|x| x.c.a21),
                a22: m.map(|x| x.c.a22),
                g1: core::array::from_fn(|j| m.map(|x| x.c.g1[j])),
                g2: core::array::from_fn(|j| m.map(|x| x.c.g2[j])),
                yq: core::array::from_fn(|k| m.map(|x| x.yq[k])),
                yv: core::array::from_fn(|k| m.map(|x| x.yv[k])),
            })
            .collect();
        FusedModalZoh {
            dt_s: self.dt_s,
            blocks,
            tail: tail.to_vec(),
            feedthrough,
        }
    }
}

impl<const NU: usize, const NY: usize> FusedModalZoh<NU, NY> {
    /// The step, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Number of modes.
    pub fn mode_count(&self) -> usize {
        self.blocks.len() * LANES + self.tail.len()
    }

    /// Advance one step with the input `u` held and return the outputs of the new state.
    /// The state must have [`Self::mode_count`] modes (a shorter one is updated only in its
    /// whole blocks of four, a longer one only in its first `mode_count` modes). No
    /// allocation, no panic.
    #[inline]
    pub fn step(&self, s: &mut ModalState, u: &[f64; NU]) -> [f64; NY] {
        let n = self.mode_count();
        let q = s.q.get_mut(..n).unwrap_or(&mut []);
        let v = s.v.get_mut(..n).unwrap_or(&mut []);
        let (qb, qt) = q.as_chunks_mut::<LANES>();
        let (vb, vt) = v.as_chunks_mut::<LANES>();
        let mut p = [[0.0; LANES]; NY];
        for ((b, q), v) in self.blocks.iter().zip(qb).zip(vb) {
            let (q0, v0) = (*q, *v);
            for ((pk, yq), yv) in p.iter_mut().zip(&b.yq).zip(&b.yv) {
                *pk = add2(*pk, add2(mul2(*yq, q0), mul2(*yv, v0)));
            }
            let mut f1 = [0.0; LANES];
            let mut f2 = [0.0; LANES];
            for ((g1, g2), &uj) in b.g1.iter().zip(&b.g2).zip(u) {
                f1 = add2(f1, mul2(*g1, [uj; LANES]));
                f2 = add2(f2, mul2(*g2, [uj; LANES]));
            }
            *q = add2(add2(mul2(b.a11, q0), mul2(b.a12, v0)), f1);
            *v = add2(add2(mul2(b.a21, q0), mul2(b.a22, v0)), f2);
        }
        let mut y: [f64; NY] = core::array::from_fn(|k| p[k][0] + p[k][1]);
        for ((m, q), v) in self.tail.iter().zip(qt).zip(vt) {
            let (qi, vi) = (*q, *v);
            for ((yk, a), b) in y.iter_mut().zip(&m.yq).zip(&m.yv) {
                *yk += a * qi + b * vi;
            }
            let (f1, f2) = forces(&m.c, u);
            *q = m.c.a11 * qi + m.c.a12 * vi + f1;
            *v = m.c.a21 * qi + m.c.a22 * vi + f2;
        }
        for (yk, row) in y.iter_mut().zip(&self.feedthrough) {
            for (d, uj) in row.iter().zip(u) {
                *yk += d * uj;
            }
        }
        y
    }
}

/// Lane-wise product (written out so the compiler emits packed instructions).
#[inline(always)]
fn mul2(a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES] {
    [a[0] * b[0], a[1] * b[1]]
}

/// Lane-wise sum.
#[inline(always)]
fn add2(a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES] {
    [a[0] + b[0], a[1] + b[1]]
}
