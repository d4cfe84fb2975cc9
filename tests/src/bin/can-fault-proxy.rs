//! `can-fault-proxy`: forwards every frame between two SocketCAN interfaces in both directions,
//! with seeded, reproducible faults (drop, duplicate, corrupt, delay, silence) applied by
//! [`system_tests::faults::FaultInjector`].
//!
//! ```text
//! emulator --vcan0-- can-fault-proxy --vcan1-- controller-node
//! can-fault-proxy --a vcan0 --b vcan1 --drop 5 --seed 1 --stats proxy.json
//! ```
//!
//! It prints `can-fault-proxy: ready` (flushed) once both sockets are open, and on SIGTERM or
//! SIGINT writes the statistics JSON (atomically: a temporary file renamed into place) and
//! exits 0. Frames the proxy writes on one side are not looped back to its own socket there
//! (SocketCAN delivers a written frame to the *other* sockets of the interface), so the two
//! directions never feed each other.

use std::{
    collections::{BTreeMap, VecDeque},
    io::{self, Write as _},
    os::fd::AsFd,
    path::{Path, PathBuf},
    process::ExitCode,
    sync::{
        Arc,
        atomic::{AtomicBool, Ordering},
    },
    time::{Duration, Instant},
};

use anyhow::{Context, Result, bail};
use can_transport::bus::{
    Bus as _,
    socketcan::{SocketCanBus, SocketCanError},
};
use clap::Parser;
use embedded_can::{Frame as _, Id};
use nix::{
    errno::Errno,
    poll::{PollFd, PollFlags, PollTimeout, poll},
};
use protocol::ClassicFrame;
use serde::Serialize;
use system_tests::faults::{Direction, DirectionStats, Fate, FaultConfig, FaultInjector, Silence};

/// The longest the loop sleeps in `poll` when nothing is due, so a signal is seen promptly
/// even where it does not interrupt `poll`.
const IDLE_POLL_MS: u16 = 20;

/// Command line.
#[derive(Debug, Parser)]
#[command(
    name = "can-fault-proxy",
    about = "Forward CAN frames between two SocketCAN interfaces with seeded faults",
    long_about = "Forwards every frame a->b and b->a. Each frame is silenced (inside --silence), \
                  else dropped (--drop %), else forwarded, possibly with one payload bit flipped \
                  (--corrupt %) and sent twice (--duplicate %), after --delay-ms. The decisions \
                  come from a ChaCha8 generator seeded with --seed, one stream per direction: \
                  the same seed gives the same faults. Prints `can-fault-proxy: ready` when both \
                  sockets are open; SIGTERM/SIGINT writes --stats and exits 0. \
                  Exit status: 0 clean stop; 1 runtime error (CAN socket, --stats file); 2 usage error."
)]
struct Args {
    /// First interface (e.g. vcan0).
    #[arg(long = "a", value_name = "IFACE")]
    a: String,
    /// Second interface (e.g. vcan1).
    #[arg(long = "b", value_name = "IFACE")]
    b: String,
    /// Percentage of frames dropped (0..=100).
    #[arg(long, value_name = "PCT", default_value_t = 0.0)]
    drop: f64,
    /// Percentage of forwarded frames sent twice (0..=100).
    #[arg(long, value_name = "PCT", default_value_t = 0.0)]
    duplicate: f64,
    /// Percentage of forwarded frames with one random payload bit flipped (0..=100).
    #[arg(long, value_name = "PCT", default_value_t = 0.0)]
    corrupt: f64,
    /// Delay of every forwarded frame, in ms.
    #[arg(long = "delay-ms", value_name = "MS", default_value_t = 0)]
    delay_ms: u64,
    /// Forward nothing from START_MS for LEN_MS, counted from the first frame received on --a.
    #[arg(long, value_name = "START_MS:LEN_MS", value_parser = parse_silence)]
    silence: Option<Silence>,
    /// Seed of the fault decisions.
    #[arg(long, value_name = "N", default_value_t = 0)]
    seed: u64,
    /// Where to write the statistics JSON at exit.
    #[arg(long, value_name = "FILE.json")]
    stats: Option<PathBuf>,
}

/// clap's parser for `--silence`.
fn parse_silence(text: &str) -> Result<Silence, String> {
    Silence::parse(text).map_err(|e| e.to_string())
}

/// The statistics JSON.
#[derive(Debug, Serialize)]
struct Stats<'a> {
    /// Interface `--a`.
    a: &'a str,
    /// Interface `--b`.
    b: &'a str,
    /// The fault configuration (seed included).
    config: FaultConfig,
    /// Frames from a to b.
    a_to_b: DirectionReport,
    /// Frames from b to a.
    b_to_a: DirectionReport,
    /// Milliseconds from the first frame on `--a` to the stop (0 when none came).
    active_ms: u64,
}

/// The counters of one direction: in total (at the top level of the object) and per CAN id.
#[derive(Debug, Default, Serialize)]
struct DirectionReport {
    /// Every frame.
    #[serde(flatten)]
    total: DirectionStats,
    /// Per CAN id, keyed `110` (three hex digits, standard ids) or `1ABCDEF0` (eight, extended).
    by_id: BTreeMap<String, DirectionStats>,
}

impl DirectionReport {
    /// The counters of `frame`'s id.
    fn of(&mut self, frame: &ClassicFrame) -> &mut DirectionStats {
        let key = match frame.id() {
            Id::Standard(id) => format!("{:03X}", id.as_raw()),
            Id::Extended(id) => format!("{:08X}", id.as_raw()),
        };
        self.by_id.entry(key).or_default()
    }
}

/// One side of the proxy: can-transport's non-blocking SocketCAN bus.
struct Side {
    bus: SocketCanBus,
}

/// A copy waiting for its delay.
struct Pending {
    due: Instant,
    frame: ClassicFrame,
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!(
                "can-fault-proxy: error: {}",
                can_transport::report::chain(e.chain())
            );
            ExitCode::FAILURE
        }
    }
}

/// Opens `iface` non-blocking.
fn open(iface: &str) -> Result<Side> {
    Ok(Side {
        bus: SocketCanBus::open(iface)?,
    })
}

fn run(args: Args) -> Result<()> {
    let config = FaultConfig {
        drop_pct: args.drop,
        duplicate_pct: args.duplicate,
        corrupt_pct: args.corrupt,
        delay_ms: args.delay_ms,
        silence: args.silence,
        seed: args.seed,
    };
    let mut injector = FaultInjector::new(config)?;
    if args.a == args.b {
        bail!(
            "--a and --b are both `{}`: the proxy needs two interfaces",
            args.a
        );
    }
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .context("cannot install the SIGTERM/SIGINT handler")?;
    }
    let mut sides = [open(&args.a)?, open(&args.b)?];
    println!("can-fault-proxy: ready");
    io::stdout()
        .flush()
        .context("cannot write the ready line")?;

    let delay = Duration::from_millis(args.delay_ms);
    let mut stats = [DirectionReport::default(), DirectionReport::default()];
    let mut queues: [VecDeque<Pending>; 2] = [VecDeque::new(), VecDeque::new()];
    let mut first_frame: Option<Instant> = None;
    while !stop.load(Ordering::Relaxed) {
        let timeout = next_timeout(&queues);
        let mut fds = [
            PollFd::new(sides[0].bus.as_fd(), PollFlags::POLLIN),
            PollFd::new(sides[1].bus.as_fd(), PollFlags::POLLIN),
        ];
        match poll(&mut fds, timeout) {
            Ok(_) | Err(Errno::EINTR) => {}
            Err(e) => return Err(e).context("poll on the two CAN sockets failed"),
        }
        let readable = fds.map(|fd| fd.any().unwrap_or(false));
        for direction in Direction::BOTH {
            let from = direction.index();
            if !readable[from] {
                continue;
            }
            // Everything queued in the socket now; the arrival time is taken per frame.
            loop {
                let frame = match sides[from].bus.try_receive() {
                    Ok(Some(frame)) => frame,
                    // Nothing queued, or a signal: back to `poll`, which looks at the flag.
                    Ok(None) => break,
                    // Error frames (bus errors) are not traffic: not forwarded, not counted.
                    Err(SocketCanError::ErrorFrame(_)) => continue,
                    Err(e) => {
                        return Err(e).with_context(|| {
                            format!("read on `{}` failed", sides[from].bus.interface())
                        });
                    }
                };
                let now = Instant::now();
                if direction == Direction::AToB {
                    first_frame.get_or_insert(now);
                }
                let elapsed_ms = first_frame.map(|start| {
                    u64::try_from(now.duration_since(start).as_millis()).unwrap_or(u64::MAX)
                });
                let payload_len = if frame.is_remote_frame() {
                    0
                } else {
                    frame.data().len()
                };
                let fate: Fate = injector.decide(direction, payload_len, elapsed_ms);
                stats[from].total.record(fate);
                stats[from].of(&frame).record(fate);
                for copy in FaultInjector::apply(fate, &frame) {
                    queues[from].push_back(Pending {
                        due: now + delay,
                        frame: copy,
                    });
                }
            }
        }
        for direction in Direction::BOTH {
            let from = direction.index();
            let to = 1 - from;
            flush(&mut queues[from], &mut sides[to], &mut stats[from]);
        }
    }
    for (queue, stat) in queues.iter().zip(stats.iter_mut()) {
        stat.total.pending_at_exit = queue.len() as u64;
        for pending in queue {
            stat.of(&pending.frame).pending_at_exit += 1;
        }
    }
    let [a_to_b, b_to_a] = stats;
    let active_ms = first_frame.map_or(0, |t| {
        u64::try_from(t.elapsed().as_millis()).unwrap_or(u64::MAX)
    });
    let report = Stats {
        a: &args.a,
        b: &args.b,
        config,
        a_to_b,
        b_to_a,
        active_ms,
    };
    let json = serde_json::to_string_pretty(&report).context("cannot encode the statistics")?;
    eprintln!("can-fault-proxy: stopped: {json}");
    if let Some(path) = &args.stats {
        write_atomically(path, &json)?;
    }
    Ok(())
}

/// How long `poll` may sleep: until the earliest due copy, at most [`IDLE_POLL_MS`].
fn next_timeout(queues: &[VecDeque<Pending>; 2]) -> PollTimeout {
    let now = Instant::now();
    let wait_ms = queues
        .iter()
        .filter_map(|q| q.front())
        .map(|p| {
            // Round up, so the loop does not spin through the last partial millisecond.
            let left = p.due.saturating_duration_since(now);
            u16::try_from(left.as_micros().div_ceil(1000)).unwrap_or(IDLE_POLL_MS)
        })
        .min()
        .unwrap_or(IDLE_POLL_MS);
    PollTimeout::from(wait_ms.min(IDLE_POLL_MS))
}

/// Writes every due copy of `queue` to `to`. A full transmit queue (`ENOBUFS`/`EAGAIN`) leaves
/// the rest for the next turn; any other refusal loses that copy and counts a send error.
fn flush(queue: &mut VecDeque<Pending>, to: &mut Side, stats: &mut DirectionReport) {
    let now = Instant::now();
    while let Some(pending) = queue.front() {
        if pending.due > now {
            break;
        }
        match to.bus.send(&pending.frame) {
            Ok(()) => {
                stats.total.forwarded += 1;
                stats.of(&pending.frame).forwarded += 1;
            }
            Err(SocketCanError::TxQueueFull) => break,
            Err(e) => {
                stats.total.send_errors += 1;
                stats.of(&pending.frame).send_errors += 1;
                eprintln!(
                    "can-fault-proxy: write on `{}` failed: {e}",
                    to.bus.interface()
                );
            }
        }
        queue.pop_front();
    }
}

/// Writes `text` to `path` through a temporary file in the same folder and a rename.
fn write_atomically(path: &Path, text: &str) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text).with_context(|| format!("cannot write `{}`", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("cannot rename `{}` to `{}`", tmp.display(), path.display()))
}
