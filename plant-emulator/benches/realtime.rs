//! Real-time factor of the plant at the 10 kHz physics tick, one core.
//!
//! `cargo bench -p plant-emulator --bench realtime`
//!
//! Prints simulated seconds per wall-clock second and ns per tick for the full plant
//! (high-order drivetrain + DFIG + aero), and for reduced variants to show what bounds it.
//! Each plant figure is the best 2000-tick block of three 20 s runs (a loaded machine
//! otherwise measures the scheduler); the whole-run mean is printed next to it.

use plant_emulator::{
    PlantParams,
    integrate::ModalState,
    model::generator::GeneratorKind,
    params::DrivetrainKind,
    plant::{DEFAULT_TICK_S, PlantInputs, PlantModel},
};
use std::{hint::black_box, time::Instant};

const SIM_S: f64 = 20.0;
/// Ticks per timed block; the best block approximates an unloaded core (CI machines are
/// shared), the whole-run figure is reported next to it.
const BLOCK: u64 = 2_000;

fn run(label: &str, params: &PlantParams) -> Result<f64, Box<dyn std::error::Error>> {
    let model = PlantModel::new(params, DEFAULT_TICK_S)?;
    let kopt = model.aero().k_opt();
    let n = model.gear_ratio();
    let w0 = 22.1 * std::f64::consts::PI / 30.0;
    let ticks = (SIM_S / DEFAULT_TICK_S) as u64;
    let mut best_block = f64::INFINITY;
    let mut best_total = f64::INFINITY;
    let mut checksum = 0.0;
    for _ in 0..3 {
        let mut s = model.steady_state(w0, kopt * w0 * w0 / n);
        let mut torque_ref = kopt * w0 * w0 / n;
        let start = Instant::now();
        let mut block_start = start;
        for k in 0..ticks {
            // 9 ± 0.5 m/s with a 4 s period (the `components` row times this line alone).
            let wind = 9.0 + 0.5 * ((k % 40_000) as f64 * 1.570_796e-4).sin();
            let out = model.step(
                &mut s,
                black_box(&PlantInputs {
                    torque_ref_nm: torque_ref,
                    wind_m_s: wind,
                    pitch_deg: -3.5,
                }),
            );
            let w_rot = out.generator_speed_rad_s / n;
            torque_ref = kopt * w_rot * w_rot / n;
            checksum += out.lss_torque_nm;
            if (k + 1) % BLOCK == 0 {
                let now = Instant::now();
                best_block = best_block.min((now - block_start).as_secs_f64() / BLOCK as f64);
                block_start = now;
            }
        }
        best_total = best_total.min(start.elapsed().as_secs_f64() / ticks as f64);
    }
    black_box(checksum);
    let ns = best_block * 1e9;
    println!(
        "{label:<44} {:>8.1} ns/tick  {:>9.0} x real time  (whole run: {:.1} ns/tick, {:.0} x)",
        ns,
        DEFAULT_TICK_S / best_block,
        best_total * 1e9,
        DEFAULT_TICK_S / best_total
    );
    Ok(ns)
}

fn drivetrain_only(params: &PlantParams) -> Result<(), Box<dyn std::error::Error>> {
    let model = PlantModel::new(params, DEFAULT_TICK_S)?;
    let n = model.modes().len();
    let zoh = plant_emulator::integrate::ModalZoh::<2>::new(
        &model.modes().omega_rad_s,
        &model.modes().damping_ratio,
        &vec![[1e-3, -1e-2]; n],
        DEFAULT_TICK_S,
    )?;
    let mut s = ModalState::zeros(n);
    let ticks = (SIM_S / DEFAULT_TICK_S) as u64;
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let start = Instant::now();
        for k in 0..ticks {
            zoh.step(&mut s, black_box(&[1e5 + (k & 7) as f64, 1e3]));
        }
        best = best.min(start.elapsed().as_secs_f64());
    }
    black_box(&s);
    println!(
        "{:<44} {:>8.1} ns/tick  {:>9.0} x real time",
        format!("modal ZOH step only ({n} modes)"),
        best / ticks as f64 * 1e9,
        SIM_S / best
    );
    Ok(())
}

/// Time one component call per tick over the same number of ticks.
fn component(label: &str, mut f: impl FnMut(u64) -> f64) {
    let ticks = (SIM_S / DEFAULT_TICK_S) as u64;
    let mut best = f64::INFINITY;
    let mut acc = 0.0;
    for _ in 0..5 {
        let start = Instant::now();
        for k in 0..ticks {
            acc += f(black_box(k));
        }
        best = best.min(start.elapsed().as_secs_f64());
    }
    black_box(acc);
    println!("{label:<44} {:>8.1} ns/tick", best / ticks as f64 * 1e9);
}

fn components(params: &PlantParams) -> Result<(), Box<dyn std::error::Error>> {
    // The plant rows' wind is a sine evaluated in the timed loop: its cost is part of their
    // figures, so it is shown on its own.
    component("  the plant rows' wind (one sin per tick)", |k| {
        9.0 + 0.5 * ((k % 40_000) as f64 * 1.570_796e-4).sin()
    });
    let model = PlantModel::new(params, DEFAULT_TICK_S)?;
    let aero = model.aero().clone();
    component("  aero_torque_nm only", |k| {
        let w = 2.3 + (k & 15) as f64 * 1e-3;
        aero.aero_torque_nm(9.0, w, (k as f64) * 2.3e-4, -3.5)
    });
    let dfig = params.generator.dfig.try_build()?;
    let zoh = plant_emulator::model::dfig_zoh::DfigZoh::new(&dfig, DEFAULT_TICK_S)?;
    let mut ds = dfig.steady_state(1500.0);
    component("  DFIG exact ZOH step only (the plant's)", |k| {
        zoh.step(
            &mut ds,
            1500.0 + (k & 15) as f64,
            190.0 + (k & 7) as f64 * 1e-3,
        )
        .torque_em_nm
    });
    let mut ds = dfig.steady_state(1500.0);
    component("  DFIG RK4 step only", |k| {
        dfig.step(&mut ds, 1500.0 + (k & 15) as f64, 190.0, DEFAULT_TICK_S)
            .torque_em_nm
    });
    let lag = params.generator.torque_lag.try_build()?;
    let mut ls = plant_emulator::model::torque_lag::TorqueLagState::at_torque(1500.0);
    component("  torque-lag step only", |k| {
        lag.step(&mut ls, 1500.0 + (k & 15) as f64, 190.0, DEFAULT_TICK_S)
            .torque_em_nm
    });
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let base = PlantParams::grc750()?;
    println!(
        "plant-emulator realtime bench: {SIM_S} s simulated at {} kHz; plant rows: best {BLOCK}-tick block of 3 runs; component rows: best of 5 whole runs",
        1e-3 / DEFAULT_TICK_S
    );
    let mut full = base.clone();
    full.drivetrain.model = DrivetrainKind::HighOrder;
    full.generator.model = GeneratorKind::Dfig;
    let ns = run("high-order drivetrain + DFIG + aero (full)", &full)?;
    let mut lag = full.clone();
    lag.generator.model = GeneratorKind::TorqueLag;
    run("high-order drivetrain + torque lag + aero", &lag)?;
    let mut two = full.clone();
    two.drivetrain.model = DrivetrainKind::TwoMass;
    run("two-mass drivetrain + DFIG + aero", &two)?;
    drivetrain_only(&full)?;
    components(&full)?;
    println!(
        "full model: {:.0} x real time (goal >= 1000 x)",
        DEFAULT_TICK_S * 1e9 / ns
    );
    Ok(())
}
