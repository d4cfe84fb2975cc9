//! The flashed artifact on real SocketCAN: the `qemu-slcan` Cortex-M4F image under QEMU,
//! attached by Linux's `slcand` as `slcan0` (the kernel's slcan driver, as for a USB-CAN
//! adapter), and the unchanged `plant-emulator run const9 --controller vic --can slcan0 --mode
//! lockstep` against it. The trace CSV and the run's metrics must be bit-identical to the
//! in-process run, no frame rejected on either side, and the image must have run exactly the
//! emulator's periods.
//!
//! QEMU runs inside the TCG VM of `cargo xtask hil` here (emulation inside emulation), about
//! 30 ms per period, so the window is short: [`DURATION_S`] after the pre-roll.
#![cfg(feature = "vcan")]

use system_tests::{
    HilError,
    bins::Binary,
    process::Process,
    rig::{self, JsonFile, Rig},
    slcand::SlcanImage,
};

/// The interface `slcand` creates.
const IFACE: &str = "slcan0";

/// Simulated seconds after the controller's pre-roll (which adds its own periods): 0.3 s is
/// 3300 periods with const9's 3 s pre-roll, about 100 s in the VM.
const DURATION_S: &str = "0.3";

/// Generous reference time-out, ms: in the VM a round trip took up to 214 ms; a reference
/// later than this would count as missing and break the bit-identity.
const REFERENCE_TIMEOUT_MS: &str = "5000";

/// The image sends a heartbeat every this many periods (`firmware::board`).
const HEARTBEAT_PERIODS: u64 = 100;

#[test]
fn the_image_behind_slcand_is_bit_identical_to_the_in_process_run() -> Result<(), HilError> {
    let rig = Rig::new("slcand-fil", "vic")?;
    let image = SlcanImage::start(IFACE)?;
    println!("slcand attached {} as {}", image.pty, image.iface);
    let emulator = rig.start_emulator(IFACE, DURATION_S, REFERENCE_TIMEOUT_MS, &[])?;
    let (_, metrics) = emulator.finish()?;
    let (figures, _) = image.stop()?;
    let bus = &metrics.value["bus"];
    println!("bus figures: {bus}");
    println!("image figures: {:?}", figures.0);

    let duration_s: f64 = DURATION_S.parse().expect("duration");
    let n = rig.preroll as u64 + (duration_s * f64::from(rig.config.control_rate_hz)) as u64;
    let wall_s = metrics.f64("/bus/wall_s")?;
    println!(
        "slcand_fil: {n} periods in {wall_s:.1} s wall: {:.4} simulated s per wall s \
         ({:.4} counting the pre-roll)",
        duration_s / wall_s,
        n as f64 / f64::from(rig.config.control_rate_hz) / wall_s
    );

    // Every period answered in time over slcan0, nothing rejected or lost on the way.
    assert_eq!(metrics.str("/bus/interface")?, IFACE, "{bus}");
    assert_eq!(metrics.str("/bus/mode")?, "lockstep", "{bus}");
    assert!(!metrics.bool("/bus/interrupted")?, "{bus}");
    for (field, want) in [
        ("periods", n),
        ("frames_sent", n),
        ("references_accepted", n),
        ("references_missing", 0),
        ("references_stale", 0),
        ("frames_rejected", 0),
        ("send_errors", 0),
        ("receive_errors", 0),
    ] {
        assert_eq!(
            metrics.u64(&format!("/bus/{field}"))?,
            want,
            "{field}: {bus}"
        );
    }
    let step = metrics.f64("/bus/max_torque_ref_step_nm")?;
    assert!(
        step <= rig.bound_nm,
        "max torque step {step} N·m > {} N·m",
        rig.bound_nm
    );

    // The image's own count: one period per measurement, every one accepted, no line refused
    // (slcand's `C`, `S8`, `O` and `C` included), no frame it ignored.
    for (figure, want) in [
        ("fil.periods", n),
        ("fil.accepted", n),
        ("fil.rejected_frames", 0),
        ("fil.refused_lines", 0),
        ("fil.ignored_frames", 0),
    ] {
        assert_eq!(figures.get(figure)?, want, "{figure}: {:?}", figures.0);
    }

    // The emulator's candump log of slcan0: n measurements, n references, the image's
    // heartbeats, each followed by its period timing (one per 100 periods, the last one
    // possibly after the emulator stopped reading) and nothing that does not decode.
    let log = rig::read_candump(&rig.log())?;
    let (mut measurements, mut references, mut heartbeats, mut other) = (0, 0, 0, 0);
    let mut timings = Vec::new();
    for m in &log {
        match m {
            Ok(protocol::Message::Measurement(_)) => measurements += 1,
            Ok(protocol::Message::TorqueReference(_)) => references += 1,
            Ok(protocol::Message::Heartbeat(_)) => heartbeats += 1,
            Ok(protocol::Message::PeriodTiming(t)) => timings.push(*t),
            _ => other += 1,
        }
    }
    assert_eq!((measurements, references, other), (n, n, 0), "log census");
    assert!(
        (n / HEARTBEAT_PERIODS - 1..=n / HEARTBEAT_PERIODS).contains(&heartbeats),
        "{heartbeats} heartbeats in {n} periods"
    );
    assert_eq!(
        timings.len() as u64,
        heartbeats,
        "one period timing per heartbeat"
    );
    assert_eq!(
        measurements + references + heartbeats + heartbeats,
        metrics.u64("/bus/frames_sent")? + metrics.u64("/bus/frames_received")?,
        "log lines vs frames: {bus}"
    );
    // The board's timing as the bus shows it: instructions under QEMU, each report's worst the
    // largest of the recent figures so far, and never above the worst the image reports at
    // the end over semihosting.
    let image_worst = figures.get("fil.step.worst_instructions")?;
    let mut worst_so_far = 0;
    for t in &timings {
        assert_eq!(t.unit, protocol::CostUnit::Instructions, "{t}");
        worst_so_far = worst_so_far.max(t.recent);
        assert_eq!(t.worst, worst_so_far, "{t}");
        assert!(
            u64::from(t.worst) <= image_worst,
            "{t} vs image worst {image_worst}"
        );
    }
    assert!(worst_so_far > 0, "no period timing on the bus");

    // The in-process run of the same scenario and window by the same binary: bit for bit.
    let emulator = rig::binary(Binary::PlantEmulator)?;
    let inproc_out = rig.dir.join("inproc");
    let scenario = rig.scenario.display().to_string();
    let out = inproc_out.display().to_string();
    Process::spawn(
        &emulator,
        [
            "run",
            &scenario,
            "--controller",
            "vic",
            "--duration",
            DURATION_S,
            "--no-plots",
            "--out",
            &out,
        ],
        "plant-emulator",
    )?
    .wait(rig::RUN_TIMEOUT)?
    .success()?;
    let reference = JsonFile::read(&inproc_out.join("metrics.json"))?;
    if let Err(e) = hil_binaries::identity::compare_metrics(&metrics.value, &reference.value) {
        panic!("metrics over slcan0 vs in-process: {e}");
    }
    let read = |p: std::path::PathBuf| {
        std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
    };
    let csv = "const9_vic.csv";
    if let Err(e) = hil_binaries::identity::compare_traces(
        &read(rig.out().join(csv)),
        &read(inproc_out.join(csv)),
    ) {
        panic!("trace {csv} over slcan0 vs in-process: {e}");
    }
    println!("slcand_fil: trace CSV and metrics bit-identical to the in-process run");
    Ok(())
}
