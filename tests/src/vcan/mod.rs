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
    env,
    sync::{Mutex, MutexGuard, PoisonError},
    time::{Duration, Instant},
};

pub use crate::{CANLOG_ENV, HilError, canlog_binary};
use can_transport::bus::Bus as _;
pub use can_transport::bus::socketcan::{SocketCanBus, SocketCanError};
pub use can_utils::{DecodePipe, cansend, frame_spec};
use embedded_can::{Frame, Id};
pub use protocol::ClassicFrame;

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

/// Opens `iface` as a [`SocketCanBus`], the same transport `controller-node` and the emulator
/// use (non-blocking, classic frames as [`ClassicFrame`]).
///
/// # Errors
/// [`HilError::OpenBus`], with the commands that create the interface.
pub fn open(iface: &str) -> Result<SocketCanBus, HilError> {
    SocketCanBus::open(iface).map_err(|e| match e {
        SocketCanError::Open { interface, source } => HilError::OpenBus {
            iface: interface,
            source,
        },
        other => HilError::Bus {
            iface: iface.to_owned(),
            op: "open",
            source: other,
        },
    })
}

/// Writes `frame` on `bus`.
///
/// # Errors
/// [`HilError::Bus`] when the kernel refuses the frame (for example a full TX queue,
/// [`SocketCanError::TxQueueFull`]).
pub fn send(bus: &mut SocketCanBus, frame: &ClassicFrame) -> Result<(), HilError> {
    bus.send(frame).map_err(|source| HilError::Bus {
        iface: bus.interface().to_owned(),
        op: "write",
        source,
    })
}

/// Reads the next frame on `bus`, waiting at most [`RECV_TIMEOUT`].
///
/// # Errors
/// [`HilError::Timeout`] when none arrives, [`HilError::Bus`] when the read fails.
pub fn recv(bus: &mut SocketCanBus, what: &str) -> Result<ClassicFrame, HilError> {
    recv_within(bus, RECV_TIMEOUT)?.ok_or_else(|| HilError::Timeout {
        what: format!("{what} on `{}`", bus.interface()),
        waited: RECV_TIMEOUT,
    })
}

/// The next frame on `bus` if one arrives within `timeout`, else `None`.
///
/// # Errors
/// [`HilError::Bus`] when the read fails.
pub fn recv_within(
    bus: &mut SocketCanBus,
    timeout: Duration,
) -> Result<Option<ClassicFrame>, HilError> {
    bus.receive_timeout(timeout)
        .map_err(|source| HilError::Bus {
            iface: bus.interface().to_owned(),
            op: "read",
            source,
        })
}

/// Reads frames on `bus` until `count` frames with the standard id `id` have arrived, or
/// `timeout` has passed. Returns the last of them.
///
/// # Errors
/// [`HilError::Timeout`] (saying how many came) or [`HilError::Bus`].
pub fn wait_for_count(
    bus: &mut SocketCanBus,
    id: u16,
    count: usize,
    timeout: Duration,
) -> Result<ClassicFrame, HilError> {
    let deadline = Instant::now() + timeout;
    let mut seen = 0usize;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        // A wait interrupted by a signal returns `None` early; the deadline decides.
        if let Some(frame) = recv_within(bus, left)? {
            if has_standard_id(&frame, id) {
                seen += 1;
                if seen >= count {
                    return Ok(frame);
                }
            }
        } else if Instant::now() >= deadline {
            return Err(HilError::Timeout {
                what: format!(
                    "{count} frames with id {id:03X} on `{}` ({seen} came)",
                    bus.interface()
                ),
                waited: timeout,
            });
        }
    }
}

/// Whether `frame` has the standard id `id`.
#[must_use]
pub fn has_standard_id(frame: &impl Frame, id: u16) -> bool {
    matches!(frame.id(), Id::Standard(s) if s.as_raw() == id)
}

/// The frame of `message`.
///
/// # Errors
/// [`HilError::Frame`] if the message has no classic frame.
pub fn frame_of(message: &protocol::Message) -> Result<ClassicFrame, HilError> {
    message
        .to_frame()
        .ok_or_else(|| HilError::Frame(format!("no classic CAN frame for {message}")))
}

/// Writes the frame of `message` on `bus`.
///
/// # Errors
/// As [`frame_of`] and [`send`].
pub fn send_message(bus: &mut SocketCanBus, message: &protocol::Message) -> Result<(), HilError> {
    send(bus, &frame_of(message)?)
}
