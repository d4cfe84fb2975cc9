//! The closed loop in one process: plant emulator and controller exchanging real protocol
//! frames through an in-memory bus, one period after the other, as fast as the CPU goes
//! (the [`crate::period_loop`]'s in-process pacing).
//!
//! # One control period `k` (period `T = 1 / controller.rate_hz`)
//!
//! 1. Plant side: the measurement at `t_k` (generator speed, rotor speed, electromagnetic
//!    torque; sequence number `k mod 256`) is encoded as a [`protocol::Measurement`] frame
//!    (postcard + CRC-8) and sent on the bus.
//! 2. Controller side: the controller crate's CAN node ([`controller::Node`]) runs one period
//!    on the frame received ([`controller::Node::period`] on a tick, the firmware's call:
//!    decode — id, length, CRC, ranges — sequence-counter check, one control period in the
//!    protocol's raw scaling) and answers with a [`protocol::TorqueReference`] frame (echoing
//!    the sequence number, with its own 4-bit alive counter and CRC); a period without a valid
//!    measurement runs the supervisor's comm-loss path and answers too.
//! 3. Plant side: the torque-reference frame is received and decoded; it is accepted when its
//!    alive counter is good and it echoes the sequence number just sent (otherwise the
//!    previous reference is held and the period counted as missing).
//! 4. The plant advances `physics_rate_hz / rate_hz` physics ticks with that reference held
//!    (zero-order hold).
//!
//! The same frames would cross a SocketCAN interface; only the transport differs
//! ([`crate::bus::Bus`]). The plant's side of the bus is a [`Link`], as in a run over CAN, so
//! an in-process run gets the same bus figures ([`BusReport`]) and `candump -L` log.
//! Everything runs in one thread in a fixed order and the plant is deterministic, so the same
//! scenario and seed give bit-identical traces.

use crate::controller_seam::{Config, Controller, Node, PeriodEnd, Strategy};
use crate::{
    bus::{
        Bus,
        local::{LocalBus, LocalEndpoint},
    },
    metrics::{
        Del, Stats, Window, WindowMetrics,
        detrend::{DETREND_WINDOW_S, detrend},
        window_metrics,
    },
    period_loop::{self, BusReport, Pacing},
    plant::{PlantError, PlantModel},
    scenario::{Scenario, ScenarioError},
};
use can_transport::{candump_log::CandumpLog, link::Link, pacing::MonotonicClock};
use serde::Serialize;
use std::sync::atomic::AtomicBool;

/// Why a closed-loop run could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The plant could not be built.
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    /// The controller configuration is invalid (the message names the field).
    #[error("controller configuration: {0}")]
    Controller(String),
    /// The plant produced a value that is not finite; the run stopped there and wrote nothing.
    #[error("{0}")]
    NonFinite(NonFinite),
}

pub use crate::plant_loop::{
    NonFinite, PlantCounts, PlantLoop, REFERENCE_MAX_DELTA, Reception, preroll_periods,
};
pub use crate::trace::Trace;

/// The results of a [`PlantLoop`]: defined here, beside the result types, so that the plant
/// loop knows nothing of them.
impl PlantLoop<'_> {
    /// The result of what was simulated so far (the whole run once [`PlantLoop::finished`]):
    /// metrics over the scenario's windows, clipped to the trace. `frames` supplies the
    /// counters only the caller knows (frames sent, the controller's accepted and rejected
    /// measurements); the reference counters are the plant's.
    pub fn into_result(
        self,
        scenario: &Scenario,
        strategy: Strategy,
        mut frames: FrameCounts,
    ) -> RunResult {
        let counts = self.counts();
        frames.references_accepted = counts.references_accepted;
        frames.references_missing = counts.references_missing;
        let trace = self.into_trace();
        let metrics = compute_metrics(
            strategy,
            &trace,
            &scenario.windows(),
            scenario.metrics.mode_hz,
            frames,
        );
        RunResult {
            strategy,
            trace,
            metrics,
        }
    }

    /// [`PlantLoop::into_result`] of a hosted controller ([`hosted_plant_loop`]), its metrics
    /// labelled `label` (e.g. `discon:libdiscon`).
    pub fn into_hosted_result(
        self,
        scenario: &Scenario,
        label: &str,
        frames: FrameCounts,
    ) -> RunResult {
        let mut result = self.into_result(scenario, Strategy::None, frames);
        label.clone_into(&mut result.metrics.controller);
        result
    }
}

/// Frame counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct FrameCounts {
    /// Frames sent on the bus (both directions).
    pub sent: u64,
    /// Measurements the controller accepted (in-process runs; 0 in runs over SocketCAN,
    /// where the remote node counts them: `controller-node --stats`).
    pub measurements_accepted: u64,
    /// Frames the controller rejected (decode or counter errors; in-process runs only, as
    /// `measurements_accepted`).
    pub controller_rejected: u64,
    /// Torque references the plant accepted.
    pub references_accepted: u64,
    /// Periods in which the plant got no valid, fresh reference (the previous one was held).
    pub references_missing: u64,
}

/// Metrics of one window of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowReport {
    /// LSS torque metrics (kN·m), whole window and steady part.
    pub lss_torque_knm: WindowMetrics,
    /// Grid power statistics over the whole window, kW.
    pub power_kw: Stats,
    /// Grid power statistics over the steady part, kW.
    pub power_steady_kw: Stats,
    /// Mean rotor speed over the steady part, rpm.
    pub rotor_speed_mean_rpm: f64,
    /// DELs of the detrended LSS torque over the whole window (the record minus its centred
    /// 2 s mean, [`crate::metrics::detrend`]), kN·m: the resonant fatigue load without the
    /// torque law's mean rise with speed.
    pub lss_detrended_del_knm: Del,
}

/// Metrics of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Controller that ran (`none`, `sdc`, `vic`).
    pub controller: String,
    /// Per-window reports (the first is the whole run).
    pub windows: Vec<WindowReport>,
    /// Frame counters.
    pub frames: FrameCounts,
    /// Fraction of periods with the VIC at medium or high.
    pub vic_engaged_fraction: f64,
    /// Time of the first period with the VIC at medium or high, s (`None`: never engaged).
    pub vic_first_engaged_s: Option<f64>,
}

impl RunMetrics {
    /// The report of the window labelled `label`.
    pub fn window(&self, label: &str) -> Option<&WindowReport> {
        self.windows
            .iter()
            .find(|w| w.lss_torque_knm.window.label == label)
    }
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Controller that ran ([`Strategy::None`] for a hosted library such as a DISCON one,
    /// whose name is in [`RunMetrics::controller`]).
    pub strategy: Strategy,
    /// The time series.
    pub trace: Trace,
    /// Its metrics.
    pub metrics: RunMetrics,
}

/// The controller configuration a scenario runs with: the shipped GRC default
/// ([`controller::Config::GRC`]) at the scenario's control rate ([`Config::at_rate`]), the chosen strategy, and
/// the torque law's `k_opt` taken from the plant's aerodynamics (generator side,
/// `k_opt,LSS / N³`) so that region 2 tracks the plant's own optimum.
pub fn controller_config(scenario: &Scenario, model: &PlantModel, strategy: Strategy) -> Config {
    let mut c = Config::GRC.at_rate(scenario.controller.rate_hz);
    c.strategy = strategy;
    let n = model.gear_ratio();
    c.torque.k_opt_nm_s2_per_rad2 =
        fixed::types::I32F32::from_num(model.aero().k_opt() / (n * n * n));
    c
}

/// The plant loop of a controller hosted outside this crate (a DISCON library,
/// `crate::discon_host`): the pre-roll and period of the scenario's `none` configuration, so
/// that the hosted controller starts on the same held operating point as the in-process one.
///
/// # Errors
/// [`RunError`] when the plant or the scenario's wind cannot be set up.
pub fn hosted_plant_loop<'m>(
    scenario: &Scenario,
    model: &'m PlantModel,
) -> Result<PlantLoop<'m>, RunError> {
    Ok(PlantLoop::new(
        scenario,
        model,
        &controller_config(scenario, model, Strategy::None),
    )?)
}

/// The controller's CAN node ([`controller::Node`]) on its bus endpoint: one
/// [`controller::Node::period`] per control period on the frame received (the plant sends one
/// measurement per period), its answer sent — the call the firmware makes on its tick.
struct ControllerNode {
    node: Node,
    bus: LocalEndpoint,
}

impl ControllerNode {
    /// One control period.
    fn period(&mut self) {
        let received = self.bus.try_receive().ok().flatten();
        if let Some(answer) = self.node.period(received.as_ref(), PeriodEnd::Tick) {
            // A full queue drops the answer: the plant then holds its last reference.
            let _ = self.bus.send(&answer);
        }
    }
}

/// Progress callback: called with the fraction of the run done (0..=1).
pub type Progress<'a> = &'a mut dyn FnMut(f64);

/// Run `scenario` on `model` with the controller configuration `config` (see
/// [`controller_config()`]); `progress` is called about once per simulated second.
pub fn run_with_config(
    scenario: &Scenario,
    model: &PlantModel,
    config: &Config,
    progress: Progress<'_>,
) -> Result<RunResult, RunError> {
    run_observed(scenario, model, config, progress, &mut |_, _| {})
}

/// [`run_with_config`], calling `observe(k, plant)` after each live period `k` has been
/// stepped (the plant then holds the state at `t_(k+1)`), e.g. to record element torques.
pub fn run_observed(
    scenario: &Scenario,
    model: &PlantModel,
    config: &Config,
    progress: Progress<'_>,
    observe: &mut dyn FnMut(usize, &PlantLoop<'_>),
) -> Result<RunResult, RunError> {
    let bus = InProcessBus {
        log: None,
        bitrate_bit_s: IN_PROCESS_BITRATE_BIT_S,
    };
    run_in_process(scenario, model, config, bus, progress, observe).map(|run| run.result)
}

/// A finished in-process run ([`run_in_process`]).
#[derive(Debug)]
pub struct InProcessRun {
    /// Trace and metrics.
    pub result: RunResult,
    /// Bus and timing figures of the in-memory bus, as a run over CAN reports them.
    pub bus: BusReport,
    /// The first error writing the candump log, if any (logging stopped there; the run
    /// completed).
    pub log_error: Option<std::io::Error>,
}

/// What a hosted run does after each simulated period (the `after` of [`period_loop::run`]):
/// for a live period `k`, `observe(k, plant)`, and `progress` about once per simulated second.
/// The in-process controller's runs and the DISCON runs share it.
pub(crate) fn after_live_period<'a>(
    scenario: &Scenario,
    periods: usize,
    progress: Progress<'a>,
    observe: &'a mut dyn FnMut(usize, &PlantLoop<'_>),
) -> impl FnMut(&PlantLoop<'_>, Option<usize>) + 'a {
    let every = (scenario.controller.rate_hz as usize).max(1);
    move |plant, live| {
        if let Some(k) = live {
            observe(k, plant);
            if k.is_multiple_of(every) {
                progress(k as f64 / periods as f64);
            }
        }
    }
}

/// Bit rate an in-process run's bus load refers to by default, bit/s (the bench's CAN bus).
pub const IN_PROCESS_BITRATE_BIT_S: u32 = 1_000_000;

/// The in-process bus's settings: the optional `candump -L` log of its frames (stamped on the
/// simulated period grid, interface `memory`) and the bit rate of its bus load.
#[derive(Debug)]
pub struct InProcessBus<'a> {
    /// Receives every frame the plant sent or received.
    pub log: Option<&'a mut CandumpLog>,
    /// Bit rate the bus load refers to, bit/s.
    pub bitrate_bit_s: u32,
}

/// The in-process run of [`run_observed`] with its bus figures: plant and controller on an
/// in-memory bus, the plant's side through a [`Link`] (counters, bus load, log) and the one
/// pacing loop ([`crate::period_loop`], in-process pacing).
///
/// # Errors
/// [`RunError`] when the run cannot start or the plant stopped on a non-finite value.
pub fn run_in_process(
    scenario: &Scenario,
    model: &PlantModel,
    config: &Config,
    bus: InProcessBus<'_>,
    progress: Progress<'_>,
    observe: &mut dyn FnMut(usize, &PlantLoop<'_>),
) -> Result<InProcessRun, RunError> {
    let coefficients = config
        .try_build()
        .map_err(|e| RunError::Controller(e.to_string()))?;
    let mut plant = PlantLoop::new(scenario, model, config)?;
    let memory = LocalBus::new(8);
    let mut plant_bus = memory.endpoint();
    let mut node = ControllerNode {
        node: Node::new(Controller::new(coefficients)),
        bus: memory.endpoint(),
    };
    let mut link = Link::new(&mut plant_bus, bus.log, bus.bitrate_bit_s);
    let mut after = after_live_period(scenario, plant.live_periods(), &mut *progress, observe);
    let mut peer = || node.period();
    // Pre-roll: the controller boots (supervisor start-up, filters, torque-law state) on the
    // initial operating point while the plant is held there, so t = 0 starts from a steady
    // operating point on both sides instead of a controller start-up transient.
    let started = std::time::Instant::now();
    let figures = period_loop::run(
        &mut plant,
        &mut link,
        &MonotonicClock,
        Pacing::InProcess(&mut peer),
        &AtomicBool::new(false),
        &mut after,
    );
    drop(after);
    let wall_s = started.elapsed().as_secs_f64();
    if let Some(e) = plant.non_finite() {
        return Err(RunError::NonFinite(e));
    }
    progress(1.0);
    let report = period_loop::bus_report(
        "memory",
        period_loop::Mode::InProcess,
        &plant,
        &link,
        &figures,
        wall_s,
    );
    let log_error = link.log_error.take();
    let frames = FrameCounts {
        // Frames on the bus, both directions.
        sent: link.sent + link.received,
        measurements_accepted: u64::from(node.node.accepted()),
        controller_rejected: node.node.rejected().iter().map(|&n| u64::from(n)).sum(),
        ..FrameCounts::default()
    };
    Ok(InProcessRun {
        result: plant.into_result(scenario, config.strategy, frames),
        bus: report,
        log_error,
    })
}

/// Run `scenario` with `strategy` and the default configuration ([`controller_config()`]).
pub fn run(
    scenario: &Scenario,
    model: &PlantModel,
    strategy: Strategy,
    progress: Progress<'_>,
) -> Result<RunResult, RunError> {
    let config = controller_config(scenario, model, strategy);
    run_with_config(scenario, model, &config, progress)
}

/// Build the plant model a scenario asks for (parameters, drivetrain and generator choice,
/// physics tick).
pub fn plant_model(scenario: &Scenario) -> Result<PlantModel, RunError> {
    let params = scenario.plant_params()?;
    Ok(PlantModel::new(
        &params,
        1.0 / f64::from(scenario.plant.physics_rate_hz),
    )?)
}

/// Metrics of a trace in each window.
pub fn compute_metrics(
    strategy: Strategy,
    trace: &Trace,
    windows: &[Window],
    mode_hz: f64,
    frames: FrameCounts,
) -> RunMetrics {
    let lss = window_metrics(&trace.torque_lss_knm, 0.0, trace.dt_s, windows, mode_hz);
    let detrended = detrend(&trace.torque_lss_knm, trace.dt_s, DETREND_WINDOW_S);
    let index = |t: f64| ((t / trace.dt_s).round().max(0.0) as usize).min(trace.time_s.len());
    let windows = lss
        .into_iter()
        .map(|m| {
            let a = index(m.window.start_s);
            let s = index(m.window.steady_start_s).max(a);
            let b = index(m.window.end_s).max(s);
            WindowReport {
                power_kw: Stats::of(&trace.power_kw[a..b]),
                power_steady_kw: Stats::of(&trace.power_kw[s..b]),
                rotor_speed_mean_rpm: Stats::of(&trace.rotor_speed_rpm[s..b]).mean,
                lss_detrended_del_knm: Del::of(
                    &detrended[a.min(detrended.len())..b.min(detrended.len())],
                    (b - a) as f64 * trace.dt_s,
                ),
                lss_torque_knm: m,
            }
        })
        .collect();
    let engaged = trace.vic_level.iter().filter(|&&l| l > 0).count();
    RunMetrics {
        controller: strategy.name().to_string(),
        windows,
        frames,
        vic_engaged_fraction: engaged as f64 / trace.vic_level.len().max(1) as f64,
        vic_first_engaged_s: trace
            .vic_level
            .iter()
            .position(|&l| l > 0)
            .map(|i| i as f64 * trace.dt_s),
    }
}
