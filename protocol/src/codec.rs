//! Encoding and stateless decoding of frames: postcard for the fields, E2E CRC last.

use embedded_can::Id;
use serde::{Serialize, de::DeserializeOwned};

use crate::{
    DecodeError, FaultReport, Heartbeat, Measurement, Message, MessageId, MessageKind,
    PROTOCOL_VERSION, PeriodTiming, TorqueReference, e2e,
};

/// Payload length of every message (classic CAN, DLC 8).
pub const FRAME_LEN: usize = 8;

/// Bytes before the CRC byte.
pub(crate) const BODY_LEN: usize = FRAME_LEN - 1;

/// Serialize `body` with postcard into `buf[..7]` and append the CRC byte (also via postcard)
/// computed over the Data ID of `id`/`version` and the body bytes. Returns the frame length.
///
/// postcard writes a struct as the concatenation of its fields, so the frame equals the
/// postcard encoding of `(body, crc)`.
pub(crate) fn encode_body<B: Serialize>(
    body: &B,
    id: MessageId,
    version: u8,
    buf: &mut [u8; FRAME_LEN],
) -> usize {
    // Neither call can fail: every body's `MaxSize` is proven == BODY_LEN at compile time.
    // Should postcard ever refuse, the frame length 0 makes every receiver reject it.
    let (head, tail) = buf.split_at_mut(BODY_LEN);
    let body_len = match postcard::to_slice(body, head) {
        Ok(written) => written.len(),
        Err(_) => return 0,
    };
    if body_len != BODY_LEN {
        return 0;
    }
    let crc = e2e::crc8_with_version(id, version, head);
    match postcard::to_slice(&crc, tail) {
        Ok(written) => body_len + written.len(),
        Err(_) => 0,
    }
}

/// A received payload split into its postcard-decoded body, the received CRC byte and the
/// bytes the CRC covers. Checks the length first.
pub(crate) struct Received<'a, B> {
    pub(crate) body: B,
    pub(crate) crc: u8,
    pub(crate) covered: &'a [u8],
}

pub(crate) fn split<B: DeserializeOwned>(data: &[u8]) -> Result<Received<'_, B>, DecodeError> {
    if data.len() != FRAME_LEN {
        return Err(DecodeError::WrongLength {
            expected: FRAME_LEN,
            actual: data.len(),
        });
    }
    let (body, rest) = postcard::take_from_bytes::<B>(data).map_err(|_| DecodeError::Malformed)?;
    let covered = data
        .get(..data.len() - rest.len())
        .ok_or(DecodeError::Malformed)?;
    let (crc, rest) = postcard::take_from_bytes::<u8>(rest).map_err(|_| DecodeError::Malformed)?;
    if !rest.is_empty() {
        return Err(DecodeError::Malformed);
    }
    Ok(Received { body, crc, covered })
}

/// Compare the received CRC with the one computed for `id` and `version`.
pub(crate) fn check_crc(
    id: MessageId,
    version: u8,
    covered: &[u8],
    received: u8,
) -> Result<(), DecodeError> {
    let computed = e2e::crc8_with_version(id, version, covered);
    if computed == received {
        Ok(())
    } else {
        Err(DecodeError::BadCrc { computed, received })
    }
}

/// Decode one received frame, statelessly: id, length, CRC, version, field ranges. The alive
/// counter sequence is checked separately, per stream, by [`crate::AliveCounterCheck`].
///
/// Never panics, for any id and any payload.
///
/// # Errors
/// Every [`DecodeError`] except the counter errors, in the order documented there.
///
/// ```
/// use embedded_can::{Id, StandardId};
/// use protocol::{DecodeError, decode};
/// let id = Id::Standard(StandardId::new(0x110).unwrap());
/// assert_eq!(decode(id, &[0; 7]), Err(DecodeError::WrongLength { expected: 8, actual: 7 }));
/// ```
pub fn decode(id: Id, data: &[u8]) -> Result<Message, DecodeError> {
    let raw = match id {
        Id::Standard(std_id) => std_id.as_raw(),
        Id::Extended(ext_id) => {
            return Err(DecodeError::ExtendedId {
                id: ext_id.as_raw(),
            });
        }
    };
    let id = MessageId::new(raw).ok_or(DecodeError::UnknownId { id: raw })?;
    match id.kind() {
        MessageKind::Measurement => Measurement::decode_payload(data).map(Message::Measurement),
        MessageKind::TorqueReference => {
            TorqueReference::decode_payload(data).map(Message::TorqueReference)
        }
        MessageKind::Heartbeat => Heartbeat::decode_payload(id, data).map(Message::Heartbeat),
        MessageKind::FaultReport => FaultReport::decode_payload(id, data).map(Message::FaultReport),
        MessageKind::PeriodTiming => {
            PeriodTiming::decode_payload(id, data).map(Message::PeriodTiming)
        }
    }
}

/// The Data ID version used by data messages (all but the heartbeat).
pub(crate) const DATA_VERSION: u8 = PROTOCOL_VERSION;
