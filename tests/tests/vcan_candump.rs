//! `candump -L vcan0 | canlog decode`, as a user types it, while the test puts protocol
//! traffic on the bus: every frame the tool prints is decoded to exactly the message sent, and
//! malformed frames from `cansend` are printed as rejected with the right reason.
#![cfg(feature = "vcan")]

use std::{path::Path, time::Duration};

use protocol::{AliveCounter, Heartbeat, Message, NodeId, NodeState};
use system_tests::{
    messages::stream,
    vcan::{self, DecodePipe, HilError, SocketCanBus},
};

/// The node id of the probe heartbeats (the largest allowed; no real node uses it).
const PROBE_NODE: u8 = NodeId::MAX;

/// How long to wait for the decoder to print a line about a frame already sent. Generous: in
/// the software-emulated VM processes start and run several times slower than on the host.
const LINE_TIMEOUT: Duration = Duration::from_secs(20);

/// Starts the pipe and waits until `candump` demonstrably captures: sends probe heartbeats
/// (node [`PROBE_NODE`], alive counter counting up) until one comes out decoded. Returns the
/// pipe and the number of probes sent (each of which may or may not have been captured).
fn start_pipe(tx: &mut SocketCanBus) -> Result<(DecodePipe, usize), HilError> {
    let iface = tx.interface().to_owned();
    let canlog = vcan::canlog_binary(Path::new(env!("CARGO_TARGET_TMPDIR")))?;
    let mut pipe = DecodePipe::start(&iface, &canlog)?;
    let probe_id = format!(
        " {:03X} Heartbeat node={PROBE_NODE} ",
        0x700 + u16::from(PROBE_NODE)
    );
    let mut alive = AliveCounter::ZERO;
    for sent in 1..=100 {
        let probe = Message::Heartbeat(Heartbeat {
            node: NodeId::new(PROBE_NODE).unwrap_or(NodeId::PLANT),
            state: NodeState::Boot,
            tick: 0,
            alive,
        });
        alive = alive.next();
        vcan::send_message(tx, &probe)?;
        let ready = pipe.wait_for("a probe heartbeat", Duration::from_millis(200), |line| {
            line.contains(&probe_id)
        });
        if ready.is_ok() {
            return Ok((pipe, sent));
        }
    }
    Err(HilError::Timeout {
        what: "candump to capture one of 100 probe heartbeats".to_owned(),
        waited: Duration::from_millis(200 * 100),
    })
}

/// The lines of `lines` that are about frames on `iface` (not the summary), without the probes.
fn frame_lines<'a>(lines: &'a [String], iface: &str) -> Vec<&'a str> {
    let probe = format!(" {:03X} ", 0x700 + u16::from(PROBE_NODE));
    lines
        .iter()
        .map(String::as_str)
        .filter(|l| l.starts_with('(') && l.contains(&format!(" {iface} ")) && !l.contains(&probe))
        .collect()
}

/// The number of probe lines, all of which must be decoded heartbeats.
fn probe_lines(lines: &[String]) -> usize {
    let probe = format!(
        " {:03X} Heartbeat node={PROBE_NODE} ",
        0x700 + u16::from(PROBE_NODE)
    );
    lines.iter().filter(|l| l.contains(&probe)).count()
}

#[test]
fn candump_piped_to_canlog_decodes_every_frame_of_a_control_stream() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let mut tx = vcan::open(&iface)?;
    let (mut pipe, _) = start_pipe(&mut tx)?;
    let sent = stream(40);
    for message in &sent {
        vcan::send_message(&mut tx, message)?;
    }
    let last = sent.last().map(ToString::to_string).unwrap_or_default();
    pipe.wait_for("the line of the last frame sent", LINE_TIMEOUT, |line| {
        line.ends_with(&last)
    })?;
    let lines = pipe.finish(LINE_TIMEOUT)?;

    let frames = frame_lines(&lines, &iface);
    assert_eq!(
        frames.len(),
        sent.len(),
        "candump | canlog printed {} frame lines for {} frames sent: {frames:#?}",
        frames.len(),
        sent.len()
    );
    for (line, message) in frames.iter().zip(&sent) {
        let expected = format!(" {iface} {} {message}", message.id());
        assert!(
            line.ends_with(&expected),
            "line {line:?} should end with {expected:?}"
        );
    }
    let probes = probe_lines(&lines);
    let total = probes + sent.len();
    let summary = format!("summary: {total} frames, {total} decoded, 0 rejected");
    assert!(
        lines.iter().any(|l| l == &summary),
        "expected {summary:?} in the decoder output {lines:#?}"
    );
    Ok(())
}

#[test]
fn candump_piped_to_canlog_reports_malformed_frames_with_their_reason() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let mut tx = vcan::open(&iface)?;
    let (mut pipe, _) = start_pipe(&mut tx)?;
    let good = vcan::frame_of(&Message::Measurement(protocol::Measurement::from_si(
        9, 146.6, 1.8, 2400.0,
    )))?;
    let good_spec = vcan::frame_spec(&good);
    let mut bad_crc = good_spec.clone();
    let crc_digit = bad_crc.pop().unwrap_or('0');
    bad_crc.push(if crc_digit == '0' { '1' } else { '0' });
    let cases = [
        ("110#DEADBEEF".to_owned(), "REJECTED wrong_length"),
        (bad_crc, "REJECTED bad_crc"),
        ("123#0102030405060708".to_owned(), "REJECTED unknown_id"),
        (good_spec.clone(), "Measurement seq=9 "),
        // The same frame again: the receiver's counter check sees the repeat.
        (good_spec, "REJECTED counter_repeat"),
    ];
    for (spec, _) in &cases {
        vcan::cansend(&iface, spec)?;
    }
    let last_expected = cases.last().map_or("", |c| c.1);
    pipe.wait_for("the line of the last frame sent", LINE_TIMEOUT, |line| {
        line.contains(last_expected)
    })?;
    let lines = pipe.finish(LINE_TIMEOUT)?;
    let frames = frame_lines(&lines, &iface);
    assert_eq!(frames.len(), cases.len(), "frame lines: {frames:#?}");
    for (line, (spec, expected)) in frames.iter().zip(&cases) {
        assert!(
            line.contains(expected),
            "`cansend {iface} {spec}` printed {line:?}, expected {expected:?} in it"
        );
    }
    let probes = probe_lines(&lines);
    let summary = format!(
        "summary: {} frames, {} decoded, 4 rejected",
        probes + cases.len(),
        probes + 1
    );
    assert!(
        lines.iter().any(|l| l == &summary),
        "expected {summary:?} in the decoder output {lines:#?}"
    );
    Ok(())
}
