//! Cost per call of the generator, aerodynamics and wind functions that run every physics tick.
//!
//! `cargo bench -p plant-emulator --bench elec_step` prints ns per call: the best of 300
//! windows of 20 000 calls (about 1 ms each, short enough to run within one scheduler slice on
//! a loaded machine), inputs varied per call so nothing is hoisted out of the loop.

use plant_emulator::{
    PlantParams,
    wind::{KaimalParams, PeriodicSeries, Sweep, SweepParams},
};
use std::{hint::black_box, time::Instant};

const N: usize = 20_000;
const WINDOWS: usize = 300;
const DT_S: f64 = 1e-4;

fn best_ns(mut f: impl FnMut(usize) -> f64) -> f64 {
    let mut best = f64::MAX;
    let mut sink = 0.0;
    for _ in 0..WINDOWS {
        let t0 = Instant::now();
        for k in 0..N {
            sink += f(black_box(k));
        }
        best = best.min(t0.elapsed().as_secs_f64() * 1e9 / N as f64);
    }
    black_box(sink);
    best
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = PlantParams::grc750()?;
    let dfig = p.generator.dfig.try_build()?;
    let lag = p.generator.torque_lag.try_build()?;
    let aero = p.aero.try_build(p.turbine.rotor_radius_m.value)?;
    let sweep = Sweep::try_new(&SweepParams::paper())?;
    let kaimal = PeriodicSeries::kaimal(&KaimalParams {
        mean_m_s: 9.0,
        turbulence_intensity: 0.16,
        hub_height_m: 55.0,
        duration_s: 600.0,
        sample_rate_hz: 20.0,
        seed: 1,
    })?;

    let mut s = dfig.steady_state(2000.0);
    let ns_dfig = best_ns(|k| {
        let t = 2000.0 + (k & 255) as f64;
        dfig.step(&mut s, t, 205.0, DT_S).torque_em_nm
    });
    let mut ls = plant_emulator::model::torque_lag::TorqueLagState::at_torque(2000.0);
    let ns_lag = best_ns(|k| {
        let t = 2000.0 + (k & 255) as f64;
        lag.step(&mut ls, t, 205.0, DT_S).torque_em_nm
    });
    let ns_aero = best_ns(|k| {
        let psi = k as f64 * 2.5e-4;
        aero.aero_torque_nm(9.0 + (k & 7) as f64 * 0.01, 2.46, psi, -3.5)
    });
    // Inside the sweep (after the 50 s hold), so every call evaluates the sinusoid.
    let ns_sweep = best_ns(|k| sweep.speed_m_s(60.0 + k as f64 * DT_S * 0.28));
    let ns_kaimal = best_ns(|k| kaimal.speed_m_s(k as f64 * DT_S));
    println!("DfigModel::step (RK4, 1 substep)   {ns_dfig:7.1} ns/call");
    println!("TorqueLag::step                    {ns_lag:7.1} ns/call");
    println!("AeroModel::aero_torque_nm          {ns_aero:7.1} ns/call");
    println!("Sweep::speed_m_s                   {ns_sweep:7.1} ns/call");
    println!("PeriodicSeries::speed_m_s (Kaimal) {ns_kaimal:7.1} ns/call");
    Ok(())
}
