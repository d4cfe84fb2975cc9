//! A Linux SocketCAN interface as a [`Bus`] (socketcan 4's `CanSocket`, classic frames).
//!
//! The socket is non-blocking: [`Bus::send`] fails with [`SocketCanError::TxQueueFull`]
//! instead of blocking when the interface's transmit queue is full (`ENOBUFS`, which
//! socketcan 4 reports as an error rather than retrying), [`Bus::try_receive`] returns
//! `None` when nothing is queued, and [`Bus::receive_timeout`] waits with `ppoll(2)`
//! (nanosecond timeout: `poll(2)`'s millisecond timeout is too coarse for a 1 kHz period). Frames
//! are converted to and from the protocol's [`protocol::ClassicFrame`], so the HIL loop runs
//! the same code over SocketCAN as over the in-memory bus. A signal that interrupts the wait
//! (`EINTR`, e.g. SIGINT) ends it early with `None`, so the caller can look at its stop flag.
//!
//! On Linux a raw CAN socket does not receive its own frames (`CAN_RAW_RECV_OWN_MSGS` is off
//! by default) while every other socket on the interface does: the same broadcast semantics
//! as [`super::memory`].

use super::Bus;
use embedded_can::{ErrorKind, Frame as _};
use nix::{
    poll::{PollFd, PollFlags, ppoll},
    sys::time::TimeSpec,
};
use protocol::ClassicFrame;
use socketcan::{CanFrame, CanSocket, Socket};
use std::{
    io,
    os::fd::{AsFd, BorrowedFd},
    time::Duration,
};

/// Why a SocketCAN operation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SocketCanError {
    /// The interface could not be opened (missing, down, or no SocketCAN in the kernel).
    #[error(
        "opening CAN interface {interface}: {source} (a vcan on Linux: `sudo modprobe vcan; \
         sudo ip link add dev {interface} type vcan; sudo ip link set up {interface}`)"
    )]
    Open {
        /// The interface name.
        interface: String,
        /// The OS error.
        source: io::Error,
    },
    /// The transmit queue is full (`ENOBUFS` / `EAGAIN`): the frame was not sent.
    #[error("CAN transmit queue full: frame not sent")]
    TxQueueFull,
    /// Another socket error.
    #[error("CAN socket: {0}")]
    Io(#[from] io::Error),
    /// The kernel delivered an error frame (bus error, controller problem).
    #[error("CAN error frame: {0}")]
    ErrorFrame(String),
}

impl embedded_can::Error for SocketCanError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::TxQueueFull => ErrorKind::Overrun,
            _ => ErrorKind::Other,
        }
    }
}

/// One raw CAN socket bound to an interface.
#[derive(Debug)]
pub struct SocketCanBus {
    socket: CanSocket,
    interface: String,
}

impl SocketCanBus {
    /// Open `interface` (e.g. `vcan0`) in non-blocking mode.
    ///
    /// # Errors
    /// [`SocketCanError::Open`] naming the interface.
    pub fn open(interface: &str) -> Result<Self, SocketCanError> {
        let open = || -> io::Result<CanSocket> {
            let s = CanSocket::open(interface)?;
            s.set_nonblocking(true)?;
            Ok(s)
        };
        let socket = open().map_err(|source| SocketCanError::Open {
            interface: interface.to_string(),
            source,
        })?;
        Ok(Self {
            socket,
            interface: interface.to_string(),
        })
    }

    /// The interface name.
    pub fn interface(&self) -> &str {
        &self.interface
    }

    fn convert(frame: CanFrame) -> Result<ClassicFrame, SocketCanError> {
        let converted = match frame {
            CanFrame::Data(d) => ClassicFrame::new(d.id(), d.data()),
            CanFrame::Remote(r) => ClassicFrame::new_remote(r.id(), r.dlc()),
            CanFrame::Error(e) => {
                return Err(SocketCanError::ErrorFrame(e.into_error().to_string()));
            }
        };
        // A classic socket never hands out more than 8 data bytes.
        converted.ok_or_else(|| SocketCanError::Io(io::Error::from(io::ErrorKind::InvalidData)))
    }
}

/// The socket's descriptor, for a caller that waits on several buses at once (`poll(2)`), as
/// `can-fault-proxy` does on its two interfaces.
impl AsFd for SocketCanBus {
    fn as_fd(&self) -> BorrowedFd<'_> {
        self.socket.as_fd()
    }
}

fn is_would_block(e: &io::Error) -> bool {
    e.kind() == io::ErrorKind::WouldBlock || e.raw_os_error() == Some(libc_enobufs())
}

/// `ENOBUFS` on Linux (errno 105): the transmit queue of the interface is full.
const fn libc_enobufs() -> i32 {
    105
}

impl Bus for SocketCanBus {
    type Frame = ClassicFrame;
    type Error = SocketCanError;

    fn send(&mut self, frame: &ClassicFrame) -> Result<(), SocketCanError> {
        let out = if frame.is_remote_frame() {
            CanFrame::new_remote(frame.id(), frame.dlc())
        } else {
            CanFrame::new(frame.id(), frame.data())
        }
        .ok_or_else(|| SocketCanError::Io(io::Error::from(io::ErrorKind::InvalidInput)))?;
        match self.socket.write_frame(&out) {
            Ok(()) => Ok(()),
            Err(e) if is_would_block(&e) => Err(SocketCanError::TxQueueFull),
            Err(e) => Err(SocketCanError::Io(e)),
        }
    }

    fn try_receive(&mut self) -> Result<Option<ClassicFrame>, SocketCanError> {
        match self.socket.read_frame() {
            Ok(f) => Self::convert(f).map(Some),
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => Ok(None),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(None),
            Err(e) => Err(SocketCanError::Io(e)),
        }
    }

    fn receive_timeout(
        &mut self,
        timeout: Duration,
    ) -> Result<Option<ClassicFrame>, SocketCanError> {
        if let Some(frame) = self.try_receive()? {
            return Ok(Some(frame));
        }
        if timeout.is_zero() {
            return Ok(None);
        }
        let mut fds = [PollFd::new(self.socket.as_fd(), PollFlags::POLLIN)];
        match ppoll(&mut fds, Some(TimeSpec::from_duration(timeout)), None) {
            Ok(0) | Err(nix::errno::Errno::EINTR) => Ok(None),
            Ok(_) => self.try_receive(),
            Err(e) => Err(SocketCanError::Io(e.into())),
        }
    }
}
