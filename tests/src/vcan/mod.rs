//! SocketCAN plumbing for the HIL tests (feature `vcan`).
//!
//! # How the tests share one bus
//! Every test in a `vcan_*.rs` binary talks on the same interface ([`iface`], `vcan0` unless
//! `HIL_CAN_IFACE` says otherwise), and a receiving socket sees every frame on it. Tests of one
//! binary run on parallel threads, so each takes [`exclusive_bus`] first; cargo runs the test
//! binaries one after the other, and so does `tests/hil/run.sh` inside the VM.
//!
//! A frame written by one socket is looped back by the kernel to every *other* socket on the
//! interface (not to the writer itself), which is what lets one process play both nodes.

mod can_utils;

use std::{
    env, io,
    sync::{Mutex, MutexGuard, PoisonError},
    time::Duration,
};

pub use crate::{CANLOG_ENV, HilError, canlog_binary};
pub use can_utils::{DecodePipe, cansend, frame_spec};
use socketcan::{CanFrame, CanSocket, ShouldRetry, Socket};

/// Environment variable that names the CAN interface of the tests.
pub const IFACE_ENV: &str = "HIL_CAN_IFACE";

/// The interface used when [`IFACE_ENV`] is not set.
pub const DEFAULT_IFACE: &str = "vcan0";

/// How long a helper waits for one frame before it reports [`HilError::Timeout`]. Generous:
/// inside the software-emulated VM everything runs about 7x slower than on the host.
pub const RECV_TIMEOUT: Duration = Duration::from_secs(5);

/// The interface the tests use: `$HIL_CAN_IFACE`, or [`DEFAULT_IFACE`].
#[must_use]
pub fn iface() -> String {
    env::var(IFACE_ENV).unwrap_or_else(|_| DEFAULT_IFACE.to_owned())
}

/// The bus lock: hold the guard for the whole test so no other test's frames interleave.
///
/// A test that panicked while holding it poisons the mutex; the next test takes it anyway
/// (the bus itself holds no state that a panic could corrupt).
pub fn exclusive_bus() -> MutexGuard<'static, ()> {
    static BUS: Mutex<()> = Mutex::new(());
    BUS.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Opens a raw CAN socket on `iface`.
///
/// # Errors
/// [`HilError::OpenBus`], with the commands that create the interface.
pub fn open(iface: &str) -> Result<CanSocket, HilError> {
    CanSocket::open(iface).map_err(|source| HilError::OpenBus {
        iface: iface.to_owned(),
        source,
    })
}

/// Writes `frame` on `socket` (bound to `iface`).
///
/// # Errors
/// [`HilError::Bus`] when the kernel refuses the frame (for example `ENOBUFS` when the TX
/// queue is full: socketcan 4 does not retry).
pub fn send(socket: &CanSocket, iface: &str, frame: &CanFrame) -> Result<(), HilError> {
    socket.write_frame(frame).map_err(|source| HilError::Bus {
        iface: iface.to_owned(),
        op: "write",
        source,
    })
}

/// Reads the next frame on `socket`, waiting at most [`RECV_TIMEOUT`].
///
/// # Errors
/// [`HilError::Timeout`] when none arrives, [`HilError::Bus`] when the read fails.
pub fn recv(socket: &CanSocket, iface: &str, what: &str) -> Result<CanFrame, HilError> {
    match socket.read_frame_timeout(RECV_TIMEOUT) {
        Ok(frame) => Ok(frame),
        // socketcan reports a poll timeout as `TimedOut`, a non-blocking miss as `WouldBlock`.
        Err(e) if e.kind() == io::ErrorKind::TimedOut || e.should_retry() => {
            Err(HilError::Timeout {
                what: format!("{what} on `{iface}`"),
                waited: RECV_TIMEOUT,
            })
        }
        Err(source) => Err(HilError::Bus {
            iface: iface.to_owned(),
            op: "read",
            source,
        }),
    }
}

/// Reads frames on `socket` until `count` frames with the standard id `id` have arrived, or
/// `timeout` has passed. Returns the last of them.
///
/// # Errors
/// [`HilError::Timeout`] (saying how many came) or [`HilError::Bus`].
pub fn wait_for_count(
    socket: &CanSocket,
    iface: &str,
    id: u16,
    count: usize,
    timeout: Duration,
) -> Result<CanFrame, HilError> {
    use embedded_can::{Frame as _, Id};
    let deadline = std::time::Instant::now() + timeout;
    let mut seen = 0usize;
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        let timed_out = || HilError::Timeout {
            what: format!("{count} frames with id {id:03X} on `{iface}` ({seen} came)"),
            waited: timeout,
        };
        if left.is_zero() {
            return Err(timed_out());
        }
        match socket.read_frame_timeout(left) {
            Ok(frame) => {
                if matches!(frame.id(), Id::Standard(s) if s.as_raw() == id) {
                    seen += 1;
                    if seen >= count {
                        return Ok(frame);
                    }
                }
            }
            Err(e) if e.kind() == io::ErrorKind::TimedOut || e.should_retry() => {
                return Err(timed_out());
            }
            Err(source) => {
                return Err(HilError::Bus {
                    iface: iface.to_owned(),
                    op: "read",
                    source,
                });
            }
        }
    }
}
