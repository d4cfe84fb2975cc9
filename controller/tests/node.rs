//! CAN node: frames in/out, rejection counters by reason, and a property test that no frame
//! can make the periodic path panic.

use controller::{Config, Controller, Node, PeriodEnd, Strategy as Algo};
use embedded_can::{ExtendedId, Frame, Id, StandardId};
use proptest::prelude::*;
use protocol::{ErrorKind, Measurement, Message, TorqueReference};

// The protocol's plain frame, standing in for socketcan's or an MCU driver's.
use protocol::ClassicFrame as TestFrame;

fn node() -> Node {
    Node::new(Controller::new(Config::GRC.try_build().expect("valid")))
}

fn measurement(seq: u8, w: f64) -> TestFrame {
    Message::Measurement(Measurement::from_si(seq, w, w / 81.49, 0.0))
        .to_frame()
        .expect("8-byte frame")
}

fn answer(f: &TestFrame) -> TorqueReference {
    match Message::from_frame(f) {
        Ok(Message::TorqueReference(r)) => r,
        other => panic!("expected a torque reference, got {other:?}"),
    }
}

#[test]
fn measurement_frame_is_answered_with_a_valid_torque_reference() {
    let mut n = node();
    let mut last = None;
    for seq in 0..=255u8 {
        let f = n
            .period(Some(&measurement(seq, 200.0)), PeriodEnd::Tick)
            .expect("answer to a valid measurement");
        let r = answer(&f);
        assert_eq!(r.echo_seq, seq);
        last = Some(r);
    }
    let r = last.expect("frames sent");
    assert_eq!(r.status.controller, protocol::ActiveController::Vic);
    assert!(r.torque_ref_raw > 0, "torque ref raw {}", r.torque_ref_raw);
    assert_eq!(n.accepted(), 256);
    assert_eq!(n.rejected().iter().sum::<u32>(), 0, "{:?}", n.rejected());
}

#[test]
fn rejected_frames_are_counted_by_reason() {
    let mut n = node();
    n.period(Some(&measurement(0, 200.0)), PeriodEnd::Measurement);
    // Wrong length.
    assert!(
        n.period(
            Some(
                &TestFrame::new(StandardId::new(0x110).expect("id"), &[1, 2, 3, 4]).expect("frame")
            ),
            PeriodEnd::Measurement
        )
        .is_none()
    );
    // Bad CRC.
    let good = measurement(1, 200.0);
    let mut bytes = [0u8; 8];
    bytes.copy_from_slice(good.data());
    bytes[7] ^= 0x5A;
    let bad = TestFrame::new(good.id(), &bytes).expect("frame");
    assert!(n.period(Some(&bad), PeriodEnd::Measurement).is_none());
    // Unknown id.
    assert!(
        n.period(
            Some(&TestFrame::new(StandardId::new(0x555).expect("id"), &[0; 8]).expect("frame")),
            PeriodEnd::Measurement
        )
        .is_none()
    );
    // Extended id and remote frame.
    assert!(
        n.period(
            Some(&TestFrame::new(ExtendedId::new(0x110).expect("id"), &[0; 8]).expect("frame")),
            PeriodEnd::Measurement
        )
        .is_none()
    );
    assert!(
        n.period(
            Some(&TestFrame::new_remote(StandardId::new(0x110).expect("id"), 8).expect("frame")),
            PeriodEnd::Measurement
        )
        .is_none()
    );
    // Counter repeat: seq 0 again. It is answered (the period still runs, as "no measurement").
    assert!(
        n.period(Some(&measurement(0, 200.0)), PeriodEnd::Measurement)
            .is_some()
    );
    let r = n.rejected();
    for (kind, want) in [
        (ErrorKind::WrongLength, 1),
        (ErrorKind::BadCrc, 1),
        (ErrorKind::UnknownId, 1),
        (ErrorKind::ExtendedId, 1),
        (ErrorKind::RemoteFrame, 1),
        (ErrorKind::CounterRepeat, 1),
    ] {
        assert_eq!(r[kind.index()], want, "{kind:?}: counters {r:?}");
    }
    assert_eq!(n.accepted(), 1);
}

#[test]
fn missing_measurements_drive_comm_loss_through_period_ticks() {
    let mut n = node();
    for seq in 0..50u8 {
        n.period(Some(&measurement(seq, 200.0)), PeriodEnd::Tick);
    }
    let mut flagged = false;
    for _ in 0..20 {
        let f = n
            .period::<TestFrame>(None, PeriodEnd::Tick)
            .expect("a frame per period without measurement");
        flagged |= answer(&f).status.comm_loss;
    }
    assert!(flagged, "comm-loss flag never set");
}

#[test]
fn strategy_switch_and_remote_fault() {
    let mut n = node();
    n.controller_mut().set_strategy(Algo::Sdc);
    let r = answer(
        &n.period(Some(&measurement(0, 200.0)), PeriodEnd::Measurement)
            .expect("answer"),
    );
    assert_eq!(r.status.controller, protocol::ActiveController::Sdc);
    let fault = protocol::FaultReport {
        node: protocol::NodeId::PLANT,
        code: protocol::FaultCode::OverTorque,
        active: true,
        value: 0,
        alive: protocol::AliveCounter::ZERO,
    };
    assert!(
        n.period(
            Some(
                &Message::FaultReport(fault)
                    .to_frame::<TestFrame>()
                    .expect("frame")
            ),
            PeriodEnd::Measurement
        )
        .is_none()
    );
    let r = answer(
        &n.period(Some(&measurement(1, 200.0)), PeriodEnd::Measurement)
            .expect("answer"),
    );
    assert!(r.status.fault_latched, "remote fault not latched");
    assert!(n.clear_fault());
}

fn arb_frame() -> impl Strategy<Value = TestFrame> {
    let id = prop_oneof![
        4 => Just(0x110u16),
        1 => Just(0x100u16),
        1 => Just(0x181u16),
        1 => Just(0x701u16),
        1 => 0u16..0x800,
    ];
    (
        id,
        any::<bool>(),
        any::<bool>(),
        0usize..=8,
        any::<[u8; 8]>(),
    )
        .prop_map(|(id, ext, remote, len, data)| {
            let id: Id = if ext {
                ExtendedId::new(u32::from(id)).expect("29-bit").into()
            } else {
                StandardId::new(id).expect("11-bit").into()
            };
            if remote {
                TestFrame::new_remote(id, len).expect("dlc <= 8")
            } else {
                TestFrame::new(id, &data[..len]).expect("len <= 8")
            }
        })
}

fn arb_measurement() -> impl Strategy<Value = TestFrame> {
    (any::<u8>(), any::<u16>(), any::<u16>(), any::<i16>()).prop_map(|(seq, g, r, t)| {
        Message::Measurement(Measurement {
            seq,
            gen_speed_raw: g,
            rotor_speed_raw: r,
            torque_em_raw: t,
        })
        .to_frame()
        .expect("frame")
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Any sequence of frames (random ids, lengths, payloads, and valid measurements with any
    /// field values) is handled without panic; every answer decodes and stays in the limits.
    #[test]
    fn step_never_panics_for_any_frame(
        frames in proptest::collection::vec(prop_oneof![arb_frame(), arb_measurement()], 1..400),
        strategy in prop_oneof![Just(Algo::None), Just(Algo::Sdc), Just(Algo::Vic)],
    ) {
        let mut n = node();
        n.controller_mut().set_strategy(strategy);
        for f in &frames {
            let a = n.period(Some(f), PeriodEnd::Tick).expect("a period tick always answers");
            let r = answer(&a);
            prop_assert!(r.torque_ref_raw >= -600 && r.torque_ref_raw <= 6600, "torque {}", r.torque_ref_raw);
        }
    }
}
