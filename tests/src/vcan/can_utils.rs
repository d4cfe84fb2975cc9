//! can-utils from the tests: `cansend` for hand-made frames, `candump -L | canlog decode`.

use std::{
    path::Path,
    process::{Child, Command, Stdio},
    sync::mpsc::{Receiver, RecvTimeoutError},
    time::{Duration, Instant},
};

use embedded_can::{Frame, Id};

use crate::{
    HilError,
    process::{line_receiver, recv_matching},
};

/// Where `cansend` and `candump` come from, for error messages.
const CAN_UTILS_HINT: &str = "install can-utils: `sudo apt-get install can-utils`";

/// A frame in the `ID#DATA` notation of `cansend` and `candump -L`: three hex digits for a
/// standard id, eight for an extended one, then the payload in hex (for a remote frame `R`,
/// followed by the length when it is not 0).
///
/// ```
/// use embedded_can::{Frame, StandardId};
/// use system_tests::vcan::{ClassicFrame, frame_spec};
/// let frame = ClassicFrame::new(StandardId::new(0x110).unwrap(), &[0xDE, 0xAD]).unwrap();
/// assert_eq!(frame_spec(&frame), "110#DEAD");
/// ```
#[must_use]
pub fn frame_spec(frame: &impl Frame) -> String {
    let mut spec = match frame.id() {
        Id::Standard(id) => format!("{:03X}#", id.as_raw()),
        Id::Extended(id) => format!("{:08X}#", id.as_raw()),
    };
    if frame.is_remote_frame() {
        // As can-utils prints it: `R`, then the length only when it is not 0.
        spec.push('R');
        if frame.dlc() > 0 {
            spec.push_str(&frame.dlc().to_string());
        }
    } else {
        for byte in frame.data() {
            spec.push_str(&format!("{byte:02X}"));
        }
    }
    spec
}

/// Sends one frame with can-utils' `cansend IFACE SPEC` (`SPEC` as made by [`frame_spec`], or
/// written by hand such as `110#DEADBEEF`).
///
/// # Errors
/// [`HilError::Spawn`] without can-utils, [`HilError::Failed`] when `cansend` refuses.
pub fn cansend(iface: &str, spec: &str) -> Result<(), HilError> {
    let out = Command::new("cansend")
        .args([iface, spec])
        .output()
        .map_err(|source| HilError::Spawn {
            program: "cansend".to_owned(),
            source,
            hint: CAN_UTILS_HINT,
        })?;
    if out.status.success() {
        Ok(())
    } else {
        Err(HilError::Failed {
            command: format!("cansend {iface} {spec}"),
            status: out.status,
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        })
    }
}

/// `candump -L IFACE | canlog decode`, running, with the decoder's output lines in hand.
///
/// Both are real child processes joined by a real pipe, exactly as a user types it. Dropping
/// the pipe kills both processes.
pub struct DecodePipe {
    candump: Child,
    canlog: Child,
    lines: Receiver<String>,
    seen: Vec<String>,
}

impl DecodePipe {
    /// Starts `candump -L iface` piped into `canlog decode`.
    ///
    /// `candump` needs a moment to bind its socket: frames sent before that are not captured.
    /// Wait for a probe frame with [`DecodePipe::wait_for`] before sending the frames that count.
    ///
    /// # Errors
    /// [`HilError::Spawn`] when either program cannot start.
    pub fn start(iface: &str, canlog: &Path) -> Result<Self, HilError> {
        let mut candump = Command::new("candump")
            .args(["-L", iface])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|source| HilError::Spawn {
                program: "candump".to_owned(),
                source,
                hint: CAN_UTILS_HINT,
            })?;
        let Some(dump_out) = candump.stdout.take() else {
            let _ = candump.kill();
            let _ = candump.wait();
            return Err(HilError::Pipe {
                program: "candump".to_owned(),
                source: std::io::ErrorKind::BrokenPipe.into(),
            });
        };
        let spawned = Command::new(canlog)
            .arg("decode")
            .stdin(Stdio::from(dump_out))
            .stdout(Stdio::piped())
            .spawn();
        let mut canlog_child = match spawned {
            Ok(child) => child,
            Err(source) => {
                let _ = candump.kill();
                let _ = candump.wait();
                return Err(HilError::Spawn {
                    program: canlog.display().to_string(),
                    source,
                    hint: "the protocol crate's decode tool",
                });
            }
        };
        let lines = line_receiver(canlog_child.stdout.take());
        Ok(Self {
            candump,
            canlog: canlog_child,
            lines,
            seen: Vec::new(),
        })
    }

    // The signature of `Process::wait_for_line`; both wait through `recv_matching`.
    /// Waits up to `timeout` for a decoder output line for which `matches` is true, and
    /// returns it. Every line read on the way is kept for [`DecodePipe::finish`].
    ///
    /// # Errors
    /// [`HilError::Timeout`] when no such line came, also when the decoder stopped early.
    pub fn wait_for(
        &mut self,
        what: &str,
        timeout: Duration,
        mut matches: impl FnMut(&str) -> bool,
    ) -> Result<String, HilError> {
        let deadline = Instant::now() + timeout;
        recv_matching(&self.lines, &mut self.seen, deadline, &mut matches).map_err(|_| {
            HilError::Timeout {
                what: format!(
                    "{what} in the output of `candump -L | canlog decode` (lines so far: {:?})",
                    self.seen
                ),
                waited: timeout,
            }
        })
    }

    /// Stops `candump`, lets `canlog` read to the end of its input and exit, and returns every
    /// line `canlog` printed (those seen by [`DecodePipe::wait_for`] first).
    ///
    /// Call it only after [`DecodePipe::wait_for`] has seen the line of the last frame sent:
    /// `candump` is killed, so anything still in its buffers would be lost.
    ///
    /// # Errors
    /// [`HilError::Failed`] when `canlog` exits non-zero, [`HilError::Timeout`] when it does not
    /// exit within `timeout` of losing its input.
    pub fn finish(mut self, timeout: Duration) -> Result<Vec<String>, HilError> {
        let _ = self.candump.kill();
        let _ = self.candump.wait();
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => self.seen.push(line),
                Err(RecvTimeoutError::Disconnected) => break,
                Err(RecvTimeoutError::Timeout) => {
                    return Err(HilError::Timeout {
                        what: "`canlog decode` to finish after candump stopped".to_owned(),
                        waited: timeout,
                    });
                }
            }
        }
        let status = self.canlog.wait().map_err(|source| HilError::Pipe {
            program: "canlog".to_owned(),
            source,
        })?;
        if !status.success() {
            return Err(HilError::Failed {
                command: "candump -L | canlog decode".to_owned(),
                status,
                stderr: format!("(printed above) after stdout {:?}", self.seen),
            });
        }
        Ok(std::mem::take(&mut self.seen))
    }
}

impl Drop for DecodePipe {
    fn drop(&mut self) {
        // Both children are ours; after `finish` they have exited and these are no-ops.
        let _ = self.candump.kill();
        let _ = self.candump.wait();
        let _ = self.canlog.kill();
        let _ = self.canlog.wait();
    }
}
