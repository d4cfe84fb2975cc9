//! The `can-fault-proxy` binary alone between `vcan0` (its `--a`) and `vcan1` (`--b`): the test
//! plays both ends, sends numbered frames and checks, fault by fault, that exactly the frames the
//! seeded model ([`FaultInjector`]) decides come out on the other side, and that the proxy's
//! statistics JSON counts them.
#![cfg(feature = "vcan")]

use std::{
    path::{Path, PathBuf},
    thread,
    time::{Duration, Instant},
};

use embedded_can::{Frame as _, StandardId};
use system_tests::{
    faults::{Direction, DirectionStats, FaultConfig, FaultInjector},
    json,
    process::{Exit, Process},
    scratch,
    vcan::{self, ClassicFrame, HilError, SocketCanBus},
};

/// The proxy's two interfaces.
const A: &str = "vcan0";
/// See [`A`].
const B: &str = "vcan1";

/// How long the bus must stay quiet before the test takes it that everything has arrived.
/// Generous: the software-emulated VM is several times slower than the host.
const QUIET: Duration = Duration::from_secs(2);

/// How long the proxy may take to print its ready line or to stop.
const PROCESS_TIMEOUT: Duration = Duration::from_secs(30);

/// Gap between two frames the test sends, so no socket queue overflows.
const SEND_GAP: Duration = Duration::from_millis(2);

/// A running proxy and where its statistics go.
struct Proxy {
    process: Process,
    stats: PathBuf,
}

impl Proxy {
    /// Starts `can-fault-proxy --a vcan0 --b vcan1 ARGS --stats ...` and waits for `ready`.
    fn start(args: &[&str]) -> Result<Self, HilError> {
        let dir = scratch::fresh_dir("proxy")?;
        let stats = dir.join("proxy-stats.json");
        let mut all = vec!["--a", A, "--b", B];
        all.extend_from_slice(args);
        let stats_arg = stats.display().to_string();
        all.extend(["--stats", &stats_arg]);
        let mut process = Process::spawn(
            Path::new(env!("CARGO_BIN_EXE_can-fault-proxy")),
            &all,
            "this crate's can-fault-proxy binary",
        )?;
        process.wait_for_prefix("can-fault-proxy: ready", PROCESS_TIMEOUT)?;
        Ok(Self { process, stats })
    }

    /// SIGTERM; exit 0 expected; returns the statistics JSON.
    fn stop(self) -> Result<(serde_json::Value, PathBuf), HilError> {
        let exit: Exit = self.process.terminate(PROCESS_TIMEOUT)?.success()?;
        assert!(
            exit.stderr.contains("can-fault-proxy: stopped"),
            "stderr: {}",
            exit.stderr
        );
        Ok((json::read(&self.stats)?, self.stats))
    }
}

/// Frame `k` of a test stream with id `id`: the index in the first two bytes, a fixed pattern
/// after them.
fn numbered(id: u16, k: u16) -> Result<ClassicFrame, HilError> {
    let [lo, hi] = k.to_le_bytes();
    StandardId::new(id)
        .and_then(|id| ClassicFrame::new(id, &[lo, hi, 0xA5, 0x5A, 0x0F, 0xF0, 0x00, 0xFF]))
        .ok_or_else(|| HilError::Frame(format!("frame {k} with id {id:#x}")))
}

/// The index of a numbered frame.
fn index_of(frame: &ClassicFrame) -> u16 {
    let d = frame.data();
    u16::from_le_bytes([
        d.first().copied().unwrap_or(0),
        d.get(1).copied().unwrap_or(0),
    ])
}

/// Every frame with id `id` that arrives on `rx` until the bus is quiet for [`QUIET`], with its
/// arrival time.
fn collect(rx: &mut SocketCanBus, id: u16) -> Result<Vec<(ClassicFrame, Instant)>, HilError> {
    let mut got = Vec::new();
    while let Some(frame) = vcan::recv_within(rx, QUIET)? {
        if vcan::has_standard_id(&frame, id) {
            got.push((frame, Instant::now()));
        }
    }
    Ok(got)
}

/// Sends `frames` on `tx` with [`SEND_GAP`] between them; returns the send times.
fn send_all(
    tx: &mut SocketCanBus,
    frames: &[ClassicFrame],
    gap: Duration,
) -> Result<Vec<Instant>, HilError> {
    let mut times = Vec::with_capacity(frames.len());
    for frame in frames {
        times.push(Instant::now());
        vcan::send(tx, frame)?;
        thread::sleep(gap);
    }
    Ok(times)
}

/// What the proxy must forward for `frames` in `direction` under `config` (no silence): the
/// seeded model replayed.
fn expected(config: FaultConfig, direction: Direction, frames: &[ClassicFrame]) -> Vec<String> {
    let mut injector = FaultInjector::new(config).unwrap_or_else(|e| panic!("{e}"));
    frames
        .iter()
        .flat_map(|f| FaultInjector::apply(injector.decide(direction, f.data().len(), Some(0)), f))
        .map(|f| vcan::frame_spec(&f))
        .collect()
}

/// The frames as `ID#DATA` texts.
fn specs(frames: &[(ClassicFrame, Instant)]) -> Vec<String> {
    frames.iter().map(|(f, _)| vcan::frame_spec(f)).collect()
}

/// A counter of the proxy's statistics.
fn stat(stats: &(serde_json::Value, PathBuf), pointer: &str) -> Result<u64, HilError> {
    json::u64_at(&stats.0, pointer, &stats.1)
}

/// Runs `n` numbered frames a→b through a proxy started with `args` (= `config`), and checks
/// the frames out against the model and the statistics against the frames.
fn one_way(config: FaultConfig, args: &[&str], n: u16) -> Result<(), HilError> {
    let mut tx = vcan::open(A)?;
    let mut rx = vcan::open(B)?;
    let proxy = Proxy::start(args)?;
    let frames = (0..n)
        .map(|k| numbered(0x201, k))
        .collect::<Result<Vec<_>, _>>()?;
    send_all(&mut tx, &frames, SEND_GAP)?;
    let got = collect(&mut rx, 0x201)?;
    let stats = proxy.stop()?;
    let want = expected(config, Direction::AToB, &frames);
    assert_eq!(
        specs(&got),
        want,
        "frames out of the proxy ({} got, {} expected by the seeded model) for {args:?}",
        got.len(),
        want.len()
    );
    assert_eq!(
        stat(&stats, "/a_to_b/received")?,
        u64::from(n),
        "{}",
        stats.0
    );
    assert_eq!(
        stat(&stats, "/a_to_b/by_id/201/received")?,
        u64::from(n),
        "{}",
        stats.0
    );
    assert_eq!(
        stat(&stats, "/a_to_b/by_id/201/forwarded")?,
        got.len() as u64,
        "{}",
        stats.0
    );
    assert_eq!(
        stat(&stats, "/a_to_b/forwarded")?,
        got.len() as u64,
        "{}",
        stats.0
    );
    assert_eq!(stat(&stats, "/a_to_b/send_errors")?, 0, "{}", stats.0);
    assert_eq!(stat(&stats, "/b_to_a/received")?, 0, "{}", stats.0);
    Ok(())
}

#[test]
fn without_faults_every_frame_crosses_unchanged_both_ways() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let (mut tx_a, mut rx_a, mut tx_b, mut rx_b) = (
        vcan::open(A)?,
        vcan::open(A)?,
        vcan::open(B)?,
        vcan::open(B)?,
    );
    let proxy = Proxy::start(&[])?;
    let to_b = (0..100)
        .map(|k| numbered(0x201, k))
        .collect::<Result<Vec<_>, _>>()?;
    let to_a = (0..100)
        .map(|k| numbered(0x202, k))
        .collect::<Result<Vec<_>, _>>()?;
    send_all(&mut tx_a, &to_b, SEND_GAP)?;
    send_all(&mut tx_b, &to_a, SEND_GAP)?;
    let got_b = collect(&mut rx_b, 0x201)?;
    let got_a = collect(&mut rx_a, 0x202)?;
    let stats = proxy.stop()?;
    let sent_b: Vec<String> = to_b.iter().map(vcan::frame_spec).collect();
    let sent_a: Vec<String> = to_a.iter().map(vcan::frame_spec).collect();
    assert_eq!(specs(&got_b), sent_b, "a->b");
    assert_eq!(specs(&got_a), sent_a, "b->a");
    for dir in ["a_to_b", "b_to_a"] {
        assert_eq!(
            stat(&stats, &format!("/{dir}/received"))?,
            100,
            "{}",
            stats.0
        );
        assert_eq!(
            stat(&stats, &format!("/{dir}/forwarded"))?,
            100,
            "{}",
            stats.0
        );
        for zero in DirectionStats::FAULT_FIELDS {
            assert_eq!(stat(&stats, &format!("/{dir}/{zero}"))?, 0, "{}", stats.0);
        }
    }
    Ok(())
}

#[test]
fn drop_30_percent_drops_exactly_the_frames_the_seed_decides() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let config = FaultConfig {
        drop_pct: 30.0,
        seed: 42,
        ..FaultConfig::default()
    };
    one_way(config, &["--drop", "30", "--seed", "42"], 200)?;
    // The model itself drops a plausible share (so the check above compared something).
    let frames = (0..200)
        .map(|k| numbered(0x201, k))
        .collect::<Result<Vec<_>, _>>()?;
    let kept = expected(config, Direction::AToB, &frames).len();
    assert!(
        (110..170).contains(&kept),
        "the model kept {kept} of 200 at 30 % drop"
    );
    Ok(())
}

#[test]
fn duplicate_and_corrupt_follow_the_seeded_model() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let config = FaultConfig {
        duplicate_pct: 20.0,
        corrupt_pct: 25.0,
        seed: 7,
        ..FaultConfig::default()
    };
    one_way(
        config,
        &["--duplicate", "20", "--corrupt", "25", "--seed", "7"],
        200,
    )?;
    let frames = (0..200)
        .map(|k| numbered(0x201, k))
        .collect::<Result<Vec<_>, _>>()?;
    let out = expected(config, Direction::AToB, &frames);
    let sent: Vec<String> = frames.iter().map(vcan::frame_spec).collect();
    let corrupted = out.iter().filter(|s| !sent.contains(s)).count();
    assert!(
        out.len() > 200 && corrupted > 0,
        "model: {} out, {corrupted} corrupted",
        out.len()
    );
    Ok(())
}

#[test]
fn a_corrupted_frame_differs_in_exactly_one_payload_bit() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let mut tx = vcan::open(A)?;
    let mut rx = vcan::open(B)?;
    let proxy = Proxy::start(&["--corrupt", "100", "--seed", "3"])?;
    let frames = (0..50)
        .map(|k| numbered(0x201, k))
        .collect::<Result<Vec<_>, _>>()?;
    send_all(&mut tx, &frames, SEND_GAP)?;
    let got = collect(&mut rx, 0x201)?;
    let stats = proxy.stop()?;
    assert_eq!(
        got.len(),
        frames.len(),
        "every corrupted frame is still forwarded"
    );
    for (sent, (got, _)) in frames.iter().zip(&got) {
        let flipped: u32 = sent
            .data()
            .iter()
            .zip(got.data())
            .map(|(a, b)| (a ^ b).count_ones())
            .sum();
        assert_eq!(
            flipped,
            1,
            "sent {} got {}",
            vcan::frame_spec(sent),
            vcan::frame_spec(got)
        );
    }
    assert_eq!(stat(&stats, "/a_to_b/corrupted")?, 50, "{}", stats.0);
    Ok(())
}

#[test]
fn a_delay_holds_every_frame_at_least_that_long_and_keeps_the_order() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let mut tx = vcan::open(B)?;
    let mut rx = vcan::open(A)?;
    let proxy = Proxy::start(&["--delay-ms", "80"])?;
    let frames = (0..20)
        .map(|k| numbered(0x202, k))
        .collect::<Result<Vec<_>, _>>()?;
    let sent_at = send_all(&mut tx, &frames, Duration::from_millis(10))?;
    let got = collect(&mut rx, 0x202)?;
    let stats = proxy.stop()?;
    let sent: Vec<String> = frames.iter().map(vcan::frame_spec).collect();
    assert_eq!(
        specs(&got),
        sent,
        "b->a with delay: same frames, same order"
    );
    for ((frame, arrived), sent) in got.iter().zip(&sent_at) {
        let held = arrived.duration_since(*sent);
        assert!(
            held >= Duration::from_millis(80),
            "frame {} arrived {held:?} after it was sent, before the 80 ms delay",
            index_of(frame)
        );
    }
    assert_eq!(stat(&stats, "/b_to_a/forwarded")?, 20, "{}", stats.0);
    Ok(())
}

#[test]
fn a_silence_window_swallows_one_contiguous_run_of_frames() -> Result<(), HilError> {
    let _bus = vcan::exclusive_bus();
    let mut tx = vcan::open(A)?;
    let mut rx = vcan::open(B)?;
    let proxy = Proxy::start(&["--silence", "200:300"])?;
    // 100 frames 10 ms apart: about 1 s, the window in the middle.
    let frames = (0..100)
        .map(|k| numbered(0x201, k))
        .collect::<Result<Vec<_>, _>>()?;
    send_all(&mut tx, &frames, Duration::from_millis(10))?;
    let got = collect(&mut rx, 0x201)?;
    let stats = proxy.stop()?;
    let arrived: Vec<u16> = got.iter().map(|(f, _)| index_of(f)).collect();
    let missing: Vec<u16> = (0..100).filter(|k| !arrived.contains(k)).collect();
    let silenced = stat(&stats, "/a_to_b/silenced")?;
    assert!(!missing.is_empty(), "nothing was silenced: {}", stats.0);
    assert_eq!(
        missing.len() as u64,
        silenced,
        "missing {missing:?}, stats {}",
        stats.0
    );
    let (first, last) = (missing[0], missing[missing.len() - 1]);
    assert_eq!(
        usize::from(last - first) + 1,
        missing.len(),
        "the silenced frames are not one run: {missing:?}"
    );
    assert!(
        first > 0 && last < 99,
        "the window starts 200 ms after the first frame and ends before the last: {missing:?}"
    );
    assert_eq!(stat(&stats, "/a_to_b/dropped")?, 0, "{}", stats.0);
    assert_eq!(
        stats.0.pointer("/config/silence"),
        Some(&serde_json::json!({"start_ms": 200, "len_ms": 300})),
        "{}",
        stats.0
    );
    Ok(())
}

#[test]
fn bad_arguments_are_refused_with_the_option_named() -> Result<(), HilError> {
    let program = Path::new(env!("CARGO_BIN_EXE_can-fault-proxy"));
    for (args, named) in [
        (vec!["--a", A, "--b", B, "--drop", "150"], "--drop"),
        (vec!["--a", A, "--b", B, "--silence", "200"], "--silence"),
        (vec!["--a", A, "--b", A], "--a and --b"),
        (vec!["--a", "nosuchcan7", "--b", B], "nosuchcan7"),
    ] {
        let exit = Process::spawn(program, &args, "can-fault-proxy")?.wait(PROCESS_TIMEOUT)?;
        assert!(!exit.status.success(), "{args:?} accepted: {exit:?}");
        assert!(
            exit.stderr.contains(named),
            "{args:?}: stderr {}",
            exit.stderr
        );
    }
    Ok(())
}
