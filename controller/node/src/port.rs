//! The CAN port the node loop runs on ([`Port`]).

use std::time::Duration;

/// A CAN interface as the node loop needs it: `embedded_can`'s blocking `Can` plus a receive
/// timeout, so the loop can wait for a frame *or* its next timer deadline in one call.
///
/// Implemented by [`crate::SocketCanPort`] (Linux SocketCAN) and [`crate::mock::MockPort`]
/// (host tests, simulated time).
pub trait Port {
    /// The frame type.
    type Frame: embedded_can::Frame;
    /// The error type.
    type Error: std::error::Error;

    /// Waits up to `timeout` for one frame. `Ok(None)` when none arrived in time (or a signal
    /// interrupted the wait); a zero timeout only takes a frame that is already queued.
    ///
    /// # Errors
    /// A socket error.
    fn receive_timeout(&mut self, timeout: Duration) -> Result<Option<Self::Frame>, Self::Error>;

    /// Sends one frame without blocking.
    ///
    /// # Errors
    /// The transmit queue is full, or another socket error; the frame was not sent.
    fn transmit(&mut self, frame: &Self::Frame) -> Result<(), Self::Error>;
}
