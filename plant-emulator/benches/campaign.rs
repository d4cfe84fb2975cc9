//! Throughput of the closed loop and of a fatigue campaign, measured side by side in one run.
//!
//! `cargo bench -p plant-emulator --bench campaign`
//!
//! 1. **Closed loop against the plant alone.** const9 (60 s at the 10 kHz physics tick) in
//!    process with each controller (plant, controller node, in-memory bus with its counters,
//!    trace and metrics: everything `plant-emulator run` does but writing files), against the
//!    same plant model stepped alone over the same ticks and wind with the `f64` k·ω² law per
//!    tick (as the `realtime` bench). [`ROUNDS`] rounds, each running the plant alone and then
//!    every controller once: the best whole run of each row, ns per physics tick, and the
//!    closed loop's cost as a multiple of the plant alone, twice: the median over the rounds of
//!    each round's own ratio (with its quartiles), so that a machine whose speed drifts
//!    between rows does not move the ratio, and the ratio of the best runs (the least
//!    disturbed of each row).
//! 2. **Campaign throughput.** `campaigns/quick.toml` (18 runs × 40 s) on one worker thread and
//!    on every core: simulated seconds per wall second, and the parallel efficiency
//!    `(T_1 / T_N) / N`. Best of three executions each, into a scratch folder.
//!
//! Like the `plant-emulator` binary, the bench first applies
//! [`plant_emulator::memory::keep_freed_memory`] (runs that follow one another reuse freed
//! memory instead of faulting fresh pages in).
//!
//! Wall-clock figures: run it on an idle machine; the numbers are reported, never asserted.

use plant_emulator::{
    campaign::{self, CampaignSpec, Options, Shard},
    closed_loop,
    plant::PlantInputs,
    scenario::Scenario,
};
use std::{hint::black_box, path::Path, time::Instant};

/// Repetitions per campaign figure (the best is reported: a shared machine otherwise measures
/// its scheduler).
const REPEATS: usize = 3;

/// Rounds of the closed-loop comparison (plant alone and each controller once per round). On
/// a shared 2-vCPU machine one round's ratio ranges over about ±0.25 (5 rounds printed ranges
/// such as 1.01–1.58), and even the median of 21 rounds moved by up to ±0.07 between runs of
/// one binary: compare several runs, or alternate two binaries, rather than read one figure.
const ROUNDS: usize = 21;

fn manifest_path(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Best wall time of `f` over [`REPEATS`] calls, s.
fn best_of(
    mut f: impl FnMut() -> Result<(), Box<dyn std::error::Error>>,
) -> Result<f64, Box<dyn std::error::Error>> {
    let mut best = f64::INFINITY;
    for _ in 0..REPEATS {
        let start = Instant::now();
        f()?;
        best = best.min(start.elapsed().as_secs_f64());
    }
    Ok(best)
}

fn closed_loop_vs_plant() -> Result<(), Box<dyn std::error::Error>> {
    let sc = Scenario::from_toml_file(manifest_path("scenarios/const9.toml"))?;
    let model = closed_loop::plant_model(&sc)?;
    let tick_s = 1.0 / f64::from(sc.plant.physics_rate_hz);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let ticks = (sc.duration_s / tick_s).round() as u64;
    let wind_m_s = 9.0;
    let kopt = model.aero().k_opt();
    let n = model.gear_ratio();
    let w0 = 22.1 * std::f64::consts::PI / 30.0;
    let plant_alone = || {
        let start = Instant::now();
        let mut s = model.steady_state(w0, kopt * w0 * w0 / n);
        let mut torque_ref = kopt * w0 * w0 / n;
        let mut checksum = 0.0;
        for _ in 0..ticks {
            let out = model.step(
                &mut s,
                black_box(&PlantInputs {
                    torque_ref_nm: torque_ref,
                    wind_m_s,
                    pitch_deg: model.aero().fine_pitch_deg(),
                }),
            );
            let w_rot = out.generator_speed_rad_s / n;
            torque_ref = kopt * w_rot * w_rot / n;
            checksum += out.lss_torque_nm;
        }
        black_box(checksum);
        start.elapsed().as_secs_f64()
    };
    // Rounds of [plant alone, none, sdc, vic], one after the other: a machine whose speed
    // drifts (other tenants) slows a whole round rather than one row, so each round's ratio
    // to its own plant-alone run is the robust figure (median over the rounds).
    let strategies = controller::Strategy::ALL;
    let mut best = vec![f64::INFINITY; 1 + strategies.len()];
    let mut ratios = vec![Vec::new(); strategies.len()];
    for _ in 0..ROUNDS {
        let plant_s = plant_alone();
        best[0] = best[0].min(plant_s);
        for (i, strategy) in strategies.into_iter().enumerate() {
            let start = Instant::now();
            black_box(closed_loop::run(&sc, &model, strategy, &mut |_| {})?);
            let wall_s = start.elapsed().as_secs_f64();
            best[i + 1] = best[i + 1].min(wall_s);
            ratios[i].push(wall_s / plant_s);
        }
    }
    #[allow(clippy::cast_precision_loss)]
    let per_tick = |s: f64| s / ticks as f64 * 1e9;
    println!(
        "{:<40} {:>7.1} ns/tick  {:>6.0} x real time",
        format!("plant alone ({} s const9, {ticks} ticks)", sc.duration_s),
        per_tick(best[0]),
        sc.duration_s / best[0]
    );
    for (i, strategy) in strategies.into_iter().enumerate() {
        let r = &mut ratios[i];
        r.sort_by(f64::total_cmp);
        println!(
            "{:<40} {:>7.1} ns/tick  {:>6.0} x real time  {:.2} x the plant alone (median of \
             {ROUNDS} rounds, quartiles {:.2}-{:.2}; best runs {:.2}; goal <= 1.3)",
            format!("closed loop in process, {}", strategy.name()),
            per_tick(best[i + 1]),
            sc.duration_s / best[i + 1],
            r[r.len() / 2],
            r[r.len() / 4],
            r[3 * r.len() / 4],
            best[i + 1] / best[0]
        );
    }
    Ok(())
}

fn campaign_throughput() -> Result<(), Box<dyn std::error::Error>> {
    let spec = CampaignSpec::from_toml_file(manifest_path("campaigns/quick.toml"))?;
    #[allow(clippy::cast_precision_loss)]
    let simulated_s = campaign::plan(&spec).len() as f64 * spec.duration_s;
    let scratch = std::env::temp_dir().join(format!(
        "plant-emulator-bench-campaign-{}",
        std::process::id()
    ));
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let mut one_thread_s = f64::NAN;
    for threads in [1, cores] {
        let wall_s = best_of(|| {
            let _ = std::fs::remove_dir_all(&scratch);
            let opts = Options {
                out_dir: scratch.clone(),
                resume: false,
                shard: Shard::ALL,
                threads: Some(threads),
                write_scenarios: false,
            };
            campaign::execute(&spec, &opts, &|_, _, _| {})?;
            Ok(())
        })?;
        if threads == 1 {
            one_thread_s = wall_s;
        }
        #[allow(clippy::cast_precision_loss)]
        let efficiency = one_thread_s / wall_s / threads as f64;
        println!(
            "campaign quick.toml, {threads} thread(s): {wall_s:.2} s wall, {:.0} simulated s per wall s, parallel efficiency {:.0} % (goal >= 85 %)",
            simulated_s / wall_s,
            efficiency * 100.0
        );
        if cores == 1 {
            break;
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The allocator settings of the `plant-emulator` binary, which runs these the same way.
    plant_emulator::memory::keep_freed_memory();
    println!(
        "plant-emulator campaign bench: closed loop {ROUNDS} rounds, campaign best of {REPEATS} \
         whole runs per row"
    );
    closed_loop_vs_plant()?;
    campaign_throughput()?;
    Ok(())
}
