//! The FAST-style two-mass drivetrain (Girsang et al. Fig. 5: `J_rot`, `k_d`, `c_d`, `N`,
//! `J_gen`) derived from the high-order model.
//!
//! # Derivation
//!
//! - `J_rot`: the high-order rotor inertia.
//! - `N`: the rigid-body speed ratio generator/rotor of the high-order model.
//! - `J_gen` (high-speed side): the high-order total inertia referred to the generator minus
//!   the rotor's share, `J_gen = J_tot,HSS − J_rot/N²`, so both models have the same total
//!   inertia (same rigid-body response to torque).
//! - `k_d` (low-speed side): chosen so the two-mass frequency equals the high-order first
//!   eigenfrequency, `k_d = ω₁² J_rot J'_gen / (J_rot + J'_gen)`, `J'_gen = N² J_gen`.
//! - `c_d`: the same modal damping ratio `ζ`, `c_d = 2 ζ ω₁ J_rot J'_gen / (J_rot + J'_gen)`.
//!
//! Its single elastic mode therefore matches the first high-order mode in frequency and
//! damping; the higher modes are missing (the incompleteness the paper points out).

use crate::{
    modal::Modes,
    model::drivetrain::{Drivetrain, Element, ElementKind, Inertia},
    params::ParamsError,
};

/// The two-mass parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoMassParams {
    /// Rotor inertia, kg·m².
    pub rotor_inertia_kg_m2: f64,
    /// Generator-side inertia (HSS), kg·m².
    pub generator_inertia_kg_m2: f64,
    /// Gear ratio `N` (-).
    pub gear_ratio: f64,
    /// Drivetrain torsional stiffness, low-speed side, N·m/rad.
    pub stiffness_nm_per_rad: f64,
    /// Drivetrain torsional damping, low-speed side, N·m·s/rad.
    pub damping_nm_s_per_rad: f64,
}

impl TwoMassParams {
    /// Derive the two-mass parameters from a high-order drivetrain.
    pub fn from_high_order(dt: &Drivetrain) -> Result<Self, ParamsError> {
        let modes = Modes::of(dt)?;
        let n = modes.rigid_ratio(dt.rotor_dof, dt.generator_dof);
        let j_rot = dt.dofs[dt.rotor_dof].inertia_kg_m2;
        let j_tot_hss = modes.referred_inertia_kg_m2(dt.generator_dof);
        let j_gen = j_tot_hss - j_rot / (n * n);
        if j_gen <= 0.0 {
            return Err(ParamsError::Model(format!(
                "two-mass generator inertia must be > 0, got {j_gen}"
            )));
        }
        let jg_lss = n * n * j_gen;
        let j_eq = j_rot * jg_lss / (j_rot + jg_lss);
        let w1 = modes.omega_rad_s[1];
        Ok(Self {
            rotor_inertia_kg_m2: j_rot,
            generator_inertia_kg_m2: j_gen,
            gear_ratio: n,
            stiffness_nm_per_rad: w1 * w1 * j_eq,
            damping_nm_s_per_rad: 2.0 * dt.modal_damping_ratio * w1 * j_eq,
        })
    }

    /// The two-mass model as a [`Drivetrain`] (DOF 0 rotor, DOF 1 generator; one shaft with
    /// twist `θ_rot − θ_gen/N`). Its modal damping ratio reproduces `c_d`.
    pub fn drivetrain(&self) -> Drivetrain {
        let j_eq = {
            let jg = self.gear_ratio.powi(2) * self.generator_inertia_kg_m2;
            self.rotor_inertia_kg_m2 * jg / (self.rotor_inertia_kg_m2 + jg)
        };
        let w1 = (self.stiffness_nm_per_rad / j_eq).sqrt();
        Drivetrain {
            dofs: vec![
                Inertia {
                    name: "rotor".into(),
                    inertia_kg_m2: self.rotor_inertia_kg_m2,
                },
                Inertia {
                    name: "generator".into(),
                    inertia_kg_m2: self.generator_inertia_kg_m2,
                },
            ],
            elements: vec![Element {
                name: "lss".into(),
                kind: ElementKind::Shaft,
                stiffness: self.stiffness_nm_per_rad,
                coefficients: vec![(0, 1.0), (1, -1.0 / self.gear_ratio)],
                torque_arm_m: 1.0,
            }],
            rotor_dof: 0,
            generator_dof: 1,
            lss_element: 0,
            modal_damping_ratio: self.damping_nm_s_per_rad / (2.0 * w1 * j_eq),
        }
    }
}
