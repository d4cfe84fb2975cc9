//! Campbell diagram data (Girsang et al. Fig. 9): drivetrain eigenfrequencies against rotor
//! speed, the blade-passing harmonics `f_b,i = i · m · f_rot` (3) and their crossings.
//!
//! The free eigenfrequencies do not depend on speed; the "held" ones (generator held by the
//! `k_opt ω²` law, linearised at each speed) do, slightly, through the speed-dependent damping
//! `2 k_opt ω / N²`.

use crate::{
    modal::{Modes, damped_modes, kopt_generator_damping},
    model::drivetrain::Drivetrain,
    params::ParamsError,
};
use std::io::{self, Write};

/// One rotor-speed point of the diagram.
#[derive(Debug, Clone, PartialEq)]
pub struct CampbellPoint {
    /// Rotor speed, rpm.
    pub rotor_speed_rpm: f64,
    /// Blade-passing harmonic frequencies `i · m · f_rot` for each requested harmonic, Hz.
    pub harmonics_hz: Vec<f64>,
    /// Free drivetrain eigenfrequencies (elastic modes), Hz.
    pub free_hz: Vec<f64>,
    /// Natural frequencies with the generator held by the linearised `k_opt ω²` law, Hz.
    pub held_hz: Vec<f64>,
}

/// A crossing of a blade-passing harmonic with an eigenfrequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResonancePoint {
    /// Harmonic order `i` (1 → 3P, 2 → 6P, 3 → 9P for three blades).
    pub harmonic: u32,
    /// Multiple of the rotor frequency, `i · m` (3, 6, 9...).
    pub per_rev: u32,
    /// Elastic mode number (1 = first).
    pub mode: usize,
    /// Eigenfrequency, Hz (free drivetrain).
    pub frequency_hz: f64,
    /// Rotor speed where `i · m · f_rot` equals it, rpm.
    pub rotor_speed_rpm: f64,
}

/// Campbell diagram data.
#[derive(Debug, Clone, PartialEq)]
pub struct Campbell {
    /// Blade count `m`.
    pub blade_count: u32,
    /// Harmonic orders `i` drawn.
    pub harmonics: Vec<u32>,
    /// The speed sweep.
    pub points: Vec<CampbellPoint>,
    /// Every crossing inside the swept speed range.
    pub resonances: Vec<ResonancePoint>,
}

impl Campbell {
    /// Sweep rotor speed from `min_rpm` to `max_rpm` in `steps` intervals for harmonics
    /// `harmonics` (e.g. `[1, 2, 3]` for 3P/6P/9P), with `k_opt` (LSS side, N·m·s²/rad²) for
    /// the held frequencies.
    pub fn sweep(
        dt: &Drivetrain,
        blade_count: u32,
        harmonics: &[u32],
        kopt_nm_s2: f64,
        min_rpm: f64,
        max_rpm: f64,
        steps: usize,
    ) -> Result<Self, ParamsError> {
        if !(min_rpm.is_finite() && max_rpm.is_finite() && min_rpm >= 0.0 && max_rpm > min_rpm) {
            return Err(ParamsError::Invalid {
                field: "campbell.max_rpm".into(),
                requirement: "> min_rpm >= 0",
                value: max_rpm,
            });
        }
        if steps == 0 {
            return Err(ParamsError::Invalid {
                field: "campbell.steps".into(),
                requirement: ">= 1",
                value: 0.0,
            });
        }
        let modes = Modes::of(dt)?;
        let ratio = modes.rigid_ratio(dt.rotor_dof, dt.generator_dof);
        let free_hz: Vec<f64> = (1..modes.len()).map(|i| modes.frequency_hz(i)).collect();
        let (m, k) = (dt.mass_matrix(), dt.stiffness_matrix());
        let c0 = modes.damping_matrix(dt);
        let g = dt.generator_dof;
        let mut points = Vec::with_capacity(steps + 1);
        for s in 0..=steps {
            let rpm = min_rpm + (max_rpm - min_rpm) * s as f64 / steps as f64;
            let w = rpm * core::f64::consts::PI / 30.0;
            let mut c = c0.clone();
            c[(g, g)] += kopt_generator_damping(kopt_nm_s2, w, ratio);
            let held_hz = damped_modes(&m, &c, &k)
                .iter()
                .map(|d| d.natural_hz)
                .collect();
            let f_rot = rpm / 60.0;
            points.push(CampbellPoint {
                rotor_speed_rpm: rpm,
                harmonics_hz: harmonics
                    .iter()
                    .map(|&i| f64::from(i * blade_count) * f_rot)
                    .collect(),
                free_hz: free_hz.clone(),
                held_hz,
            });
        }
        let mut resonances = Vec::new();
        for &i in harmonics {
            let per_rev = i * blade_count;
            for (mode, &f) in free_hz.iter().enumerate() {
                let rpm = 60.0 * f / f64::from(per_rev);
                if (min_rpm..=max_rpm).contains(&rpm) {
                    resonances.push(ResonancePoint {
                        harmonic: i,
                        per_rev,
                        mode: mode + 1,
                        frequency_hz: f,
                        rotor_speed_rpm: rpm,
                    });
                }
            }
        }
        Ok(Self {
            blade_count,
            harmonics: harmonics.to_vec(),
            points,
            resonances,
        })
    }

    /// Write the sweep as CSV: `rotor_speed_rpm, <i·m>P_hz..., free_mode<k>_hz...,
    /// held_mode<k>_hz...` (as many mode columns as the first point has).
    pub fn write_csv(&self, mut w: impl Write) -> io::Result<()> {
        let first = match self.points.first() {
            Some(p) => p,
            None => return Ok(()),
        };
        write!(w, "rotor_speed_rpm")?;
        for &i in &self.harmonics {
            write!(w, ",{}P_hz", i * self.blade_count)?;
        }
        for k in 1..=first.free_hz.len() {
            write!(w, ",free_mode{k}_hz")?;
        }
        for k in 1..=first.held_hz.len() {
            write!(w, ",held_mode{k}_hz")?;
        }
        writeln!(w)?;
        for p in &self.points {
            write!(w, "{}", p.rotor_speed_rpm)?;
            for x in p.harmonics_hz.iter().chain(&p.free_hz) {
                write!(w, ",{x}")?;
            }
            for k in 0..first.held_hz.len() {
                match p.held_hz.get(k) {
                    Some(x) => write!(w, ",{x}")?,
                    None => write!(w, ",")?,
                }
            }
            writeln!(w)?;
        }
        Ok(())
    }
}
