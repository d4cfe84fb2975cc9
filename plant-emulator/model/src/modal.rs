//! Modal analysis of a lumped drivetrain: the undamped modes of `K φ = ω² M φ`, modal
//! damping, the generator held by the linearised `k_opt·ω²` law, and the paper's Table III.
//!
//! # Method
//!
//! `M` is diagonal and positive, so the symmetric generalised eigenproblem reduces to the
//! standard symmetric one `M^{-1/2} K M^{-1/2} ψ = ω² ψ`, solved with nalgebra's
//! `SymmetricEigen`; `φ = M^{-1/2} ψ` is then mass-normalised (`φᵀ M φ = 1`). Exactly one
//! rigid-body mode (`ω = 0`) is expected: the ring's spring to the housing removes the second.
//! Damping is modal: every elastic mode gets the same ratio `ζ`, which is
//! `C = M Φ diag(2 ζ ω) Φᵀ M` in physical coordinates.
//!
//! With the generator held by the maximum-power law `τ_gen = k_opt ω_rot² / N`, the
//! linearisation about the rotor speed `ω₀` is a damper to ground on the generator DOF with
//! `c_gen = dτ_gen/dω_gen = 2 k_opt ω₀ / N²` (N·m·s/rad); that damping is not proportional,
//! so those modes come from the complex eigenvalues of the first-order state matrix.

use crate::{model::drivetrain::Drivetrain, params::ParamsError};
use core::fmt;
use nalgebra::{DMatrix, DVector};

/// Undamped modes of a drivetrain, mass-normalised, in increasing frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Natural angular frequencies, rad/s; index 0 is the rigid-body mode (exactly 0).
    pub omega_rad_s: Vec<f64>,
    /// Modal damping ratios (0 for the rigid-body mode).
    pub damping_ratio: Vec<f64>,
    /// Mode shapes as columns, `φᵀ M φ = I` (rad per unit modal coordinate).
    pub shapes: DMatrix<f64>,
}

impl Modes {
    /// Modal analysis of `dt`.
    pub fn of(dt: &Drivetrain) -> Result<Self, ParamsError> {
        let n = dt.dof_count();
        let m = dt.mass_matrix();
        let k = dt.stiffness_matrix();
        let mut inv_sqrt = DVector::zeros(n);
        for j in 0..n {
            let mj = m[(j, j)];
            if !(mj.is_finite() && mj > 0.0) {
                return Err(ParamsError::Model(format!(
                    "inertia of DOF `{}` must be > 0, got {mj}",
                    dt.dofs[j].name
                )));
            }
            inv_sqrt[j] = 1.0 / mj.sqrt();
        }
        let a = DMatrix::from_fn(n, n, |i, j| inv_sqrt[i] * k[(i, j)] * inv_sqrt[j]);
        let eig = a.symmetric_eigen();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));
        let lambda_max = eig.eigenvalues.iter().fold(0.0_f64, |a, &b| a.max(b.abs()));
        let tol = 1e-10 * lambda_max.max(1.0);
        let rigid = order
            .iter()
            .filter(|&&i| eig.eigenvalues[i].abs() <= tol)
            .count();
        if rigid != 1 {
            return Err(ParamsError::Model(format!(
                "the drivetrain must have exactly one rigid-body mode, found {rigid} (disconnected or grounded DOFs?)"
            )));
        }
        let mut omega = Vec::with_capacity(n);
        let mut shapes = DMatrix::zeros(n, n);
        for (col, &i) in order.iter().enumerate() {
            let lam = eig.eigenvalues[i];
            if col > 0 && lam <= tol {
                return Err(ParamsError::Model(format!(
                    "stiffness matrix is not positive semi-definite (eigenvalue {lam})"
                )));
            }
            omega.push(if col == 0 { 0.0 } else { lam.sqrt() });
            // Sign convention: the rotor entry of each shape is >= 0 (generator entry if the
            // rotor does not move), so shapes are reproducible.
            let psi = eig.eigenvectors.column(i);
            let pivot = if psi[dt.rotor_dof].abs() > 1e-12 {
                psi[dt.rotor_dof]
            } else {
                psi[dt.generator_dof]
            };
            let s = if pivot < 0.0 { -1.0 } else { 1.0 };
            for j in 0..n {
                shapes[(j, col)] = s * psi[j] * inv_sqrt[j];
            }
        }
        let zeta = dt.modal_damping_ratio;
        let damping_ratio = (0..n).map(|i| if i == 0 { 0.0 } else { zeta }).collect();
        Ok(Self {
            omega_rad_s: omega,
            damping_ratio,
            shapes,
        })
    }

    /// Number of modes (= DOFs, rigid-body mode included).
    pub fn len(&self) -> usize {
        self.omega_rad_s.len()
    }

    /// True when there are no modes.
    pub fn is_empty(&self) -> bool {
        self.omega_rad_s.is_empty()
    }

    /// Natural frequency of mode `i`, Hz.
    pub fn frequency_hz(&self, i: usize) -> f64 {
        self.omega_rad_s[i] / (2.0 * core::f64::consts::PI)
    }

    /// First elastic eigenfrequency, Hz.
    pub fn first_elastic_hz(&self) -> f64 {
        self.frequency_hz(1)
    }

    /// The rigid-body speed ratio between two DOFs, `φ₀[b] / φ₀[a]` (e.g. generator/rotor
    /// gives the gear ratio).
    pub fn rigid_ratio(&self, a: usize, b: usize) -> f64 {
        self.shapes[(b, 0)] / self.shapes[(a, 0)]
    }

    /// Total inertia referred to DOF `a` (kg·m²), `1/φ₀[a]²` for the mass-normalised rigid mode.
    pub fn referred_inertia_kg_m2(&self, a: usize) -> f64 {
        1.0 / self.shapes[(a, 0)].powi(2)
    }

    /// Share of mode `i`'s kinetic energy held by each DOF (sums to 1).
    pub fn energy_shares(&self, dt: &Drivetrain, i: usize) -> Vec<f64> {
        dt.dofs
            .iter()
            .enumerate()
            .map(|(j, d)| d.inertia_kg_m2 * self.shapes[(j, i)].powi(2))
            .collect()
    }

    /// The modal damping matrix `C = M Φ diag(2 ζ ω) Φᵀ M`, N·m·s/rad.
    pub fn damping_matrix(&self, dt: &Drivetrain) -> DMatrix<f64> {
        let m = dt.mass_matrix();
        let d = DMatrix::from_diagonal(&DVector::from_iterator(
            self.len(),
            (0..self.len()).map(|i| 2.0 * self.damping_ratio[i] * self.omega_rad_s[i]),
        ));
        let mp = &m * &self.shapes;
        &mp * d * mp.transpose()
    }
}

/// A damped mode from a complex eigenvalue `λ = −ζω ± jω√(1−ζ²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampedMode {
    /// Undamped natural frequency `|λ|/2π`, Hz.
    pub natural_hz: f64,
    /// Damped frequency `Im λ / 2π`, Hz.
    pub damped_hz: f64,
    /// Damping ratio `−Re λ / |λ|` (negative: unstable).
    pub damping_ratio: f64,
}

impl DampedMode {
    /// From a complex eigenvalue (rad/s).
    pub fn from_eigenvalue(re: f64, im: f64) -> Self {
        let mag = re.hypot(im);
        Self {
            natural_hz: mag / (2.0 * core::f64::consts::PI),
            damped_hz: im.abs() / (2.0 * core::f64::consts::PI),
            damping_ratio: if mag > 0.0 { -re / mag } else { 0.0 },
        }
    }
}

/// The oscillatory modes (Im λ > 0) of `M ẍ + C ẋ + K x = 0`, sorted by natural frequency.
///
/// Real eigenvalues (the rigid-body mode, over-damped motion) are not returned.
pub fn damped_modes(m: &DMatrix<f64>, c: &DMatrix<f64>, k: &DMatrix<f64>) -> Vec<DampedMode> {
    let n = m.nrows();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        let mi = m[(i, i)];
        for j in 0..n {
            a[(n + i, j)] = -k[(i, j)] / mi;
            a[(n + i, n + j)] = -c[(i, j)] / mi;
        }
    }
    oscillatory(&a)
}

/// Oscillatory eigenvalues of a real state matrix, as [`DampedMode`]s sorted by frequency.
pub fn oscillatory(a: &DMatrix<f64>) -> Vec<DampedMode> {
    let ev = a.complex_eigenvalues();
    let scale = ev.iter().fold(1.0_f64, |s, z| s.max(z.norm()));
    let mut modes: Vec<DampedMode> = ev
        .iter()
        .filter(|z| z.im > 1e-9 * scale)
        .map(|z| DampedMode::from_eigenvalue(z.re, z.im))
        .collect();
    modes.sort_by(|x, y| x.natural_hz.total_cmp(&y.natural_hz));
    modes
}

/// Damping of the generator DOF (N·m·s/rad) from the `k_opt ω²` law linearised at rotor speed
/// `rotor_speed_rad_s`: `2 k_opt ω₀ / N²` with `k_opt` on the low-speed side (N·m·s²/rad²).
pub fn kopt_generator_damping(kopt_nm_s2: f64, rotor_speed_rad_s: f64, gear_ratio: f64) -> f64 {
    2.0 * kopt_nm_s2 * rotor_speed_rad_s / (gear_ratio * gear_ratio)
}

/// One row of Table III.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeRow {
    /// Mode number (1 = first elastic mode).
    pub number: usize,
    /// Free drivetrain natural frequency, Hz.
    pub free_hz: f64,
    /// Free drivetrain damping ratio (modal).
    pub free_damping_ratio: f64,
    /// With the generator held by the linearised `k_opt ω²` law: natural frequency, Hz.
    pub held_hz: f64,
    /// With the generator held: damping ratio.
    pub held_damping_ratio: f64,
    /// The DOF holding the largest share of the mode's kinetic energy, and that share.
    pub dominant_dof: (String, f64),
}

/// Table III: eigenfrequencies and damping ratios of the drivetrain, free and held by the
/// `k_opt ω²` law.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalTable {
    /// Rotor speed of the linearisation, rad/s.
    pub rotor_speed_rad_s: f64,
    /// `k_opt` used (LSS side), N·m·s²/rad².
    pub kopt_nm_s2: f64,
    /// Gear ratio from the rigid-body mode.
    pub gear_ratio: f64,
    /// Rows, one per elastic mode.
    pub rows: Vec<ModeRow>,
}

impl ModalTable {
    /// Build the table for `dt` with the law linearised at `rotor_speed_rad_s`.
    pub fn new(
        dt: &Drivetrain,
        kopt_nm_s2: f64,
        rotor_speed_rad_s: f64,
    ) -> Result<Self, ParamsError> {
        let modes = Modes::of(dt)?;
        let ratio = modes.rigid_ratio(dt.rotor_dof, dt.generator_dof);
        let m = dt.mass_matrix();
        let k = dt.stiffness_matrix();
        let mut c = modes.damping_matrix(dt);
        let g = dt.generator_dof;
        c[(g, g)] += kopt_generator_damping(kopt_nm_s2, rotor_speed_rad_s, ratio);
        let held = damped_modes(&m, &c, &k);
        let rows = (1..modes.len())
            .map(|i| {
                let shares = modes.energy_shares(dt, i);
                let (j, s) = shares
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map(|(j, s)| (j, *s))
                    .unwrap_or((0, 0.0));
                let h = held.get(i - 1).copied().unwrap_or(DampedMode {
                    natural_hz: f64::NAN,
                    damped_hz: f64::NAN,
                    damping_ratio: f64::NAN,
                });
                ModeRow {
                    number: i,
                    free_hz: modes.frequency_hz(i),
                    free_damping_ratio: modes.damping_ratio[i],
                    held_hz: h.natural_hz,
                    held_damping_ratio: h.damping_ratio,
                    dominant_dof: (dt.dofs[j].name.clone(), s),
                }
            })
            .collect();
        Ok(Self {
            rotor_speed_rad_s,
            kopt_nm_s2,
            gear_ratio: ratio,
            rows,
        })
    }
}

impl fmt::Display for ModalTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "TABLE III  Eigenfrequencies of the GRC drivetrain (gear ratio {:.4}; held: k_opt = {:.1} N m s^2/rad^2 at {:.2} rpm)",
            self.gear_ratio,
            self.kopt_nm_s2,
            self.rotor_speed_rad_s * 60.0 / (2.0 * core::f64::consts::PI)
        )?;
        writeln!(
            f,
            "{:>4} | {:>12} {:>8} | {:>12} {:>8} | dominant DOF (kinetic-energy share)",
            "mode", "free [Hz]", "zeta", "held [Hz]", "zeta"
        )?;
        for r in &self.rows {
            writeln!(
                f,
                "{:>4} | {:>12.3} {:>8.4} | {:>12.3} {:>8.4} | {} ({:.0} %)",
                r.number,
                r.free_hz,
                r.free_damping_ratio,
                r.held_hz,
                r.held_damping_ratio,
                r.dominant_dof.0,
                100.0 * r.dominant_dof.1
            )?;
        }
        Ok(())
    }
}
