//! The error type of the test helpers (bus, can-utils, the decode tool).

use std::{fmt, io, process::ExitStatus, time::Duration};

/// What went wrong in the HIL plumbing: the bus, a can-utils tool, or the decode tool.
///
/// Each message says what to do about it (how to create `vcan0`, which package provides a
/// tool). `Debug` prints the same text as `Display`, so a test returning
/// `Result<(), HilError>` fails with the readable message rather than a struct dump.
#[derive(thiserror::Error)]
#[non_exhaustive]
pub enum HilError {
    /// The SocketCAN interface could not be opened (missing, down, or no `AF_CAN` in the kernel).
    #[error(
        "cannot open SocketCAN interface `{iface}`: {source}. Create it with `sudo modprobe vcan && \
         sudo ip link add dev {iface} type vcan && sudo ip link set up {iface}`, or run \
         `cargo xtask hil`, which boots a VM with vcan when the host kernel has none"
    )]
    OpenBus {
        /// The interface name, e.g. `vcan0`.
        iface: String,
        /// The socket error.
        source: io::Error,
    },
    /// Reading or writing a frame failed.
    #[cfg(feature = "vcan")]
    #[error("{op} on `{iface}` failed: {source}")]
    Bus {
        /// The interface name.
        iface: String,
        /// What was attempted (`"open"`, `"write"`, `"read"`).
        op: &'static str,
        /// The transport's error.
        source: can_transport::bus::socketcan::SocketCanError,
    },
    /// Nothing arrived in time.
    #[error("timed out after {waited:?} waiting for {what}")]
    Timeout {
        /// What was awaited.
        what: String,
        /// How long the helper waited.
        waited: Duration,
    },
    /// An external program could not be started.
    #[error("cannot start `{program}`: {source} ({hint})")]
    Spawn {
        /// The program.
        program: String,
        /// The spawn error.
        source: io::Error,
        /// Where the program comes from.
        hint: &'static str,
    },
    /// An external program ran and failed.
    #[error("`{command}` failed ({status}): {stderr}")]
    Failed {
        /// The command line.
        command: String,
        /// Its exit status.
        status: ExitStatus,
        /// What it printed on stderr.
        stderr: String,
    },
    /// Talking to a child process (its pipes) failed.
    #[error("I/O with `{program}` failed: {source}")]
    Pipe {
        /// The program.
        program: String,
        /// The I/O error.
        source: io::Error,
    },
    /// A frame could not be built (wrong id or length for a CAN frame).
    #[error("cannot build a CAN frame: {0}")]
    Frame(String),
    /// cargo built, but its output was not what was asked for.
    #[error("`{command}`: {reason}")]
    Cargo {
        /// The cargo command line.
        command: String,
        /// What was missing.
        reason: String,
    },
    /// A child process stopped before it printed the line a test waits for.
    #[error(
        "`{command}` exited ({status}) before printing {what}; stdout {stdout:?}, stderr: {stderr}"
    )]
    ExitedEarly {
        /// The command line.
        command: String,
        /// What was awaited.
        what: String,
        /// Its exit status.
        status: ExitStatus,
        /// The stdout lines it printed.
        stdout: Vec<String>,
        /// What it printed on stderr.
        stderr: String,
    },
    /// A child process did not print the awaited line in time (it is killed).
    #[error("`{command}` printed no {what} within {waited:?}; stdout {stdout:?}, stderr: {stderr}")]
    NoReadyLine {
        /// The command line.
        command: String,
        /// What was awaited.
        what: String,
        /// How long the helper waited.
        waited: Duration,
        /// The stdout lines it printed.
        stdout: Vec<String>,
        /// What it printed on stderr so far.
        stderr: String,
    },
    /// A JSON file (statistics, metrics) is missing, unreadable or lacks a field.
    #[error("JSON file `{path}`: {reason}")]
    Json {
        /// The file.
        path: String,
        /// What is wrong with it (the parse error, or the missing field).
        reason: String,
    },
}

impl fmt::Debug for HilError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}
