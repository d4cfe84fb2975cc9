//! The `controller-node` binary on a real SocketCAN bus (vcan): it answers every measurement
//! with a decodable torque reference echoing its `seq`, rejects and counts garbage (some sent
//! with can-utils' `cansend`), keeps sending comm-loss references and heartbeats when the plant
//! falls silent, and on SIGTERM exits 0 with the stats JSON.
//!
//! The test plays the plant: one socket (can-transport's `SocketCanBus`) sends measurements and reads everything the node
//! sends (a socket does not receive its own frames). Run by `cargo xtask hil`.
#![cfg(feature = "vcan")]

use embedded_can::{Frame as _, Id};
use protocol::{Heartbeat, Measurement, Message, NodeState, TorqueReference};
use serde_json::Value;
use std::{
    path::{Path, PathBuf},
    time::{Duration, Instant},
};
use system_tests::{
    bins::{self, Binary},
    json,
    process::Process,
    rig::ControllerNode,
    scratch,
    vcan::{self, ClassicFrame, HilError, SocketCanBus},
};

/// Generous: the VM runs everything about 7x slower than the host.
const EXIT_TIMEOUT: Duration = Duration::from_secs(20);

fn grc_toml() -> PathBuf {
    bins::workspace_root().join("controller/node/grc.toml")
}

/// Starts the node on `iface` with the shipped GRC configuration and `extra` arguments, and
/// waits for its ready line.
fn start_node(iface: &str, stats: &Path, extra: &[&str]) -> Result<ControllerNode, HilError> {
    ControllerNode::start_with(iface, &grc_toml(), stats, extra)
}

fn measurement_frame(seq: u8) -> Result<ClassicFrame, HilError> {
    let m = Measurement::from_si(seq, 150.0 + f64::from(seq) * 0.01, 150.0 / 81.49, 1200.0);
    vcan::frame_of(&Message::Measurement(m))
}

/// What the node sent, decoded.
enum FromNode {
    Reference(TorqueReference),
    Heartbeat(Heartbeat),
    Other(String),
}

/// The ids the node (id 2) sends on: reference, heartbeat, fault report. Frames on other ids
/// are the test's own `cansend` frames, which this socket sees too.
fn sent_by_node(frame: &ClassicFrame) -> bool {
    matches!(frame.id(), Id::Standard(id) if [0x100, 0x702, 0x182].contains(&id.as_raw()))
}

fn read_from_node(rx: &mut SocketCanBus, what: &str) -> Result<FromNode, HilError> {
    let frame = loop {
        let frame = vcan::recv(rx, what)?;
        if sent_by_node(&frame) {
            break frame;
        }
    };
    Ok(match Message::from_frame(&frame) {
        Ok(Message::TorqueReference(r)) => FromNode::Reference(r),
        Ok(Message::Heartbeat(h)) => FromNode::Heartbeat(h),
        Ok(other) => FromNode::Other(other.to_string()),
        Err(e) => FromNode::Other(format!("undecodable {}: {e}", vcan::frame_spec(&frame))),
    })
}

/// Reads until a torque reference arrives (heartbeats skipped); it must echo `seq`.
fn reference_for(rx: &mut SocketCanBus, seq: u8) -> Result<TorqueReference, HilError> {
    loop {
        match read_from_node(rx, &format!("the reference to measurement {seq}"))? {
            FromNode::Reference(r) => {
                assert_eq!(r.echo_seq, seq, "reference to measurement {seq}: {r:?}");
                return Ok(r);
            }
            FromNode::Heartbeat(_) => {}
            FromNode::Other(o) => panic!("the node sent {o} while answering {seq}"),
        }
    }
}

fn stats_u64(stats: &Value, pointer: &str, path: &Path) -> Result<u64, HilError> {
    json::u64_at(stats, pointer, path)
}

#[test]
fn node_answers_measurements_counts_garbage_and_exits_cleanly() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let dir = scratch::fresh_dir("node-answers")?;
    let stats_path = dir.join("stats.json");
    let mut sock = vcan::open(&iface)?;
    // A long grace: this test checks answers and counts, not the period timer.
    let node = start_node(&iface, &stats_path, &["--missing-after-ms", "600000"])?;

    let mut round_trip_us = Vec::new();
    for seq in 0..50u8 {
        let sent = Instant::now();
        vcan::send(&mut sock, &measurement_frame(seq)?)?;
        let r = reference_for(&mut sock, seq)?;
        round_trip_us.push(sent.elapsed().as_secs_f64() * 1e6);
        assert!(!r.status.comm_loss && !r.status.fault_latched, "{r:?}");
        // Startup: the torque law runs (k·ω² at 150 rad/s is about 960 N·m), no compensation.
        let torque = r.torque_ref_nm();
        assert!(
            (0.0..=3300.0).contains(&torque),
            "reference to {seq}: {torque} N·m"
        );
    }

    // Garbage: wrong length and unknown id from can-utils, a bad CRC from our socket.
    vcan::cansend(&iface, "110#DEADBEEF")?;
    vcan::cansend(&iface, "123#0102030405060708")?;
    let good = measurement_frame(50)?;
    let mut data = [0u8; 8];
    data.copy_from_slice(good.data());
    data[7] ^= 0xFF;
    let bad_crc =
        ClassicFrame::new(good.id(), &data).ok_or_else(|| HilError::Frame("crc".into()))?;
    vcan::send(&mut sock, &bad_crc)?;
    // The loop keeps running: the next valid measurement is answered (frames are handled in
    // order, so the garbage was handled before it).
    vcan::send(&mut sock, &good)?;
    reference_for(&mut sock, 50)?;

    let (exit, stats) = node.terminate()?;
    assert!(
        exit.stderr.contains("controller-node: stopped"),
        "{}",
        exit.stderr
    );
    let stats = stats.value;
    let p = &stats_path;
    assert_eq!(stats_u64(&stats, "/accepted", p)?, 51, "{stats}");
    assert_eq!(
        stats_u64(&stats, "/rejected/wrong_length", p)?,
        1,
        "{stats}"
    );
    assert_eq!(stats_u64(&stats, "/rejected/unknown_id", p)?, 1, "{stats}");
    assert_eq!(stats_u64(&stats, "/rejected/bad_crc", p)?, 1, "{stats}");
    assert_eq!(stats_u64(&stats, "/rejected_total", p)?, 3, "{stats}");
    assert_eq!(stats_u64(&stats, "/frames_received", p)?, 54, "{stats}");
    assert_eq!(stats_u64(&stats, "/periods_missing", p)?, 0, "{stats}");
    assert_eq!(stats_u64(&stats, "/send_errors", p)?, 0, "{stats}");
    let sent = stats_u64(&stats, "/frames_sent", p)?;
    assert!(
        sent > 51,
        "51 references and at least one heartbeat: {stats}"
    );
    assert_eq!(stats["fault_latched"], false, "{stats}");
    // 51 of the 2000 start-up periods of the GRC configuration.
    assert_eq!(stats["supervisor_state"], "startup", "{stats}");

    round_trip_us.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        #[allow(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            clippy::cast_precision_loss
        )]
        round_trip_us[((round_trip_us.len() - 1) as f64 * q).round() as usize]
    };
    println!(
        "controller-node round trip on {iface} (measurement sent -> reference read by the test, \
         50 frames): p50 {:.0} us, p99 {:.0} us, max {:.0} us",
        pct(0.5),
        pct(0.99),
        pct(1.0)
    );
    let _ = std::fs::remove_dir_all(dir);
    Ok(())
}

#[test]
fn node_keeps_sending_comm_loss_references_and_heartbeats_when_the_plant_is_silent()
-> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let dir = scratch::fresh_dir("node-comm-loss")?;
    let stats_path = dir.join("stats.json");
    let mut sock = vcan::open(&iface)?;
    // 20 ms grace: the test's own pacing in the VM cannot trip the timer early.
    let node = start_node(&iface, &stats_path, &["--missing-after-ms", "20"])?;
    for seq in 0..20u8 {
        vcan::send(&mut sock, &measurement_frame(seq)?)?;
        reference_for(&mut sock, seq)?;
    }

    // Silence: read for one second.
    let window = Duration::from_secs(1);
    let start = Instant::now();
    let (mut refs, mut heartbeats) = (Vec::new(), Vec::new());
    while start.elapsed() < window {
        match read_from_node(&mut sock, "comm-loss frames")? {
            FromNode::Reference(r) => refs.push(r),
            FromNode::Heartbeat(h) => heartbeats.push(h),
            FromNode::Other(o) => panic!("unexpected frame from the node: {o}"),
        }
    }
    // The GRC supervisor declares comm loss after 10 periods without a measurement.
    assert!(
        refs.len() >= 10,
        "comm-loss references in 1 s of silence: {}",
        refs.len()
    );
    assert!(
        refs.iter().all(|r| r.echo_seq == 19),
        "comm-loss references echo the last seq 19: {:?}",
        refs.iter().map(|r| r.echo_seq).collect::<Vec<_>>()
    );
    let last = refs.last().map(|r| r.status);
    assert!(
        last.is_some_and(|s| s.comm_loss && !s.fault_latched),
        "status of the last comm-loss reference: {last:?}"
    );
    // 10 Hz heartbeats (plus one on the state change to safe); the VM's timing is loose, so
    // the count is only bounded, not exact.
    assert!(
        (5..=20).contains(&heartbeats.len()),
        "heartbeats in 1 s: {}",
        heartbeats.len()
    );
    assert_eq!(
        heartbeats.last().map(|h| h.state),
        Some(NodeState::Safe),
        "{heartbeats:?}"
    );
    let ticks: Vec<u32> = heartbeats.iter().map(|h| h.tick).collect();
    assert!(
        ticks.windows(2).all(|w| w[0] <= w[1]),
        "heartbeat ticks count periods: {ticks:?}"
    );

    let stats = node.terminate()?.1.value;
    let p = &stats_path;
    assert_eq!(stats["supervisor_state"], "comm_loss", "{stats}");
    assert_eq!(stats_u64(&stats, "/accepted", p)?, 20, "{stats}");
    let missing = stats_u64(&stats, "/periods_missing", p)?;
    assert!(
        missing >= refs.len() as u64,
        "periods_missing {missing} vs {} comm-loss references read",
        refs.len()
    );
    assert!(stats_u64(&stats, "/comm_loss_periods", p)? >= 1, "{stats}");
    let _ = std::fs::remove_dir_all(dir);
    Ok(())
}

#[test]
fn node_refuses_a_missing_interface_and_a_bad_config_with_a_clear_message() -> Result<(), HilError>
{
    let program = bins::locate(
        Binary::ControllerNode,
        Path::new(env!("CARGO_TARGET_TMPDIR")),
    )?;
    let config = grc_toml();
    let config = config.display().to_string();
    let node = Process::spawn(
        &program,
        ["--can", "nosuchcan9", "--config", config.as_str()],
        "controller-node",
    )?;
    let exit = node.wait(EXIT_TIMEOUT)?;
    assert!(!exit.status.success(), "{exit:?}");
    assert!(exit.stderr.contains("nosuchcan9"), "{}", exit.stderr);
    assert!(exit.stdout.is_empty(), "no ready line: {:?}", exit.stdout);

    let iface = vcan::iface();
    let node = Process::spawn(
        &program,
        [
            "--can",
            iface.as_str(),
            "--config",
            "/nonexistent/ctrl.toml",
        ],
        "controller-node",
    )?;
    let exit = node.wait(EXIT_TIMEOUT)?;
    assert!(!exit.status.success(), "{exit:?}");
    assert!(
        exit.stderr.contains("/nonexistent/ctrl.toml"),
        "{}",
        exit.stderr
    );
    Ok(())
}
