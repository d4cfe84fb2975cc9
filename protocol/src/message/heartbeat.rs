//! `0x700 + node` Heartbeat: each node's state, protocol version and clock.

use core::fmt;

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use crate::{
    AliveCounter, DecodeError, FRAME_LEN, MessageId, NodeId, PROTOCOL_VERSION, codec, wire::U32Le,
};

/// A node's state, CANopen NMT-like.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NodeState {
    /// Starting up; not yet exchanging control frames.
    #[default]
    Boot = 0,
    /// Operational: control frames are valid.
    Running = 1,
    /// Safe state: the controller holds a safe torque (for example after comm loss), the plant
    /// ignores torque references. Recoverable.
    Safe = 2,
    /// A fault is latched; a reset is needed.
    Fault = 3,
}

impl NodeState {
    const fn from_wire(raw: u8) -> Result<Self, DecodeError> {
        match raw {
            0 => Ok(Self::Boot),
            1 => Ok(Self::Running),
            2 => Ok(Self::Safe),
            3 => Ok(Self::Fault),
            other => Err(DecodeError::OutOfRange {
                field: "state",
                raw: other as u32,
            }),
        }
    }
}

impl fmt::Display for NodeState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Boot => "boot",
            Self::Running => "running",
            Self::Safe => "safe",
            Self::Fault => "fault",
        })
    }
}

/// A node's periodic heartbeat. The protocol version travels explicitly (and in the CRC's
/// Data ID), so a receiver can tell a peer of another version ([`DecodeError::VersionMismatch`])
/// from corruption ([`DecodeError::BadCrc`]).
///
/// | byte | field | type | unit | range |
/// |---|---|---|---|---|
/// | 0 | `state` | u8 | [`NodeState`] | 0..=3 |
/// | 1 | version | u8 | | [`PROTOCOL_VERSION`] |
/// | 2-5 | `tick` | u32 LE | control periods | 0..=2^32-1, wraps |
/// | 6 | `alive` | u8 | | 0..=14, wraps |
/// | 7 | CRC-8 | u8 | | |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Heartbeat {
    /// The sending node (from the CAN id, `0x700 + node`).
    pub node: NodeId,
    /// The node's state.
    pub state: NodeState,
    /// The node's control-period counter since start. For the plant its low 8 bits equal the
    /// `seq` of the measurement sent in the same period.
    pub tick: u32,
    /// Alive counter, incremented by one per heartbeat sent.
    pub alive: AliveCounter,
}

/// The bytes before the CRC, in wire order.
#[derive(Serialize, Deserialize, MaxSize)]
pub(crate) struct Body {
    state: u8,
    version: u8,
    tick: U32Le,
    alive: u8,
}

/// Worst-case encoded length, computed by postcard's `MaxSize` (body + CRC byte).
const MAX_LEN: usize = Body::POSTCARD_MAX_SIZE + u8::POSTCARD_MAX_SIZE;
const _: () = assert!(
    MAX_LEN == FRAME_LEN,
    "Heartbeat must encode to exactly 8 bytes"
);

impl Heartbeat {
    /// Worst-case encoded length in bytes (postcard `MaxSize` of the fields + CRC): 8.
    pub const MAX_ENCODED_LEN: usize = MAX_LEN;

    /// The CAN id of this node's heartbeat.
    #[must_use]
    pub const fn id(&self) -> MessageId {
        MessageId::heartbeat(self.node)
    }

    /// Encode into `buf` with this implementation's [`PROTOCOL_VERSION`]; returns the payload
    /// length (always 8).
    pub fn encode_payload(&self, buf: &mut [u8; FRAME_LEN]) -> usize {
        let body = Body {
            state: self.state as u8,
            version: PROTOCOL_VERSION,
            tick: U32Le(self.tick),
            alive: self.alive.get(),
        };
        codec::encode_body(&body, self.id(), PROTOCOL_VERSION, buf)
    }

    /// Decode a payload received on `id` (a heartbeat id). The CRC is checked with the
    /// version the frame announces, then the version is compared with ours.
    ///
    /// # Errors
    /// [`DecodeError::UnknownId`] if `id` is not a heartbeat id, [`DecodeError::WrongLength`],
    /// [`DecodeError::BadCrc`], [`DecodeError::VersionMismatch`], [`DecodeError::OutOfRange`]
    /// (`state`, `alive`).
    pub fn decode_payload(id: MessageId, data: &[u8]) -> Result<Self, DecodeError> {
        let node = match (id.kind(), id.node()) {
            (crate::MessageKind::Heartbeat, Some(node)) => node,
            _ => return Err(DecodeError::UnknownId { id: id.raw() }),
        };
        let rx = codec::split::<Body>(data)?;
        let b = rx.body;
        codec::check_crc(id, b.version, rx.covered, rx.crc)?;
        if b.version != PROTOCOL_VERSION {
            return Err(DecodeError::VersionMismatch {
                expected: PROTOCOL_VERSION,
                actual: b.version,
            });
        }
        Ok(Self {
            node,
            state: NodeState::from_wire(b.state)?,
            tick: b.tick.0,
            alive: AliveCounter::from_wire(b.alive)?,
        })
    }
}

impl fmt::Display for Heartbeat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Heartbeat node={} state={} version={} tick={} alive={}",
            self.node, self.state, PROTOCOL_VERSION, self.tick, self.alive
        )
    }
}
