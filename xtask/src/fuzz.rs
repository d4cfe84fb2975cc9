//! `cargo xtask fuzz`: the cargo-fuzz targets of `tests/fuzz/` (libFuzzer), each for a
//! bounded time or number of runs, from a seed corpus built out of the project's own sample
//! files.
//!
//! ```text
//! cargo xtask fuzz                          every target, 20 s each (the CI step)
//! cargo xtask fuzz --seconds 600 slcan_line one target, 10 min
//! cargo xtask fuzz --runs 100000000         every target, 10^8 executions each (the soak)
//! cargo xtask fuzz --runs 100000000 --jobs 2 candump_line
//!                                           the soak of one target on two cores
//! cargo xtask fuzz --no-trace-compares --runs 100000000 --jobs 2 scenario_file
//!                                           a faster soak (see below)
//! ```
//!
//! `--jobs N` (N > 1) runs libFuzzer's fork mode (`-fork=N`): N worker processes fuzz the
//! same corpus, their new inputs merged into it as each job ends, and the run stops once the
//! workers' executions together reach `--runs` (or the time is up). A crash in any worker
//! stops the run and fails the step, as in a single process. libFuzzer's output is passed
//! through as it comes, so a long soak shows its progress lines (`#N` executions so far).
//!
//! The seeds (`target/fuzz/seeds/<target>/`) are written fresh from the golden vectors, the
//! sample candump log, the controller configuration and the scenario files, so they follow
//! the formats when those change; what libFuzzer finds goes to `target/fuzz/corpus/<target>/`,
//! which later runs reuse. A crash fails the step; cargo-fuzz prints the input file and the
//! command that reproduces it.
//!
//! Built with `--sanitizer none` and `--debug-assertions`: the parsers are safe Rust, so what
//! a fuzzer can find is a panic (an index, an unwrap, an integer overflow, which the debug
//! assertions turn into panics), not a memory error that AddressSanitizer would need to see;
//! without ASan the build is several minutes shorter, and it needs no nightly toolchain:
//! cargo-fuzz's coverage flags without a sanitizer are stable `-C` options, so the targets are
//! built by the machine's stable toolchain.
//!
//! `--no-trace-compares` builds the targets without LLVM's `trace-compares` instrumentation
//! (cargo-fuzz's option of that name), into their own folder (`target/fuzz/no-trace-compares/`,
//! so switching does not rebuild the other set) and on the same corpus. Every comparison of
//! the instrumented code otherwise calls back into libFuzzer, which then uses the operands to
//! steer its mutations; without it each execution is cheaper but the fuzzer no longer learns
//! the constants a comparison wants. For `scenario_file`, whose time goes to the TOML lexer's
//! comparisons, that is about twice the executions per second (`tests/fuzz/README.md`).

use anyhow::{Context, Result, bail};
use std::{
    fs,
    io::{BufRead, BufReader},
    path::Path,
    process::{Command, Stdio},
    time::Instant,
};

use embedded_can::{Frame as _, Id};
use protocol::{
    ClassicFrame,
    candump::{self, FrameKind},
    slcan,
};

use crate::cmd::{output, root, run, step, target_dir};

/// The targets of `tests/fuzz/Cargo.toml`, in the order they run.
pub const TARGETS: [&str; 5] = [
    "frame_decode",
    "candump_line",
    "slcan_line",
    "config_file",
    "scenario_file",
];

/// Seconds per target in `cargo xtask ci`.
pub const CI_SECONDS: u32 = 20;

/// How long each target runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Budget {
    /// Wall time per target, s (libFuzzer `-max_total_time`).
    Seconds(u32),
    /// Executions per target (libFuzzer `-runs`).
    Runs(u64),
}

/// The parsed command line of `cargo xtask fuzz`.
#[derive(Debug, PartialEq, Eq)]
struct Args {
    budget: Budget,
    /// Worker processes per target (libFuzzer `-fork`; 1: the fuzzer in one process).
    jobs: u32,
    /// Whether the targets are built with `trace-compares` (`--no-trace-compares`: false).
    trace_compares: bool,
    targets: Vec<String>,
}

fn parse_args(args: &[String]) -> Result<Args> {
    let mut budget = Budget::Seconds(CI_SECONDS);
    let mut jobs = 1;
    let mut trace_compares = true;
    let mut targets = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seconds" => {
                let v = it.next().context("--seconds needs a number")?;
                budget = Budget::Seconds(v.parse().with_context(|| format!("--seconds {v}"))?);
            }
            "--runs" => {
                let v = it.next().context("--runs needs a number")?;
                budget = Budget::Runs(v.parse().with_context(|| format!("--runs {v}"))?);
            }
            "--jobs" => {
                let v = it.next().context("--jobs needs a number")?;
                jobs = v.parse().with_context(|| format!("--jobs {v}"))?;
                if jobs == 0 {
                    bail!("--jobs 0: at least one worker is needed");
                }
            }
            "--no-trace-compares" => trace_compares = false,
            t if TARGETS.contains(&t) => targets.push(t.to_owned()),
            other => bail!(
                "unknown argument {other:?}: cargo xtask fuzz [--seconds S | --runs N] [--jobs J] \
                 [--no-trace-compares] [TARGET..] \
                 with TARGET one of {}",
                TARGETS.join(", ")
            ),
        }
    }
    if targets.is_empty() {
        targets = TARGETS.iter().map(|t| (*t).to_owned()).collect();
    }
    Ok(Args {
        budget,
        jobs,
        trace_compares,
        targets,
    })
}

/// The build options `cargo fuzz build` and `cargo fuzz run` share: the target folder (under
/// `base`, one per instrumentation, so switching does not rebuild) and the instrumentation.
fn build_options(base: &Path, trace_compares: bool) -> Vec<String> {
    let dir = if trace_compares {
        base.to_owned()
    } else {
        base.join("no-trace-compares")
    };
    let mut v = vec![
        "--target-dir".to_owned(),
        dir.display().to_string(),
        "--sanitizer".to_owned(),
        "none".to_owned(),
        "--debug-assertions".to_owned(),
    ];
    if !trace_compares {
        v.push("--no-trace-compares".to_owned());
    }
    v
}

/// Installs cargo-fuzz when missing.
fn ensure_tools() -> Result<()> {
    if output("cargo", &["fuzz", "--version"]).is_none() {
        run("cargo", &["install", "cargo-fuzz", "--locked"])
            .context("could not install cargo-fuzz")?;
    }
    Ok(())
}

/// The classic data frames of a candump log, parsed by the protocol's own candump parser
/// (unparsable, remote and FD lines are left out).
fn candump_frames(text: &str) -> Vec<ClassicFrame> {
    text.lines()
        .filter_map(|line| candump::parse_line(line).ok())
        .filter(|f| f.kind == FrameKind::Data)
        .filter_map(|f| ClassicFrame::new(f.id, &f.data))
        .collect()
}

/// One `frame_decode` input: flags byte (bit 0: extended id), id (4 bytes, little endian),
/// payload.
fn frame_input(frame: &ClassicFrame) -> Vec<u8> {
    let (extended, raw) = match frame.id() {
        Id::Standard(id) => (false, u32::from(id.as_raw())),
        Id::Extended(id) => (true, id.as_raw()),
    };
    let mut v = vec![u8::from(extended)];
    v.extend_from_slice(&raw.to_le_bytes());
    v.extend_from_slice(frame.data());
    v
}

/// One SLCAN data-frame line, as the protocol's SLCAN encoder writes it.
fn slcan_line(frame: &ClassicFrame) -> Vec<u8> {
    let mut buf = [0u8; slcan::LINE_BUF_LEN];
    let n = slcan::encode(&slcan::Line::Frame(*frame), &mut buf);
    buf[..n].to_vec()
}

/// Writes the seed corpus of every target under `dir/<target>/`, fresh.
fn write_seeds(dir: &Path) -> Result<()> {
    let root = root();
    let read = |p: &str| {
        fs::read_to_string(root.join(p)).with_context(|| format!("reading seed source {p}"))
    };
    let golden = read("protocol/testdata/golden.candump")?;
    let sample = read("protocol/testdata/sample.candump")?;
    let frames: Vec<ClassicFrame> = candump_frames(&golden)
        .into_iter()
        .chain(candump_frames(&sample))
        .collect();
    let mut seeds: Vec<(&str, String, Vec<u8>)> = Vec::new();
    for (i, frame) in frames.iter().enumerate() {
        seeds.push(("frame_decode", format!("frame{i}"), frame_input(frame)));
    }
    seeds.push(("candump_line", "golden".into(), golden.clone().into_bytes()));
    seeds.push(("candump_line", "sample".into(), sample.into_bytes()));
    let mut session = b"C\rS8\rO\rV\rZ0\r".to_vec();
    session.extend(frames.iter().flat_map(slcan_line));
    session.extend_from_slice(b"C\r");
    seeds.push(("slcan_line", "session".into(), session));
    seeds.push((
        "config_file",
        "grc".into(),
        read("controller/node/grc.toml")?.into_bytes(),
    ));
    for entry in fs::read_dir(root.join("plant-emulator/scenarios"))? {
        let path = entry?.path();
        if path.extension().is_some_and(|e| e == "toml") {
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("scenario")
                .to_owned();
            seeds.push(("scenario_file", name, fs::read(&path)?));
        }
    }
    seeds.push((
        "scenario_file",
        "grc750-params".into(),
        read("plant-emulator/params/grc750.toml")?.into_bytes(),
    ));
    if dir.exists() {
        fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    for (target, name, bytes) in seeds {
        let d = dir.join(target);
        fs::create_dir_all(&d)?;
        fs::write(d.join(name), bytes)?;
    }
    Ok(())
}

/// What one target's run did: executions and wall time, from libFuzzer's last line.
struct Report {
    target: String,
    runs: Option<u64>,
    seconds: f64,
    corpus: usize,
}

/// The executions of a libFuzzer run, from its output: the `Done N runs in S second(s)` line
/// of a single process, or in fork mode `INFO: fuzzed for N iterations` (the run reached
/// `-runs`) or else the last progress line `#N: cov: ...` (the time was up). In fork mode the
/// figure counts the jobs that had ended; the workers stopped then had run more.
fn done_runs(stderr: &str) -> Option<u64> {
    let number = |s: &str| s.split_whitespace().next()?.parse().ok();
    let lines = || stderr.lines().rev();
    lines()
        .find_map(|l| number(l.strip_prefix("Done ")?))
        .or_else(|| {
            lines().find_map(|l| {
                number(
                    l.strip_prefix("INFO: fuzzed for ")?
                        .strip_suffix(" iterations, wrapping up soon")?,
                )
            })
        })
        .or_else(|| lines().find_map(|l| l.strip_prefix('#')?.split_once(": cov:")?.0.parse().ok()))
}

fn fuzz_one(
    target: &str,
    args: &Args,
    build: &[String],
    seeds: &Path,
    corpus: &Path,
) -> Result<Report> {
    let (budget, jobs) = (args.budget, args.jobs);
    let corpus_dir = corpus.join(target);
    fs::create_dir_all(&corpus_dir)?;
    let limit = match budget {
        Budget::Seconds(s) => format!("-max_total_time={s}"),
        Budget::Runs(n) => format!("-runs={n}"),
    };
    let mut libfuzzer = vec![limit, "-print_final_stats=1".to_owned()];
    if jobs > 1 {
        libfuzzer.push(format!("-fork={jobs}"));
    }
    let started = Instant::now();
    let mut child = Command::new("cargo")
        .current_dir(root())
        .args(["fuzz", "run", "--fuzz-dir", "tests/fuzz"])
        .args(build)
        .arg(target)
        .arg(&corpus_dir)
        .arg(seeds.join(target))
        .arg("--")
        .args(&libfuzzer)
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("could not start cargo fuzz for {target}"))?;
    // libFuzzer writes everything to stderr: pass it through as it comes (a soak's progress)
    // and keep it for the summary.
    let mut stderr = String::new();
    if let Some(pipe) = child.stderr.take() {
        let mut reader = BufReader::new(pipe);
        let mut line = Vec::new();
        while reader.read_until(b'\n', &mut line)? > 0 {
            let text = String::from_utf8_lossy(&line);
            eprint!("{text}");
            stderr.push_str(&text);
            line.clear();
        }
    }
    let status = child.wait()?;
    if !status.success() {
        bail!("fuzz target {target} failed ({status}); libFuzzer's output is above");
    }
    Ok(Report {
        target: target.to_owned(),
        runs: done_runs(&stderr),
        seconds: started.elapsed().as_secs_f64(),
        corpus: fs::read_dir(&corpus_dir)?.count(),
    })
}

/// `cargo xtask fuzz [--seconds S | --runs N] [TARGET..]`.
pub fn fuzz(args: &[String]) -> Result<()> {
    let args = parse_args(args)?;
    ensure_tools()?;
    let base = target_dir().join("fuzz");
    let seeds = base.join("seeds");
    let corpus = base.join("corpus");
    write_seeds(&seeds)?;
    // Build every target first, so each target's time budget is spent fuzzing.
    let build = build_options(&base, args.trace_compares);
    let mut build_cmd = vec!["fuzz", "build", "--fuzz-dir", "tests/fuzz"];
    build_cmd.extend(build.iter().map(String::as_str));
    run("cargo", &build_cmd)?;
    let mut reports = Vec::new();
    for t in &args.targets {
        let r = step(&format!("fuzz {t}"), || {
            fuzz_one(t, &args, &build, &seeds, &corpus)
        })?;
        reports.push(r);
    }
    let built = if args.trace_compares {
        "with trace-compares"
    } else {
        "without trace-compares"
    };
    println!("\nfuzz target      executions   wall s   corpus files   ({built})");
    for r in &reports {
        println!(
            "{:<15} {:>12} {:>8.1} {:>14}",
            r.target,
            r.runs.map_or_else(|| "?".to_owned(), |n| n.to_string()),
            r.seconds,
            r.corpus
        );
    }
    println!("xtask fuzz: no target failed");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_can::StandardId;

    #[test]
    fn arguments() {
        let a = |v: &[&str]| parse_args(&v.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>());
        let all = a(&[]).expect("no arguments");
        assert_eq!(all.budget, Budget::Seconds(CI_SECONDS));
        assert_eq!(all.targets.len(), TARGETS.len());
        let one = a(&["--runs", "100000000", "slcan_line"]).expect("runs");
        assert_eq!(one.budget, Budget::Runs(100_000_000));
        assert_eq!(one.jobs, 1);
        assert!(one.trace_compares);
        assert_eq!(one.targets, ["slcan_line"]);
        let fast = a(&["--no-trace-compares", "scenario_file"]).expect("fast");
        assert!(!fast.trace_compares);
        assert_eq!(fast.targets, ["scenario_file"]);
        let forked = a(&["--jobs", "2", "candump_line"]).expect("jobs");
        assert_eq!(forked.jobs, 2);
        assert!(a(&["--jobs", "0"]).is_err());
        assert!(a(&["nonsense"]).is_err());
        assert!(a(&["--seconds"]).is_err());
    }

    #[test]
    fn the_instrumentation_has_its_own_folder() {
        let base = Path::new("/t/fuzz");
        let full = build_options(base, true);
        assert_eq!(
            full,
            [
                "--target-dir",
                "/t/fuzz",
                "--sanitizer",
                "none",
                "--debug-assertions"
            ]
        );
        let fast = build_options(base, false);
        assert_eq!(fast[1], "/t/fuzz/no-trace-compares");
        assert_eq!(fast.last().map(String::as_str), Some("--no-trace-compares"));
        assert_eq!(fast[2..5], full[2..5]);
    }

    #[test]
    fn seeds_from_candump_lines() {
        let f =
            candump_frames("(1.000000) g0 110#0000000000000011\n(2.000000) v 1ABCDEF0#01\nbad\n");
        assert_eq!(f.len(), 2, "{f:?}");
        assert_eq!(
            frame_input(&f[0]),
            [0, 0x10, 0x01, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x11]
        );
        assert_eq!(frame_input(&f[1]), [1, 0xF0, 0xDE, 0xBC, 0x1A, 1]);
        let std_ab = ClassicFrame::new(StandardId::new(0x110).expect("id"), &[0xAB]).expect("f");
        assert_eq!(slcan_line(&std_ab), b"t1101AB\r");
        assert_eq!(slcan_line(&f[1]), b"T1ABCDEF0101\r");
    }

    #[test]
    fn libfuzzer_summary_is_read() {
        let text = "#1024 pulse\nDone 123456 runs in 21 second(s)\nstat::number_of_executed_units: 123456\n";
        assert_eq!(done_runs(text), Some(123_456));
        assert_eq!(done_runs("nothing"), None);
        let fork = "#2048: cov: 10 ft: 20 corp: 5 exec/s: 9000 oom/timeout/crash: 0/0/0 time: 3s job: 2 dft_time: 0\n\
                    #4096: cov: 10 ft: 20 corp: 5 exec/s: 9000 oom/timeout/crash: 0/0/0 time: 5s job: 3 dft_time: 0\n";
        assert_eq!(done_runs(fork), Some(4096));
        let reached = format!(
            "{fork}INFO: fuzzed for 100000123 iterations, wrapping up soon\nINFO: exiting: 0 time: 9s\n"
        );
        assert_eq!(done_runs(&reached), Some(100_000_123));
    }

    #[test]
    fn every_target_is_declared() {
        let manifest = fs::read_to_string(root().join("tests/fuzz/Cargo.toml")).expect("manifest");
        for t in TARGETS {
            assert!(manifest.contains(&format!("name = \"{t}\"")), "{t}");
        }
        let declared = manifest.matches("[[bin]]").count();
        assert_eq!(
            declared,
            TARGETS.len(),
            "a target in Cargo.toml but not in TARGETS"
        );
    }
}
