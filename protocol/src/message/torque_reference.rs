//! `0x100` TorqueReference, controller -> plant, once per control period.

use core::fmt;

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use crate::{
    AliveCounter, DecodeError, FRAME_LEN, MessageId, Status,
    codec::DATA_VERSION,
    e2e,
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
    ///
    /// This is the controller's transmit hot path, so it writes the fixed little-endian layout
    /// directly and starts the CRC from the `const` Data ID state instead of going through
    /// postcard (measured on the Cortex-M4: see `controller/firmware/README.md`). The bytes are
    /// the same as postcard's (`Body`); `tests::direct_encode_equals_postcard` checks it.
    pub fn encode_payload(&self, buf: &mut [u8; FRAME_LEN]) -> usize {
        let [r0, r1] = self.torque_ref_raw.to_le_bytes();
        let [c0, c1] = self.torque_comp_raw.to_le_bytes();
        let body = [
            self.echo_seq,
            r0,
            r1,
            c0,
            c1,
            self.status.to_bits(),
            self.alive.get(),
        ];
        let crc = e2e::crc8_from_state(CRC_STATE, &body);
        *buf = [body[0], r0, r1, c0, c1, body[5], body[6], crc];
        FRAME_LEN
    }

    /// The postcard encoder of the same layout (reference for the direct one above).
    #[cfg(test)]
    fn encode_payload_postcard(&self, buf: &mut [u8; FRAME_LEN]) -> usize {
        let body = Body {
            echo_seq: self.echo_seq,
            torque_ref: I16Le(self.torque_ref_raw),
            torque_comp: I16Le(self.torque_comp_raw),
            status: self.status.to_bits(),
            alive: self.alive.get(),
        };
        crate::codec::encode_body(&body, Self::ID, DATA_VERSION, buf)
    }

    /// Decode a payload received on [`Self::ID`].
    ///
    /// # Errors
    /// [`DecodeError::WrongLength`], [`DecodeError::BadCrc`], [`DecodeError::OutOfRange`]
    /// (`status.*`, `alive`).
    ///
    /// The plant's receive hot path, written like the controller's receive of a measurement:
    /// the fixed layout read directly, the CRC from the `const` Data ID state, then the field
    /// checks (the same errors in the same order as postcard's decoding of `Body`;
    /// `tests::direct_decode_equals_postcard` checks it).
    pub fn decode_payload(data: &[u8]) -> Result<Self, DecodeError> {
        let Ok(&[echo_seq, r0, r1, c0, c1, status, alive, crc]) =
            <&[u8; FRAME_LEN]>::try_from(data)
        else {
            return Err(DecodeError::WrongLength {
                expected: FRAME_LEN,
                actual: data.len(),
            });
        };
        let computed = e2e::crc8_from_state(CRC_STATE, &[echo_seq, r0, r1, c0, c1, status, alive]);
        if computed != crc {
            return Err(DecodeError::BadCrc {
                computed,
                received: crc,
            });
        }
        Ok(Self {
            echo_seq,
            torque_ref_raw: i16::from_le_bytes([r0, r1]),
            torque_comp_raw: i16::from_le_bytes([c0, c1]),
            status: Status::from_bits(status)?,
            alive: AliveCounter::from_wire(alive)?,
        })
    }

    /// The postcard decoder of the same layout (reference for the direct one above).
    #[cfg(test)]
    fn decode_payload_postcard(data: &[u8]) -> Result<Self, DecodeError> {
        let rx = crate::codec::split::<Body>(data)?;
        crate::codec::check_crc(Self::ID, DATA_VERSION, rx.covered, rx.crc)?;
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

/// The CRC register after this message's Data ID.
const CRC_STATE: u8 = e2e::data_id_state(TorqueReference::ID, DATA_VERSION);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ActiveController, VicLevel};

    #[test]
    fn direct_decode_equals_postcard() {
        for (n, mut frame) in
            (0u32..).zip(crate::message::test_frames(0x9E37_79B9_7F4A_7C15, 40_000))
        {
            if n % 4 == 1 {
                // Valid status bits (controller and VIC level 0..=2, reserved bit clear, the
                // flags as drawn) and alive counter, so the field path is compared too.
                let bits = frame[5] & 0b0111_1111;
                let (controller, vic_level) = ((bits & 0b11) % 3, ((bits >> 2) & 0b11) % 3);
                frame[5] = (bits & !0b1111) | (vic_level << 2) | controller;
                frame[6] %= 15;
            }
            if n % 2 == 1 {
                frame[7] = e2e::crc8(TorqueReference::ID, &frame[..7]);
            }
            let len = if n % 50 == 0 {
                (n / 50 % 8) as usize
            } else {
                8
            };
            let data = &frame[..len];
            assert_eq!(
                TorqueReference::decode_payload(data),
                TorqueReference::decode_payload_postcard(data),
                "frame {data:02X?}"
            );
        }
    }

    #[test]
    fn direct_encode_equals_postcard() {
        for b in crate::message::test_frames(0x2545_F491_4F6C_DD1D, 20_000) {
            let status = Status {
                controller: [
                    ActiveController::None,
                    ActiveController::Sdc,
                    ActiveController::Vic,
                ][usize::from(b[5] % 3)],
                vic_level: [VicLevel::Zero, VicLevel::Medium, VicLevel::High]
                    [usize::from(b[6] % 3)],
                comm_loss: b[7] & 1 != 0,
                fault_latched: b[7] & 2 != 0,
                saturated: b[7] & 4 != 0,
            };
            let t = TorqueReference {
                echo_seq: b[0],
                torque_ref_raw: i16::from_le_bytes([b[1], b[2]]),
                torque_comp_raw: i16::from_le_bytes([b[3], b[4]]),
                status,
                alive: AliveCounter::new((b[7] >> 4) % 15).unwrap_or(AliveCounter::ZERO),
            };
            let (mut direct, mut reference) = ([0u8; FRAME_LEN], [0u8; FRAME_LEN]);
            let n_direct = t.encode_payload(&mut direct);
            let n_reference = t.encode_payload_postcard(&mut reference);
            assert_eq!((n_direct, direct), (n_reference, reference), "{t:?}");
        }
    }
}
