//! Malformed frames put on the bus with can-utils' `cansend` while the plant emulator and the
//! controller node run their lock-step loop on `vcan0`: each is rejected and counted by the
//! receiver it was meant for (node statistics, emulator bus figures), and the loop does not
//! miss a single period.
#![cfg(feature = "vcan")]

use embedded_can::Frame as _;
use protocol::{Measurement, Message, TorqueReference};
use system_tests::{
    HilError,
    rig::{self, Rig},
    vcan::{self, ClassicFrame},
};

/// The bus of the pair.
const IFACE: &str = "vcan0";

/// `frame` with its last (CRC) byte inverted, in `cansend` notation.
fn with_bad_crc(message: &Message) -> Result<String, HilError> {
    let frame = vcan::frame_of(message)?;
    let mut data = frame.data().to_vec();
    if let Some(crc) = data.last_mut() {
        *crc = !*crc;
    }
    let bad = ClassicFrame::new(frame.id(), &data)
        .ok_or_else(|| HilError::Frame(format!("{} bytes", data.len())))?;
    Ok(vcan::frame_spec(&bad))
}

#[test]
fn malformed_frames_during_a_run_are_rejected_counted_and_the_loop_keeps_running()
-> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let rig = Rig::new("hil-malformed", "vic")?;
    let bound = rig.bound_nm;
    // Long timeouts on both sides: the node always answers here, so neither its comm-loss
    // timer nor the plant's reference timeout may fire, even when the VM stalls.
    let node = rig.start_node(IFACE, Some(5000.0), "node.json")?;
    let mut monitor = vcan::open(IFACE)?;
    let log = rig.log();
    let emulator = rig.start_emulator(IFACE, "1", "5000", &[])?;
    // Mid-run: 300 periods into the traced second, after the controller's pre-roll.
    let preroll = rig.preroll;
    vcan::wait_for_count(&mut monitor, 0x110, preroll + 300, rig::START_TIMEOUT)?;
    vcan::cansend(IFACE, "110#DEADBEEF")?;
    let measurement = Message::Measurement(Measurement::from_si(77, 146.6, 1.8, 2400.0));
    vcan::cansend(IFACE, &with_bad_crc(&measurement)?)?;
    let reference = Message::TorqueReference(TorqueReference {
        echo_seq: 77,
        torque_ref_raw: 4800,
        torque_comp_raw: 0,
        status: protocol::Status::default(),
        alive: protocol::AliveCounter::ZERO,
    });
    vcan::cansend(IFACE, &with_bad_crc(&reference)?)?;
    drop(monitor);

    let (_, metrics) = emulator.finish()?;
    let stats = node.stop()?;

    // The node decodes every frame on its bus: the short measurement is wrong_length, the
    // measurement and the reference with an inverted CRC are bad_crc, and nothing else.
    assert_eq!(stats.u64("/rejected/wrong_length")?, 1, "{}", stats.value);
    assert_eq!(stats.u64("/rejected/bad_crc")?, 2, "{}", stats.value);
    assert_eq!(stats.u64("/rejected_total")?, 3, "{}", stats.value);
    assert!(!stats.bool("/fault_latched")?, "{}", stats.value);
    // The emulator: the bad-CRC reference (and the two measurement-id frames, if it decodes
    // frames of its own id) rejected; no period without its reference.
    let rejected = metrics.u64("/bus/frames_rejected")?;
    assert!(
        (1..=3).contains(&rejected),
        "emulator rejected {rejected} frames"
    );
    assert_eq!(
        metrics.u64("/bus/references_missing")?,
        0,
        "{}",
        metrics.value["bus"]
    );
    assert!(
        !metrics.bool("/bus/interrupted")?,
        "{}",
        metrics.value["bus"]
    );
    let periods = metrics.u64("/bus/periods")?;
    assert!(periods >= 1000, "1 s at 1 kHz ran {periods} periods");
    // Every measurement the node accepted was a real one, and its answer reached the plant.
    assert_eq!(
        stats.u64("/accepted")?,
        metrics.u64("/bus/references_accepted")?,
        "node {} / emulator {}",
        stats.value,
        metrics.value["bus"]
    );
    let step = metrics.f64("/bus/max_torque_ref_step_nm")?;
    assert!(
        step <= bound,
        "max torque-reference step {step} N·m > bound {bound} N·m"
    );
    // The emulator's own log saw the malformed frames (they were on its bus) and they decode
    // as rejected there too.
    let frames = rig::read_candump(&log)?;
    let bad = frames.iter().filter(|f| f.is_err()).count();
    assert!(bad >= 1, "no rejected frame in the emulator's candump log");
    Ok(())
}
