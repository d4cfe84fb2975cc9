//! Records a closed-loop trajectory for the ROSCO-client check (`rosco_client_check.py`):
//! runs a scenario with the in-process controller node and writes, into `OUT_DIR`,
//!
//! - `<strategy>.toml`: the controller configuration the node ran (the library's `accINFILE`);
//! - `<strategy>.csv`: one row per control period from the controller's first period on:
//!   `time_s,gen_speed_rad_s,rotor_speed_rad_s,torque_em_nm,torque_ref_nm` (measurements as
//!   the plant's measurement frame carried them, the node's torque reference).
//!
//! ```text
//! cargo run -p controller-discon --example record_trajectory -- SCENARIO SECONDS OUT_DIR
//! ```

#[path = "../tests/support/trajectory.rs"]
mod trajectory;

use anyhow::{Context, Result, bail};
use controller::Strategy;
use controller_config::ConfigFile;
use std::{fmt::Write as _, path::PathBuf};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scenario, seconds, out] = args.as_slice() else {
        bail!("usage: record_trajectory SCENARIO SECONDS OUT_DIR");
    };
    let seconds: f64 = seconds.parse().context("SECONDS")?;
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out).with_context(|| format!("create {}", out.display()))?;
    for (strategy, name) in [
        (Strategy::None, "none"),
        (Strategy::Sdc, "sdc"),
        (Strategy::Vic, "vic"),
    ] {
        let (config, periods) = trajectory::record(scenario.as_ref(), strategy, seconds);
        let dt = 1.0 / f64::from(config.control_rate_hz);
        std::fs::write(
            out.join(format!("{name}.toml")),
            ConfigFile::from_config(&config).to_toml_string(),
        )?;
        let mut csv =
            String::from("time_s,gen_speed_rad_s,rotor_speed_rad_s,torque_em_nm,torque_ref_nm\n");
        for (k, p) in periods.iter().enumerate() {
            let m = &p.measurement;
            writeln!(
                csv,
                "{},{},{},{},{}",
                k as f64 * dt,
                m.gen_speed_rad_s(),
                m.rotor_speed_rad_s(),
                m.torque_em_nm(),
                p.reference.torque_ref_nm()
            )?;
        }
        std::fs::write(out.join(format!("{name}.csv")), csv)?;
        println!("{name}: {} periods", periods.len());
    }
    Ok(())
}
