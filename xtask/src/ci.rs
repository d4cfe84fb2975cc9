//! `cargo xtask ci`: every check and test of the project, each step timed.

use anyhow::Result;

use crate::{
    cmd::{Timings, run, run_with_env, step},
    dbc, discon, features, fil, firmware, fuzz, hil,
    setup::{CROSS_TARGETS, EMBEDDED_TARGET, setup},
};

/// The firmware-in-the-loop runs of [`ci`]: short windows of the two bit-identity scenarios.
const FIL_CI_ARGS: [&str; 4] = ["const9", "dwell", "--duration", "2"];

/// Builds the no_std crates for the embedded target.
pub fn check_target() -> Result<()> {
    run(
        "cargo",
        &[
            "build",
            "--package",
            "protocol",
            "--package",
            "controller",
            "--target",
            EMBEDDED_TARGET,
            "--release",
        ],
    )
}

/// The crates that must build on Windows and macOS too (SocketCAN is compiled on Linux only).
const PORTABLE_PACKAGES: [&str; 7] = [
    "plant-emulator",
    "plant-model",
    "controller",
    "controller-config",
    "protocol",
    "can-transport",
    "discon-host",
];

/// `cargo check` of [`PORTABLE_PACKAGES`] for every [`CROSS_TARGETS`] entry (a check, not a
/// link: no cross linker is needed).
pub fn check_cross() -> Result<()> {
    for target in CROSS_TARGETS {
        let mut args = vec!["check"];
        for package in PORTABLE_PACKAGES {
            args.extend(["--package", package]);
        }
        args.extend(["--target", target]);
        run("cargo", &args)?;
    }
    Ok(())
}

/// Every check and test of the project.
pub fn ci() -> Result<()> {
    let timings = Timings::start();
    let result = steps();
    println!("\n{}", timings.report());
    result?;
    println!("xtask ci: all checks passed");
    Ok(())
}

/// The steps of [`ci`], stopping at the first that fails.
fn steps() -> Result<()> {
    setup()?;
    run("cargo", &["fmt", "--all", "--check"])?;
    run(
        "cargo",
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--all-features",
            "--",
            "-D",
            "warnings",
        ],
    )?;
    // Every later host build resolves shared packages as the test build below does, so it
    // reuses that build's artifacts (xtask/workspace-hack).
    step("cargo xtask features", features::features)?;
    // system-tests' `vcan` feature needs SocketCAN: its tests run in `hil::hil` below.
    run(
        "cargo",
        &[
            "test",
            "--workspace",
            "--exclude",
            "system-tests",
            "--all-features",
        ],
    )?;
    // The binaries the system tests spawn, built once (the `test` profile's artifacts of the
    // step above) and passed in their HIL_* variables: without them each test would build them
    // again into a target folder of its own.
    let binaries = step(
        "build the binaries the system tests spawn",
        hil::build::build_binaries,
    )?;
    run_with_env("cargo", &["test", "--package", "system-tests"], &binaries)?;
    // cantools (pinned, installed with pip when missing) against `canlog decode`.
    step("cargo xtask dbc", dbc::dbc)?;
    // ROSCO's Python client drives the DISCON library; ROSCO's own library runs const9.
    step("cargo xtask discon", discon::discon)?;
    step("cargo xtask hil", || hil::hil(&[]))?;
    check_target()?;
    check_cross()?;
    // The Cortex-M4F images under QEMU: instruction, stack and size budgets
    // (controller/firmware/budgets.toml), panic-freedom and no-FPU checks, the board image build.
    // The budget table also as JSON for dashboards: target/firmware-budgets.json.
    step("cargo xtask firmware", || {
        let json = crate::cmd::target_dir().join("firmware-budgets.json");
        firmware::firmware(&["--json".to_owned(), json.display().to_string()])
    })?;
    // The flashed image in the loop: 2 s of const9 and of the dwell through the qemu-slcan image,
    // bit-identical to the in-process runs, worst period against the budget (about 0.07 simulated
    // s per wall s under -icount, so the full runs are `cargo xtask fil` by hand).
    step("cargo xtask fil const9 dwell --duration 2", || {
        fil::fil(&FIL_CI_ARGS.map(String::from))
    })?;
    // Every parser that takes outside input under libFuzzer, a short bounded run per target
    // (the long soak is `cargo xtask fuzz --runs 100000000`, README).
    step("cargo xtask fuzz", || fuzz::fuzz(&[]))?;
    Ok(())
}
