//! Hosting a Bladed-style DISCON controller library (ROSCO's `libdiscon.so`, this project's
//! `libcontroller_discon.so`, any other) in the closed loop, in place of the controller node.
//!
//! The library sits behind the protocol as a [`DisconNode`] on the in-memory bus: each
//! control period the plant's measurement frame goes to the node, whose library call gets the
//! frame's quantised speeds and torque in avrSWAP, and the node's torque-reference frame (the
//! demand avrSWAP(47), 0.5 N·m steps) is applied through the same converter model as any
//! controller's. The calls follow ROSCO's own Python client (`ControllerInterface`, `sim.py`):
//! one first call (status 0) at t = 0, then one time step (status 1) per control period from
//! t = 0, a final call (status -1) at the end. Time starts at the first pre-roll period (the
//! library boots on the held operating point like the in-process controller). What the frame
//! does not carry is constant, as on a CAN bus (`discon_host::node`): the blade pitch is the
//! plant's fine pitch, the hub wind speed avrSWAP(27) is 0.
//!
//! The library is loaded and called by [`discon_host::DisconHost`] (the same code the
//! `discon-node` binary puts behind the protocol on SocketCAN). Its error flag is honoured:
//! `aviFAIL < 0` stops the run with its `avcMSG`, `aviFAIL > 0` is a warning whose message is
//! kept and shown. Its generator contactor avrSWAP(35) is honoured as ServoDyn does: 0 switches
//! the torque off. Its pitch demand avrSWAP(45) is recorded but not applied: the plant holds
//! fine pitch (region 2 only).
//!
//! The library runs in this process. A library that dies (a Fortran runtime error in ROSCO
//! terminates the process) ends the run without outputs, as the outputs are only written,
//! atomically, after the run; its runtime prints the reason on stderr. A child process would
//! let the emulator report it itself; it is not needed for the outputs' integrity.

use crate::{
    bus::local::LocalBus,
    closed_loop::{
        FrameCounts, IN_PROCESS_BITRATE_BIT_S, PlantLoop, RunError, RunResult, after_live_period,
        hosted_plant_loop,
    },
    metrics::Stats,
    period_loop::{self, Pacing},
    plant::PlantModel,
    scenario::Scenario,
};
use can_transport::{link::Link, pacing::MonotonicClock};
pub use discon_host::{
    DisconDemands, DisconHost, DisconInputs, DisconNode, HostError, NodeError, NodeSettings,
};
use protocol::NodeId;
use std::{
    sync::atomic::{AtomicBool, Ordering},
    time::Duration,
};

/// Why a DISCON run could not be set up or stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DisconError {
    /// The library could not be loaded or failed a call.
    #[error(transparent)]
    Host(#[from] HostError),
    /// The plant or scenario could not be set up.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The node failed otherwise (not on the in-memory bus).
    #[error(transparent)]
    Node(NodeError),
}

/// A finished run with a DISCON library.
#[derive(Debug, Clone)]
pub struct DisconRun {
    /// Trace and metrics (labelled `label`).
    pub result: RunResult,
    /// The library's collective pitch demand over the live periods, deg (not applied).
    pub pitch_demand_deg: Stats,
    /// The fine pitch the plant held, deg.
    pub fine_pitch_deg: f64,
}

/// Runs `scenario` on `model` with the DISCON library of `host` as the controller; the
/// result's controller name is `label`. `progress` is called about once per simulated second.
///
/// The library sits behind the protocol as a [`DisconNode`] on the other endpoint of the
/// in-memory bus, the node the `discon-node` binary puts on SocketCAN, and the plant goes
/// through the one pacing loop ([`period_loop`], in-process pacing) as with any controller.
/// The pre-roll is the in-process controller's ([`hosted_plant_loop`]).
///
/// # Errors
/// [`DisconError`] when the plant cannot be built or the library fails.
pub fn run(
    scenario: &Scenario,
    model: &PlantModel,
    host: &mut DisconHost,
    label: &str,
    progress: crate::closed_loop::Progress<'_>,
) -> Result<DisconRun, DisconError> {
    run_observed(scenario, model, host, label, progress, &mut |_, _| {})
}

/// [`run`], calling `observe(k, plant)` after each live period `k` has been simulated (as
/// [`crate::closed_loop::run_observed`] does for the in-process controller; the campaign
/// records element torques this way).
///
/// # Errors
/// As [`run`].
pub fn run_observed(
    scenario: &Scenario,
    model: &PlantModel,
    host: &mut DisconHost,
    label: &str,
    progress: crate::closed_loop::Progress<'_>,
    observe: &mut dyn FnMut(usize, &PlantLoop<'_>),
) -> Result<DisconRun, DisconError> {
    let mut plant = hosted_plant_loop(scenario, model)?;
    let fine_pitch_deg = model.aero().fine_pitch_deg();
    let preroll = plant.total_periods() - plant.live_periods();
    let memory = LocalBus::new(8);
    let mut plant_bus = memory.endpoint();
    let settings = NodeSettings {
        control_rate_hz: scenario.controller.rate_hz,
        pitch_rad: fine_pitch_deg.to_radians(),
        node_id: NodeId::CONTROLLER,
        // Not sent in-process: `poll` answers frames only.
        heartbeat_period: Duration::from_millis(100),
    };
    let mut node = DisconNode::new(memory.endpoint(), &mut *host, settings);
    let mut link = Link::new(&mut plant_bus, None, IN_PROCESS_BITRATE_BIT_S);
    let stop = AtomicBool::new(false);
    let mut failure = None;
    let mut pitch_deg = Vec::with_capacity(plant.total_periods());
    let mut peer = || {
        if failure.is_some() {
            return;
        }
        match node.poll() {
            Ok(()) => pitch_deg.push(
                node.last_demands()
                    .map_or(f64::NAN, |d| d.pitch_rad.to_degrees()),
            ),
            Err(e) => {
                failure = Some(e);
                stop.store(true, Ordering::Relaxed);
            }
        }
    };
    let mut after = after_live_period(scenario, plant.live_periods(), &mut *progress, observe);
    period_loop::run(
        &mut plant,
        &mut link,
        &MonotonicClock,
        Pacing::InProcess(&mut peer),
        &stop,
        &mut after,
    );
    drop(after);
    if let Some(e) = failure {
        return Err(node_error(e));
    }
    if let Some(e) = plant.non_finite() {
        return Err(RunError::NonFinite(e).into());
    }
    node.finish().map_err(node_error)?;
    progress(1.0);
    let counts = node.counts();
    let frames = FrameCounts {
        // Frames on the bus, both directions.
        sent: link.sent + link.received,
        measurements_accepted: counts.measurements_answered,
        controller_rejected: counts.rejected_total(),
        ..FrameCounts::default()
    };
    Ok(DisconRun {
        result: plant.into_hosted_result(scenario, label, frames),
        pitch_demand_deg: Stats::of(pitch_deg.get(preroll..).unwrap_or_default()),
        fine_pitch_deg,
    })
}

/// The in-memory bus cannot fail a read, so a node error is the library's.
fn node_error(e: NodeError) -> DisconError {
    match e {
        NodeError::Library(h) => DisconError::Host(h),
        other => DisconError::Node(other),
    }
}
