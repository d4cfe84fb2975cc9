//! Command-line parsing (clap derive) and wiring; no simulation logic lives here.

use anyhow::{Context, Result, bail};
use clap::{
    Parser, Subcommand, ValueEnum,
    builder::{PossibleValue, PossibleValuesParser, TypedValueParser},
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
#[cfg(target_os = "linux")]
use plant_emulator::bus::socketcan::SocketCanBus;
use plant_emulator::controller_seam::Strategy;
use plant_emulator::{
    bus::{
        Bus,
        slcan::{SlcanBus, Target},
    },
    closed_loop::{self, RunResult},
    discon_host,
    modal::ModalTable,
    model::generator::GeneratorKind,
    on_bus::{self, candump_log::CandumpLog},
    output::{self, figures},
    params::DrivetrainKind,
    scenario::Scenario,
    slip::SlipRange,
    wind::WindParams,
};
use std::{
    io::{self, IsTerminal, Write},
    path::{Path, PathBuf},
    sync::{Arc, atomic::AtomicBool},
    time::Duration,
};

/// GRC 750 kW wind-turbine plant emulator with the resonance-aware converter controller in
/// the loop (Girsang et al., IEEE JESTPE 2013).
///
/// Typical use:
///
///   plant-emulator run plant-emulator/scenarios/const9.toml
///       9 m/s through the 6P resonance with the VIC; plots, CSV and metrics go to out/const9/
///
///   plant-emulator run plant-emulator/scenarios/sweep.toml --controller all
///       the paper's sinusoidal sweep with no control, SDC and VIC (Fig. 15)
///
///   plant-emulator modal            Table III: the drivetrain's eigenfrequencies
///
///   plant-emulator campbell         the Campbell diagram (Fig. 9)
///
///   candump -L vcan0 | plant-emulator decode     decode CAN traffic of the protocol
///
/// HIL over SocketCAN (the controller as its own process, `controller-node`):
///
///   plant-emulator controller-config plant-emulator/scenarios/const9.toml -o ctrl.toml
///   controller-node --can vcan0 --config ctrl.toml &
///   plant-emulator run plant-emulator/scenarios/const9.toml --can vcan0 --mode lockstep
#[derive(Debug, Parser)]
#[command(
    name = "plant-emulator",
    version,
    verbatim_doc_comment,
    after_help = EXIT_STATUS
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The exit status convention, shown by `--help`.
pub const EXIT_STATUS: &str = "Exit status: 0 success; 1 input or runtime error (a bad scenario, \
parameter or log file, a value out of range, a non-finite result, an I/O or CAN error); \
2 usage error (unknown option, bad option value).";

/// `--duration` and `--rpm`/`--max-rpm` are checked while parsing, so a value out of range is
/// a usage error (exit 2) that names the option.
fn in_range(text: &str, low: f64, high: f64, unit: &str) -> Result<f64, String> {
    let v: f64 = text
        .parse()
        .map_err(|_| format!("not a number: {text:?}"))?;
    if v.is_finite() && v > low && v <= high {
        Ok(v)
    } else {
        Err(format!("must be in ({low}, {high}] {unit}, got {text}"))
    }
}

fn duration_s(text: &str) -> Result<f64, String> {
    in_range(text, 0.0, plant_emulator::scenario::MAX_DURATION_S, "s")
}

/// Rotor speed, rpm: the scenario's `initial.rotor_speed_rpm` range (the GRC's rated rotor
/// speed is 30.6 rpm).
fn rotor_rpm(text: &str) -> Result<f64, String> {
    in_range(text, 0.0, 100.0, "rpm")
}

/// Sub-commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario in closed loop (plant + controller exchanging protocol frames over an
    /// in-memory CAN bus) and write CSV time series, metrics JSON and plots.
    ///
    /// Shipped scenarios: plant-emulator/scenarios/{sweep,const9,dwell}.toml. Each run
    /// prints a summary table (LSS torque peak-to-peak, std, damage-equivalent load, mean
    /// power) and where its files went.
    Run(RunArgs),
    /// Print the drivetrain's eigenfrequencies and damping ratios (the paper's Table III),
    /// free and with the generator held by the k_opt ω² law.
    Modal(ModalArgs),
    /// Write the Campbell diagram (the paper's Fig. 9): eigenfrequencies and 3P/6P/9P
    /// blade-passing lines vs rotor speed, as CSV and PNG/SVG, and print the resonance points.
    Campbell(CampbellArgs),
    /// Decode a `candump -L` log (or standard input) of the protocol's frames, one line per
    /// frame, with a summary of decoded and rejected frames at the end.
    Decode(DecodeArgs),
    /// Write the controller configuration file (TOML, `controller-node --config`) of a
    /// scenario: exactly the configuration the in-process run uses (the shipped GRC defaults
    /// at the scenario's control rate, the chosen strategy, k_opt from the plant).
    ControllerConfig(ControllerConfigArgs),
    /// Run a fatigue campaign (plant-emulator/campaigns/*.toml): turbulent runs across the
    /// wind bins, seeds and controllers, in parallel, then the per-bin and lifetime table
    /// (DEL per drivetrain element, AEP, power std, VIC engaged vs resonance-band time).
    Campaign(crate::cli_campaign::CampaignArgs),
    /// Build a campaign's table from the output folders of its shards (`campaign --shard`).
    CampaignMerge(crate::cli_campaign::MergeArgs),
}

/// `--controller` of `run`: a built-in controller or a DISCON library.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ControllerArg {
    /// The project's controller (one strategy or all three).
    Builtin(ControllerChoice),
    /// `discon:PATH`: a Bladed-style DISCON shared library.
    Discon(PathBuf),
}

/// Parses a strategy name, `all` or `discon:PATH`.
fn parse_controller(s: &str) -> Result<ControllerArg, String> {
    if let Some(path) = s.strip_prefix("discon:") {
        if path.is_empty() {
            return Err("discon: needs the library's path (discon:PATH)".to_owned());
        }
        return Ok(ControllerArg::Discon(PathBuf::from(path)));
    }
    match Strategy::from_name(s) {
        Some(strategy) => Ok(ControllerArg::Builtin(ControllerChoice::One(strategy))),
        None if s == "all" => Ok(ControllerArg::Builtin(ControllerChoice::All)),
        None => Err(format!(
            "`{s}`: expected {}, all or discon:PATH",
            Strategy::ALL.map(Strategy::name).join(", ")
        )),
    }
}

/// Which controller(s) `run` runs: one [`Strategy`] (by its [`Strategy::name`]) or `all`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerChoice {
    /// One strategy.
    One(Strategy),
    /// All three, one after the other (comparison plots and table).
    All,
}

impl ControllerChoice {
    /// The strategies to run, in [`Strategy::ALL`] order.
    pub fn strategies(self) -> Vec<Strategy> {
        match self {
            Self::One(s) => vec![s],
            Self::All => Strategy::ALL.to_vec(),
        }
    }
}

/// What `--help` says of each strategy.
const fn strategy_help(s: Strategy) -> &'static str {
    match s {
        Strategy::None => "Maximum power capture only (τ_comp = 0)",
        Strategy::Sdc => "Stress damper controller (band-pass on generator speed)",
        Strategy::Vic => "Virtual inertia controller (the paper's proposal)",
    }
}

/// The possible values of a strategy argument: every [`Strategy::name`] with its help.
fn strategy_values() -> impl Iterator<Item = PossibleValue> {
    Strategy::ALL
        .into_iter()
        .map(|s| PossibleValue::new(s.name()).help(strategy_help(s)))
}

/// Parses `--controller` of `controller-config`: one strategy by its name.
fn strategy_parser() -> impl TypedValueParser<Value = Strategy> {
    PossibleValuesParser::new(strategy_values())
        .try_map(|name| Strategy::from_name(&name).ok_or("not a strategy name"))
}

/// Parses `--controller` of `run` ([`parse_controller`]); `--help` lists the strategies, `all`
/// and `discon:PATH`.
#[derive(Debug, Clone, Copy)]
struct ControllerArgParser;

impl TypedValueParser for ControllerArgParser {
    type Value = ControllerArg;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        _arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<ControllerArg, clap::Error> {
        let text = value.to_str().ok_or_else(|| {
            clap::Error::raw(
                clap::error::ErrorKind::InvalidUtf8,
                "--controller: not UTF-8\n",
            )
            .with_cmd(cmd)
        })?;
        parse_controller(text).map_err(|why| {
            clap::Error::raw(
                clap::error::ErrorKind::InvalidValue,
                format!("--controller {why}\n"),
            )
            .with_cmd(cmd)
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(strategy_values().chain([
            PossibleValue::new("all")
                .help("All three, one after the other (comparison plots and table)"),
            PossibleValue::new("discon:PATH").help(
                "A Bladed-style DISCON library (e.g. ROSCO's libdiscon.so) with --discon-infile",
            ),
        ])))
    }
}

/// Drivetrain model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelChoice {
    /// The GRC high-order torsional model (12 DOF, planetary + two parallel stages).
    HighOrder,
    /// The FAST-style two-mass model.
    TwoMass,
}

/// Generator model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GeneratorChoice {
    /// dq DFIG with its rotor-side current controller.
    Dfig,
    /// First-order torque lag.
    TorqueLag,
}

/// Pacing of a run over SocketCAN.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeChoice {
    /// Advance a control period only when its torque reference arrived (deterministic).
    Lockstep,
    /// Fixed tick on the monotonic clock with absolute deadlines; late references hold
    /// the last one.
    Realtime,
}

/// The scenario and its overrides (shared by `run` and `controller-config`).
#[derive(Debug, clap::Args)]
pub struct ScenarioArgs {
    /// Scenario file (TOML), e.g. plant-emulator/scenarios/const9.toml.
    pub scenario: PathBuf,
    /// Override the scenario's drivetrain model.
    #[arg(long, value_enum)]
    pub model: Option<ModelChoice>,
    /// Override the scenario's generator model.
    #[arg(long, value_enum)]
    pub generator: Option<GeneratorChoice>,
    /// Override the simulated duration, s (0 < S <= 3600).
    #[arg(long, value_name = "S", value_parser = duration_s)]
    pub duration: Option<f64>,
    /// Override the scenario's seed (random elements such as turbulent wind).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
}

/// `run` arguments.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Controller to run: a strategy, `all`, or `discon:PATH` (a Bladed-style DISCON library,
    /// e.g. ROSCO's libdiscon.so, with --discon-infile). With --can it only labels the run (the
    /// remote node controls; run it with the file of `controller-config` for the same
    /// strategy) and `all` and `discon:` are refused.
    #[arg(long, default_value = "vic", value_parser = ControllerArgParser, value_name = "CONTROLLER")]
    pub controller: ControllerArg,
    /// The DISCON library's input file (its accINFILE: ROSCO's DISCON.IN, or this project's
    /// controller config for libcontroller_discon.so).
    #[arg(long, value_name = "FILE")]
    pub discon_infile: Option<PathBuf>,
    /// Run over this CAN bus against a remote controller instead of the in-process one: a
    /// SocketCAN interface (`vcan0`, `can0`, `slcan0`; Linux) or `slcan:TARGET`, SLCAN
    /// (LAWICEL) lines over a serial device (`slcan:/dev/ttyACM0`, `slcan:COM3`,
    /// `slcan:/dev/ttyUSB0@115200`), a Unix socket (`slcan:unix:PATH`) or TCP
    /// (`slcan:tcp:HOST:PORT`), e.g. a USB-CAN adapter or the QEMU firmware image.
    #[arg(long, value_name = "IFACE")]
    pub can: Option<String>,
    /// Pacing over --can.
    #[arg(long, value_enum, default_value = "lockstep", requires = "can")]
    pub mode: ModeChoice,
    /// Lock-step: wait this long for a period's torque reference before holding the last one.
    #[arg(long, value_name = "MS", default_value_t = 1000, requires = "can")]
    pub reference_timeout_ms: u64,
    /// Write every frame the plant sent or received to FILE in `candump -L` format: over
    /// --can with the wall-clock time, in-process (interface `memory`) on the simulated period
    /// grid; with --controller all one log per controller, `<stem>_<controller>.<ext>`.
    #[arg(long, value_name = "FILE")]
    pub candump_log: Option<PathBuf>,
    /// Bit rate the reported bus load refers to, bit/s (in-process: the bus the in-memory one
    /// stands for).
    #[arg(long, value_name = "BIT_S", default_value_t = 1_000_000)]
    pub bitrate: u32,
    /// Output folder [default: out/<scenario name>]. Each run replaces it as one set (written
    /// beside it as .<NAME>.partial-<pid> and renamed into place, listed in manifest.json); an
    /// existing folder without a manifest.json is refused unless empty.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Skip the plots (CSV and metrics only).
    #[arg(long)]
    pub no_plots: bool,
    /// Channels written to the CSV (and .out), comma separated, in this order after `time`
    /// [default: all]: time, wind, rotor_speed, gen_speed, torque_lss, torque_aero,
    /// torque_em, torque_ref, torque_comp, power, vic_level.
    #[arg(long, value_name = "LIST", value_parser = channels)]
    pub channels: Option<Channels>,
    /// Also write each trace as OpenFAST-style text output (<scenario>_<controller>.out: the
    /// CSV's channels and numbers, tab separated, names and units on lines 7 and 8).
    #[arg(long)]
    pub openfast_out: bool,
}

/// The `--channels` list: indices into `trace::COLUMNS`, `time` first. One value, not a
/// list of clap values (clap would take an `Option<Vec<_>>` as a repeated argument).
#[derive(Debug, Clone)]
pub struct Channels(Vec<usize>);

/// `--channels`: checked while parsing (an unknown name is a usage error that lists the
/// known ones).
fn channels(text: &str) -> Result<Channels, String> {
    plant_emulator::trace::select(Some(text))
        .map(Channels)
        .map_err(|e| e.to_string())
}

/// `modal` arguments.
#[derive(Debug, clap::Args)]
pub struct ModalArgs {
    /// Rotor speed of the k_opt ω² linearisation, rpm (0 < RPM <= 100).
    #[arg(long, default_value_t = 22.4, value_parser = rotor_rpm)]
    pub rpm: f64,
    /// Drivetrain model.
    #[arg(long, value_enum, default_value = "high-order")]
    pub model: ModelChoice,
}

/// `campbell` arguments.
#[derive(Debug, clap::Args)]
pub struct CampbellArgs {
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out/campbell")]
    pub out: PathBuf,
    /// Highest rotor speed, rpm (0 < RPM <= 100).
    #[arg(long, default_value_t = 35.0, value_parser = rotor_rpm)]
    pub max_rpm: f64,
}

/// `controller-config` arguments.
#[derive(Debug, clap::Args)]
pub struct ControllerConfigArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Controller strategy.
    #[arg(long, default_value = "vic", value_parser = strategy_parser())]
    pub controller: Strategy,
    /// Output file (TOML).
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `decode` arguments.
#[derive(Debug, clap::Args)]
pub struct DecodeArgs {
    /// candump -L log file; standard input when omitted.
    pub file: Option<PathBuf>,
}

/// Parse the command line and run it.
pub fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Run(a) => run(&a),
        Command::Modal(a) => modal(&a),
        Command::Campbell(a) => campbell(&a),
        Command::Decode(a) => decode(&a),
        Command::ControllerConfig(a) => controller_config(&a),
        Command::Campaign(a) => crate::cli_campaign::campaign(&a),
        Command::CampaignMerge(a) => crate::cli_campaign::merge(&a),
    }
}

fn drivetrain_kind(m: ModelChoice) -> DrivetrainKind {
    match m {
        ModelChoice::HighOrder => DrivetrainKind::HighOrder,
        ModelChoice::TwoMass => DrivetrainKind::TwoMass,
    }
}

fn load_scenario(a: &ScenarioArgs) -> Result<Scenario> {
    let mut sc = Scenario::from_toml_file(&a.scenario)?;
    if let Some(m) = a.model {
        sc.plant.model = Some(drivetrain_kind(m));
    }
    if let Some(g) = a.generator {
        sc.plant.generator = Some(match g {
            GeneratorChoice::Dfig => GeneratorKind::Dfig,
            GeneratorChoice::TorqueLag => GeneratorKind::TorqueLag,
        });
    }
    if let Some(d) = a.duration {
        sc.duration_s = d;
        // The file's windows were checked against its own duration; a shortened run leaves
        // out those that would start after its end (they would have no samples), and says so.
        sc.metrics.windows.retain(|w| {
            let keep = w.start_s < d;
            if !keep {
                println!(
                    "note: metrics window `{}` ({} .. {} s) starts after the {d} s run \
                     (--duration): left out",
                    w.label, w.start_s, w.end_s
                );
            }
            keep
        });
    }
    if let Some(s) = a.seed {
        sc.seed = s;
    }
    sc.validate()?;
    Ok(sc)
}

fn controller_config(a: &ControllerConfigArgs) -> Result<()> {
    let sc = load_scenario(&a.scenario)?;
    let model = closed_loop::plant_model(&sc)?;
    let config = closed_loop::controller_config(&sc, &model, a.controller);
    config
        .try_build()
        .map_err(|e| anyhow::anyhow!("controller configuration of {}: {e}", sc.name))?;
    let text = controller_config::ConfigFile::from_config(&config).to_toml_string();
    output::write_atomic(&a.out, |w| w.write_all(text.as_bytes()))?;
    println!(
        "controller configuration of scenario {} ({}, {} Hz) written to {}",
        sc.name,
        config.strategy.name(),
        config.control_rate_hz,
        a.out.display()
    );
    Ok(())
}

fn run(a: &RunArgs) -> Result<()> {
    let sc = load_scenario(&a.scenario)?;
    let choice = match &a.controller {
        ControllerArg::Builtin(c) => *c,
        ControllerArg::Discon(lib) => return run_discon(a, &sc, lib),
    };
    if a.discon_infile.is_some() {
        bail!("--discon-infile needs --controller discon:PATH");
    }
    let strategies = choice.strategies();
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&sc.name));
    // Checked before the run: a folder that is not an output set is refused up front.
    let mut set = output::set::OutputSet::create(&dir)?;
    // A log directly inside the output folder belongs to the set (written into the staging
    // folder, swapped into place with the rest); deeper inside it would be lost. With several
    // controllers each run gets its own log, `<stem>_<controller>.<ext>` beside the named one.
    let log_target = match &a.candump_log {
        Some(log) => {
            let log_abs = std::path::absolute(log)?;
            let dir_abs = std::path::absolute(&dir)?;
            if log_abs.parent() == Some(dir_abs.as_path()) {
                let name = log_abs
                    .file_name()
                    .and_then(|n| n.to_str())
                    .context("--candump-log needs a UTF-8 file name")?;
                Some(LogTarget::InSet(name.to_owned()))
            } else if log_abs.starts_with(&dir_abs) {
                bail!(
                    "--candump-log {} lies in a subfolder of --out {}: each run replaces the \
                     output folder as a whole; put the log directly in it or outside it",
                    log.display(),
                    dir.display()
                );
            } else {
                Some(LogTarget::Outside(log.clone()))
            }
        }
        None => None,
    };
    let several = strategies.len() > 1;
    let mut log_path_for = |s: Strategy| -> Option<PathBuf> {
        let suffix = several.then(|| s.name());
        match &log_target {
            Some(LogTarget::InSet(name)) => Some(set.path(&per_controller_name(name, suffix))),
            Some(LogTarget::Outside(path)) => Some(
                path.with_file_name(per_controller_name(
                    &path
                        .file_name()
                        .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
                    suffix,
                )),
            ),
            None => None,
        }
    };
    let model = closed_loop::plant_model(&sc)?;
    println!(
        "scenario {}: {} ({} s simulated, {} Hz control, {} Hz physics)",
        sc.name, sc.description, sc.duration_s, sc.controller.rate_hz, sc.plant.physics_rate_hz
    );
    if let Some(iface) = &a.can {
        let [s] = strategies[..] else {
            bail!(
                "--controller all cannot run over --can: one remote controller-node controls the plant; choose none, sdc or vic"
            );
        };
        let log_path = log_path_for(s);
        let (r, bus) = run_can(a, iface, &sc, &model, s, log_path.as_deref())?;
        return write_outputs(a, !a.no_plots, &sc, &model, set, vec![r], &[bus]);
    }
    let mut results: Vec<RunResult> = Vec::new();
    let mut buses = Vec::new();
    let mut logs_written = Vec::new();
    for s in strategies {
        let mut log = match log_path_for(s) {
            Some(p) => Some(
                CandumpLog::create(&p, "memory")
                    .with_context(|| format!("creating {}", p.display()))?,
            ),
            None => None,
        };
        let bar = progress_bar(&format!("{:<4}", s.name()));
        let started = std::time::Instant::now();
        let config = closed_loop::controller_config(&sc, &model, s);
        let run = closed_loop::run_in_process(
            &sc,
            &model,
            &config,
            closed_loop::InProcessBus {
                log: log.as_mut(),
                bitrate_bit_s: a.bitrate,
            },
            &mut |f| bar.set_position((f * 1000.0) as u64),
            &mut |_, _| {},
        )?;
        bar.finish_and_clear();
        if let Some(e) = run.log_error {
            bail!("candump log: {e}");
        }
        let r = run.result;
        buses.push(run.bus);
        println!(
            "  {:<4} done: {:.1} s simulated in {:.2} s wall ({:.0}x real time)",
            s.name(),
            sc.duration_s,
            started.elapsed().as_secs_f64(),
            sc.duration_s / started.elapsed().as_secs_f64().max(1e-9)
        );
        results.push(r);
        if let Some(log) = log {
            logs_written.push(log.finish()?);
        }
    }
    for p in logs_written {
        println!("  candump log: {}", p.display());
    }
    write_outputs(a, !a.no_plots, &sc, &model, set, results, &buses)
}

/// Where `--candump-log` goes: a file of the output set, or a path outside `--out`.
enum LogTarget {
    /// Directly inside `--out`: written into the set's staging folder under this name.
    InSet(String),
    /// Anywhere else.
    Outside(PathBuf),
}

/// `name` with `_<controller>` before its extension (`bus.candump` -> `bus_vic.candump`), or
/// unchanged when `controller` is `None` (one run).
fn per_controller_name(name: &str, controller: Option<&str>) -> String {
    let Some(c) = controller else {
        return name.to_owned();
    };
    match name.rsplit_once('.') {
        Some((stem, ext)) if !stem.is_empty() => format!("{stem}_{c}.{ext}"),
        _ => format!("{name}_{c}"),
    }
}

/// One in-process run with a DISCON library as the controller.
fn run_discon(a: &RunArgs, sc: &Scenario, lib: &Path) -> Result<()> {
    if a.can.is_some() {
        bail!("--controller discon: runs in-process; it cannot be combined with --can");
    }
    let Some(infile) = &a.discon_infile else {
        bail!("--controller discon:PATH needs --discon-infile FILE (the library's accINFILE)");
    };
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&sc.name));
    let mut set = output::set::OutputSet::create(&dir)?;
    let label = format!(
        "discon:{}",
        lib.file_stem().map_or_else(
            || lib.display().to_string(),
            |s| s.to_string_lossy().into_owned()
        )
    );
    let model = closed_loop::plant_model(sc)?;
    println!(
        "scenario {}: {} ({} s simulated, {} Hz control, {} Hz physics)",
        sc.name, sc.description, sc.duration_s, sc.controller.rate_hz, sc.plant.physics_rate_hz
    );
    // The library's own files (avcOUTNAME is their root) go into the set as well.
    let outname = set.staging_dir().join(format!("{}_discon", sc.name));
    let mut host = discon_host::DisconHost::load(lib, infile, &outname)?;
    let bar = progress_bar("discon");
    let started = std::time::Instant::now();
    let run = discon_host::run(sc, &model, &mut host, &label, &mut |f| {
        bar.set_position((f * 1000.0) as u64)
    });
    bar.finish_and_clear();
    let (warnings, count) = host.warnings();
    for w in warnings {
        println!("  DISCON warning (aviFAIL > 0): {w}");
    }
    if count > warnings.len() as u64 {
        println!("  DISCON warnings: {count} in all");
    }
    let run = run?;
    println!(
        "  {label} done: {:.1} s simulated in {:.2} s wall",
        sc.duration_s,
        started.elapsed().as_secs_f64()
    );
    println!(
        "  pitch demand avrSWAP(45): {:.3} .. {:.3} deg, not applied: the plant holds fine pitch \
         {:.3} deg (region 2)",
        run.pitch_demand_deg.min, run.pitch_demand_deg.max, run.fine_pitch_deg
    );
    set.record_unlisted()?;
    // The plots compare the built-in strategies; a DISCON run writes its CSV and metrics.
    write_outputs(a, false, sc, &model, set, vec![run.result], &[])
}

/// One run over a CAN bus against a remote controller: `slcan:TARGET` on any OS, a SocketCAN
/// interface on Linux.
fn run_can(
    a: &RunArgs,
    iface: &str,
    sc: &Scenario,
    model: &plant_emulator::plant::PlantModel,
    s: Strategy,
    log_path: Option<&Path>,
) -> Result<(RunResult, on_bus::BusReport)> {
    // SIGINT/SIGTERM set the flag; the loop then stops and the outputs of what was
    // simulated so far are written (atomically) as after a complete run.
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .with_context(|| format!("installing the handler of signal {sig}"))?;
    }
    let config = closed_loop::controller_config(sc, model, s);
    if let Some(target) = iface.strip_prefix("slcan:") {
        let target = Target::parse(target)?;
        // A QEMU image may still be starting: wait up to 30 s for its socket.
        let mut bus = SlcanBus::open(&target, Duration::from_secs(30))?;
        return run_on(a, iface, sc, model, s, &config, &mut bus, &stop, log_path);
    }
    #[cfg(target_os = "linux")]
    {
        let mut bus = SocketCanBus::open(iface)?;
        run_on(a, iface, sc, model, s, &config, &mut bus, &stop, log_path)
    }
    #[cfg(not(target_os = "linux"))]
    bail!(
        "--can {iface}: SocketCAN exists only on Linux; here use --can slcan:TARGET (a serial \
         CAN adapter or a socket) or run in-process"
    )
}

/// The HIL run of [`run_can`] on an open bus.
#[allow(clippy::too_many_arguments)]
fn run_on<B: Bus<Frame = protocol::ClassicFrame>>(
    a: &RunArgs,
    iface: &str,
    sc: &Scenario,
    model: &plant_emulator::plant::PlantModel,
    s: Strategy,
    config: &plant_emulator::controller_seam::Config,
    bus: &mut B,
    stop: &AtomicBool,
    log_path: Option<&Path>,
) -> Result<(RunResult, on_bus::BusReport)> {
    println!("plant-emulator: running on {iface}");
    io::stdout().flush()?;
    let mut log = match log_path {
        Some(p) => Some(
            CandumpLog::create(p, iface).with_context(|| format!("creating {}", p.display()))?,
        ),
        None => None,
    };
    let options = on_bus::BusRunOptions {
        interface: iface.to_string(),
        mode: match a.mode {
            ModeChoice::Lockstep => on_bus::Mode::Lockstep,
            ModeChoice::Realtime => on_bus::Mode::Realtime,
        },
        reference_timeout: Duration::from_millis(a.reference_timeout_ms),
        bitrate_bit_s: a.bitrate,
    };
    let bar = progress_bar(&format!("{:<4}", s.name()));
    let run = on_bus::run(
        sc,
        model,
        config,
        &options,
        on_bus::BusRunIo {
            bus,
            log: log.as_mut(),
            stop,
        },
        &mut |f| bar.set_position((f * 1000.0) as u64),
    );
    bar.finish_and_clear();
    // The log is closed (renamed into place) even when the run reports an error.
    log.map(CandumpLog::finish).transpose()?;
    let run = run?;
    println!(
        "  {:<4} {} over {iface} ({}): {:.1} s simulated in {:.2} s wall",
        s.name(),
        if run.bus.interrupted {
            "interrupted"
        } else {
            "done"
        },
        options.mode.name(),
        run.result.trace.time_s.len() as f64 * run.result.trace.dt_s,
        run.bus.wall_s
    );
    if let Some(p) = &a.candump_log {
        println!("  candump log: {}", p.display());
    }
    Ok((run.result, run.bus))
}

/// Writes the run's files into `set` and swaps the set into place (one consistent set).
fn write_outputs(
    a: &RunArgs,
    plots: bool,
    sc: &Scenario,
    model: &plant_emulator::plant::PlantModel,
    mut set: output::set::OutputSet,
    results: Vec<RunResult>,
    buses: &[on_bus::BusReport],
) -> Result<()> {
    let every = (sc.controller.rate_hz / sc.metrics.output_rate_hz) as usize;
    let columns = match &a.channels {
        Some(Channels(c)) => c.clone(),
        None => plant_emulator::trace::select(None)?,
    };
    for r in &results {
        let stem = format!("{}_{}", sc.name, file_label(&r.metrics.controller));
        let csv = set.path(&format!("{stem}.csv"));
        output::csv::write_trace(&csv, &r.trace, every, &columns)?;
        if a.openfast_out {
            let out = set.path(&format!("{stem}.out"));
            let title = format!("scenario {}, controller {}", sc.name, r.metrics.controller);
            output::openfast::write_out(&out, &r.trace, every, &columns, &title, &sc.description)?;
        }
    }
    let json = set.path("metrics.json");
    let all: Vec<&closed_loop::RunMetrics> = results.iter().map(|r| &r.metrics).collect();
    let slips: Vec<SlipRange> = results
        .iter()
        .map(|r| SlipRange::of(&r.trace, model.synchronous_speed_rad_s()))
        .collect();
    let doc = output::json::metrics_document(sc, &all, buses, &slips);
    output::json::write_json(&json, &doc)?;
    if plots {
        let staging = set.staging_dir().to_owned();
        let figures = if matches!(sc.wind, WindParams::Sweep(_)) {
            let mut f = figures::fig15(&staging, &results)?;
            f.extend(figures::sweep_steps(&staging, &results)?);
            f
        } else {
            figures::fig16(
                &staging,
                &format!("drivetrain responses, scenario {}", sc.name),
                &results,
            )?
        };
        for f in &figures {
            set.record(f);
        }
    }
    let dir = set.dir().to_owned();
    let files = set.commit(&sc.name)?;
    println!("{}", output::summary::table(&results));
    for (r, slip) in results.iter().zip(&slips) {
        println!("  {:<4} {slip}", r.metrics.controller);
    }
    // The bus summary of a run over CAN (an in-process run's figures are in metrics.json).
    if let Some(b) = buses.iter().find(|b| b.mode != on_bus::Mode::InProcess) {
        println!("{}", output::summary::bus(b));
    }
    println!("outputs in {}:", dir.display());
    for f in files {
        println!("  {}", f.display());
    }
    Ok(())
}

/// A controller name as part of a file name (`discon:libdiscon` -> `discon_libdiscon`).
fn file_label(controller: &str) -> String {
    controller
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn progress_bar(prefix: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(1000),
        if io::stdout().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    if let Ok(style) = ProgressStyle::with_template("{prefix} [{bar:40}] {percent:>3}% eta {eta}") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(prefix.to_string());
    bar
}

fn modal(a: &ModalArgs) -> Result<()> {
    let mut params = plant_emulator::PlantParams::grc750()?;
    params.drivetrain.model = drivetrain_kind(a.model);
    let model =
        plant_emulator::plant::PlantModel::new(&params, plant_emulator::plant::DEFAULT_TICK_S)?;
    let w = a.rpm * std::f64::consts::PI / 30.0;
    let table = ModalTable::new(model.drivetrain(), model.aero().k_opt(), w)?;
    println!("{table}");
    Ok(())
}

fn campbell(a: &CampbellArgs) -> Result<()> {
    let params = plant_emulator::PlantParams::grc750()?;
    let model =
        plant_emulator::plant::PlantModel::new(&params, plant_emulator::plant::DEFAULT_TICK_S)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let c = figures::Campbell::of(&model, a.max_rpm, 12.0);
    let files = c.write(&a.out)?;
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header([
        "resonance",
        "harmonic",
        "mode",
        "rotor speed [rpm]",
        "frequency [Hz]",
    ]);
    for (k, m, rpm, f) in &c.resonances {
        let name = if *k == 6 && *m == 1 { "R (paper)" } else { "" };
        t.add_row([
            name.to_string(),
            format!("{k}P"),
            m.to_string(),
            format!("{rpm:.2}"),
            format!("{f:.3}"),
        ]);
    }
    println!("{t}");
    println!("outputs:");
    for f in files {
        println!("  {}", f.display());
    }
    Ok(())
}

fn decode(a: &DecodeArgs) -> Result<()> {
    let stdout = io::stdout().lock();
    let stderr = io::stderr().lock();
    let summary = match &a.file {
        Some(p) => {
            let f = std::fs::File::open(p).with_context(|| format!("opening {}", p.display()))?;
            protocol::logdecode::run(io::BufReader::new(f), stdout, stderr)?
        }
        None => protocol::logdecode::run(io::stdin().lock(), stdout, stderr)?,
    };
    if summary.unparsable > 0 {
        bail!("{} unparsable line(s)", summary.unparsable);
    }
    Ok(())
}
