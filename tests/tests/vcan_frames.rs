//! Protocol frames across a real SocketCAN bus: one socket sends, another receives, through
//! `Message::to_frame` / `Message::from_frame` and can-transport's `SocketCanBus`, exactly as
//! the emulator and `controller-node` do.
#![cfg(feature = "vcan")]

use embedded_can::Frame as _;
use protocol::{AliveCounterCheck, CounterStatus, Message, MessageId};
use system_tests::{
    messages::{every_message, stream},
    vcan::{self, HilError},
};

#[test]
fn every_message_type_arrives_bit_exact_and_decodes_to_itself() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let mut tx = vcan::open(&iface)?;
    let mut rx = vcan::open(&iface)?;
    let messages = every_message();
    for message in &messages {
        let frame = vcan::frame_of(message)?;
        vcan::send(&mut tx, &frame)?;
        let received = vcan::recv(&mut rx, &format!("the frame of {message}"))?;
        assert_eq!(
            vcan::frame_spec(&received),
            vcan::frame_spec(&frame),
            "the bus changed the frame of {message}"
        );
        assert!(
            received.is_standard() && !received.is_remote_frame() && received.dlc() == 8,
            "frame of {message} arrived as {}",
            vcan::frame_spec(&received)
        );
        let decoded = Message::from_frame(&received);
        assert_eq!(
            decoded,
            Ok(*message),
            "frame {} decoded to {decoded:?}",
            vcan::frame_spec(&received)
        );
    }
    let kinds: std::collections::BTreeSet<_> =
        messages.iter().map(|m| m.id().kind().name()).collect();
    assert_eq!(kinds.len(), 5, "message kinds covered: {kinds:?}");
    Ok(())
}

#[test]
fn a_long_stream_arrives_in_order_and_passes_every_counter_check() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let mut tx = vcan::open(&iface)?;
    let mut rx = vcan::open(&iface)?;
    // 300 periods: the 8-bit measurement seq wraps once, the 4-bit alive counters many times.
    let sent = stream(300);
    let mut checks: std::collections::BTreeMap<MessageId, AliveCounterCheck> =
        std::collections::BTreeMap::new();
    let mut accepted = 0_usize;
    // Send and receive in lockstep: the socket's receive queue never holds more than one frame,
    // so no frame can be dropped for a full buffer, and any loss is the bus's.
    for (index, message) in sent.iter().enumerate() {
        vcan::send_message(&mut tx, message)?;
        let received = vcan::recv(&mut rx, &format!("frame {index} ({message})"))?;
        let decoded = Message::from_frame(&received);
        assert_eq!(decoded, Ok(*message), "frame {index} of the stream");
        let counter = message.counter();
        let check_was_new = !checks.contains_key(&message.id());
        let check = checks
            .entry(message.id())
            .or_insert_with(|| AliveCounterCheck::new(counter.width));
        let verdict = check.check(counter.value);
        let first_of_stream = check_was_new;
        match verdict {
            Ok(CounterStatus::Ok { lost: 0 }) => accepted += 1,
            Ok(CounterStatus::First) if first_of_stream => accepted += 1,
            other => panic!("frame {index} ({message}): counter check said {other:?}"),
        }
    }
    assert_eq!(accepted, sent.len(), "frames accepted of {}", sent.len());
    Ok(())
}
