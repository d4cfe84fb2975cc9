//! `0x180 + node` FaultReport: a node raises or clears a fault (CANopen EMCY-like).

use core::fmt;

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use crate::{
    AliveCounter, DecodeError, FRAME_LEN, MessageId, MessageKind, NodeId,
    codec::{self, DATA_VERSION},
    wire::I32Le,
};

/// What went wrong. The meaning of [`FaultReport::value`] depends on the code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FaultCode {
    /// No valid frame from the peer within the timeout. `value`: control periods since the
    /// last valid frame.
    CommLoss = 1,
    /// The torque reference answers an old measurement (`echo_seq` behind). `value`: age in
    /// control periods.
    StaleData = 2,
    /// CRC errors over the limit. `value`: CRC errors counted.
    CrcErrors = 3,
    /// Alive counter errors (repeat or jump) over the limit. `value`: errors counted.
    CounterErrors = 4,
    /// The peer's heartbeat announces another protocol version. `value`: the peer's version.
    VersionMismatch = 5,
    /// Generator over-speed. `value`: the generator speed, raw (rad/s x 2^7).
    OverSpeed = 6,
    /// Torque beyond the limit. `value`: the torque, raw (N·m x 2).
    OverTorque = 7,
    /// A control period overran its deadline. `value`: overruns counted.
    DeadlineMiss = 8,
    /// An internal check failed. `value`: implementation-specific.
    Internal = 9,
}

impl FaultCode {
    /// Every code, in wire order.
    pub const ALL: [Self; 9] = [
        Self::CommLoss,
        Self::StaleData,
        Self::CrcErrors,
        Self::CounterErrors,
        Self::VersionMismatch,
        Self::OverSpeed,
        Self::OverTorque,
        Self::DeadlineMiss,
        Self::Internal,
    ];

    /// The code's name as in SPEC.md.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::CommLoss => "comm_loss",
            Self::StaleData => "stale_data",
            Self::CrcErrors => "crc_errors",
            Self::CounterErrors => "counter_errors",
            Self::VersionMismatch => "version_mismatch",
            Self::OverSpeed => "over_speed",
            Self::OverTorque => "over_torque",
            Self::DeadlineMiss => "deadline_miss",
            Self::Internal => "internal",
        }
    }

    const fn from_wire(raw: u8) -> Result<Self, DecodeError> {
        match raw {
            1 => Ok(Self::CommLoss),
            2 => Ok(Self::StaleData),
            3 => Ok(Self::CrcErrors),
            4 => Ok(Self::CounterErrors),
            5 => Ok(Self::VersionMismatch),
            6 => Ok(Self::OverSpeed),
            7 => Ok(Self::OverTorque),
            8 => Ok(Self::DeadlineMiss),
            9 => Ok(Self::Internal),
            other => Err(DecodeError::OutOfRange {
                field: "code",
                raw: other as u32,
            }),
        }
    }
}

impl fmt::Display for FaultCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A fault raised (`active`) or cleared by a node.
///
/// | byte | field | type | unit | range |
/// |---|---|---|---|---|
/// | 0 | `code` | u8 | [`FaultCode`] | 1..=9 |
/// | 1 | flags | u8 | bit 0 `active`, bits 1-7 reserved 0 | 0..=1 |
/// | 2-5 | `value` | i32 LE | per code | full range |
/// | 6 | `alive` | u8 | | 0..=14, wraps |
/// | 7 | CRC-8 | u8 | | |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FaultReport {
    /// The reporting node (from the CAN id, `0x180 + node`).
    pub node: NodeId,
    /// The fault.
    pub code: FaultCode,
    /// `true`: the fault is raised (or still present); `false`: it cleared.
    pub active: bool,
    /// Code-specific detail (see [`FaultCode`]).
    pub value: i32,
    /// Alive counter, incremented by one per fault report this node sends.
    pub alive: AliveCounter,
}

/// The bytes before the CRC, in wire order.
#[derive(Serialize, Deserialize, MaxSize)]
pub(crate) struct Body {
    code: u8,
    flags: u8,
    value: I32Le,
    alive: u8,
}

const ACTIVE: u8 = 1;

/// Worst-case encoded length, computed by postcard's `MaxSize` (body + CRC byte).
const MAX_LEN: usize = Body::POSTCARD_MAX_SIZE + u8::POSTCARD_MAX_SIZE;
const _: () = assert!(
    MAX_LEN == FRAME_LEN,
    "FaultReport must encode to exactly 8 bytes"
);

impl FaultReport {
    /// Worst-case encoded length in bytes (postcard `MaxSize` of the fields + CRC): 8.
    pub const MAX_ENCODED_LEN: usize = MAX_LEN;

    /// The CAN id of this node's fault reports.
    #[must_use]
    pub const fn id(&self) -> MessageId {
        MessageId::fault_report(self.node)
    }

    /// Encode into `buf`; returns the payload length (always 8).
    pub fn encode_payload(&self, buf: &mut [u8; FRAME_LEN]) -> usize {
        let body = Body {
            code: self.code as u8,
            flags: if self.active { ACTIVE } else { 0 },
            value: I32Le(self.value),
            alive: self.alive.get(),
        };
        codec::encode_body(&body, self.id(), DATA_VERSION, buf)
    }

    /// Decode a payload received on `id` (a fault report id).
    ///
    /// # Errors
    /// [`DecodeError::UnknownId`] if `id` is not a fault report id,
    /// [`DecodeError::WrongLength`], [`DecodeError::BadCrc`], [`DecodeError::OutOfRange`]
    /// (`code`, `flags`, `alive`).
    pub fn decode_payload(id: MessageId, data: &[u8]) -> Result<Self, DecodeError> {
        let node = match (id.kind(), id.node()) {
            (MessageKind::FaultReport, Some(node)) => node,
            _ => return Err(DecodeError::UnknownId { id: id.raw() }),
        };
        let rx = codec::split::<Body>(data)?;
        codec::check_crc(id, DATA_VERSION, rx.covered, rx.crc)?;
        let b = rx.body;
        let code = FaultCode::from_wire(b.code)?;
        if b.flags & !ACTIVE != 0 {
            return Err(DecodeError::OutOfRange {
                field: "flags",
                raw: u32::from(b.flags),
            });
        }
        Ok(Self {
            node,
            code,
            active: b.flags & ACTIVE != 0,
            value: b.value.0,
            alive: AliveCounter::from_wire(b.alive)?,
        })
    }
}

impl fmt::Display for FaultReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "FaultReport node={} code={} active={} value={} alive={}",
            self.node, self.code, self.active, self.value, self.alive
        )
    }
}
