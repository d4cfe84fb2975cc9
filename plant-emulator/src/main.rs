//! `plant-emulator`: run the paper's scenarios in a closed loop with the converter controller,
//! print the drivetrain's modal table and Campbell diagram, decode CAN logs.
//!
//! `plant-emulator --help` lists the commands; `cli.rs` parses and wires, the work is done
//! by the library.

mod cli;
mod cli_campaign;

use std::process::ExitCode;

/// Exit status: 0 success, 1 input or runtime error, 2 usage error (clap's own exit code for
/// a bad command line); see [`cli::EXIT_STATUS`].
fn main() -> ExitCode {
    // Campaigns and `--controller all` run one simulation after another.
    plant_emulator::memory::keep_freed_memory();
    match cli::main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", can_transport::report::chain(e.chain()));
            ExitCode::FAILURE
        }
    }
}
