//! The library's torque demands equal the in-process controller node's over a recorded
//! closed-loop trajectory (const9, each strategy): the measurements go through avrSWAP as f32
//! and come out of the same protocol quantisation, so the demands are equal bit for bit.

#[path = "support/trajectory.rs"]
mod trajectory;

use controller::Strategy;
use controller_config::ConfigFile;
use controller_discon::{Discon, swap::record};
use std::path::{Path, PathBuf};

fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../plant-emulator/scenarios/const9.toml")
}

/// Simulated seconds of the recorded run (after the pre-roll): the VIC engages only near the
/// 6P crossing (first engagement about 2.8 s into const9), so the run is long enough for the
/// compensating path to be compared over thousands of periods.
const RUN_S: f64 = 8.0;

fn replay(strategy: Strategy) {
    let (config, periods) = trajectory::record(&scenario(), strategy, RUN_S);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("discon-replay");
    std::fs::create_dir_all(&dir).unwrap();
    let infile = dir.join(format!("{strategy:?}.toml"));
    std::fs::write(&infile, ConfigFile::from_config(&config).to_toml_string()).unwrap();
    let infile = infile.to_str().unwrap();
    let dt = 1.0 / config.control_rate_hz as f32;
    let mut swap = vec![0f32; 500];
    swap[record::COMM_INTERVAL - 1] = dt;
    let mut d = Discon::new();
    d.call(&mut swap, infile).expect("first call");
    let mut nonzero_comp = 0;
    for (k, p) in periods.iter().enumerate() {
        let m = &p.measurement;
        swap[record::STATUS - 1] = 1.0;
        swap[record::TIME - 1] = k as f32 * dt;
        swap[record::GEN_SPEED - 1] = m.gen_speed_rad_s() as f32;
        swap[record::ROTOR_SPEED - 1] = m.rotor_speed_rad_s() as f32;
        swap[record::GEN_TORQUE - 1] = m.torque_em_nm() as f32;
        d.call(&mut swap, infile)
            .unwrap_or_else(|e| panic!("period {k}: {e}"));
        let demand = swap[record::TORQUE_DEMAND - 1];
        let expected = p.reference.torque_ref_nm() as f32;
        assert_eq!(
            demand.to_bits(),
            expected.to_bits(),
            "period {k}: DISCON {demand} N·m, node {expected} N·m"
        );
        nonzero_comp += usize::from(p.reference.torque_comp_raw != 0);
    }
    assert!(periods.len() > 4000, "{} periods", periods.len());
    if strategy != Strategy::None {
        // The comparison must cover the compensating path, not only the torque law.
        assert!(
            nonzero_comp > periods.len() / 4,
            "{strategy:?} compensated in {nonzero_comp} of {} periods",
            periods.len()
        );
    }
}

#[test]
fn none_equals_the_node() {
    replay(Strategy::None);
}

#[test]
fn sdc_equals_the_node() {
    replay(Strategy::Sdc);
}

#[test]
fn vic_equals_the_node() {
    replay(Strategy::Vic);
}
