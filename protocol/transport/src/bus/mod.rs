//! CAN buses the emulator talks through.
//!
//! [`Bus`] is the one interface the closed loop uses: send a frame, poll for a received one,
//! or wait for one up to a timeout, with [`embedded_can::Frame`] frames so the same code
//! drives the in-memory buses ([`memory`] across threads, [`local`] within one), SLCAN lines over a serial device or socket
//! ([`slcan`], any OS) and a Linux SocketCAN interface (`socketcan`, socketcan 4's
//! `CanSocket`, whose frames are converted to the protocol's plain
//! [`protocol::ClassicFrame`]). Errors map to an [`embedded_can::ErrorKind`].
//!
//! Like CAN itself, a bus is broadcast: every frame one endpoint sends is received by every
//! other endpoint, in send order, and never by the sender.

pub mod local;
pub mod memory;
pub mod slcan;
#[cfg(target_os = "linux")]
pub mod socketcan;

use std::time::Duration;

/// A CAN endpoint: send, poll and wait for classic CAN frames.
pub trait Bus {
    /// The frame type (`embedded_can::Frame`).
    type Frame: embedded_can::Frame;
    /// The error type; [`embedded_can::Error::kind`] classifies it.
    type Error: embedded_can::Error + std::error::Error;

    /// Queue `frame` for transmission. Fails (without blocking) when the transmit queue is
    /// full, like SocketCAN's `ENOBUFS`.
    fn send(&mut self, frame: &Self::Frame) -> Result<(), Self::Error>;

    /// The next received frame, or `None` when nothing is pending (non-blocking).
    fn try_receive(&mut self) -> Result<Option<Self::Frame>, Self::Error>;

    /// The next received frame, waiting up to `timeout` for one; `None` when none arrived in
    /// time. A zero timeout is [`Bus::try_receive`].
    fn receive_timeout(&mut self, timeout: Duration) -> Result<Option<Self::Frame>, Self::Error>;
}
