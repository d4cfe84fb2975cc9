//! Comm loss by a dead controller: mid-run the controller node is killed with SIGKILL (no
//! clean shutdown, as a crashed board), the plant holds its last torque reference and counts
//! every period without one, then a new node process is started on the same bus: it takes over
//! bumplessly (its rate limit starts from the measured torque), so the plant never sees a
//! torque-reference step beyond the rate limit × period (+ the wire quantisation), and it
//! answers every measurement to the end of the run.
#![cfg(feature = "vcan")]

use system_tests::{
    HilError,
    rig::{self, Rig},
    vcan,
};

/// The bus of the pair.
const IFACE: &str = "vcan0";

/// Measurements after the controller's pre-roll before the kill: 0.5 s into the 2 s run.
const KILL_AFTER: usize = 500;

/// Measurements the plant sends into the void before the node is restarted.
const GONE_PERIODS: usize = 50;

/// Measurements the restarted node must answer back to back at the end of the run.
const ANSWERED_TAIL: usize = 1000;

#[test]
fn a_killed_node_is_held_over_and_a_restarted_one_takes_over_bumplessly() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let rig = Rig::new("hil-restart", "vic")?;
    let bound = rig.bound_nm;
    let first = rig.start_node(IFACE, Some(500.0), "node-1.json")?;
    let mut monitor = vcan::open(IFACE)?;
    let log = rig.log();
    // A short reference timeout: each period without a node costs that much wall time.
    let emulator = rig.start_emulator(IFACE, "2", "20", &[])?;
    let preroll = rig.preroll;
    vcan::wait_for_count(
        &mut monitor,
        0x110,
        preroll + KILL_AFTER,
        rig::START_TIMEOUT,
    )?;
    let killed = first.kill()?;
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&killed.status),
        Some(9),
        "{killed:?}"
    );
    // Periods that certainly found no node: counted after its exit was reaped.
    vcan::wait_for_count(&mut monitor, 0x110, GONE_PERIODS, rig::START_TIMEOUT)?;
    let second = rig.start_node(IFACE, Some(500.0), "node-2.json")?;
    drop(monitor);
    let (_, metrics) = emulator.finish()?;
    let stats = second.stop()?;
    let bus = &metrics.value["bus"];

    let missing = metrics.u64("/bus/references_missing")?;
    assert!(
        missing >= GONE_PERIODS as u64,
        "{missing} periods counted missing, but {GONE_PERIODS} measurements went out with no node: {bus}"
    );
    assert!(!metrics.bool("/bus/interrupted")?, "{bus}");
    let step = metrics.f64("/bus/max_torque_ref_step_nm")?;
    assert!(
        step <= bound,
        "max torque-reference step {step} N·m over the kill and restart > rate limit x period + \
         quantisation = {bound} N·m"
    );
    // The restarted node controlled the rest of the run.
    let accepted = stats.u64("/accepted")?;
    assert!(
        accepted >= ANSWERED_TAIL as u64,
        "restarted node accepted {accepted}: {}",
        stats.value
    );
    assert_eq!(stats.u64("/rejected_total")?, 0, "{}", stats.value);
    assert!(!stats.bool("/fault_latched")?, "{}", stats.value);
    let frames = rig::read_candump(&log)?;
    let answered = rig::answered_among_last(&frames, ANSWERED_TAIL);
    assert_eq!(
        answered, ANSWERED_TAIL,
        "of the last {ANSWERED_TAIL} measurements only {answered} were answered after the restart"
    );
    Ok(())
}
