//! The QEMU harness run: the `qemu` image under mps2-an386 with `-icount shift=0`, and the
//! `figure NAME VALUE` lines it prints.

use std::{
    collections::BTreeMap,
    io::{self, Read},
    path::Path,
    process::{Child, Command, Stdio},
    thread::{self, JoinHandle},
    time::{Duration, Instant},
};

use anyhow::{Context, Result, bail};

use crate::cmd::step;

/// How long the QEMU harness may run before it is taken as hung.
const QEMU_TIMEOUT: Duration = Duration::from_secs(300);

/// Reads the `figure NAME VALUE [note...]` lines of the harness output.
pub fn parse_figures(output: &str) -> Result<BTreeMap<String, u64>> {
    let mut figures = BTreeMap::new();
    for (n, line) in output.lines().enumerate() {
        let Some(rest) = line.strip_prefix("figure ") else {
            continue;
        };
        let mut words = rest.split_whitespace();
        let (Some(name), Some(value)) = (words.next(), words.next()) else {
            bail!("harness output line {}: malformed figure `{line}`", n + 1);
        };
        let value: u64 = value.parse().with_context(|| {
            format!(
                "harness output line {}: figure `{name}` is not an integer",
                n + 1
            )
        })?;
        if figures.insert(name.to_owned(), value).is_some() {
            bail!("harness output line {}: figure `{name}` twice", n + 1);
        }
    }
    Ok(figures)
}

/// Runs the harness ELF under QEMU (the runner of the firmware's `.cargo/config.toml`), echoing
/// and returning its output; fails on a non-zero exit or after [`QEMU_TIMEOUT`].
pub fn run_qemu(elf: &Path) -> Result<String> {
    let args = [
        "-cpu",
        "cortex-m4",
        "-machine",
        "mps2-an386",
        "-nographic",
        "-semihosting-config",
        "enable=on,target=native",
        "-icount",
        "shift=0,sleep=off",
        "-kernel",
    ];
    let title = format!("qemu-system-arm {} {}", args.join(" "), elf.display());
    step(&title, || harness_output(&args, elf))
}

/// Runs `qemu-system-arm ARGS ELF` (see [`run_qemu`]).
fn harness_output(args: &[&str], elf: &Path) -> Result<String> {
    let mut cmd = Command::new("qemu-system-arm");
    cmd.args(args).arg(elf);
    QemuRun::spawn(cmd)?.finish(QEMU_TIMEOUT, "the firmware harness")
}

/// A running `qemu-system-arm` whose stdout and stderr are collected (without `-nographic`
/// QEMU writes the semihosting console to stderr, so both are read). Killed when dropped
/// unfinished, so QEMU never outlives a failed run.
pub struct QemuRun {
    child: Child,
    reader: Option<JoinHandle<io::Result<String>>>,
}

impl QemuRun {
    /// Starts `cmd` (a `qemu-system-arm` command) with its output piped.
    pub fn spawn(mut cmd: Command) -> Result<Self> {
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .context("could not start `qemu-system-arm`")?;
        let mut stdout = child.stdout.take().context("qemu stdout")?;
        let mut stderr = child.stderr.take().context("qemu stderr")?;
        let reader = thread::spawn(move || {
            let mut s = String::new();
            stdout.read_to_string(&mut s)?;
            stderr.read_to_string(&mut s)?;
            Ok(s)
        });
        Ok(Self {
            child,
            reader: Some(reader),
        })
    }

    /// Waits up to `timeout` for QEMU to exit, echoes and returns its output; fails (naming
    /// `what`) when it does not exit in time or exits with an error.
    pub fn finish(mut self, timeout: Duration, what: &str) -> Result<String> {
        let started = Instant::now();
        let status = loop {
            if let Some(status) = self.child.try_wait()? {
                break status;
            }
            if started.elapsed() > timeout {
                bail!("{what} did not exit within {timeout:?} (hung?)");
            }
            thread::sleep(Duration::from_millis(20));
        };
        let text = self
            .reader
            .take()
            .context("qemu output already read")?
            .join()
            .map_err(|_| anyhow::anyhow!("qemu output reader panicked"))?
            .context("could not read qemu output")?;
        print!("{text}");
        if !status.success() {
            bail!("{what} failed under QEMU ({status}); its output is above");
        }
        Ok(text)
    }
}

impl Drop for QemuRun {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_parse_and_reject_garbage() {
        let f = parse_figures("hello\nfigure step.worst_instructions 312 at frame 7\nfigure x 1\n")
            .unwrap();
        assert_eq!(f.get("step.worst_instructions"), Some(&312), "parsed {f:?}");
        assert_eq!(f.len(), 2, "parsed {f:?}");
        let err = parse_figures("figure a b\n").unwrap_err().to_string();
        assert!(err.contains("line 1"), "error was: {err}");
        assert!(parse_figures("figure a 1\nfigure a 2\n").is_err());
    }
}
