//! End-to-end protection in the spirit of AUTOSAR E2E profile 1: a CRC-8 SAE J1850 over a
//! Data ID (the CAN id and the protocol version) followed by the payload bytes before the CRC.

use crc::{CRC_8_SAE_J1850, Crc};

use crate::{MessageId, PROTOCOL_VERSION, codec::BODY_LEN};

/// CRC-8 SAE J1850: polynomial `0x1D`, init `0xFF`, not reflected, final XOR `0xFF`
/// (check value over ASCII `"123456789"`: `0x4B`).
const CRC8: Crc<u8> = Crc::<u8>::new(&CRC_8_SAE_J1850);

/// The Data ID bytes that precede the payload in the CRC: id low byte, id high byte, version.
#[must_use]
pub const fn data_id(id: MessageId, version: u8) -> [u8; 3] {
    let [lo, hi] = id.raw().to_le_bytes();
    [lo, hi, version]
}

/// The CRC byte of a frame on `id` whose payload (without the CRC byte) is `payload`, for this
/// implementation's [`PROTOCOL_VERSION`].
///
/// ```
/// use protocol::{MessageId, e2e};
/// // Worked example of SPEC.md: Data ID 10 01 03, payload 00 00 00 00 00 00 00.
/// assert_eq!(e2e::crc8(MessageId::MEASUREMENT, &[0; 7]), 0x11);
/// ```
#[must_use]
pub fn crc8(id: MessageId, payload: &[u8]) -> u8 {
    crc8_with_version(id, PROTOCOL_VERSION, payload)
}

/// The CRC register after the Data ID of `id`/`version` (before the payload, not finalised).
/// A `const` per message id: the receive and transmit hot paths start from it instead of
/// feeding the three Data ID bytes every frame.
///
/// CRC-8/SAE-J1850 is not reflected, so finalising is only the XOR with `0xFF`: the register is
/// the checksum of the Data ID XOR `0xFF`.
#[must_use]
pub const fn data_id_state(id: MessageId, version: u8) -> u8 {
    CRC8.checksum(&data_id(id, version)) ^ CRC_8_SAE_J1850.xorout
}

/// The CRC byte of a message body (the 7 bytes before the CRC) continued from
/// `state` (a [`data_id_state`]). Equals [`crc8_with_version`] for the same id, version and
/// body.
///
/// On the host the body is folded in with one table per byte position (`SLICES`): seven
/// independent look-ups instead of a chain of seven dependent ones (the `crc` crate slices
/// only 16-byte blocks; a 7-byte body takes its byte-at-a-time loop, whose chain of loads
/// was a few per cent of an in-process control period). A Cortex-M has no out-of-order
/// execution to gain from it, so the board keeps the crate's loop and its 256-byte table.
#[must_use]
#[inline]
pub fn crc8_from_state(state: u8, body: &[u8; BODY_LEN]) -> u8 {
    #[cfg(not(target_os = "none"))]
    {
        sliced_register(state, body) ^ CRC_8_SAE_J1850.xorout
    }
    #[cfg(target_os = "none")]
    {
        crc8_from_state_bytewise(state, body)
    }
}

/// [`crc8_from_state`] by the `crc` crate's byte-at-a-time update.
#[cfg(any(test, target_os = "none"))]
#[must_use]
#[inline]
fn crc8_from_state_bytewise(state: u8, body: &[u8]) -> u8 {
    let mut digest = CRC8.digest_with_initial(state);
    digest.update(body);
    digest.finalize()
}

/// The CRC register after `body`, from register `state`, by [`SLICES`]. The register update is
/// linear over GF(2) (CRC-8/SAE-J1850 is not reflected): the register after the body is the XOR
/// of each byte's contribution alone, with `state` entering through the first byte.
#[cfg(not(target_os = "none"))]
#[inline]
fn sliced_register(state: u8, body: &[u8; BODY_LEN]) -> u8 {
    let t = &SLICES;
    let [b0, b1, b2, b3, b4, b5, b6] = *body;
    (t[6][usize::from(b0 ^ state)] ^ t[5][usize::from(b1)] ^ t[4][usize::from(b2)])
        ^ (t[3][usize::from(b3)] ^ t[2][usize::from(b4)])
        ^ (t[1][usize::from(b5)] ^ t[0][usize::from(b6)])
}

/// `SLICES[k][x]`: the CRC register, from 0, after the byte `x` followed by `k` zero bytes;
/// made at compile time by the `crc` crate (the same polynomial with no initial value and no
/// final XOR).
#[cfg(not(target_os = "none"))]
static SLICES: [[u8; 256]; BODY_LEN] = {
    const RAW: Crc<u8> = Crc::<u8>::new(&crc::Algorithm {
        init: 0,
        xorout: 0,
        ..CRC_8_SAE_J1850
    });
    let mut t = [[0u8; 256]; BODY_LEN];
    let mut k = 0;
    while k < BODY_LEN {
        let mut x = 0;
        while x < 256 {
            let mut bytes = [0u8; BODY_LEN];
            bytes[0] = x as u8;
            t[k][x] = RAW.checksum(bytes.split_at(k + 1).0);
            x += 1;
        }
        k += 1;
    }
    t
};

/// The CRC byte with an explicit protocol version in the Data ID (the heartbeat, whose CRC
/// covers the version it announces).
#[must_use]
pub fn crc8_with_version(id: MessageId, version: u8, payload: &[u8]) -> u8 {
    let mut digest = CRC8.digest();
    digest.update(&data_id(id, version));
    digest.update(payload);
    digest.finalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_is_sae_j1850() {
        let check = CRC8.checksum(b"123456789");
        assert_eq!(check, 0x4B, "check value {check:02X}");
        // AUTOSAR CRC library spec, SAE J1850 test vectors.
        let v = CRC8.checksum(&[0x00, 0x00, 0x00, 0x00]);
        assert_eq!(v, 0x59, "00000000 -> {v:02X}");
        let v = CRC8.checksum(&[0xF2, 0x01, 0x83]);
        assert_eq!(v, 0x37, "F20183 -> {v:02X}");
        let v = CRC8.checksum(&[0xFF, 0xFF, 0xFF, 0xFF]);
        assert_eq!(v, 0x74, "FFFFFFFF -> {v:02X}");
    }

    /// The sliced update equals the crate's byte-at-a-time one for every register and every
    /// value of every body byte (the rest zero; linearity covers their combinations, and the
    /// random bodies below check some).
    #[test]
    fn the_sliced_crc_equals_the_bytewise_one() {
        for state in 0..=255u8 {
            for position in 0..BODY_LEN {
                for value in 0..=255u8 {
                    let mut body = [0u8; BODY_LEN];
                    body[position] = value;
                    assert_eq!(
                        crc8_from_state(state, &body),
                        crc8_from_state_bytewise(state, &body),
                        "state {state:02X} body {body:02X?}"
                    );
                }
            }
        }
    }

    #[test]
    fn continuing_from_the_data_id_state_equals_the_full_crc() {
        let ids = [
            MessageId::MEASUREMENT,
            MessageId::TORQUE_REFERENCE,
            MessageId::heartbeat(crate::NodeId::CONTROLLER),
        ];
        let mut x: u32 = 0x1234_5678;
        for id in ids {
            for version in [0u8, 1, 2, 255] {
                for _ in 0..200 {
                    let mut payload = [0u8; 7];
                    for b in &mut payload {
                        x ^= x << 13;
                        x ^= x >> 17;
                        x ^= x << 5;
                        *b = x.to_le_bytes()[0];
                    }
                    let full = crc8_with_version(id, version, &payload);
                    let fast = crc8_from_state(data_id_state(id, version), &payload);
                    assert_eq!(fast, full, "id {:X} v{version} {payload:02X?}", id.raw());
                    let bytewise = crc8_from_state_bytewise(data_id_state(id, version), &payload);
                    assert_eq!(
                        bytewise,
                        full,
                        "id {:X} v{version} {payload:02X?}",
                        id.raw()
                    );
                }
            }
        }
    }
}
