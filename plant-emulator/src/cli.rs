//! Command-line parsing (clap derive) and wiring; no simulation logic lives here.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use controller::Strategy;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plant_emulator::{
    closed_loop::{self, RunResult},
    modal::ModalTable,
    model::dfig::GeneratorKind,
    output::{self, figures},
    params::DrivetrainKind,
    scenario::Scenario,
    wind::WindParams,
};
use std::{
    io::{self, IsTerminal},
    path::{Path, PathBuf},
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
#[derive(Debug, Parser)]
#[command(name = "plant-emulator", version, verbatim_doc_comment)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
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
}

/// Which controller(s) to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerChoice {
    /// Maximum power capture only (τ_comp = 0).
    None,
    /// Stress damper controller (band-pass on generator speed).
    Sdc,
    /// Virtual inertia controller (the paper's proposal).
    Vic,
    /// All three, one after the other (comparison plots and table).
    All,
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

/// `run` arguments.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file (TOML), e.g. plant-emulator/scenarios/const9.toml.
    pub scenario: PathBuf,
    /// Controller to run.
    #[arg(long, value_enum, default_value = "vic")]
    pub controller: ControllerChoice,
    /// Override the scenario's drivetrain model.
    #[arg(long, value_enum)]
    pub model: Option<ModelChoice>,
    /// Override the scenario's generator model.
    #[arg(long, value_enum)]
    pub generator: Option<GeneratorChoice>,
    /// Override the simulated duration, s.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Override the scenario's seed (random elements such as turbulent wind).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Output folder [default: out/<scenario name>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Skip the plots (CSV and metrics only).
    #[arg(long)]
    pub no_plots: bool,
}

/// `modal` arguments.
#[derive(Debug, clap::Args)]
pub struct ModalArgs {
    /// Rotor speed of the k_opt ω² linearisation, rpm.
    #[arg(long, default_value_t = 22.4)]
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
    /// Highest rotor speed, rpm.
    #[arg(long, default_value_t = 35.0)]
    pub max_rpm: f64,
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
    }
}

fn drivetrain_kind(m: ModelChoice) -> DrivetrainKind {
    match m {
        ModelChoice::HighOrder => DrivetrainKind::HighOrder,
        ModelChoice::TwoMass => DrivetrainKind::TwoMass,
    }
}

fn run(a: &RunArgs) -> Result<()> {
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
    }
    if let Some(s) = a.seed {
        sc.seed = s;
    }
    sc.validate()?;
    let strategies: Vec<Strategy> = match a.controller {
        ControllerChoice::None => vec![Strategy::None],
        ControllerChoice::Sdc => vec![Strategy::Sdc],
        ControllerChoice::Vic => vec![Strategy::Vic],
        ControllerChoice::All => vec![Strategy::None, Strategy::Sdc, Strategy::Vic],
    };
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&sc.name));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let model = closed_loop::plant_model(&sc)?;
    println!(
        "scenario {}: {} ({} s simulated, {} Hz control, {} Hz physics)",
        sc.name, sc.description, sc.duration_s, sc.controller.rate_hz, sc.plant.physics_rate_hz
    );
    let mut results: Vec<RunResult> = Vec::new();
    let mut files: Vec<PathBuf> = Vec::new();
    let every = (sc.controller.rate_hz / sc.metrics.output_rate_hz) as usize;
    for s in strategies {
        let bar = progress_bar(&format!("{:<4}", closed_loop::strategy_name(s)));
        let started = std::time::Instant::now();
        let r = closed_loop::run(&sc, &model, s, &mut |f| {
            bar.set_position((f * 1000.0) as u64)
        })?;
        bar.finish_and_clear();
        println!(
            "  {:<4} done: {:.1} s simulated in {:.2} s wall ({:.0}x real time)",
            closed_loop::strategy_name(s),
            sc.duration_s,
            started.elapsed().as_secs_f64(),
            sc.duration_s / started.elapsed().as_secs_f64().max(1e-9)
        );
        let csv = dir.join(format!("{}_{}.csv", sc.name, closed_loop::strategy_name(s)));
        output::csv::write_trace(&csv, &r.trace, every)?;
        files.push(csv);
        results.push(r);
    }
    let json = dir.join("metrics.json");
    let all: Vec<&closed_loop::RunMetrics> = results.iter().map(|r| &r.metrics).collect();
    output::json::write_json(&json, &serde_json::json!({ "scenario": sc, "runs": all }))?;
    files.push(json);
    if !a.no_plots {
        if matches!(sc.wind, WindParams::Sweep(_)) {
            files.extend(figures::fig15(&dir, &results)?);
            files.extend(figures::sweep_steps(&dir, &results)?);
        } else {
            files.extend(figures::fig16(&dir, &sc.name, &results)?);
        }
    }
    println!("{}", output::summary::table(&results));
    println!("outputs in {}:", dir.display());
    for f in files {
        println!("  {}", f.display());
    }
    Ok(())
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
    if !(a.rpm.is_finite() && a.rpm > 0.0) {
        bail!("--rpm must be > 0, got {}", a.rpm);
    }
    let w = a.rpm * std::f64::consts::PI / 30.0;
    let table = ModalTable::new(model.drivetrain(), model.aero().k_opt(), w)?;
    println!("{table}");
    Ok(())
}

fn campbell(a: &CampbellArgs) -> Result<()> {
    if !(a.max_rpm.is_finite() && a.max_rpm > 0.0) {
        bail!("--max-rpm must be > 0, got {}", a.max_rpm);
    }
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
