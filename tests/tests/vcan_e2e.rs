//! End to end over SocketCAN: the paper's constant-wind resonance crossing (const9: 9 m/s from
//! 22.1 rpm through the 6P resonance) with the VIC, as two processes on `vcan0`:
//!
//! ```text
//! plant-emulator controller-config const9.toml --controller vic -o ctrl.toml
//! controller-node --can vcan0 --config ctrl.toml --missing-after-ms 10000 --stats node.json
//! plant-emulator run const9.toml --controller vic --can vcan0 --mode lockstep --duration 8 \
//!     --candump-log bus.candump --out DIR
//! ```
//!
//! - lock-step: the metrics JSON agrees **bit for bit** (tolerance zero) with the in-process
//!   run of the same scenario, both as the same `plant-emulator` binary runs it (every window
//!   metric, the VIC fraction, the 100 Hz trace CSV byte for byte) and as computed here through
//!   the library. Both runs apply exactly the same
//!   reference sequence: the node is the same `controller::Node` fed the same measurement
//!   frames (`Node::period`, the period ended by each measurement), and the plant side is the same
//!   `PlantLoop`. The node's comm-loss timer is set to 10 s so that no stall of the slow VM
//!   can make it run a period without measurement, which the in-process run never does.
//!   The duration is cut to 8 s to keep the VM time short (about 6 ms per period there).
//! - the emulator's candump log decodes frame for frame with the protocol decoder;
//! - real time (2 s after the pre-roll, default node timer): every bus figure is present and
//!   consistent with the counts; no wall-clock threshold is asserted.
#![cfg(feature = "vcan")]

use controller::Strategy;
use plant_emulator::{closed_loop, scenario::Scenario};
use protocol::Message;
use system_tests::{
    HilError,
    bins::Binary,
    process::Process,
    rig::{self, ControllerNode, JsonFile, Rig},
    scratch, vcan,
};

/// Simulated seconds of the lock-step run: the first 8 s of the crossing window (its largest
/// 6P response is 3-20 s in). The TCG VM (no KVM) takes about 6 ms of wall time per control
/// period in lock step, so 11 000 periods (with the pre-roll) keep this test near one minute.
const LOCKSTEP_S: f64 = 8.0;

/// Simulated seconds of the real-time run (after the pre-roll).
const REALTIME_S: f64 = 2.0;

/// The node's missing-after in lock step: far longer than any stall of the VM.
const NO_TIMER_MS: f64 = 10_000.0;

/// The const9 scenario shortened to `duration_s`, as the emulator's `--duration` makes it.
fn const9(duration_s: f64) -> Scenario {
    let mut s = Scenario::from_toml_file(rig::scenario("const9")).expect("const9.toml");
    s.duration_s = duration_s;
    s
}

/// Periods of a run of `duration_s` including the controller's pre-roll.
fn periods(sc: &Scenario) -> u64 {
    let model = closed_loop::plant_model(sc).expect("plant");
    let config = closed_loop::controller_config(sc, &model, Strategy::Vic);
    (closed_loop::preroll_periods(&config) as f64 + sc.duration_s * 1000.0).round() as u64
}

/// One run of the pair on vcan0: the emulator's metrics, the node's statistics, the decoded
/// candump log and the trace CSV.
struct PairRun {
    metrics: JsonFile,
    node: JsonFile,
    log: Vec<Result<Message, protocol::DecodeError>>,
    trace_csv: String,
    bound_nm: f64,
}

fn run_pair(
    tag: &str,
    mode: &str,
    duration_s: f64,
    missing_after_ms: Option<f64>,
) -> Result<PairRun, HilError> {
    let iface = vcan::iface();
    let rig = Rig::new(&format!("e2e-{tag}"), "vic")?;
    // The file the node reads is exactly the configuration of the in-process run.
    let sc = const9(duration_s);
    let model = closed_loop::plant_model(&sc).expect("plant");
    assert_eq!(
        rig.config,
        closed_loop::controller_config(&sc, &model, Strategy::Vic),
        "controller-config wrote another configuration"
    );
    let node = rig.start_node(&iface, missing_after_ms, "node.json")?;
    let emulator = rig.start_emulator_in(&iface, mode, &duration_s.to_string(), &[])?;
    let (_, metrics) = emulator.finish()?;
    let node = node.stop()?;
    let trace = rig.out().join("const9_vic.csv");
    let trace_csv = std::fs::read_to_string(&trace).map_err(|e| HilError::Json {
        path: trace.display().to_string(),
        reason: e.to_string(),
    })?;
    Ok(PairRun {
        metrics,
        node,
        log: rig::read_candump(&rig.log())?,
        trace_csv,
        bound_nm: rig.bound_nm,
    })
}

/// Walks two JSON documents of the same shape and keeps the largest relative difference of
/// their numbers (and where it is) in `worst`; a shape or non-number mismatch is infinite.
fn compare_numbers(
    a: &serde_json::Value,
    b: &serde_json::Value,
    at: &str,
    worst: &mut (f64, String),
) {
    use serde_json::Value;
    fn note(worst: &mut (f64, String), d: f64, at: &str) {
        if d > worst.0 || (d.is_nan() && !worst.0.is_nan()) {
            *worst = (d, at.to_owned());
        }
    }
    match (a, b) {
        (Value::Object(x), Value::Object(y)) if x.len() == y.len() => {
            for (k, v) in x {
                match y.get(k) {
                    Some(w) => compare_numbers(v, w, &format!("{at}/{k}"), worst),
                    None => note(worst, f64::INFINITY, &format!("{at}/{k}")),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                compare_numbers(v, w, &format!("{at}/{i}"), worst);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (
                x.as_f64().unwrap_or(f64::NAN),
                y.as_f64().unwrap_or(f64::NAN),
            );
            let d = if x.to_bits() == y.to_bits() {
                0.0
            } else {
                (x - y).abs() / x.abs().max(y.abs())
            };
            note(worst, d, at);
        }
        _ if a == b => {}
        _ => note(worst, f64::INFINITY, at),
    }
}

/// The message counts of a decoded log: (measurements, torque references, heartbeats, fault
/// reports and period timings, rejected frames).
fn census(log: &[Result<Message, protocol::DecodeError>]) -> (u64, u64, u64, u64) {
    let mut c = (0, 0, 0, 0);
    for m in log {
        match m {
            Ok(Message::Measurement(_)) => c.0 += 1,
            Ok(Message::TorqueReference(_)) => c.1 += 1,
            Ok(Message::Heartbeat(_) | Message::FaultReport(_) | Message::PeriodTiming(_)) => {
                c.2 += 1;
            }
            Err(_) => c.3 += 1,
        }
    }
    c
}

#[test]
fn lockstep_pair_on_vcan_is_bit_identical_to_the_in_process_run() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let r = run_pair("lockstep", "lockstep", LOCKSTEP_S, Some(NO_TIMER_MS))?;
    let bus = &r.metrics.value["bus"];
    println!("lock-step bus figures: {bus}");

    // 1. The in-process run of the same scenario by the same plant-emulator binary: bit
    //    for bit (every window metric, the VIC fraction, the trace CSV byte for byte).
    let dir = scratch::fresh_dir("e2e-reference")?;
    let emulator = rig::binary(Binary::PlantEmulator)?;
    let duration_arg = LOCKSTEP_S.to_string();
    let inproc_out = dir.join("inproc");
    let scenario_path = rig::scenario("const9");
    let args: [&std::ffi::OsStr; 9] = [
        "run".as_ref(),
        scenario_path.as_os_str(),
        "--controller".as_ref(),
        "vic".as_ref(),
        "--duration".as_ref(),
        duration_arg.as_ref(),
        "--no-plots".as_ref(),
        "--out".as_ref(),
        inproc_out.as_os_str(),
    ];
    Process::spawn(&emulator, args, "plant-emulator")?
        .wait(rig::RUN_TIMEOUT)?
        .success()?;
    let inproc = JsonFile::read(&inproc_out.join("metrics.json"))?;
    let got_windows = &r.metrics.value["runs"][0]["windows"];
    let same_binary = &inproc.value["runs"][0]["windows"];
    assert_eq!(
        got_windows, same_binary,
        "window metrics differ from the same binary's in-process run:\nvcan: {got_windows}\nin-process: {same_binary}"
    );
    assert_eq!(
        r.metrics.value["runs"][0]["vic_engaged_fraction"],
        inproc.value["runs"][0]["vic_engaged_fraction"],
        "VIC engaged fraction"
    );
    let expected_csv =
        std::fs::read_to_string(inproc_out.join("const9_vic.csv")).expect("in-process CSV");
    if let Some((i, (a, b))) = r
        .trace_csv
        .lines()
        .zip(expected_csv.lines())
        .enumerate()
        .find(|(_, (a, b))| a != b)
    {
        panic!("trace CSV line {i} differs:\nvcan:       {a}\nin-process: {b}");
    }
    assert_eq!(
        r.trace_csv.lines().count(),
        expected_csv.lines().count(),
        "CSV lengths"
    );

    // 2. The in-process run computed here through the library (this test binary is another
    //    compilation of the same code: test profile vs the release binary with thin LTO):
    //    exact too (measured in the TCG VM: largest difference 0). This needs serde_json's
    //    `float_roundtrip` parser for reading the metrics JSON: the default one read the LSS
    //    torque minimum 1 ulp off (123.86256956975625 for ...623).
    let sc = const9(LOCKSTEP_S);
    let model = closed_loop::plant_model(&sc).expect("plant");
    let reference =
        closed_loop::run(&sc, &model, Strategy::Vic, &mut |_| {}).expect("in-process run");
    let expected_windows = serde_json::to_value(&reference.metrics.windows).expect("json");
    let mut worst = (0.0_f64, String::new());
    compare_numbers(got_windows, &expected_windows, "", &mut worst);
    assert!(
        worst.0.to_bits() == 0.0_f64.to_bits(),
        "largest relative difference {:e} at {} (vcan vs library in-process run)",
        worst.0,
        worst.1
    );
    println!(
        "vcan vs library in-process run: largest relative difference {:e} at {}",
        worst.0, worst.1
    );
    let fraction = r.metrics.f64("/runs/0/vic_engaged_fraction")?;
    assert!(
        fraction.to_bits() == reference.metrics.vic_engaged_fraction.to_bits(),
        "VIC engaged fraction {fraction} vs {}",
        reference.metrics.vic_engaged_fraction
    );

    // Every period's reference came back in time, none was lost or rejected, and the node
    // never ran its comm-loss path.
    let n = periods(&sc);
    assert_eq!(r.metrics.str("/bus/mode")?, "lockstep", "{bus}");
    assert_eq!(r.metrics.u64("/bus/periods")?, n, "{bus}");
    assert_eq!(r.metrics.u64("/bus/references_accepted")?, n, "{bus}");
    assert_eq!(r.metrics.u64("/bus/references_missing")?, 0, "{bus}");
    assert_eq!(r.metrics.u64("/bus/frames_rejected")?, 0, "{bus}");
    assert_eq!(r.metrics.u64("/bus/frames_sent")?, n, "{bus}");
    assert!(!r.metrics.bool("/bus/interrupted")?, "{bus}");
    assert_eq!(r.node.u64("/accepted")?, n, "{}", r.node.value);
    assert_eq!(r.node.u64("/rejected_total")?, 0, "{}", r.node.value);
    assert_eq!(r.node.u64("/comm_loss_periods")?, 0, "{}", r.node.value);
    let step = r.metrics.f64("/bus/max_torque_ref_step_nm")?;
    assert!(
        step <= r.bound_nm,
        "max applied torque step {step} N·m > bound {} N·m",
        r.bound_nm
    );
    assert!(
        r.metrics.value["bus"]["tick_jitter_us"].is_null(),
        "lock-step has no ticks: {bus}"
    );
    let rtt_max = r.metrics.f64("/bus/round_trip_us/max")?;
    let rtt_p50 = r.metrics.f64("/bus/round_trip_us/p50")?;
    assert!(rtt_p50 > 0.0 && rtt_p50 <= rtt_max, "{bus}");

    // The emulator's candump log: every frame it sent or received, each decoded.
    let (measurements, references, others, rejected) = census(&r.log);
    assert_eq!(
        (measurements, references, rejected),
        (n, n, 0),
        "log census"
    );
    assert_eq!(
        measurements + references + others,
        r.metrics.u64("/bus/frames_sent")? + r.metrics.u64("/bus/frames_received")?,
        "log lines vs frames: {bus}"
    );
    // The node's period cost on the bus: a PeriodTiming (ns) after each periodic heartbeat,
    // its worst the running maximum of the recent figures, and a real cost (not 0).
    let timings: Vec<protocol::PeriodTiming> = r
        .log
        .iter()
        .filter_map(|m| match m {
            Ok(Message::PeriodTiming(t)) if t.node == protocol::NodeId::CONTROLLER => Some(*t),
            _ => None,
        })
        .collect();
    println!(
        "controller-node period cost (ns, worst since start) over {} reports: last {:?}",
        timings.len(),
        timings.last()
    );
    assert!(timings.len() > 10, "timings: {timings:?}");
    let mut running = 0;
    for t in &timings {
        assert_eq!(t.unit, protocol::CostUnit::Nanoseconds, "{t:?}");
        running = running.max(t.recent);
        assert_eq!(t.worst, running, "{timings:?}");
    }
    assert!(running > 0, "{timings:?}");
    // The node also reported before the emulator listened: the log holds at most its count.
    assert!(
        timings.len() as u64 <= r.node.u64("/timings_sent")?,
        "timings in the log vs the node's count"
    );
    Ok(())
}

#[test]
fn realtime_pair_on_vcan_reports_sane_bus_figures() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let r = run_pair("realtime", "realtime", REALTIME_S, None)?;
    let bus = &r.metrics.value["bus"];
    println!("real-time bus figures: {bus}");
    let n = periods(&const9(REALTIME_S));
    assert_eq!(r.metrics.str("/bus/mode")?, "realtime", "{bus}");
    assert!(!r.metrics.bool("/bus/interrupted")?, "{bus}");
    assert_eq!(r.metrics.u64("/bus/periods")?, n, "{bus}");
    assert_eq!(r.metrics.u64("/bus/frames_sent")?, n, "{bus}");
    let accepted = r.metrics.u64("/bus/references_accepted")?;
    let missing = r.metrics.u64("/bus/references_missing")?;
    assert_eq!(accepted + missing, n, "{bus}");
    assert!(accepted > 0, "no reference in time: {bus}");
    // Every frame the emulator saw is counted once in the bits of the load.
    let frames = r.metrics.u64("/bus/frames_sent")? + r.metrics.u64("/bus/frames_received")?;
    assert_eq!(
        r.metrics.u64("/bus/bus_bits")?,
        135 * frames,
        "8-byte frames, {bus}"
    );
    let load = r.metrics.f64("/bus/bus_load_percent")?;
    let wall = r.metrics.f64("/bus/wall_s")?;
    let expected = 100.0 * (135 * frames) as f64 / (1e6 * wall);
    assert!(
        (load - expected).abs() <= 1e-9 * expected,
        "load {load} vs {expected}: {bus}"
    );
    assert!(load > 0.0 && load < 100.0, "{bus}");
    for what in ["tick_jitter_us", "round_trip_us"] {
        let p50 = r.metrics.f64(&format!("/bus/{what}/p50"))?;
        let p99 = r.metrics.f64(&format!("/bus/{what}/p99"))?;
        let max = r.metrics.f64(&format!("/bus/{what}/max"))?;
        assert!(0.0 <= p50 && p50 <= p99 && p99 <= max, "{what}: {bus}");
    }
    assert!(r.metrics.u64("/bus/deadline_misses")? <= n, "{bus}");
    // A held reference followed by a fresh one may step by more than one period's rate
    // limit (the fault tests bound it); here only that the figure is there.
    let step = r.metrics.f64("/bus/max_torque_ref_step_nm")?;
    assert!(step.is_finite() && step >= 0.0, "{bus}");
    let (measurements, _, _, rejected) = census(&r.log);
    assert_eq!((measurements, rejected), (n, 0), "log census");
    assert_eq!(r.node.u64("/rejected_total")?, 0, "{}", r.node.value);
    Ok(())
}

/// The emulator's candump log while it is being written (`FILE.tmp`, renamed at the end).
fn log_in_progress(log: &std::path::Path) -> std::path::PathBuf {
    let mut p = log.as_os_str().to_owned();
    p.push(".tmp");
    p.into()
}

#[test]
fn sigint_leaves_complete_outputs_of_what_was_simulated() -> Result<(), HilError> {
    use nix::{sys::signal, unistd::Pid};
    use std::time::{Duration, Instant};

    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    let dir = scratch::fresh_dir("e2e-sigint")?;
    let scenario = rig::scenario("const9");
    let config_path = dir.join("ctrl.toml");
    rig::controller_config(&scenario, "vic", &config_path)?;
    let node = ControllerNode::start(
        &iface,
        &config_path,
        Some(NO_TIMER_MS),
        &dir.join("node.json"),
    )?;
    let log = dir.join("bus.candump");
    let out = dir.join("out");
    let emulator = rig::binary(Binary::PlantEmulator)?;
    let args: Vec<String> = vec![
        "run".into(),
        scenario.display().to_string(),
        "--can".into(),
        iface.clone(),
        "--mode".into(),
        "lockstep".into(),
        "--candump-log".into(),
        log.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--no-plots".into(),
    ];
    let mut process = Process::spawn(&emulator, args, "plant-emulator")?;
    process.wait_for_prefix(
        &format!("plant-emulator: running on {iface}"),
        rig::START_TIMEOUT,
    )?;
    // Wait until the run is past the pre-roll (its log holds 2 lines of at least 40 bytes per
    // period, written in 8 KiB blocks), then interrupt it as Ctrl-C does.
    let sc = const9(60.0);
    let preroll = periods(&sc) - 60_000;
    let past_preroll = (preroll + 500) * 2 * 40;
    let waited = Instant::now();
    while std::fs::metadata(log_in_progress(&log)).map_or(0, |m| m.len()) < past_preroll {
        assert!(
            waited.elapsed() < rig::RUN_TIMEOUT,
            "the run never got past its pre-roll; stderr: {}",
            process.stderr_so_far()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let pid = Pid::from_raw(i32::try_from(process.pid()).expect("pid"));
    signal::kill(pid, signal::Signal::SIGINT).expect("SIGINT");
    let exit = process.wait(rig::START_TIMEOUT)?.success()?;
    let _ = node.stop()?;

    // Complete files: the metrics JSON parses and says where the run stopped, the CSV holds
    // every 10th traced period, no temporary file is left, the log decodes.
    let metrics = JsonFile::read(&out.join("metrics.json"))?;
    let bus = &metrics.value["bus"];
    assert!(metrics.bool("/bus/interrupted")?, "{bus}");
    let periods_run = metrics.u64("/bus/periods")?;
    assert!(
        periods_run > preroll && periods_run < preroll + 60_000,
        "{bus}"
    );
    let live = periods_run - preroll;
    let csv = std::fs::read_to_string(out.join("const9_vic.csv")).expect("trace CSV");
    assert_eq!(
        csv.lines().count() as u64,
        1 + live.div_ceil(10),
        "CSV rows for {live} periods"
    );
    assert!(
        exit.stdout.iter().any(|l| l.contains("interrupted")),
        "stdout: {:?}",
        exit.stdout
    );
    for f in [
        out.join("metrics.json.tmp"),
        out.join("const9_vic.csv.tmp"),
        log_in_progress(&log),
    ] {
        assert!(!f.exists(), "{} left behind", f.display());
    }
    let decoded = rig::read_candump(&log)?;
    let (measurements, _, _, rejected) = census(&decoded);
    assert_eq!((measurements, rejected), (periods_run, 0), "log census");
    assert!(
        metrics.f64("/runs/0/windows/0/lss_torque_knm/whole/stats/peak_to_peak")? > 0.0,
        "{}",
        metrics.value["runs"]
    );
    Ok(())
}
