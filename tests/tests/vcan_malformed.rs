//! Malformed frames put on the bus with can-utils' `cansend`, as a faulty node or a person at
//! a terminal would: the receiver gets them and rejects each with the right typed error.
#![cfg(feature = "vcan")]

use protocol::{DecodeError, ErrorKind, Measurement, Message, TorqueReference};
use system_tests::vcan::{self, HilError, SocketCanBus};

/// Sends `spec` with `cansend` and returns what a receiver on the same interface made of it.
fn cansend_and_decode(
    rx: &mut SocketCanBus,
    spec: &str,
) -> Result<Result<Message, DecodeError>, HilError> {
    let iface = rx.interface().to_owned();
    vcan::cansend(&iface, spec)?;
    let received = vcan::recv(rx, &format!("`cansend {iface} {spec}`"))?;
    assert_eq!(
        vcan::frame_spec(&received),
        spec,
        "cansend's frame arrived changed"
    );
    Ok(Message::from_frame(&received))
}

#[test]
fn a_four_byte_measurement_is_rejected_as_wrong_length() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let mut rx = vcan::open(&iface)?;
    let result = cansend_and_decode(&mut rx, "110#DEADBEEF")?;
    assert_eq!(
        result,
        Err(DecodeError::WrongLength {
            expected: 8,
            actual: 4
        }),
        "decode of 110#DEADBEEF"
    );
    assert_eq!(result.map_err(|e| e.kind()), Err(ErrorKind::WrongLength));
    Ok(())
}

#[test]
fn a_corrupted_crc_or_payload_is_rejected_as_bad_crc() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let mut rx = vcan::open(&iface)?;
    let messages = [
        Message::Measurement(Measurement::from_si(7, 146.6, 1.8, 2400.0)),
        Message::TorqueReference(TorqueReference {
            echo_seq: 7,
            torque_ref_raw: 4800,
            torque_comp_raw: -6,
            status: protocol::Status::default(),
            alive: protocol::AliveCounter::ZERO,
        }),
    ];
    for message in messages {
        let frame = vcan::frame_of(&message)?;
        let good = vcan::frame_spec(&frame);
        let (id, data) = good.split_at(4);
        let crc =
            u8::from_str_radix(&data[14..16], 16).map_err(|e| HilError::Frame(e.to_string()))?;
        // The CRC byte inverted; then one bit of the payload flipped (byte 1's lowest bit:
        // a field bit, not the counter, so only the CRC can catch it).
        let bad_crc = format!("{id}{}{:02X}", &data[..14], !crc);
        let payload_byte =
            u8::from_str_radix(&data[2..4], 16).map_err(|e| HilError::Frame(e.to_string()))?;
        let bad_bit = format!("{id}{}{:02X}{}", &data[..2], payload_byte ^ 1, &data[4..]);
        match cansend_and_decode(&mut rx, &bad_crc)? {
            Err(DecodeError::BadCrc { computed, received }) => {
                assert_eq!(
                    (computed, received),
                    (crc, !crc),
                    "CRCs reported for {bad_crc} (valid frame {good})"
                );
            }
            other => panic!("{bad_crc} (valid frame {good}) decoded to {other:?}"),
        }
        let result = cansend_and_decode(&mut rx, &bad_bit)?;
        assert!(
            matches!(result, Err(DecodeError::BadCrc { received, .. }) if received == crc),
            "{bad_bit} (valid frame {good}, one payload bit flipped) decoded to {result:?}"
        );
    }
    Ok(())
}

#[test]
fn unknown_remote_and_extended_frames_are_rejected_with_their_kind() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let mut rx = vcan::open(&iface)?;
    let cases = [
        ("123#0102030405060708", DecodeError::UnknownId { id: 0x123 }),
        ("100#R", DecodeError::RemoteFrame { id: 0x100 }),
        (
            "18DAF110#0011223344556677",
            DecodeError::ExtendedId { id: 0x18DA_F110 },
        ),
        (
            "110#",
            DecodeError::WrongLength {
                expected: 8,
                actual: 0,
            },
        ),
    ];
    for (spec, expected) in cases {
        let result = cansend_and_decode(&mut rx, spec)?;
        assert_eq!(result, Err(expected), "decode of {spec}");
    }
    Ok(())
}
