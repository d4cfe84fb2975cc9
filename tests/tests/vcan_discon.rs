//! ROSCO on SocketCAN: a DISCON library behind the protocol as a node of its own, run by the
//! HIL rig the same way as the project's controller:
//!
//! ```text
//! discon-node --can vcan0 --discon <rosco>/lib/libdiscon.so \
//!     --discon-infile plant-emulator/discon/grc750_DISCON.IN --outname DIR/discon
//! plant-emulator run const9.toml --controller none --can vcan0 --mode lockstep --duration 2 \
//!     --candump-log bus.candump --out DIR/can
//! plant-emulator run const9.toml --controller discon:<rosco>/lib/libdiscon.so \
//!     --discon-infile plant-emulator/discon/grc750_DISCON.IN --duration 2 --out DIR/inproc
//! ```
//!
//! - every measurement is answered (no reference missing or stale in lock step) and the node
//!   rejected nothing;
//! - the trace CSV is **byte-identical** to the in-process DISCON run of the same binary: both
//!   put the library behind the same `discon_host::DisconNode` and feed it the same
//!   measurement frames, one over vcan0 in another process, one over the in-memory bus;
//! - the bus carries the node's heartbeats (node 2, running once it answered).
#![cfg(feature = "vcan")]

use protocol::{Message, NodeId, NodeState};
use std::{
    path::{Path, PathBuf},
    process::Command,
};
use system_tests::{
    HilError,
    bins::{self, Binary},
    process::Process,
    rig::{self, JsonFile, Rig},
    vcan,
};

/// Simulated seconds after the pre-roll (the TCG VM takes about 6 ms per lock-step period, so
/// with the 3 s pre-roll this is about 30 s of VM time).
const DURATION_S: &str = "2";

/// ROSCO's `libdiscon.so`: the file `HIL_ROSCO_DISCON` names (`cargo xtask hil` installs the
/// pinned wheel and sets it; the VM sees the host's files but runs as another user, whose
/// Python may not see the wheel), else the wheel this Python imports.
// The wheel look-up is the one of controller/discon/tests/hosted.rs (and xtask), kept per test
// crate: no crate of the workspace is shared by all three.
fn rosco_library() -> PathBuf {
    if let Some(path) = std::env::var_os("HIL_ROSCO_DISCON") {
        let path = PathBuf::from(path);
        assert!(
            path.is_file(),
            "HIL_ROSCO_DISCON={} is no file",
            path.display()
        );
        return path;
    }
    let out = Command::new("python3")
        .args([
            "-c",
            "import os, rosco; print(os.path.join(os.path.dirname(rosco.__file__), 'lib', 'libdiscon.so'))",
        ])
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "ROSCO's wheel is not installed (cargo xtask hil installs rosco==2.10.6): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let path = PathBuf::from(String::from_utf8(out.stdout).expect("utf-8").trim());
    assert!(path.is_file(), "no ROSCO library at {}", path.display());
    path
}

/// The one trace CSV a run wrote into `dir`.
fn trace_csv(dir: &Path) -> String {
    let csvs: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("output folder")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    assert_eq!(csvs.len(), 1, "trace CSVs in {}: {csvs:?}", dir.display());
    std::fs::read_to_string(&csvs[0]).expect("trace CSV")
}

#[test]
fn rosco_as_a_can_node_answers_every_measurement_like_the_in_process_host() -> Result<(), HilError>
{
    let _bus = vcan::exclusive_bus();
    let iface = vcan::iface();
    // The emulator's side is `--controller none`: the rig's pre-roll is that of the `none`
    // configuration, which the emulator's DISCON runs use too.
    let rig = Rig::new("discon-node", "none")?;
    let library = rosco_library();
    let infile = bins::workspace_root().join("plant-emulator/discon/grc750_DISCON.IN");

    // The DISCON library as a CAN node, and the plant against it in lock step.
    let node = rig.start_discon_node(&iface, &library, &infile)?;
    let emulator = rig.start_emulator_in(&iface, "lockstep", DURATION_S, &[])?;
    let (_, metrics) = emulator.finish()?;
    let node_exit = node.stop()?;
    println!("discon-node stderr:\n{}", node_exit.stderr);

    // 1. Every period answered, nothing rejected.
    let periods = metrics.u64("/bus/periods")?;
    let accepted = metrics.u64("/bus/references_accepted")?;
    println!(
        "lock step: {periods} periods, {accepted} references accepted, bus {}",
        metrics.value["bus"]
    );
    let expected_periods =
        rig.preroll as u64 + DURATION_S.parse::<u64>().expect("whole seconds") * 1000;
    assert_eq!(periods, expected_periods, "periods of the run");
    assert_eq!(accepted, periods, "every measurement answered");
    assert_eq!(metrics.u64("/bus/references_missing")?, 0);
    assert_eq!(metrics.u64("/bus/references_stale")?, 0);
    let answered = format!("{periods} measurements answered, 0 rejected");
    assert!(
        node_exit.stderr.contains(&answered),
        "node's counters (expected `{answered}`): {}",
        node_exit.stderr
    );

    // 2. The in-process DISCON run of the same binary: the same trace, byte for byte.
    let inproc_out = rig.dir.join("inproc");
    let emulator_bin = rig::binary(Binary::PlantEmulator)?;
    let controller = format!("discon:{}", library.display());
    let args: Vec<String> = vec![
        "run".into(),
        rig.scenario.display().to_string(),
        "--controller".into(),
        controller,
        "--discon-infile".into(),
        infile.display().to_string(),
        "--duration".into(),
        DURATION_S.into(),
        "--no-plots".into(),
        "--out".into(),
        inproc_out.display().to_string(),
    ];
    Process::spawn(&emulator_bin, &args, "plant-emulator")?
        .wait(rig::RUN_TIMEOUT)?
        .success()?;
    let inproc = JsonFile::read(&inproc_out.join("metrics.json"))?;
    let (can_csv, inproc_csv) = (trace_csv(&rig.out()), trace_csv(&inproc_out));
    assert_eq!(
        can_csv.lines().count(),
        inproc_csv.lines().count(),
        "CSV lengths"
    );
    if let Some((i, (a, b))) = can_csv
        .lines()
        .zip(inproc_csv.lines())
        .enumerate()
        .find(|(_, (a, b))| a != b)
    {
        panic!("trace CSV line {i} differs:\nvcan:       {a}\nin-process: {b}");
    }
    assert_eq!(
        metrics.value["runs"][0]["windows"], inproc.value["runs"][0]["windows"],
        "window metrics"
    );

    // 3. The node's heartbeats on the bus: node 2, running once it answered.
    let frames = rig::read_candump(&rig.log())?;
    let states: Vec<NodeState> = frames
        .iter()
        .filter_map(|m| match m {
            Ok(Message::Heartbeat(h)) if h.node == NodeId::CONTROLLER => Some(h.state),
            _ => None,
        })
        .collect();
    println!("node heartbeats in the log: {}", states.len());
    assert!(
        states.contains(&NodeState::Running),
        "no running heartbeat from node 2 among {} heartbeats",
        states.len()
    );
    assert!(
        frames.iter().all(Result::is_ok),
        "a frame on the bus does not decode"
    );
    Ok(())
}
