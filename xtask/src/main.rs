//! Project automation, one module per job.
//!
//! `cargo xtask ci` ([`ci`]) is the one command that runs every test. On a fresh Debian machine
//! with only Rust installed it first installs what is missing ([`setup`]: rustup targets and
//! components, Debian packages when run as root) and stops with a clear message when it cannot.
//! [`hil`] runs the HIL tests over SocketCAN vcan, [`firmware`] the Cortex-M4F gate, [`discon`]
//! the DISCON library against ROSCO's client and ROSCO's library; [`cmd`] runs and times every
//! step.

use std::{env, process::ExitCode};

mod ci;
mod cmd;
mod dbc;
mod discon;
mod features;
mod fil;
mod firmware;
mod fuzz;
mod hack;
mod hil;
mod pcrunch;
mod setup;

fn main() -> ExitCode {
    let args: Vec<String> = env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("ci") => ci::ci(),
        Some("check-target") => ci::check_target(),
        Some("check-cross") => ci::check_cross(),
        Some("setup") => setup::setup(),
        Some("firmware") => firmware::firmware(&args[1..]),
        Some("hil") => hil::hil(&args[1..]),
        Some("dbc") => dbc::dbc(),
        Some("fil") => fil::fil(&args[1..]),
        Some("discon") => discon::discon(),
        Some("features") => features::features(),
        Some("hack") => hack::hack(),
        Some("fuzz") => fuzz::fuzz(&args[1..]),
        _ => {
            eprintln!(
                "usage: cargo xtask <command>\n\n\
                 commands:\n  \
                 ci            install what is missing, then run every check and test\n  \
                 setup         only install what is missing\n  \
                 check-target  build the no_std crates for {}\n  \
                 check-cross   cargo check the host crates for Windows and macOS\n  \
                 firmware [--json PATH]\n                \
                 build the Cortex-M4F images, run them under QEMU, gate budgets\n                \
                 (--json: the budget table as JSON too)\n  \
                 hil [--vm]    the HIL tests over SocketCAN vcan (in a VM when the host has none)\n  \
                 dbc           cantools decodes the golden vectors and sample log with the DBC as canlog does\n  \
                 discon        the DISCON library under ROSCO's Python client; ROSCO's library on const9\n  \
                 features      every host build of `ci` shares the workspace test build's features\n  \
                 hack          regenerate xtask/workspace-hack with cargo-hakari\n  \
                 fuzz [--seconds S | --runs N] [--jobs J] [TARGET..]\n                \
                 the cargo-fuzz targets (libFuzzer), 20 s each by default; J worker processes each\n  \
                 fil [SCENARIO..] [--duration S]\n                \
                 firmware in the loop: the QEMU SLCAN image against the emulator",
                setup::EMBEDDED_TARGET
            );
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
