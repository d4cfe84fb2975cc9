//! The firmware image on real SocketCAN: QEMU mps2-an386 runs the `qemu-slcan` image (the
//! Cortex-M4F controller behind its UART, speaking SLCAN) with UART0 on a pseudo-terminal, and
//! Linux's `slcand` (can-utils) attaches that terminal as a CAN interface, as it attaches a
//! USB-CAN adapter.
//!
//! ```text
//! plant-emulator --can slcan0 ── SocketCAN slcan0 ── slcan line discipline ── /dev/pts/N
//!        ── QEMU -serial pty ── UART0 ── qemu-slcan (Node, Config::GRC, SysTick-measured)
//! ```
//!
//! Needs root (`slcand` sets the line discipline; `ip link set up`) and the `slcan` kernel
//! module, which `tests/hil/run.sh` loads; QEMU for Arm (`qemu-system-arm`) and can-utils are
//! installed by `cargo xtask hil`.

use std::{
    collections::BTreeMap,
    path::Path,
    time::{Duration, Instant},
};

use crate::{
    HilError,
    bins::Binary,
    process::{Exit, Process},
    rig::{self, START_TIMEOUT},
};

/// QEMU's arguments before `-serial`: the Cortex-M4F board, no display or monitor (the
/// terminal is the UART's), semihosting for the image's figures and exit code, and `-icount
/// shift=0` so that every period is measured in instructions (1 ns of virtual time per
/// instruction; `sleep=off`: the image busy-polls its UART and never idles).
const QEMU_ARGS: [&str; 12] = [
    "-cpu",
    "cortex-m4",
    "-machine",
    "mps2-an386",
    "-display",
    "none",
    "-monitor",
    "none",
    "-semihosting-config",
    "enable=on,target=native",
    "-icount",
    "shift=0,sleep=off",
];

/// The start of the line QEMU prints on stdout for `-serial pty`, followed by the terminal it
/// allocated (`char device redirected to /dev/pts/3 (label serial0)`).
const PTY_LINE: &str = "char device redirected to /dev/";

/// How often the interface's appearance is polled for.
const POLL: Duration = Duration::from_millis(50);

/// The `figure NAME VALUE` lines the image prints over semihosting when the channel closes.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Figures(pub BTreeMap<String, u64>);

impl Figures {
    /// The figures in QEMU's output (semihosting writes to stderr without `-nographic`).
    ///
    /// # Errors
    /// [`HilError::Json`] (naming `source`) on a `figure` line without an integer value.
    pub fn parse(output: &str, source: &str) -> Result<Self, HilError> {
        let mut figures = BTreeMap::new();
        for line in output.lines() {
            let Some(rest) = line.strip_prefix("figure ") else {
                continue;
            };
            let mut words = rest.split_whitespace();
            let (Some(name), Some(Ok(value))) = (words.next(), words.next().map(str::parse)) else {
                return Err(HilError::Json {
                    path: source.to_owned(),
                    reason: format!("malformed figure line `{line}`"),
                });
            };
            figures.insert(name.to_owned(), value);
        }
        Ok(Self(figures))
    }

    /// The figure `name` (`fil.periods`, `fil.step.worst_instructions`...).
    ///
    /// # Errors
    /// [`HilError::Json`] when the image printed no such figure.
    pub fn get(&self, name: &str) -> Result<u64, HilError> {
        self.0.get(name).copied().ok_or_else(|| HilError::Json {
            path: "the qemu-slcan image's figures".to_owned(),
            reason: format!("no figure `{name}` among {:?}", self.0),
        })
    }
}

/// The terminal in QEMU's `-serial pty` line, as `slcand` takes it (`pts/3`, relative to
/// `/dev/`: every can-utils version accepts that form).
#[must_use]
pub fn pty_of(line: &str) -> Option<&str> {
    let rest = line.strip_prefix(PTY_LINE)?;
    let name = rest.split_whitespace().next()?;
    name.starts_with("pts/").then_some(name)
}

/// The image running under QEMU, attached by `slcand` as a SocketCAN interface that is up.
pub struct SlcanImage {
    qemu: Process,
    slcand: Process,
    /// The interface (`slcan0`).
    pub iface: String,
    /// The terminal `slcand` attached (`pts/N`).
    pub pty: String,
}

impl SlcanImage {
    /// Boots the image ([`Binary::QemuSlcan`]) with `-serial pty`, runs `slcand -o -c -s8 -F
    /// pts/N IFACE` (send `S8` = 1 Mbit/s and `O` open at start, `C` close at exit; stay in
    /// the foreground, so this process owns it), waits for `IFACE` and brings it up.
    ///
    /// # Errors
    /// As [`Process::spawn`] and [`Process::wait_for_line`]; [`HilError::NoReadyLine`] when
    /// the interface does not appear within [`START_TIMEOUT`]; [`HilError::Failed`] when
    /// `ip link set up` fails.
    pub fn start(iface: &str) -> Result<Self, HilError> {
        let elf = rig::binary(Binary::QemuSlcan)?;
        let mut args: Vec<String> = QEMU_ARGS.iter().map(|a| (*a).to_owned()).collect();
        args.extend([
            "-serial".into(),
            "pty".into(),
            "-kernel".into(),
            elf.display().to_string(),
        ]);
        let mut qemu = Process::spawn(
            Path::new("qemu-system-arm"),
            &args,
            "Debian package qemu-system-arm (cargo xtask hil installs it)",
        )?;
        let line = qemu.wait_for_line("QEMU's `-serial pty` line", START_TIMEOUT, |l| {
            pty_of(l).is_some()
        })?;
        let pty = pty_of(&line).unwrap_or_default().to_owned();
        let slcand = Process::spawn(
            Path::new("slcand"),
            ["-o", "-c", "-s8", "-F", &pty, iface],
            "Debian package can-utils (cargo xtask hil installs it)",
        )?;
        let sys = Path::new("/sys/class/net").join(iface);
        let waited = Instant::now();
        while !sys.exists() {
            if waited.elapsed() >= START_TIMEOUT {
                return Err(HilError::NoReadyLine {
                    command: slcand.command().to_owned(),
                    what: format!("{} to appear", sys.display()),
                    waited: START_TIMEOUT,
                    stdout: Vec::new(),
                    stderr: slcand.stderr_so_far(),
                });
            }
            std::thread::sleep(POLL);
        }
        Process::spawn(
            Path::new("ip"),
            ["link", "set", "up", iface],
            "Debian package iproute2",
        )?
        .wait(START_TIMEOUT)?
        .success()?;
        Ok(Self {
            qemu,
            slcand,
            iface: iface.to_owned(),
            pty,
        })
    }

    /// Stops `slcand` (SIGTERM: it restores the terminal and sends `C`, which closes the
    /// channel), waits for the image to exit 0 by itself, and returns its figures and QEMU's
    /// exit.
    ///
    /// # Errors
    /// [`HilError::Failed`] when `slcand` or QEMU exits non-zero, [`HilError::NoReadyLine`]
    /// when QEMU does not exit within [`START_TIMEOUT`], [`HilError::Json`] on a malformed
    /// figure.
    pub fn stop(self) -> Result<(Figures, Exit), HilError> {
        self.slcand.terminate(START_TIMEOUT)?.success()?;
        let exit = self.qemu.wait(START_TIMEOUT)?.success()?;
        let figures = Figures::parse(&exit.stderr, &exit.command)?;
        Ok((figures, exit))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pty_is_read_from_qemu_s_line() {
        assert_eq!(
            pty_of("char device redirected to /dev/pts/12 (label serial0)"),
            Some("pts/12")
        );
        assert_eq!(
            pty_of("char device redirected to /dev/ttyS0 (label x)"),
            None
        );
        assert_eq!(pty_of("qemu-system-arm: warning"), None);
    }

    #[test]
    fn figures_are_parsed_and_a_bad_one_is_an_error() -> Result<(), HilError> {
        let f = Figures::parse(
            "noise\nfigure fil.periods 3300\nfigure fil.accepted 3300\n",
            "q",
        )?;
        assert_eq!(f.get("fil.periods")?, 3300);
        assert!(f.get("fil.none").is_err());
        assert!(Figures::parse("figure fil.periods many\n", "q").is_err());
        Ok(())
    }
}
