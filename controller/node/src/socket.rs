//! Linux SocketCAN as a [`Port`] (socketcan 4 `CanSocket`, classic frames).
//!
//! The socket is non-blocking; [`Port::receive_timeout`] waits with `ppoll(2)` (nanosecond
//! timeout: `poll(2)`'s millisecond timeout is too coarse for a 1 kHz period), then reads.
//! `ENOBUFS` on transmit (socketcan 4 reports a full TX queue instead of retrying) is an error
//! the loop counts. A raw socket does not receive its own frames.

use crate::Port;
use nix::{
    poll::{PollFd, PollFlags, ppoll},
    sys::time::TimeSpec,
};
use socketcan::{CanFrame, CanSocket, Socket};
use std::{io, os::fd::AsFd, time::Duration};

/// Why a SocketCAN operation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SocketError {
    /// The interface could not be opened.
    #[error(
        "cannot open CAN interface {interface}: {error} (on Linux with vcan: `sudo modprobe vcan; \
         sudo ip link add dev {interface} type vcan; sudo ip link set up {interface}`)"
    )]
    Open {
        /// The interface name.
        interface: String,
        /// The OS error (in the message, not repeated as a source).
        error: io::Error,
    },
    /// Another socket error.
    #[error("CAN socket: {0}")]
    Io(io::Error),
}

/// One raw CAN socket bound to an interface.
#[derive(Debug)]
pub struct SocketCanPort {
    socket: CanSocket,
}

impl SocketCanPort {
    /// Opens `interface` (for example `vcan0`), non-blocking.
    ///
    /// # Errors
    /// [`SocketError::Open`] naming the interface.
    pub fn open(interface: &str) -> Result<Self, SocketError> {
        let open = || -> io::Result<CanSocket> {
            let s = CanSocket::open(interface)?;
            s.set_nonblocking(true)?;
            Ok(s)
        };
        open()
            .map(|socket| Self { socket })
            .map_err(|error| SocketError::Open {
                interface: interface.to_owned(),
                error,
            })
    }

    fn try_read(&self) -> Result<Option<CanFrame>, SocketError> {
        match self.socket.read_frame() {
            Ok(f) => Ok(Some(f)),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(None)
            }
            Err(e) => Err(SocketError::Io(e)),
        }
    }
}

impl Port for SocketCanPort {
    type Frame = CanFrame;
    type Error = SocketError;

    fn receive_timeout(&mut self, timeout: Duration) -> Result<Option<CanFrame>, SocketError> {
        if let Some(f) = self.try_read()? {
            return Ok(Some(f));
        }
        if timeout.is_zero() {
            return Ok(None);
        }
        let mut fds = [PollFd::new(self.socket.as_fd(), PollFlags::POLLIN)];
        match ppoll(&mut fds, Some(TimeSpec::from_duration(timeout)), None) {
            Ok(0) | Err(nix::errno::Errno::EINTR) => Ok(None),
            Ok(_) => self.try_read(),
            Err(e) => Err(SocketError::Io(e.into())),
        }
    }

    fn transmit(&mut self, frame: &CanFrame) -> Result<(), SocketError> {
        self.socket.write_frame(frame).map_err(SocketError::Io)
    }
}
