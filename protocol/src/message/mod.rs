//! The message set and the frame-level API.

mod fault_report;
mod heartbeat;
mod measurement;
mod period_timing;
mod torque_reference;

use core::fmt;

use embedded_can::Frame;

pub use fault_report::{FaultCode, FaultReport};
pub use heartbeat::{Heartbeat, NodeState};
pub use measurement::Measurement;
pub use period_timing::{CostUnit, PeriodTiming};
pub use torque_reference::TorqueReference;

use crate::{CounterWidth, DecodeError, FRAME_LEN, MessageId, decode};

/// `n` pseudo-random 8-byte frames from `seed` (xorshift64), for the tests that compare a
/// message's direct layout code with postcard's.
#[cfg(test)]
fn test_frames(seed: u64, n: usize) -> impl Iterator<Item = [u8; FRAME_LEN]> {
    let mut x = seed;
    (0..n).map(move |_| {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x.to_le_bytes()
    })
}

/// Any protocol message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Message {
    /// `0x110`, plant -> controller.
    Measurement(Measurement),
    /// `0x100`, controller -> plant.
    TorqueReference(TorqueReference),
    /// `0x700 + node`.
    Heartbeat(Heartbeat),
    /// `0x180 + node`.
    FaultReport(FaultReport),
    /// `0x780 + node`.
    PeriodTiming(PeriodTiming),
}

/// A message's alive counter: its width and value, for [`crate::AliveCounterCheck`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Counter {
    /// 4-bit alive counter or 8-bit measurement sequence.
    pub width: CounterWidth,
    /// The value carried by the frame.
    pub value: u8,
}

impl Message {
    /// The CAN id this message is sent on.
    #[must_use]
    pub const fn id(&self) -> MessageId {
        match self {
            Self::Measurement(_) => Measurement::ID,
            Self::TorqueReference(_) => TorqueReference::ID,
            Self::Heartbeat(m) => m.id(),
            Self::FaultReport(m) => m.id(),
            Self::PeriodTiming(m) => m.id(),
        }
    }

    /// The frame's alive counter.
    #[must_use]
    pub const fn counter(&self) -> Counter {
        match self {
            Self::Measurement(m) => Counter {
                width: CounterWidth::Seq8,
                value: m.seq,
            },
            Self::TorqueReference(m) => Counter {
                width: CounterWidth::Alive4,
                value: m.alive.get(),
            },
            Self::Heartbeat(m) => Counter {
                width: CounterWidth::Alive4,
                value: m.alive.get(),
            },
            Self::FaultReport(m) => Counter {
                width: CounterWidth::Alive4,
                value: m.alive.get(),
            },
            Self::PeriodTiming(m) => Counter {
                width: CounterWidth::Alive4,
                value: m.alive.get(),
            },
        }
    }

    /// Encode the payload into `buf`: postcard fields, then the E2E CRC byte. Returns the id
    /// and the payload length, which is always 8 ([`FRAME_LEN`]).
    ///
    /// ```
    /// use protocol::{Measurement, Message, MessageId};
    /// let mut buf = [0u8; 8];
    /// let (id, len) = Message::Measurement(Measurement::default()).encode(&mut buf);
    /// assert_eq!((id, len), (MessageId::MEASUREMENT, 8));
    /// ```
    pub fn encode(&self, buf: &mut [u8; FRAME_LEN]) -> (MessageId, usize) {
        let len = match self {
            Self::Measurement(m) => m.encode_payload(buf),
            Self::TorqueReference(m) => m.encode_payload(buf),
            Self::Heartbeat(m) => m.encode_payload(buf),
            Self::FaultReport(m) => m.encode_payload(buf),
            Self::PeriodTiming(m) => m.encode_payload(buf),
        };
        (self.id(), len)
    }

    /// Build a data frame of any `embedded_can::Frame` type (socketcan, an MCU's CAN driver).
    ///
    /// Returns `Option` (the crate's one deviation from an infallible `-> F`) because
    /// `Frame::new` does: `None` only if the frame type refuses an 8-byte standard data frame,
    /// which no classic CAN implementation does.
    #[must_use]
    pub fn to_frame<F: Frame>(&self) -> Option<F> {
        let mut buf = [0u8; FRAME_LEN];
        let (id, len) = self.encode(&mut buf);
        F::new(id.id(), buf.get(..len)?)
    }

    /// Decode a received frame (see [`decode`]); remote frames are rejected.
    ///
    /// # Errors
    /// [`DecodeError::RemoteFrame`] and everything [`decode`] returns.
    pub fn from_frame<F: Frame>(frame: &F) -> Result<Self, DecodeError> {
        if frame.is_remote_frame() {
            return Err(match frame.id() {
                embedded_can::Id::Standard(id) => DecodeError::RemoteFrame { id: id.as_raw() },
                embedded_can::Id::Extended(id) => DecodeError::ExtendedId { id: id.as_raw() },
            });
        }
        decode(frame.id(), frame.data())
    }
}

impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Measurement(m) => m.fmt(f),
            Self::TorqueReference(m) => m.fmt(f),
            Self::Heartbeat(m) => m.fmt(f),
            Self::FaultReport(m) => m.fmt(f),
            Self::PeriodTiming(m) => m.fmt(f),
        }
    }
}

impl From<Measurement> for Message {
    fn from(m: Measurement) -> Self {
        Self::Measurement(m)
    }
}

impl From<TorqueReference> for Message {
    fn from(m: TorqueReference) -> Self {
        Self::TorqueReference(m)
    }
}

impl From<Heartbeat> for Message {
    fn from(m: Heartbeat) -> Self {
        Self::Heartbeat(m)
    }
}

impl From<FaultReport> for Message {
    fn from(m: FaultReport) -> Self {
        Self::FaultReport(m)
    }
}

impl From<PeriodTiming> for Message {
    fn from(m: PeriodTiming) -> Self {
        Self::PeriodTiming(m)
    }
}
