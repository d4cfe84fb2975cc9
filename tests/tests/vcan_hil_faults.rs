//! The fault matrix: the plant emulator on `vcan0`, `can-fault-proxy` between `vcan0` and
//! `vcan1`, the controller node on `vcan1`, lock step, one fault kind per test. Each test
//! checks the supervisor's and the plant's counters against what the proxy did (its per-id
//! statistics), the safe behaviour, and that the plant never saw a torque-reference step beyond
//! the rate limit × period (+ quantisation).
//!
//! ```text
//! plant-emulator --vcan0-- can-fault-proxy --a vcan0 --b vcan1 [fault] --vcan1-- controller-node
//! ```
//!
//! Faults that lose nothing (delay, duplicates) must leave the lock-step run bit-identical to
//! the fault-free run: its trace CSV is compared byte for byte.
#![cfg(feature = "vcan")]

use std::{
    path::{Path, PathBuf},
    sync::{Mutex, PoisonError},
};

use protocol::Message;
use system_tests::{
    HilError,
    faults::DirectionStats,
    process::Process,
    rig::{self, JsonFile, Rig, id_key},
    vcan,
};

/// The emulator's side of the proxy.
const PLANT_IFACE: &str = "vcan0";
/// The controller node's side.
const NODE_IFACE: &str = "vcan1";

/// The node's missing-after, and the plant's reference timeout, where neither may fire: lock
/// step is slower than real time in the VM, and only a stall this long would look like a
/// loss. The node goes on after the plant's run ends; it is stopped before this passes.
const NO_TIMER_MS: f64 = 5000.0;
/// [`NO_TIMER_MS`] as the emulator's `--reference-timeout-ms`.
const NO_TIMEOUT_MS: &str = "5000";

/// One run of the pair through the proxy.
struct Run {
    /// The emulator's metrics JSON.
    metrics: JsonFile,
    /// The node's statistics.
    node: JsonFile,
    /// The proxy's statistics.
    proxy: JsonFile,
    /// The emulator's candump log, decoded.
    log: Vec<Result<Message, protocol::DecodeError>>,
    /// The emulator's trace CSV.
    trace_csv: String,
    /// The torque-step bound of the configuration.
    bound_nm: f64,
}

impl Run {
    /// A counter of the emulator's bus figures.
    fn bus(&self, field: &str) -> Result<u64, HilError> {
        self.metrics.u64(&format!("/bus/{field}"))
    }

    /// A counter of the proxy for messages `id` in `direction` (`a_to_b`: plant to node).
    fn proxy_by_id(
        &self,
        direction: &str,
        id: protocol::MessageId,
        field: &str,
    ) -> Result<u64, HilError> {
        let pointer = format!("/{direction}/by_id/{}/{field}", id_key(id));
        // An id the proxy never saw has no entry: zero of everything.
        if self.proxy.value.pointer(&pointer).is_none() {
            return Ok(0);
        }
        self.proxy.u64(&pointer)
    }

    /// The checks every run must pass: it completed, the node latched no fault, and the
    /// plant's largest torque-reference step is within the bound.
    fn assert_safe(&self) -> Result<(), HilError> {
        let bus = &self.metrics.value["bus"];
        assert!(!self.metrics.bool("/bus/interrupted")?, "{bus}");
        assert!(!self.node.bool("/fault_latched")?, "{}", self.node.value);
        let step = self.metrics.f64("/bus/max_torque_ref_step_nm")?;
        assert!(
            step <= self.bound_nm,
            "max torque-reference step {step} N·m > rate limit x period + quantisation = {} N·m",
            self.bound_nm
        );
        Ok(())
    }
}

/// Runs the const9 scenario with VIC for `duration_s` through a proxy with `proxy_args`, and
/// checks what every run must pass ([`Run::assert_safe`]).
fn run(
    tag: &str,
    proxy_args: &[&str],
    duration_s: &str,
    reference_timeout_ms: &str,
    missing_after_ms: f64,
) -> Result<Run, HilError> {
    let rig = Rig::new(&format!("hil-faults-{tag}"), "vic")?;
    let node = rig.start_node(NODE_IFACE, Some(missing_after_ms), "node.json")?;
    let proxy_stats = rig.dir.join("proxy.json");
    let mut args = vec!["--a", PLANT_IFACE, "--b", NODE_IFACE];
    args.extend_from_slice(proxy_args);
    let stats_arg = proxy_stats.display().to_string();
    args.extend(["--stats", &stats_arg]);
    let mut proxy = Process::spawn(
        Path::new(env!("CARGO_BIN_EXE_can-fault-proxy")),
        &args,
        "this crate's can-fault-proxy",
    )?;
    proxy.wait_for_prefix("can-fault-proxy: ready", rig::START_TIMEOUT)?;
    let emulator = rig.start_emulator(PLANT_IFACE, duration_s, reference_timeout_ms, &[])?;
    let (_, metrics) = emulator.finish()?;
    proxy.terminate(rig::START_TIMEOUT)?.success()?;
    let node = node.stop()?;
    let trace: PathBuf = rig.out().join("const9_vic.csv");
    let trace_csv = std::fs::read_to_string(&trace).map_err(|e| HilError::Json {
        path: trace.display().to_string(),
        reason: e.to_string(),
    })?;
    let run = Run {
        metrics,
        node,
        proxy: JsonFile::read(&proxy_stats)?,
        log: rig::read_candump(&rig.log())?,
        trace_csv,
        bound_nm: rig.bound_nm,
    };
    run.assert_safe()?;
    Ok(run)
}

/// A 1 s run (after the pre-roll) through a proxy with `proxy_args`, with the plant's
/// reference timeout `reference_timeout_ms` and the node's missing-after out of reach.
fn faulted(tag: &str, proxy_args: &[&str], reference_timeout_ms: &str) -> Result<Run, HilError> {
    run(tag, proxy_args, "1", reference_timeout_ms, NO_TIMER_MS)
}

/// The fault-free run (1 s after the pre-roll) through the proxy, made once per test binary
/// and checked.
fn baseline() -> Result<String, HilError> {
    static BASELINE: Mutex<Option<String>> = Mutex::new(None);
    let mut cached = BASELINE.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(csv) = &*cached {
        return Ok(csv.clone());
    }
    let r = faulted("baseline", &[], NO_TIMEOUT_MS)?;
    let bus = &r.metrics.value["bus"];
    assert_eq!(r.bus("references_missing")?, 0, "{bus}");
    assert_eq!(r.bus("frames_rejected")?, 0, "{bus}");
    assert_eq!(r.node.u64("/rejected_total")?, 0, "{}", r.node.value);
    assert_eq!(
        r.node.u64("/accepted")?,
        r.bus("references_accepted")?,
        "node {} / emulator {bus}",
        r.node.value
    );
    for dir in ["a_to_b", "b_to_a"] {
        for zero in DirectionStats::FAULT_FIELDS {
            assert_eq!(
                r.proxy.u64(&format!("/{dir}/{zero}"))?,
                0,
                "{}",
                r.proxy.value
            );
        }
    }
    *cached = Some(r.trace_csv.clone());
    Ok(r.trace_csv)
}

#[test]
fn without_faults_the_pair_through_the_proxy_misses_nothing() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let csv = baseline()?;
    assert!(
        csv.lines().count() > 100,
        "trace of {} lines",
        csv.lines().count()
    );
    Ok(())
}

#[test]
fn dropped_frames_are_held_over_and_counted_on_both_sides() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let r = faulted("drop", &["--drop", "5", "--seed", "11"], "20")?;
    let bus = &r.metrics.value["bus"];
    let lost_measurements = r.proxy_by_id("a_to_b", protocol::Measurement::ID, "dropped")?;
    let lost_references = r.proxy_by_id("b_to_a", protocol::TorqueReference::ID, "dropped")?;
    assert!(
        lost_measurements > 0 && lost_references > 0,
        "proxy: {}",
        r.proxy.value
    );
    // Each lost measurement and each lost reference is a period without a fresh reference.
    let missing = r.bus("references_missing")?;
    assert!(
        missing >= lost_measurements + lost_references,
        "{missing} periods missing < {lost_measurements} measurements + {lost_references} \
         references dropped: {bus}"
    );
    // The node accepted exactly the measurements that got through (gaps of a few frames are
    // within its sequence check) and rejected nothing.
    assert_eq!(
        r.node.u64("/accepted")?,
        r.proxy_by_id("a_to_b", protocol::Measurement::ID, "forwarded")?,
        "node {} / proxy {}",
        r.node.value,
        r.proxy.value
    );
    assert_eq!(r.node.u64("/rejected_total")?, 0, "{}", r.node.value);
    // The plant's alive-counter check of the references allows no gap: the reference after a
    // lost one is rejected as a counter jump (and the check re-synchronises), so at most one
    // rejection per lost reference.
    let rejected = r.bus("frames_rejected")?;
    assert!(
        rejected <= lost_references,
        "plant rejected {rejected} frames, more than the {lost_references} references lost: {bus}"
    );
    Ok(())
}

#[test]
fn a_delay_changes_nothing_in_lock_step_but_the_round_trip() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let base = baseline()?;
    let r = faulted("delay", &["--delay-ms", "2"], NO_TIMEOUT_MS)?;
    let bus = &r.metrics.value["bus"];
    assert_eq!(r.bus("references_missing")?, 0, "{bus}");
    // Both directions are held 2 ms: no answer can come back sooner than 4 ms.
    let p50 = r.metrics.f64("/bus/round_trip_us/p50")?;
    assert!(
        p50 >= 4000.0,
        "round trip p50 {p50} us through a 2 ms + 2 ms delay"
    );
    assert!(
        r.trace_csv == base,
        "the delayed lock-step trace differs from the fault-free one"
    );
    Ok(())
}

#[test]
fn duplicates_are_rejected_as_repeats_and_change_nothing() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let base = baseline()?;
    let r = faulted(
        "duplicate",
        &["--duplicate", "10", "--seed", "5"],
        NO_TIMEOUT_MS,
    )?;
    let bus = &r.metrics.value["bus"];
    let twice_measurements = r.proxy_by_id("a_to_b", protocol::Measurement::ID, "duplicated")?;
    let twice_references = r.proxy_by_id("b_to_a", protocol::TorqueReference::ID, "duplicated")?;
    assert!(
        twice_measurements > 0 && twice_references > 0,
        "{}",
        r.proxy.value
    );
    // The node's sequence check rejects each repeated measurement, and only those.
    assert_eq!(
        r.node.u64("/rejected/counter_repeat")?,
        twice_measurements,
        "node {} / proxy {}",
        r.node.value,
        r.proxy.value
    );
    assert_eq!(
        r.node.u64("/rejected_total")?,
        twice_measurements,
        "{}",
        r.node.value
    );
    // The plant takes the first copy of a reference; the second is stale or rejected.
    let ignored = r.bus("references_stale")? + r.bus("frames_rejected")?;
    assert!(
        ignored >= twice_references,
        "{ignored} repeated references ignored < {twice_references} duplicated: {bus}"
    );
    assert_eq!(r.bus("references_missing")?, 0, "{bus}");
    assert!(
        r.trace_csv == base,
        "the lock-step trace with duplicates differs from the fault-free one"
    );
    Ok(())
}

#[test]
fn corrupted_frames_are_rejected_by_crc_and_held_over() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let r = faulted("corrupt", &["--corrupt", "5", "--seed", "9"], "20")?;
    let bus = &r.metrics.value["bus"];
    let bad_measurements = r.proxy_by_id("a_to_b", protocol::Measurement::ID, "corrupted")?;
    let bad_references = r.proxy_by_id("b_to_a", protocol::TorqueReference::ID, "corrupted")?;
    let bad_to_node = r.proxy.u64("/a_to_b/corrupted")?;
    let bad_to_plant = r.proxy.u64("/b_to_a/corrupted")?;
    assert!(
        bad_measurements > 0 && bad_references > 0,
        "{}",
        r.proxy.value
    );
    // A single flipped bit anywhere in a frame fails its CRC-8: every corrupted frame that
    // reached the node is rejected as bad_crc, and nothing else is rejected.
    assert_eq!(
        r.node.u64("/rejected/bad_crc")?,
        bad_to_node,
        "node {} / proxy {}",
        r.node.value,
        r.proxy.value
    );
    assert_eq!(
        r.node.u64("/rejected_total")?,
        bad_to_node,
        "{}",
        r.node.value
    );
    // Every corrupted reference reaches a plant that is waiting for it and is rejected. A
    // corrupted heartbeat may be forwarded before the emulator's socket is open (or after its
    // last period) and never be read, so the frames the proxy corrupted towards the plant
    // bound the rejections from above: nothing uncorrupted is rejected. `frames_rejected` also
    // counts stale references (valid answers that arrive after the plant's reference timeout,
    // which a loaded VM produces); they are not decode rejections, so they are taken out.
    let rejected = r.bus("frames_rejected")? - r.bus("references_stale")?;
    assert!(
        (bad_references..=bad_to_plant).contains(&rejected),
        "emulator rejected {rejected} (stale references not counted), expected between the \
         {bad_references} corrupted references and the {bad_to_plant} corrupted frames sent \
         towards it: {bus}"
    );
    let missing = r.bus("references_missing")?;
    assert!(
        missing >= bad_measurements + bad_references,
        "{missing} periods missing < {bad_measurements} + {bad_references} corrupted: {bus}"
    );
    Ok(())
}

#[test]
fn a_silence_puts_the_node_in_comm_loss_and_both_recover() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    // 300 ms of silence from 100 ms after the plant's first frame; the node declares a missing
    // measurement 50 ms late, then runs a comm-loss period every control period.
    let r = run("silence", &["--silence", "100:300"], "2", "20", 50.0)?;
    let bus = &r.metrics.value["bus"];
    let node = &r.node.value;
    assert!(r.proxy.u64("/a_to_b/silenced")? > 0, "{}", r.proxy.value);
    assert!(r.proxy.u64("/b_to_a/silenced")? > 0, "{}", r.proxy.value);
    assert!(r.bus("references_missing")? > 0, "{bus}");
    // The supervisor saw the loss: timer periods, comm-loss periods...
    assert!(r.node.u64("/periods_missing")? > 0, "{node}");
    assert!(r.node.u64("/comm_loss_periods")? > 0, "{node}");

    // The references that reached the plant flagged comm loss at first after the silence (the
    // node needs some valid measurements to recover), and all of those carried no
    // compensating torque (the safe behaviour: τ_comp = 0, the torque law held).
    let comm_loss: Vec<&protocol::TorqueReference> = r
        .log
        .iter()
        .filter_map(|m| match m {
            Ok(Message::TorqueReference(t)) if t.status.comm_loss => Some(t),
            _ => None,
        })
        .collect();
    assert!(
        !comm_loss.is_empty(),
        "no comm-loss reference reached the plant: {bus}"
    );
    let with_comp: Vec<i16> = comm_loss
        .iter()
        .map(|t| t.torque_comp_raw)
        .filter(|c| *c != 0)
        .collect();
    assert!(
        with_comp.is_empty(),
        "comm-loss references with tau_comp != 0 (raw): {with_comp:?}"
    );
    // Recovered: the last second of measurements each answered, none in comm loss any more
    // (the node itself falls back into comm loss once the plant's run is over).
    let answered = rig::answered_among_last(&r.log, 1000);
    assert_eq!(
        answered, 1000,
        "of the last 1000 measurements {answered} were answered"
    );
    let refs: Vec<&protocol::TorqueReference> = r
        .log
        .iter()
        .filter_map(|m| match m {
            Ok(Message::TorqueReference(t)) => Some(t),
            _ => None,
        })
        .collect();
    let tail = &refs[refs.len().saturating_sub(1000)..];
    let still = tail.iter().filter(|t| t.status.comm_loss).count();
    assert_eq!(
        still, 0,
        "{still} of the last 1000 references still flag comm loss"
    );
    Ok(())
}
