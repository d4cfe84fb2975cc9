//! The HIL plant loop ([`plant_emulator::on_bus::run`]) without SocketCAN: the plant in the test
//! thread on the in-memory bus, the controller in another thread behaving like
//! `controller-node` (every received frame through `Node::period` ending the period on a
//! measurement, the answer sent, a heartbeat at 10 Hz of its own clock, a period tick only
//! when no frame came for its missing-after time).
//!
//! - lock-step: bit-identical trace and metrics to the in-process run;
//! - the candump log of the run decodes frame for frame with the protocol's decoder;
//! - real time: every figure of the bus report is present and consistent with the counts;
//! - a stop request (what SIGINT does) ends the run early with the part simulated so far.

use controller::{Config, Controller, Node, PeriodEnd, Strategy};
use plant_emulator::{
    bus::{
        Bus,
        memory::{Endpoint, Frame, MemoryBus},
    },
    closed_loop::{self, RunResult},
    on_bus::{self, BusRun, BusRunIo, BusRunOptions, Mode, bus_load, candump_log::CandumpLog},
    plant::PlantModel,
    scenario::Scenario,
};
use protocol::{AliveCounter, Heartbeat, Message, NodeId, NodeState, logdecode::LogDecoder};
use std::{
    path::{Path, PathBuf},
    sync::{
        Arc,
        atomic::{AtomicBool, AtomicU64, Ordering},
    },
    thread::{self, JoinHandle},
    time::{Duration, Instant},
};

fn scenario(duration_s: f64) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut s = Scenario::from_toml_file(dir.join("const9.toml")).expect("const9.toml");
    s.duration_s = duration_s;
    s
}

/// What the node thread counted.
#[derive(Debug, Default)]
struct NodeCounts {
    answers: u64,
    heartbeats: u64,
    missing_periods: u64,
    accepted: u64,
}

/// The controller as its own thread, like `controller-node`: answers every measurement
/// frame at once; a heartbeat every 100 ms of wall time; the comm-loss path after
/// `missing_after` without a frame. `frames_seen` counts received frames (to stop the run
/// from outside in one test).
fn spawn_node(
    mut bus: Endpoint,
    config: Config,
    missing_after: Duration,
    quit: Arc<AtomicBool>,
    frames_seen: Arc<AtomicU64>,
) -> JoinHandle<NodeCounts> {
    thread::spawn(move || {
        let mut node = Node::new(Controller::new(config.try_build().expect("config")));
        let mut counts = NodeCounts::default();
        let mut last_frame = Instant::now();
        let mut next_heartbeat = Instant::now();
        let mut hb_alive = AliveCounter::ZERO;
        while !quit.load(Ordering::Relaxed) {
            if Instant::now() >= next_heartbeat {
                let hb = Heartbeat {
                    node: NodeId::CONTROLLER,
                    state: NodeState::Running,
                    tick: counts.answers as u32,
                    alive: hb_alive,
                };
                hb_alive = hb_alive.next();
                if let Some(f) = Message::Heartbeat(hb).to_frame::<Frame>()
                    && bus.send(&f).is_ok()
                {
                    counts.heartbeats += 1;
                }
                next_heartbeat += Duration::from_millis(100);
            }
            match bus.receive_timeout(Duration::from_millis(10)) {
                Ok(Some(f)) => {
                    frames_seen.fetch_add(1, Ordering::Relaxed);
                    last_frame = Instant::now();
                    // A full queue (the plant thread starved on a loaded machine) drops the
                    // answer, as controller-node does: the plant then counts that period
                    // missing.
                    if let Some(answer) = node.period(Some(&f), PeriodEnd::Measurement)
                        && bus.send(&answer).is_ok()
                    {
                        counts.answers += 1;
                    }
                }
                Ok(None) if last_frame.elapsed() >= missing_after => {
                    if let Some(answer) = node.period::<Frame>(None, PeriodEnd::Tick) {
                        let _ = bus.send(&answer);
                        counts.missing_periods += 1;
                    }
                    last_frame = Instant::now();
                }
                Ok(None) | Err(_) => {}
            }
        }
        counts.accepted = u64::from(node.accepted());
        counts
    })
}

/// A HIL run on the memory bus against the node thread.
fn hil_run(
    sc: &Scenario,
    model: &PlantModel,
    options: &BusRunOptions,
    log: Option<&mut CandumpLog>,
    stop_after_frames: Option<u64>,
) -> (BusRun, NodeCounts) {
    let config = closed_loop::controller_config(sc, model, Strategy::Vic);
    let bus = MemoryBus::new(64);
    let mut plant_bus = bus.endpoint();
    let quit = Arc::new(AtomicBool::new(false));
    let seen = Arc::new(AtomicU64::new(0));
    // Long enough that a loaded machine never triggers the comm-loss path in lock-step.
    let node = spawn_node(
        bus.endpoint(),
        config,
        Duration::from_secs(10),
        Arc::clone(&quit),
        Arc::clone(&seen),
    );
    let stop = AtomicBool::new(false);
    let mut progress = |_: f64| {
        if let Some(n) = stop_after_frames
            && seen.load(Ordering::Relaxed) >= n
        {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let run = on_bus::run(
        sc,
        model,
        &config,
        options,
        BusRunIo {
            bus: &mut plant_bus,
            log,
            stop: &stop,
        },
        &mut progress,
    );
    quit.store(true, Ordering::Relaxed);
    let counts = node.join().expect("node thread");
    (run.expect("hil run"), counts)
}

fn assert_bit_identical(a: &RunResult, b: &RunResult) {
    if let Some(d) = a.trace.first_bit_difference(&b.trace) {
        panic!("traces differ: {d}");
    }
    assert_eq!(
        a.metrics.windows, b.metrics.windows,
        "window metrics differ"
    );
    assert_eq!(
        a.metrics.vic_engaged_fraction.to_bits(),
        b.metrics.vic_engaged_fraction.to_bits(),
        "VIC engaged fraction {} vs {}",
        a.metrics.vic_engaged_fraction,
        b.metrics.vic_engaged_fraction
    );
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("hil_memory_bus");
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir.join(name)
}

#[test]
fn lockstep_with_the_node_in_a_thread_is_bit_identical_to_the_in_process_run() {
    let sc = scenario(4.0);
    let model = closed_loop::plant_model(&sc).expect("plant");
    let reference = closed_loop::run(&sc, &model, Strategy::Vic, &mut |_| {}).expect("in-process");
    let log_path = scratch("lockstep.candump");
    let mut log = CandumpLog::create(&log_path, "memory").expect("log");
    let (run, node) = hil_run(
        &sc,
        &model,
        &BusRunOptions::lockstep("memory"),
        Some(&mut log),
        None,
    );
    let lines = log.lines();
    log.finish().expect("log closed");

    assert_bit_identical(&reference, &run.result);
    let b = &run.bus;
    let periods =
        closed_loop::preroll_periods(&closed_loop::controller_config(&sc, &model, Strategy::Vic))
            as u64
            + 4000;
    assert_eq!(b.periods, periods, "{b:?}");
    assert_eq!(
        (b.references_accepted, b.references_missing),
        (periods, 0),
        "{b:?}"
    );
    assert_eq!(
        (node.accepted, node.answers, node.missing_periods),
        (periods, periods, 0),
        "{node:?}"
    );
    assert_eq!(b.frames_sent, periods, "{b:?}");
    // Every answer, and the heartbeats sent before the plant's last read.
    assert!(
        b.frames_received >= periods && b.frames_received <= periods + node.heartbeats,
        "{b:?} {node:?}"
    );
    assert_eq!(
        (b.frames_rejected, b.send_errors, b.receive_errors),
        (0, 0, 0),
        "{b:?}"
    );
    assert!(!b.interrupted, "{b:?}");
    assert_eq!(b.mode, Mode::Lockstep);
    assert!(
        b.tick_jitter_us.is_none(),
        "lock-step has no deadlines: {b:?}"
    );
    let rtt = b.round_trip_us.expect("round trips recorded");
    assert!(
        rtt.p50 > 0.0 && rtt.p50 <= rtt.p99 && rtt.p99 <= rtt.max,
        "{rtt:?}"
    );
    // Lock-step bus load is over the simulated span: measurements and references are 8-byte
    // standard frames (135 bits), heartbeats too.
    let bits = 135 * (b.frames_sent + b.frames_received);
    assert_eq!(b.bus_bits, bits, "{b:?}");
    let expected = 100.0 * bits as f64 / (1e6 * periods as f64 * 1e-3);
    assert!(
        (b.bus_load_percent - expected).abs() < 1e-9,
        "load {} vs {expected}",
        b.bus_load_percent
    );
    // The largest applied reference step is the trace's (the first against the initial torque).
    let t = &run.result.trace.torque_ref_nm;
    let trace_max = t
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(
        b.max_torque_ref_step_nm >= trace_max && b.max_torque_ref_step_nm.is_finite(),
        "max step {} vs trace {trace_max}",
        b.max_torque_ref_step_nm
    );

    // The candump log: one line per frame sent or received, each decoded by the protocol
    // decoder with its alive-counter checks, none rejected.
    assert_eq!(lines, b.frames_sent + b.frames_received, "log lines");
    let text = std::fs::read_to_string(&log_path).expect("log file");
    let mut decoder = LogDecoder::new();
    let (mut measurements, mut references, mut heartbeats) = (0u64, 0u64, 0u64);
    for line in text.lines() {
        let frame = protocol::candump::parse_line(line).unwrap_or_else(|e| panic!("{line}: {e}"));
        assert_eq!(frame.interface, "memory", "{line}");
        match decoder.decode_frame(&frame) {
            Ok(Message::Measurement(_)) => measurements += 1,
            Ok(Message::TorqueReference(_)) => references += 1,
            Ok(Message::Heartbeat(_)) => heartbeats += 1,
            Ok(other) => panic!("unexpected {other:?} in {line}"),
            Err(e) => panic!("{line}: rejected {e}"),
        }
    }
    assert_eq!(
        (measurements, references),
        (periods, periods),
        "decoded frames"
    );
    assert_eq!(
        heartbeats,
        b.frames_received - periods,
        "decoded heartbeats"
    );
    assert_eq!(decoder.rejected_total(), 0, "{}", decoder.summary());
}

#[test]
fn realtime_reports_every_bus_figure_consistently() {
    // Pre-roll (about 1.1 s) plus 0.3 s: real time, so this takes about 1.4 s of wall time.
    let sc = scenario(0.3);
    let model = closed_loop::plant_model(&sc).expect("plant");
    let (run, node) = hil_run(&sc, &model, &BusRunOptions::realtime("memory"), None, None);
    let b = &run.bus;
    println!("{b}");
    let periods = b.periods;
    assert!(!b.interrupted, "{b:?}");
    assert_eq!(b.mode, Mode::Realtime);
    assert_eq!(run.result.trace.time_s.len(), 300, "live periods traced");
    assert_eq!(
        b.references_accepted + b.references_missing,
        periods,
        "{b:?}"
    );
    assert!(b.references_accepted > 0, "no reference accepted: {b:?}");
    // One measurement per period, sent or counted as a send error: on a loaded machine the
    // controller thread can fall behind and leave its queue full (the figure is still
    // consistent, which is what this checks).
    assert_eq!(b.frames_sent + b.send_errors, periods, "{b:?}");
    assert!(
        b.frames_received <= node.answers + node.heartbeats
            && b.frames_received >= b.references_accepted,
        "{b:?} {node:?}"
    );
    let jitter = b.tick_jitter_us.expect("tick jitter in real time");
    assert!(
        jitter.p50 <= jitter.p99 && jitter.p99 <= jitter.max,
        "{jitter:?}"
    );
    let rtt = b.round_trip_us.expect("round trips");
    assert!(
        rtt.p50 > 0.0 && rtt.p50 <= rtt.p99 && rtt.p99 <= rtt.max,
        "{rtt:?}"
    );
    assert!(b.deadline_misses <= periods, "{b:?}");
    // Real-time load is over the wall-clock span.
    let expected = 100.0 * b.bus_bits as f64 / (1e6 * b.wall_s);
    assert!(
        (b.bus_load_percent - expected).abs() < 1e-9 * expected.max(1.0),
        "{b:?}"
    );
    assert_eq!(
        b.bus_bits,
        135 * (b.frames_sent + b.frames_received),
        "{b:?}"
    );
    assert!(b.max_torque_ref_step_nm.is_finite(), "{b:?}");
    // The JSON object has every field the interface names.
    let json = serde_json::to_value(b).expect("json");
    for key in [
        "interface",
        "mode",
        "tick_jitter_us",
        "deadline_misses",
        "round_trip_us",
        "bus_load_percent",
        "frames_sent",
        "frames_received",
        "frames_rejected",
        "references_missing",
        "references_accepted",
        "max_torque_ref_step_nm",
    ] {
        assert!(
            json.get(key).is_some_and(|v| !v.is_null()),
            "{key} missing in {json}"
        );
    }
    for key in ["p50", "p99", "max"] {
        assert!(json["tick_jitter_us"][key].is_number(), "{json}");
        assert!(json["round_trip_us"][key].is_number(), "{json}");
    }
    assert_eq!(json["mode"], "realtime");
}

#[test]
fn a_stop_request_ends_the_run_with_what_was_simulated() {
    let sc = scenario(20.0);
    let model = closed_loop::plant_model(&sc).expect("plant");
    let preroll =
        closed_loop::preroll_periods(&closed_loop::controller_config(&sc, &model, Strategy::Vic))
            as u64;
    // Stop once the node has seen the pre-roll and about 3 s of live periods.
    let (run, _) = hil_run(
        &sc,
        &model,
        &BusRunOptions::lockstep("memory"),
        None,
        Some(preroll + 3000),
    );
    let b = &run.bus;
    assert!(b.interrupted, "{b:?}");
    let n = run.result.trace.time_s.len() as u64;
    assert!((3000..20_000).contains(&n), "traced {n} periods");
    assert_eq!(b.periods, preroll + n, "{b:?}");
    // Metrics over the part simulated: the crossing window is clipped to the trace.
    let crossing = run
        .result
        .metrics
        .window("crossing")
        .expect("crossing window");
    let p2p = crossing.lss_torque_knm.whole.stats.peak_to_peak;
    assert!(p2p.is_finite() && p2p > 0.0, "p2p {p2p}");
    // The same first n periods as a full run.
    let mut short = sc.clone();
    short.duration_s = n as f64 * 1e-3;
    let reference = closed_loop::run(&short, &model, Strategy::Vic, &mut |_| {}).expect("run");
    assert_eq!(
        reference.trace.torque_lss_knm.last().map(|x| x.to_bits()),
        run.result.trace.torque_lss_knm.last().map(|x| x.to_bits()),
        "last traced LSS torque"
    );
}

#[test]
fn bus_load_bits_follow_the_stuffing_bound() {
    use embedded_can::{ExtendedId, Frame as _, StandardId};
    let std_id = StandardId::new(0x110).expect("id");
    let ext_id = ExtendedId::new(0x1ABC_DEF0).expect("id");
    let cases = [
        (Frame::new(std_id, &[0; 8]), 135),
        (Frame::new(std_id, &[]), 55),
        (Frame::new(std_id, &[0; 1]), 47 + 8 + (34 + 8 - 1) / 4),
        (Frame::new(ext_id, &[0; 8]), 160),
        (Frame::new_remote(std_id, 8), 55),
    ];
    for (i, (f, bits)) in cases.into_iter().enumerate() {
        let f = f.expect("frame");
        assert_eq!(bus_load::frame_bits(&f), bits, "case {i}: {f:?}");
    }
    let mut load = bus_load::BusLoad::new(500_000);
    let f = Frame::new(std_id, &[0; 8]).expect("frame");
    for _ in 0..1000 {
        load.add(&f);
    }
    assert_eq!((load.frames(), load.bits()), (1000, 135_000));
    assert!(
        (load.percent(1.0) - 27.0).abs() < 1e-12,
        "{}",
        load.percent(1.0)
    );
    assert_eq!(load.percent(0.0).to_bits(), 0.0f64.to_bits(), "zero span");
}

#[test]
fn a_stop_before_the_first_period_gives_an_empty_but_valid_result() {
    let sc = scenario(1.0);
    let model = closed_loop::plant_model(&sc).expect("plant");
    let config = closed_loop::controller_config(&sc, &model, Strategy::Vic);
    let bus = MemoryBus::new(8);
    let mut plant_bus = bus.endpoint();
    let stop = AtomicBool::new(true);
    let run = on_bus::run(
        &sc,
        &model,
        &config,
        &BusRunOptions::realtime("memory"),
        BusRunIo {
            bus: &mut plant_bus,
            log: None,
            stop: &stop,
        },
        &mut |_| {},
    )
    .expect("run");
    assert!(run.bus.interrupted, "{:?}", run.bus);
    assert_eq!(run.bus.periods, 0, "{:?}", run.bus);
    assert!(run.result.trace.time_s.is_empty());
    assert!(
        run.bus.round_trip_us.is_none() && run.bus.tick_jitter_us.is_none(),
        "{:?}",
        run.bus
    );
    // The metrics document still serialises (empty windows give nulls, not a panic).
    let doc = plant_emulator::output::json::metrics_document(
        &sc,
        &[&run.result.metrics],
        std::slice::from_ref(&run.bus),
        &[],
    );
    assert_eq!(doc["bus"]["interrupted"], true, "{doc}");
}
