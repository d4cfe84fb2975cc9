//! `0x110` Measurement, plant -> controller, once per control period.

use core::fmt;

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use crate::{
    DecodeError, FRAME_LEN, MessageId,
    codec::DATA_VERSION,
    e2e,
    scale::{self, GEN_SPEED_FRAC_BITS, ROTOR_SPEED_FRAC_BITS, TORQUE_FRAC_BITS},
    wire::{I16Le, U16Le},
};

/// What the plant measured in one control period.
///
/// | byte | field | type | scale | unit | range | resolution |
/// |---|---|---|---|---|---|---|
/// | 0 | `seq` | u8 | 1 | control periods mod 256 | 0..=255, wraps | 1 |
/// | 1-2 | `gen_speed_raw` | u16 LE | 2^7 | rad/s | 0..=511.992 | 7.813e-3 |
/// | 3-4 | `rotor_speed_raw` | u16 LE | 2^13 | rad/s | 0..=7.99988 | 1.221e-4 |
/// | 5-6 | `torque_em_raw` | i16 LE | 2^1 | N·m (generator side) | -16384..=16383.5 | 0.5 |
/// | 7 | CRC-8 | u8 | | | | |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Measurement {
    /// The plant's control-period counter mod 256. It is both the alive counter (8 bits, wraps
    /// 255 -> 0) and the plant time in control periods; the full 32-bit tick is in the plant's
    /// heartbeat. The controller echoes it in [`crate::TorqueReference::echo_seq`].
    pub seq: u8,
    /// Generator (high-speed shaft) speed, rad/s x 2^7 ([`scale::GEN_SPEED_FRAC_BITS`]).
    pub gen_speed_raw: u16,
    /// Rotor (low-speed shaft, hub) speed, rad/s x 2^13 ([`scale::ROTOR_SPEED_FRAC_BITS`]).
    pub rotor_speed_raw: u16,
    /// Measured electromagnetic torque of the generator, braking positive, N·m x 2
    /// ([`scale::TORQUE_FRAC_BITS`]).
    pub torque_em_raw: i16,
}

/// The bytes before the CRC, in wire order.
#[derive(Serialize, Deserialize, MaxSize)]
pub(crate) struct Body {
    seq: u8,
    gen_speed: U16Le,
    rotor_speed: U16Le,
    torque_em: I16Le,
}

/// Worst-case encoded length, computed by postcard's `MaxSize` (body + CRC byte).
const MAX_LEN: usize = Body::POSTCARD_MAX_SIZE + u8::POSTCARD_MAX_SIZE;
const _: () = assert!(
    MAX_LEN == FRAME_LEN,
    "Measurement must encode to exactly 8 bytes"
);

impl Measurement {
    /// The CAN id.
    pub const ID: MessageId = MessageId::MEASUREMENT;
    /// Worst-case encoded length in bytes (postcard `MaxSize` of the fields + CRC): 8.
    pub const MAX_ENCODED_LEN: usize = MAX_LEN;

    /// A measurement from SI values (rounded to nearest, saturated at each field's range).
    #[must_use]
    pub fn from_si(
        seq: u8,
        gen_speed_rad_s: f64,
        rotor_speed_rad_s: f64,
        torque_em_nm: f64,
    ) -> Self {
        Self {
            seq,
            gen_speed_raw: scale::si_to_u16(gen_speed_rad_s, GEN_SPEED_FRAC_BITS),
            rotor_speed_raw: scale::si_to_u16(rotor_speed_rad_s, ROTOR_SPEED_FRAC_BITS),
            torque_em_raw: scale::si_to_i16(torque_em_nm, TORQUE_FRAC_BITS),
        }
    }

    /// Generator speed in rad/s.
    #[must_use]
    pub fn gen_speed_rad_s(&self) -> f64 {
        scale::u16_to_si(self.gen_speed_raw, GEN_SPEED_FRAC_BITS)
    }

    /// Rotor speed in rad/s.
    #[must_use]
    pub fn rotor_speed_rad_s(&self) -> f64 {
        scale::u16_to_si(self.rotor_speed_raw, ROTOR_SPEED_FRAC_BITS)
    }

    /// Measured electromagnetic torque in N·m (generator side, braking positive).
    #[must_use]
    pub fn torque_em_nm(&self) -> f64 {
        scale::i16_to_si(self.torque_em_raw, TORQUE_FRAC_BITS)
    }

    /// Encode into `buf`; returns the payload length (always 8).
    ///
    /// The plant's transmit hot path (once per control period, also in process), written like
    /// the controller's: the fixed little-endian layout directly, the CRC from the `const` Data
    /// ID state. The bytes are postcard's (`Body`); `tests::direct_encode_equals_postcard`
    /// checks it.
    pub fn encode_payload(&self, buf: &mut [u8; FRAME_LEN]) -> usize {
        let [g0, g1] = self.gen_speed_raw.to_le_bytes();
        let [r0, r1] = self.rotor_speed_raw.to_le_bytes();
        let [t0, t1] = self.torque_em_raw.to_le_bytes();
        let body = [self.seq, g0, g1, r0, r1, t0, t1];
        let crc = e2e::crc8_from_state(CRC_STATE, &body);
        *buf = [self.seq, g0, g1, r0, r1, t0, t1, crc];
        FRAME_LEN
    }

    /// The postcard encoder of the same layout (reference for the direct one above).
    #[cfg(test)]
    fn encode_payload_postcard(&self, buf: &mut [u8; FRAME_LEN]) -> usize {
        let body = Body {
            seq: self.seq,
            gen_speed: U16Le(self.gen_speed_raw),
            rotor_speed: U16Le(self.rotor_speed_raw),
            torque_em: I16Le(self.torque_em_raw),
        };
        crate::codec::encode_body(&body, Self::ID, DATA_VERSION, buf)
    }

    /// Decode a payload received on [`Self::ID`] (length, CRC; every field value is valid).
    ///
    /// # Errors
    /// [`DecodeError::WrongLength`], [`DecodeError::BadCrc`].
    ///
    /// This is the controller's receive hot path, so it reads the fixed little-endian layout
    /// directly and starts the CRC from the `const` Data ID state instead of going through
    /// postcard (measured on the Cortex-M4: see `controller/firmware/README.md`). The bytes are
    /// the same as postcard's (`Body`); `tests::direct_decode_equals_postcard` checks it. Written
    /// out rather than through a length-and-CRC helper shared with [`crate::TorqueReference`]:
    /// one returning the body bytes cost the board 16 instructions per period (376 -> 392,
    /// `cargo xtask firmware`).
    pub fn decode_payload(data: &[u8]) -> Result<Self, DecodeError> {
        let Ok(&[seq, g0, g1, r0, r1, t0, t1, crc]) = <&[u8; FRAME_LEN]>::try_from(data) else {
            return Err(DecodeError::WrongLength {
                expected: FRAME_LEN,
                actual: data.len(),
            });
        };
        let computed = e2e::crc8_from_state(CRC_STATE, &[seq, g0, g1, r0, r1, t0, t1]);
        if computed != crc {
            return Err(DecodeError::BadCrc {
                computed,
                received: crc,
            });
        }
        Ok(Self {
            seq,
            gen_speed_raw: u16::from_le_bytes([g0, g1]),
            rotor_speed_raw: u16::from_le_bytes([r0, r1]),
            torque_em_raw: i16::from_le_bytes([t0, t1]),
        })
    }

    /// The postcard decoder of the same layout (reference for the direct one above).
    #[cfg(test)]
    fn decode_payload_postcard(data: &[u8]) -> Result<Self, DecodeError> {
        let rx = crate::codec::split::<Body>(data)?;
        crate::codec::check_crc(Self::ID, DATA_VERSION, rx.covered, rx.crc)?;
        let b = rx.body;
        Ok(Self {
            seq: b.seq,
            gen_speed_raw: b.gen_speed.0,
            rotor_speed_raw: b.rotor_speed.0,
            torque_em_raw: b.torque_em.0,
        })
    }
}

/// The CRC register after this message's Data ID.
const CRC_STATE: u8 = e2e::data_id_state(Measurement::ID, DATA_VERSION);

impl fmt::Display for Measurement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Measurement seq={} gen_speed={:.4} rad/s rotor_speed={:.5} rad/s torque_em={:.1} Nm",
            self.seq,
            self.gen_speed_rad_s(),
            self.rotor_speed_rad_s(),
            self.torque_em_nm()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direct_encode_equals_postcard() {
        for b in crate::message::test_frames(0x2545_F491_4F6C_DD1D, 20_000) {
            let m = Measurement {
                seq: b[0],
                gen_speed_raw: u16::from_le_bytes([b[1], b[2]]),
                rotor_speed_raw: u16::from_le_bytes([b[3], b[4]]),
                torque_em_raw: i16::from_le_bytes([b[5], b[6]]),
            };
            let (mut direct, mut reference) = ([0u8; FRAME_LEN], [0u8; FRAME_LEN]);
            let n_direct = m.encode_payload(&mut direct);
            let n_reference = m.encode_payload_postcard(&mut reference);
            assert_eq!((n_direct, direct), (n_reference, reference), "{m:?}");
        }
    }

    #[test]
    fn direct_decode_equals_postcard() {
        for (n, mut frame) in
            (0u32..).zip(crate::message::test_frames(0x9E37_79B9_7F4A_7C15, 20_000))
        {
            if n % 2 == 0 {
                // Half of them with a valid CRC, so the field path is compared too.
                frame[7] = e2e::crc8(Measurement::ID, &frame[..7]);
            }
            let len = if n % 50 == 0 {
                (n / 50 % 8) as usize
            } else {
                8
            };
            let data = &frame[..len];
            assert_eq!(
                Measurement::decode_payload(data),
                Measurement::decode_payload_postcard(data),
                "frame {data:02X?}"
            );
        }
    }
}
