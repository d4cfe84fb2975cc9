//! The plant: drivetrain + generator + aerodynamics stepped at a fixed physics tick.
//!
//! # Architecture
//!
//! Parameters, coefficients, state and integrator are separate:
//!
//! - [`PlantParams`] (immutable, SI units, provenance) is turned once into a [`PlantModel`]
//!   (modal coefficients, the exact ZOH update [`ModalZoh`], the aero and generator models);
//! - [`PlantState`] holds only what changes per tick (modal coordinates, generator state,
//!   azimuth, time);
//! - [`PlantModel::step`] advances a state by one tick; [`Plant`] bundles a model and a state
//!   for the common `plant.step(&inputs)` use.
//!
//! # One tick
//!
//! 1. The generator model steps with the torque reference and the generator speed at the start
//!    of the tick and returns the electromagnetic torque `τ_em`.
//! 2. The aerodynamic torque is evaluated at the start-of-tick rotor speed and azimuth (the
//!    blade-passing harmonics from a `[cos 3ψ, sin 3ψ]` phasor that is rotated by the azimuth
//!    increment each tick and set exactly from ψ at every wrap of ψ, so no `cos` per tick).
//! 3. Both torques are held over the tick (ZOH) and the drivetrain advances exactly (the
//!    modal update with the outputs fused in, [`FusedModalZoh`]); the DFIG's flux equations
//!    advance exactly too ([`DfigZoh`], slip-speed table).
//! 4. The azimuth advances by the trapezoidal mean rotor speed and wraps to `[0, 2π)`.
//!
//! The periodic path ([`PlantModel::step`]) does not allocate. Element (shaft and mesh) torques
//! are computed only on request ([`PlantModel::element_torques_nm`]).

pub use crate::model::generator::{GeneratorModel, GeneratorState};
use crate::{
    aero::AeroModel,
    integrate::{FusedModalZoh, IntegratorError, ModalOutputs, ModalState, ModalZoh},
    modal::Modes,
    model::{
        dfig_zoh::DfigZoh, drivetrain::Drivetrain, generator::GeneratorKind,
        generator_outputs::GeneratorOutputs, grc, two_mass::TwoMassParams,
    },
    params::{DrivetrainKind, ParamsError, PlantParams},
    quantity::InvalidParam,
};
use core::f64::consts::TAU;

/// Default physics tick, s (10 kHz).
pub const DEFAULT_TICK_S: f64 = 1e-4;

/// Building a plant failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlantError {
    /// Drivetrain parameters.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// A field of a model block's section (`aero`, `generator.dfig`,
    /// `generator.torque_lag`), named in the message.
    #[error(transparent)]
    Param(#[from] InvalidParam),
    /// Integrator set-up (e.g. a non-positive tick).
    #[error("integrator: {0}")]
    Integrator(#[from] IntegratorError),
}

/// Inputs of one physics tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInputs {
    /// Electromagnetic torque reference for the converter, generator side, N·m (braking
    /// positive).
    pub torque_ref_nm: f64,
    /// Hub-height wind speed, m/s.
    pub wind_m_s: f64,
    /// Blade pitch angle, deg (region 2: the fine pitch, −3.5 deg for the GRC).
    pub pitch_deg: f64,
}

/// Outputs of one physics tick (values at the end of the tick; torques are those applied
/// during it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantOutputs {
    /// Simulated time at the end of the tick, s.
    pub time_s: f64,
    /// Generator (high-speed shaft) speed, rad/s.
    pub generator_speed_rad_s: f64,
    /// Rotor (hub) speed, rad/s.
    pub rotor_speed_rad_s: f64,
    /// Rotor azimuth in `[0, 2π)`, rad.
    pub azimuth_rad: f64,
    /// Electromagnetic torque applied by the generator (what a converter measures), N·m.
    pub torque_em_nm: f64,
    /// Aerodynamic torque on the rotor, N·m.
    pub aero_torque_nm: f64,
    /// Low-speed-shaft torque `τ_opp = τ_aero − J_rot α_rot` (Girsang et al. (8)): elastic plus
    /// damping torque the LSS transmits, N·m.
    pub lss_torque_nm: f64,
    /// Aerodynamic power `τ_aero ω_rot`, W.
    pub aero_power_w: f64,
    /// Generator electrical outputs (stator, rotor, grid power, slip...).
    pub generator: GeneratorOutputs,
}

/// The plant state (mutated per tick). Build it with [`PlantModel::steady_state`] or
/// [`PlantModel::state_from_parts`]; the fields are private so the cached speeds stay in step
/// with the modal state.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantState {
    /// Modal coordinates of the drivetrain (elastic modes are twists; the rigid-body mode keeps
    /// only its velocity).
    modal: ModalState,
    /// Generator state.
    generator: GeneratorState,
    /// Rotor azimuth, rad in `[0, 2π)`.
    azimuth_rad: f64,
    /// Number of ticks taken.
    ticks: u64,
    /// `[rotor speed, generator speed]` of `modal`, rad/s.
    speeds_rad_s: [f64; 2],
    /// `[cos 3ψ, sin 3ψ]` of the azimuth ψ, rotated per tick (see [`PlantModel::step`]).
    blade_phasor: [f64; 2],
}

impl PlantState {
    /// Modal coordinates and velocities.
    pub fn modal(&self) -> &ModalState {
        &self.modal
    }

    /// Generator state.
    pub fn generator(&self) -> &GeneratorState {
        &self.generator
    }

    /// Rotor azimuth, rad in `[0, 2π)`.
    pub fn azimuth_rad(&self) -> f64 {
        self.azimuth_rad
    }

    /// Ticks taken since the state was made.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }
}

/// Plant coefficients, built once from [`PlantParams`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlantModel {
    drivetrain: Drivetrain,
    modes: Modes,
    dt_s: f64,
    /// Physical speed rows: `ω_rot = Σ rotor_row[i] η̇_i`.
    rotor_row: Vec<f64>,
    generator_row: Vec<f64>,
    /// `τ_opp = Σ lss_q[i] η_i + lss_v[i] η̇_i`.
    lss_q: Vec<f64>,
    lss_v: Vec<f64>,
    /// Element torques: `element_rows[e][i]` times `η_i`.
    element_rows: Vec<Vec<f64>>,
    /// The modal update with `[ω_rot, ω_gen, τ_opp]` fused in.
    fused: FusedModalZoh<2, 3>,
    aero: AeroModel,
    generator: GeneratorModel,
    /// The DFIG discretised exactly for `dt_s` (`None` for the torque lag).
    dfig_zoh: Option<DfigZoh>,
}

impl PlantModel {
    /// Build the plant from a parameter set at the physics tick `dt_s` (e.g.
    /// [`DEFAULT_TICK_S`]). The drivetrain instance and generator model follow the file
    /// (`drivetrain.model`, `generator.model`).
    pub fn new(params: &PlantParams, dt_s: f64) -> Result<Self, PlantError> {
        let high = grc::high_order(params)?;
        let drivetrain = match params.drivetrain.model {
            DrivetrainKind::HighOrder => high,
            DrivetrainKind::TwoMass => TwoMassParams::from_high_order(&high)?.drivetrain(),
        };
        let aero = params.aero.try_build(params.turbine.rotor_radius_m.value)?;
        let generator = match params.generator.model {
            GeneratorKind::Dfig => GeneratorModel::Dfig(params.generator.dfig.try_build()?),
            GeneratorKind::TorqueLag => {
                GeneratorModel::TorqueLag(params.generator.torque_lag.try_build()?)
            }
        };
        Self::from_parts(drivetrain, aero, generator, dt_s)
    }

    /// Build from an explicit drivetrain, aero model and generator model.
    pub fn from_parts(
        drivetrain: Drivetrain,
        aero: AeroModel,
        generator: GeneratorModel,
        dt_s: f64,
    ) -> Result<Self, PlantError> {
        let modes = Modes::of(&drivetrain)?;
        let n = modes.len();
        let (r, g) = (drivetrain.rotor_dof, drivetrain.generator_dof);
        let b: Vec<[f64; 2]> = (0..n)
            .map(|i| [modes.shapes[(r, i)], -modes.shapes[(g, i)]])
            .collect();
        let zoh = ModalZoh::new(&modes.omega_rad_s, &modes.damping_ratio, &b, dt_s)?;
        let dfig_zoh = match &generator {
            GeneratorModel::Dfig(m) => Some(DfigZoh::new(m, dt_s)?),
            GeneratorModel::TorqueLag(_) => None,
        };
        let j_rot = drivetrain.dofs[r].inertia_kg_m2;
        let rotor_row: Vec<f64> = (0..n).map(|i| modes.shapes[(r, i)]).collect();
        let generator_row_of = |i: usize| modes.shapes[(g, i)];
        // (K x + C v)_rotor with K φ_i = ω_i² M φ_i and C φ_i = 2 ζ_i ω_i M φ_i.
        let lss_q_of = |i: usize| j_rot * rotor_row[i] * modes.omega_rad_s[i].powi(2);
        let lss_v_of =
            |i: usize| j_rot * rotor_row[i] * 2.0 * modes.damping_ratio[i] * modes.omega_rad_s[i];
        let generator_row: Vec<f64> = (0..n).map(generator_row_of).collect();
        let lss_q: Vec<f64> = (0..n).map(lss_q_of).collect();
        let lss_v: Vec<f64> = (0..n).map(lss_v_of).collect();
        let outputs = ModalOutputs {
            cq: (0..n).map(|i| [0.0, 0.0, lss_q_of(i)]).collect(),
            cv: (0..n)
                .map(|i| [rotor_row[i], generator_row_of(i), lss_v_of(i)])
                .collect(),
        };
        let fused = zoh.fuse(&outputs);
        let element_rows = drivetrain
            .elements
            .iter()
            .map(|e| {
                (0..n)
                    .map(|i| {
                        let d: f64 = e
                            .coefficients
                            .iter()
                            .map(|&(j, c)| c * modes.shapes[(j, i)])
                            .sum();
                        if i == 0 {
                            0.0
                        } else {
                            e.stiffness * e.torque_arm_m * d
                        }
                    })
                    .collect()
            })
            .collect();
        Ok(Self {
            drivetrain,
            modes,
            dt_s,
            rotor_row,
            generator_row,
            lss_q,
            lss_v,
            element_rows,
            fused,
            aero,
            generator,
            dfig_zoh,
        })
    }

    /// The physics tick, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The drivetrain instance.
    pub fn drivetrain(&self) -> &Drivetrain {
        &self.drivetrain
    }

    /// Its modes.
    pub fn modes(&self) -> &Modes {
        &self.modes
    }

    /// The aerodynamic model.
    pub fn aero(&self) -> &AeroModel {
        &self.aero
    }

    /// The generator model.
    pub fn generator(&self) -> &GeneratorModel {
        &self.generator
    }

    /// The generator's synchronous speed, rad/s (DFIG: grid frequency over pole pairs;
    /// torque lag: its parameter), for the slip check ([`crate::slip`]).
    pub fn synchronous_speed_rad_s(&self) -> f64 {
        match &self.generator {
            GeneratorModel::Dfig(d) => d.synchronous_speed_rad_s(),
            GeneratorModel::TorqueLag(t) => t.synchronous_speed_rad_s(),
        }
    }

    /// The gear ratio (rigid-body generator/rotor speed ratio).
    pub fn gear_ratio(&self) -> f64 {
        self.generator_row[0] / self.rotor_row[0]
    }

    /// A state rotating rigidly at `rotor_speed_rad_s` with the drivetrain twisted statically
    /// by a generator torque `torque_em_nm` balanced by `gear_ratio · torque_em_nm` at the
    /// rotor (so a run starting at a steady operating point has no start-up transient), and
    /// the generator in its steady state at that torque.
    pub fn steady_state(&self, rotor_speed_rad_s: f64, torque_em_nm: f64) -> PlantState {
        self.quasi_static_state(
            rotor_speed_rad_s,
            self.gear_ratio() * torque_em_nm,
            torque_em_nm,
        )
    }

    /// The quasi-static state under constant torques: rotating at `rotor_speed_rad_s`, with a
    /// rotor torque `rotor_torque_nm` (driving, LSS side) and a generator torque
    /// `torque_em_nm` (braking, generator side) that need not balance. Every elastic mode
    /// sits at its static deflection `q_i = f_i/ω_i²` (`v_i = 0`), which is the exact
    /// particular solution of `q̈ + 2ζω q̇ + ω² q = f` for a constant modal force `f`: the
    /// rigid body accelerates at `(τ_rot − N·τ_em)/J_tot` and every shaft and mesh carries the
    /// torque that accelerates the inertia behind it, so no elastic mode rings from t = 0.
    /// The generator is in its steady state at `torque_em_nm`.
    pub fn quasi_static_state(
        &self,
        rotor_speed_rad_s: f64,
        rotor_torque_nm: f64,
        torque_em_nm: f64,
    ) -> PlantState {
        let n = self.modes.len();
        let mut modal = ModalState::zeros(n);
        modal.v[0] = rotor_speed_rad_s / self.rotor_row[0];
        let u = [rotor_torque_nm, torque_em_nm];
        let r = self.drivetrain.rotor_dof;
        let g = self.drivetrain.generator_dof;
        for i in 1..n {
            let f = self.modes.shapes[(r, i)] * u[0] - self.modes.shapes[(g, i)] * u[1];
            modal.q[i] = f / self.modes.omega_rad_s[i].powi(2);
        }
        self.state_from_parts(modal, self.generator.steady_state(torque_em_nm), 0.0)
    }

    /// A state from explicit modal coordinates (length = mode count; the rigid-body mode's
    /// coordinate is ignored), generator state and azimuth (rad).
    pub fn state_from_parts(
        &self,
        mut modal: ModalState,
        generator: GeneratorState,
        azimuth_rad: f64,
    ) -> PlantState {
        let n = self.modes.len();
        modal.q.resize(n, 0.0);
        modal.v.resize(n, 0.0);
        modal.q[0] = 0.0;
        let speeds_rad_s = [
            dot(&self.rotor_row, &modal.v),
            dot(&self.generator_row, &modal.v),
        ];
        let azimuth_rad = if azimuth_rad.is_finite() {
            azimuth_rad.rem_euclid(TAU)
        } else {
            0.0
        };
        PlantState {
            modal,
            generator,
            azimuth_rad,
            ticks: 0,
            speeds_rad_s,
            blade_phasor: blade_phasor(azimuth_rad),
        }
    }

    /// Rotor speed of a state, rad/s.
    #[inline]
    pub fn rotor_speed_rad_s(&self, s: &PlantState) -> f64 {
        s.speeds_rad_s[0]
    }

    /// Generator speed of a state, rad/s.
    #[inline]
    pub fn generator_speed_rad_s(&self, s: &PlantState) -> f64 {
        s.speeds_rad_s[1]
    }

    /// LSS torque `τ_opp` of a state, N·m.
    #[inline]
    pub fn lss_torque_nm(&self, s: &PlantState) -> f64 {
        dot(&self.lss_q, &s.modal.q) + dot(&self.lss_v, &s.modal.v)
    }

    /// Names of the drivetrain elements, in the order of [`Self::element_torques_nm`].
    pub fn element_names(&self) -> impl Iterator<Item = &str> {
        self.drivetrain.elements.iter().map(|e| e.name.as_str())
    }

    /// Elastic torque of every shaft and mesh (spring part; meshes as the torque on the gear
    /// named by the element's torque arm), N·m, written into `out` (length = element count;
    /// extra entries untouched).
    pub fn element_torques_nm(&self, s: &PlantState, out: &mut [f64]) {
        for (o, row) in out.iter_mut().zip(&self.element_rows) {
            *o = dot(row, &s.modal.q);
        }
    }

    /// Advance `s` by one tick. No allocation.
    #[inline]
    pub fn step(&self, s: &mut PlantState, inputs: &PlantInputs) -> PlantOutputs {
        let w_rot0 = self.rotor_speed_rad_s(s);
        let w_gen0 = self.generator_speed_rad_s(s);
        let gen_out = match (&self.dfig_zoh, &mut s.generator) {
            (Some(z), GeneratorState::Dfig(d)) => z.step(d, inputs.torque_ref_nm, w_gen0),
            (_, g) => self
                .generator
                .step(g, inputs.torque_ref_nm, w_gen0, self.dt_s),
        };
        let tau_aero = self.aero.aero_torque_at_nm(
            inputs.wind_m_s,
            w_rot0,
            s.blade_phasor[0],
            inputs.pitch_deg,
        );
        let [w_rot, w_gen, lss] = self
            .fused
            .step(&mut s.modal, &[tau_aero, gen_out.torque_em_nm]);
        s.speeds_rad_s = [w_rot, w_gen];
        let d_az = 0.5 * (w_rot0 + w_rot) * self.dt_s;
        let mut az = s.azimuth_rad + d_az;
        if (0.0..TAU).contains(&az) {
            s.blade_phasor = rotate(s.blade_phasor, 3.0 * d_az);
        } else {
            az = az.rem_euclid(TAU);
            if !az.is_finite() {
                az = 0.0;
            }
            s.blade_phasor = blade_phasor(az);
        }
        s.azimuth_rad = az;
        s.ticks += 1;
        PlantOutputs {
            time_s: s.ticks as f64 * self.dt_s,
            generator_speed_rad_s: w_gen,
            rotor_speed_rad_s: w_rot,
            azimuth_rad: az,
            torque_em_nm: gen_out.torque_em_nm,
            aero_torque_nm: tau_aero,
            lss_torque_nm: lss,
            aero_power_w: tau_aero * w_rot0,
            generator: gen_out,
        }
    }
}

/// `[cos 3ψ, sin 3ψ]`.
fn blade_phasor(azimuth_rad: f64) -> [f64; 2] {
    let (s, c) = (3.0 * azimuth_rad).sin_cos();
    [c, s]
}

/// The phasor `[c, s]` rotated by `angle_rad` and renormalised to unit length (one Newton
/// step of `1/|z|`). For `|angle| < 0.01` rad (a tick at any real rotor speed: 3 × 3 rad/s ×
/// 100 µs ≈ 1e-3) `cos` and `sin` are their Taylor polynomials to the 4th / 5th power
/// (truncation below 2e-15 there, 1e-21 at 1e-3 rad); larger angles use `sin_cos`.
#[inline]
fn rotate([c, s]: [f64; 2], angle_rad: f64) -> [f64; 2] {
    let x = angle_rad;
    let (sin, cos) = if x.abs() < 0.01 {
        let x2 = x * x;
        (
            x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0))),
            1.0 - x2 * 0.5 * (1.0 - x2 * (1.0 / 12.0)),
        )
    } else {
        x.sin_cos()
    };
    let (c1, s1) = (c * cos - s * sin, s * cos + c * sin);
    let k = 1.5 - 0.5 * (c1 * c1 + s1 * s1);
    [c1 * k, s1 * k]
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A plant model and its state: `plant.step(&inputs)` per physics tick.
///
/// ```no_run
/// use plant_model::{PlantParams, plant::{Plant, PlantInputs}};
/// let params = PlantParams::grc750()?;
/// let mut plant = Plant::new(&params, plant_model::plant::DEFAULT_TICK_S)?;
/// plant.reset(22.1 * std::f64::consts::PI / 30.0, 1500.0);
/// let out = plant.step(&PlantInputs { torque_ref_nm: 1500.0, wind_m_s: 9.0, pitch_deg: -3.5 });
/// assert!(out.rotor_speed_rad_s > 2.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    model: PlantModel,
    state: PlantState,
}

impl Plant {
    /// Build from parameters at tick `dt_s`, at rest.
    pub fn new(params: &PlantParams, dt_s: f64) -> Result<Self, PlantError> {
        let model = PlantModel::new(params, dt_s)?;
        let state = model.steady_state(0.0, 0.0);
        Ok(Self { model, state })
    }

    /// Put the plant at a steady operating point (see [`PlantModel::steady_state`]).
    pub fn reset(&mut self, rotor_speed_rad_s: f64, torque_em_nm: f64) {
        self.state = self.model.steady_state(rotor_speed_rad_s, torque_em_nm);
    }

    /// One physics tick.
    #[inline]
    pub fn step(&mut self, inputs: &PlantInputs) -> PlantOutputs {
        self.model.step(&mut self.state, inputs)
    }

    /// One physics tick with the wind speed taken from `wind` at the start-of-tick time.
    #[inline]
    pub fn step_with_wind(
        &mut self,
        torque_ref_nm: f64,
        wind: &crate::wind::WindSource,
        pitch_deg: f64,
    ) -> PlantOutputs {
        let t_s = self.state.ticks as f64 * self.model.dt_s;
        let inputs = PlantInputs {
            torque_ref_nm,
            wind_m_s: wind.speed_m_s(t_s),
            pitch_deg,
        };
        self.model.step(&mut self.state, &inputs)
    }

    /// The coefficients.
    pub fn model(&self) -> &PlantModel {
        &self.model
    }

    /// The state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Replace the state (e.g. one made by [`PlantModel::state_from_parts`]).
    pub fn set_state(&mut self, state: PlantState) {
        self.state = state;
    }

    /// Shaft and mesh torques now (see [`PlantModel::element_torques_nm`]).
    pub fn element_torques_nm(&self, out: &mut [f64]) {
        self.model.element_torques_nm(&self.state, out);
    }
}
