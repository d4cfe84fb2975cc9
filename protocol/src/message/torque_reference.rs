//! `0x100` TorqueReference, controller -> plant, once per control period.

use core::fmt;

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use crate::{
    AliveCounter, DecodeError, FRAME_LEN, MessageId, Status,
    codec::{self, DATA_VERSION},
    scale::{self, TORQUE_FRAC_BITS},
    wire::I16Le,
};

/// The controller's answer to one measurement: the generator torque the converter must
/// deliver, `tau_em_ref = k_opt * omega^2 + tau_comp` (paper, eq. 4).
///
/// | byte | field | type | scale | unit | range | resolution |
/// |---|---|---|---|---|---|---|
/// | 0 | `echo_seq` | u8 | 1 | | 0..=255 | 1 |
/// | 1-2 | `torque_ref_raw` | i16 LE | 2^1 | N·m (generator side) | -16384..=16383.5 | 0.5 |
/// | 3-4 | `torque_comp_raw` | i16 LE | 2^1 | N·m (generator side) | -16384..=16383.5 | 0.5 |
/// | 5 | `status` | u8 | bits, see [`Status`] | | | |
/// | 6 | `alive` | u8 | 1 | | 0..=14, wraps | 1 |
/// | 7 | CRC-8 | u8 | | | | |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct TorqueReference {
    /// `seq` of the [`crate::Measurement`] this reference answers; the plant compares it with
    /// its own counter to detect stale references.
    pub echo_seq: u8,
    /// Total electromagnetic torque reference, braking positive, N·m x 2.
    pub torque_ref_raw: i16,
    /// The compensating part `tau_comp` (already included in `torque_ref_raw`), N·m x 2.
    pub torque_comp_raw: i16,
    /// Active controller, VIC level and flags.
    pub status: Status,
    /// Alive counter, incremented by one per frame sent.
    pub alive: AliveCounter,
}

/// The bytes before the CRC, in wire order.
#[derive(Serialize, Deserialize, MaxSize)]
pub(crate) struct Body {
    echo_seq: u8,
    torque_ref: I16Le,
    torque_comp: I16Le,
    status: u8,
    alive: u8,
}

/// Worst-case encoded length, computed by postcard's `MaxSize` (body + CRC byte).
const MAX_LEN: usize = Body::POSTCARD_MAX_SIZE + u8::POSTCARD_MAX_SIZE;
const _: () = assert!(
    MAX_LEN == FRAME_LEN,
    "TorqueReference must encode to exactly 8 bytes"
);

impl TorqueReference {
    /// The CAN id.
    pub const ID: MessageId = MessageId::TORQUE_REFERENCE;
    /// Worst-case encoded length in bytes (postcard `MaxSize` of the fields + CRC): 8.
    pub const MAX_ENCODED_LEN: usize = MAX_LEN;

    /// Age of this reference in control periods, seen by a plant whose last sent measurement
    /// had `seq_last_sent`: `(seq_last_sent - echo_seq) mod 256` (0 = answers the latest).
    ///
    /// ```
    /// use protocol::TorqueReference;
    /// let r = TorqueReference { echo_seq: 254, ..TorqueReference::default() };
    /// assert_eq!(r.age_periods(254), 0);
    /// assert_eq!(r.age_periods(1), 3);
    /// ```
    #[must_use]
    pub const fn age_periods(&self, seq_last_sent: u8) -> u8 {
        seq_last_sent.wrapping_sub(self.echo_seq)
    }

    /// Torque reference in N·m.
    #[must_use]
    pub fn torque_ref_nm(&self) -> f64 {
        scale::i16_to_si(self.torque_ref_raw, TORQUE_FRAC_BITS)
    }

    /// Compensating torque in N·m.
    #[must_use]
    pub fn torque_comp_nm(&self) -> f64 {
        scale::i16_to_si(self.torque_comp_raw, TORQUE_FRAC_BITS)
    }

    /// Set both torques from N·m (rounded, saturated).
    pub fn set_torques_nm(&mut self, torque_ref_nm: f64, torque_comp_nm: f64) {
        self.torque_ref_raw = scale::si_to_i16(torque_ref_nm, TORQUE_FRAC_BITS);
        self.torque_comp_raw = scale::si_to_i16(torque_comp_nm, TORQUE_FRAC_BITS);
    }

    /// Encode into `buf`; returns the payload length (always 8).
    pub fn encode_payload(&self, buf: &mut [u8; FRAME_LEN]) -> usize {
        let body = Body {
            echo_seq: self.echo_seq,
            torque_ref: I16Le(self.torque_ref_raw),
            torque_comp: I16Le(self.torque_comp_raw),
            status: self.status.to_bits(),
            alive: self.alive.get(),
        };
        codec::encode_body(&body, Self::ID, DATA_VERSION, buf)
    }

    /// Decode a payload received on [`Self::ID`].
    ///
    /// # Errors
    /// [`DecodeError::WrongLength`], [`DecodeError::BadCrc`], [`DecodeError::OutOfRange`]
    /// (`status.*`, `alive`).
    pub fn decode_payload(data: &[u8]) -> Result<Self, DecodeError> {
        let rx = codec::split::<Body>(data)?;
        codec::check_crc(Self::ID, DATA_VERSION, rx.covered, rx.crc)?;
        let b = rx.body;
        Ok(Self {
            echo_seq: b.echo_seq,
            torque_ref_raw: b.torque_ref.0,
            torque_comp_raw: b.torque_comp.0,
            status: Status::from_bits(b.status)?,
            alive: AliveCounter::from_wire(b.alive)?,
        })
    }
}

impl fmt::Display for TorqueReference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "TorqueReference echo_seq={} torque_ref={:.1} Nm torque_comp={:.1} Nm {} alive={}",
            self.echo_seq,
            self.torque_ref_nm(),
            self.torque_comp_nm(),
            self.status,
            self.alive
        )
    }
}
