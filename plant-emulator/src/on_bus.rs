//! Hardware-in-the-loop runs: the plant on a CAN bus, the controller in another process
//! (`controller-node`) or thread, exchanging the protocol's frames.
//!
//! [`run`] drives the same plant side as the in-process loop
//! ([`crate::closed_loop::PlantLoop`]: measurement out, reference in with its checks,
//! physics with the reference held, trace) over any [`Bus`] of classic frames — a SocketCAN
//! interface ([`crate::bus::socketcan`]) or the in-memory bus — through the one pacing loop
//! ([`crate::period_loop`]) in one of two modes:
//!
//! - [`Mode::Lockstep`]: a period advances when its reference has arrived; with no timeout
//!   the trace is bit-identical to the in-process run's;
//! - [`Mode::Realtime`]: absolute deadlines on the monotonic clock ([`pacing`]); late or
//!   missing references hold the last one.
//!
//! Every frame is counted, added to the bus load ([`bus_load`]) and optionally logged in
//! `candump -L` format ([`candump_log`]); timing goes into HDR histograms ([`timing`]);
//! [`BusReport`] is the result. A `stop` flag (set by SIGINT/SIGTERM in the CLI) ends the
//! run early with the result of what was simulated so far.

pub use crate::period_loop::{BusReport, Mode, timing};
pub use can_transport::{bus_load, candump_log, pacing};

use crate::controller_seam::Config;
use crate::{
    bus::Bus,
    closed_loop::{FrameCounts, PlantLoop, Progress, RunError, RunResult},
    period_loop::{self, Pacing},
    plant::PlantModel,
    scenario::Scenario,
};
use can_transport::link::Link;
use candump_log::CandumpLog;
use protocol::ClassicFrame;
use std::{
    sync::atomic::AtomicBool,
    time::{Duration, Instant},
};

/// Settings of a HIL run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BusRunOptions {
    /// Interface name for the report and the candump log (`vcan0`; `memory` for the
    /// in-memory bus).
    pub interface: String,
    /// Pacing mode ([`Mode::Lockstep`] or [`Mode::Realtime`]; [`Mode::InProcess`] is the
    /// in-process harness's, [`crate::closed_loop::run_in_process`], and runs lock-step here).
    pub mode: Mode,
    /// Lock-step: how long to wait for a period's reference before holding the last one.
    /// Default 1 s.
    pub reference_timeout: Duration,
    /// Bit rate the bus load refers to, bit/s. Default 1 Mbit/s.
    pub bitrate_bit_s: u32,
}

impl BusRunOptions {
    /// Lock-step on `interface` with the defaults (1 s reference timeout, 1 Mbit/s).
    pub fn lockstep(interface: &str) -> Self {
        Self {
            interface: interface.to_string(),
            mode: Mode::Lockstep,
            reference_timeout: Duration::from_secs(1),
            bitrate_bit_s: 1_000_000,
        }
    }

    /// Real time on `interface` with the defaults.
    pub fn realtime(interface: &str) -> Self {
        Self {
            mode: Mode::Realtime,
            ..Self::lockstep(interface)
        }
    }
}

/// A finished (or interrupted) HIL run.
#[derive(Debug, Clone)]
pub struct BusRun {
    /// Trace and metrics, as an in-process run gives them.
    pub result: RunResult,
    /// Bus and timing figures.
    pub bus: BusReport,
}

/// Why a HIL run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HilError {
    /// The run could not start (scenario, plant, controller configuration).
    #[error(transparent)]
    Run(#[from] RunError),
    /// The candump log could not be written.
    #[error("candump log: {0}")]
    Log(#[from] std::io::Error),
}

/// The run's connection to the outside: the bus, the optional candump log and the stop flag
/// (set by SIGINT/SIGTERM in the CLI; the run then ends after the current period).
#[derive(Debug)]
pub struct BusRunIo<'a, B> {
    /// The bus to the controller.
    pub bus: &'a mut B,
    /// Receives every frame sent or received.
    pub log: Option<&'a mut CandumpLog>,
    /// Stops the run early when set.
    pub stop: &'a AtomicBool,
}

/// Run `scenario` on `model` against a remote controller configured as `config` (the
/// strategy only labels the run; the pre-roll length must match the remote's start-up, see
/// [`crate::closed_loop::preroll_periods`]) over `io.bus`, until the end or until `io.stop`
/// is set; `progress` gets the fraction done about once per simulated second.
///
/// # Errors
/// [`HilError::Run`] when the scenario cannot start, [`HilError::Log`] when the candump log
/// could not be written (the run itself still completed).
pub fn run<B: Bus<Frame = ClassicFrame>>(
    scenario: &Scenario,
    model: &PlantModel,
    config: &Config,
    options: &BusRunOptions,
    io: BusRunIo<'_, B>,
    progress: Progress<'_>,
) -> Result<BusRun, HilError> {
    let mut plant = PlantLoop::new(scenario, model, config).map_err(RunError::from)?;
    let stop = io.stop;
    let mut link = Link::new(io.bus, io.log, options.bitrate_bit_s);
    let total = plant.total_periods().max(1);
    let every = (scenario.controller.rate_hz as usize).max(1);
    let mut after = |p: &PlantLoop<'_>, _live: Option<usize>| {
        if p.period().is_multiple_of(every) {
            progress(p.period() as f64 / total as f64);
        }
    };
    let pacing = match options.mode {
        Mode::Realtime => Pacing::Realtime,
        Mode::Lockstep | Mode::InProcess => Pacing::Lockstep {
            reference_timeout: options.reference_timeout,
        },
    };
    let mode = pacing.mode();
    let started = Instant::now();
    let figures = period_loop::run(
        &mut plant,
        &mut link,
        &pacing::MonotonicClock,
        pacing,
        stop,
        &mut after,
    );
    let wall_s = started.elapsed().as_secs_f64();
    if let Some(e) = plant.non_finite() {
        return Err(HilError::Run(RunError::NonFinite(e)));
    }
    if plant.finished() {
        progress(1.0);
    }
    let bus_report =
        period_loop::bus_report(&options.interface, mode, &plant, &link, &figures, wall_s);
    // Frames on the bus, both directions, as the emulator saw them.
    let frames = FrameCounts {
        sent: link.sent + link.received,
        ..FrameCounts::default()
    };
    if let Some(e) = link.log_error.take() {
        return Err(HilError::Log(e));
    }
    Ok(BusRun {
        result: plant.into_result(scenario, config.strategy, frames),
        bus: bus_report,
    })
}
