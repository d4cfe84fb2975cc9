//! The in-memory CAN bus: broadcast semantics, bounded queues, and protocol frames through it.

use embedded_can::{Error as _, ErrorKind, Frame as _, Id, StandardId};
use plant_emulator::bus::{
    Bus,
    memory::{BusError, Frame, MemoryBus},
};
use protocol::{Measurement, Message};

fn id(raw: u16) -> Id {
    Id::Standard(StandardId::new(raw).expect("11-bit id"))
}

#[test]
fn frames_reach_every_other_endpoint_in_order() {
    let bus = MemoryBus::new(4);
    let mut a = bus.endpoint();
    let mut b = bus.endpoint();
    let mut c = bus.endpoint();
    let f1 = Frame::new(id(0x110), &[1]).expect("frame");
    let f2 = Frame::new(id(0x100), &[2, 3]).expect("frame");
    a.send(&f1).expect("send");
    b.send(&f2).expect("send");
    assert_eq!(c.try_receive().expect("rx"), Some(f1));
    assert_eq!(c.try_receive().expect("rx"), Some(f2));
    assert_eq!(c.try_receive().expect("rx"), None);
    assert_eq!(
        a.try_receive().expect("rx"),
        Some(f2),
        "a hears b, not itself"
    );
    assert_eq!(a.try_receive().expect("rx"), None);
    assert_eq!(b.try_receive().expect("rx"), Some(f1));
    assert_eq!(bus.frames_sent(), 2);
}

#[test]
fn full_queue_is_an_overrun_error_and_nothing_is_queued() {
    let bus = MemoryBus::new(2);
    let mut a = bus.endpoint();
    let mut b = bus.endpoint();
    let f = Frame::new(id(0x110), &[0; 8]).expect("frame");
    a.send(&f).expect("1");
    a.send(&f).expect("2");
    let e = a.send(&f).expect_err("third frame must not fit");
    assert_eq!(
        e,
        BusError::QueueFull {
            endpoint: 1,
            capacity: 2
        }
    );
    assert_eq!(e.kind(), ErrorKind::Overrun);
    let mut n = 0;
    while b.try_receive().expect("rx").is_some() {
        n += 1;
    }
    assert_eq!(n, 2, "received {n}");
}

#[test]
fn frame_type_follows_embedded_can() {
    assert!(
        Frame::new(id(0x110), &[0; 9]).is_none(),
        "9 data bytes accepted"
    );
    let r = Frame::new_remote(id(0x700), 3).expect("remote");
    assert!(r.is_remote_frame());
    assert_eq!((r.dlc(), r.data().len()), (3, 0));
    let d = Frame::new(id(0x110), &[7, 8]).expect("data");
    assert_eq!((d.dlc(), d.data()), (2, &[7u8, 8][..]));
    assert!(!d.is_extended());
}

#[test]
fn protocol_frames_cross_the_bus_unchanged() {
    let bus = MemoryBus::new(8);
    let mut plant = bus.endpoint();
    let mut ctrl = bus.endpoint();
    let m = Measurement::from_si(42, 190.0, 2.34, 1500.0);
    let f: Frame = Message::Measurement(m).to_frame().expect("8-byte frame");
    plant.send(&f).expect("send");
    let got = ctrl.try_receive().expect("rx").expect("a frame");
    assert_eq!(Message::from_frame(&got), Ok(Message::Measurement(m)));
    // A corrupted payload is rejected by the CRC.
    let mut bytes = [0u8; 8];
    bytes.copy_from_slice(got.data());
    bytes[1] ^= 0x40;
    let bad = Frame::new(got.id(), &bytes).expect("frame");
    assert!(
        Message::from_frame(&bad).is_err(),
        "corrupted frame decoded"
    );
}
