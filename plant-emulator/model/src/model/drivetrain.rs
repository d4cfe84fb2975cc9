//! General lumped torsional drivetrain: inertias (degrees of freedom) connected by linear
//! springs, assembled into the mass and stiffness matrices `M` and `K`.
//!
//! # Model
//!
//! Each degree of freedom (DOF) `j` is a rigid body rotating about its own axis with inertia
//! `J_j` and absolute rotation `θ_j` (positive in the direction of power flow for the shafts,
//! so shaft torques are positive when the rotor drives the generator). Every elastic element
//! is a spring of stiffness `k` acting on a linear combination of rotations,
//! `δ = Σ c_j θ_j`, so its potential energy is `½ k δ²` and it adds `k c cᵀ` to `K`:
//!
//! - a shaft between DOFs `a` and `b`: `δ = θ_a − θ_b` (N·m/rad stiffness, rad twist);
//! - a gear mesh: a spring along the line of action on the base-circle displacements, e.g.
//!   `δ = r_b1 θ_1 − r_b2 θ_2` for an external mesh in power-flow coordinates (N/m stiffness,
//!   m deflection). With the transverse stiffness `k_gear cos²β` this is Girsang et al. (2)
//!   `k_mesh = k_gear (r_b1 cos β)²` referred to the driving gear;
//! - a spring to ground (the ring gear's coupling to the housing): `δ = θ_ring`.
//!
//! `M` is diagonal. Damping is modal (see [`crate::modal`]); it is not attributed to elements.

use nalgebra::DMatrix;

/// One degree of freedom.
#[derive(Debug, Clone, PartialEq)]
pub struct Inertia {
    /// Name (e.g. `rotor`, `planet 2`).
    pub name: String,
    /// Rotational inertia about its own axis, kg·m².
    pub inertia_kg_m2: f64,
}

/// What an elastic element is (decides the unit of its stiffness and deflection).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    /// Torsional shaft: stiffness N·m/rad, deflection rad.
    Shaft,
    /// Gear mesh along the line of action: stiffness N/m, deflection m.
    Mesh,
    /// Torsional spring to the housing: stiffness N·m/rad, deflection rad.
    Ground,
}

/// A linear spring on a linear combination of DOF rotations.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Name (e.g. `lss`, `sun-planet 1`).
    pub name: String,
    /// Kind.
    pub kind: ElementKind,
    /// Stiffness: N·m/rad for shafts and ground springs, N/m for meshes.
    pub stiffness: f64,
    /// Deflection `δ = Σ c θ_j` as `(dof index, c)` pairs; `c` is dimensionless for shafts
    /// and a base radius in m for meshes.
    pub coefficients: Vec<(usize, f64)>,
    /// Lever arm that turns the spring force into the reported torque, m (1 for shafts and
    /// ground springs; the base radius of the reported gear for meshes).
    pub torque_arm_m: f64,
}

impl Element {
    /// Spring force (N) or torque (N·m) for the given rotations, times the torque arm: the
    /// element's torque in N·m.
    pub fn torque_nm(&self, theta_rad: &[f64]) -> f64 {
        let delta: f64 = self
            .coefficients
            .iter()
            .map(|&(j, c)| c * theta_rad[j])
            .sum();
        self.stiffness * delta * self.torque_arm_m
    }
}

/// A lumped torsional drivetrain.
#[derive(Debug, Clone, PartialEq)]
pub struct Drivetrain {
    /// Degrees of freedom.
    pub dofs: Vec<Inertia>,
    /// Elastic elements.
    pub elements: Vec<Element>,
    /// Index of the rotor DOF (aerodynamic torque acts here).
    pub rotor_dof: usize,
    /// Index of the generator DOF (electromagnetic torque acts here, braking).
    pub generator_dof: usize,
    /// Index of the low-speed shaft element (its torque is the paper's `τ_opp`).
    pub lss_element: usize,
    /// Modal damping ratio of every elastic mode (-).
    pub modal_damping_ratio: f64,
}

impl Drivetrain {
    /// Number of DOFs.
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }

    /// The (diagonal) mass matrix `M`, kg·m².
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            self.dofs.len(),
            self.dofs.iter().map(|d| d.inertia_kg_m2),
        ))
    }

    /// The stiffness matrix `K = Σ k c cᵀ`, N·m/rad.
    pub fn stiffness_matrix(&self) -> DMatrix<f64> {
        let n = self.dofs.len();
        let mut k = DMatrix::zeros(n, n);
        for e in &self.elements {
            for &(a, ca) in &e.coefficients {
                for &(b, cb) in &e.coefficients {
                    k[(a, b)] += e.stiffness * ca * cb;
                }
            }
        }
        k
    }

    /// Potential energy of the springs, J.
    pub fn potential_energy_j(&self, theta_rad: &[f64]) -> f64 {
        self.elements
            .iter()
            .map(|e| {
                let d: f64 = e.coefficients.iter().map(|&(j, c)| c * theta_rad[j]).sum();
                0.5 * e.stiffness * d * d
            })
            .sum()
    }

    /// Kinetic energy, J.
    pub fn kinetic_energy_j(&self, speed_rad_s: &[f64]) -> f64 {
        self.dofs
            .iter()
            .zip(speed_rad_s)
            .map(|(d, w)| 0.5 * d.inertia_kg_m2 * w * w)
            .sum()
    }

    /// Index of a DOF by name.
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.dofs.iter().position(|d| d.name == name)
    }

    /// Index of an element by name.
    pub fn element_index(&self, name: &str) -> Option<usize> {
        self.elements.iter().position(|e| e.name == name)
    }
}
