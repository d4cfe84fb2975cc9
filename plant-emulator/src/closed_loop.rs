//! The closed loop in one process: plant emulator and controller exchanging real protocol
//! frames through an in-memory bus, in lock-step at the controller period.
//!
//! # One control period `k` (period `T = 1 / controller.rate_hz`)
//!
//! 1. Plant side: the measurement at `t_k` (generator speed, rotor speed, electromagnetic
//!    torque; sequence number `k mod 256`) is encoded as a [`protocol::Measurement`] frame
//!    (postcard + CRC-8) and sent on the bus.
//! 2. Controller side: the controller crate's CAN node ([`controller::Node`]) handles every
//!    pending frame (`on_frame`: decode — id, length, CRC, ranges — sequence-counter check,
//!    one control period in the protocol's raw scaling) and answers with a
//!    [`protocol::TorqueReference`] frame (echoing the sequence number, with its own 4-bit
//!    alive counter and CRC); `on_period` runs a period without measurement when none was
//!    valid (the supervisor's comm-loss path).
//! 3. Plant side: the torque-reference frame is received and decoded; it is accepted when its
//!    alive counter is good and it echoes the sequence number just sent (otherwise the
//!    previous reference is held and the period counted as missing).
//! 4. The plant advances `physics_rate_hz / rate_hz` physics ticks with that reference held
//!    (zero-order hold).
//!
//! The same frames would cross a SocketCAN interface; only the transport differs
//! ([`crate::bus::Bus`]). Everything runs in one thread in a fixed order and the plant is
//! deterministic, so the same scenario and seed give bit-identical traces.

use crate::{
    bus::{
        Bus,
        memory::{Endpoint, Frame, MemoryBus},
    },
    metrics::{Stats, Window, WindowMetrics, window_metrics},
    plant::{PlantError, PlantInputs, PlantModel, PlantOutputs, PlantState},
    scenario::{Scenario, ScenarioError},
    wind::WindSource,
};
use controller::{Config, Controller, Node, Strategy};
use protocol::{AliveCounterCheck, CounterWidth, Measurement, Message};
use serde::Serialize;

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
}

/// Time series of a run, one sample per control period.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Sample period (the control period), s.
    pub dt_s: f64,
    /// Time at the start of each period, s.
    pub time_s: Vec<f64>,
    /// Hub-height wind speed, m/s.
    pub wind_m_s: Vec<f64>,
    /// Rotor speed, rpm.
    pub rotor_speed_rpm: Vec<f64>,
    /// Generator speed, rpm.
    pub gen_speed_rpm: Vec<f64>,
    /// Low-speed-shaft torque τ_opp (the paper's load), kN·m.
    pub torque_lss_knm: Vec<f64>,
    /// Aerodynamic torque, kN·m.
    pub torque_aero_knm: Vec<f64>,
    /// Electromagnetic torque (generator side, braking positive), N·m.
    pub torque_em_nm: Vec<f64>,
    /// Torque reference received by the plant (generator side), N·m.
    pub torque_ref_nm: Vec<f64>,
    /// Compensating torque τ_comp reported by the controller, N·m.
    pub torque_comp_nm: Vec<f64>,
    /// Power into the grid, mean over the period, kW.
    pub power_kw: Vec<f64>,
    /// VIC level reported by the controller (0 zero, 1 medium, 2 high).
    pub vic_level: Vec<u8>,
}

/// Frame counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct FrameCounts {
    /// Frames sent on the bus (both directions).
    pub sent: u64,
    /// Measurements the controller accepted.
    pub measurements_accepted: u64,
    /// Frames the controller rejected (decode or counter errors).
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
    /// Controller that ran.
    pub strategy: Strategy,
    /// The time series.
    pub trace: Trace,
    /// Its metrics.
    pub metrics: RunMetrics,
}

/// Lower-case name of a strategy (`none`, `sdc`, `vic`).
pub fn strategy_name(s: Strategy) -> &'static str {
    match s {
        Strategy::None => "none",
        Strategy::Sdc => "sdc",
        Strategy::Vic => "vic",
    }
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

/// The controller's CAN node ([`controller::Node`]) on its bus endpoint: every received frame
/// goes through [`controller::Node::on_frame`] (decode, counter check, control period,
/// torque-reference frame), then [`controller::Node::on_period`] covers a period without a
/// valid measurement — the same calls the firmware and the SocketCAN path make.
struct ControllerNode {
    node: Node,
    bus: Endpoint,
}

impl ControllerNode {
    /// One control period; returns whether a reference frame was sent.
    fn period(&mut self) -> bool {
        let mut sent = false;
        while let Ok(Some(frame)) = self.bus.try_receive() {
            if let Some(answer) = self.node.on_frame::<Frame>(&frame) {
                sent |= self.bus.send(&answer).is_ok();
            }
        }
        if let Some(answer) = self.node.on_period::<Frame>() {
            sent |= self.bus.send(&answer).is_ok();
        }
        sent
    }
}

/// Progress callback: called with the fraction of the run done (0..=1).
pub type Progress<'a> = &'a mut dyn FnMut(f64);

/// Run `scenario` on `model` with the controller configuration `config` (see
/// [`controller_config`]); `progress` is called about once per simulated second.
pub fn run_with_config(
    scenario: &Scenario,
    model: &PlantModel,
    config: &Config,
    progress: Progress<'_>,
) -> Result<RunResult, RunError> {
    let coefficients = config
        .try_build()
        .map_err(|e| RunError::Controller(e.to_string()))?;
    let wind: WindSource = scenario.wind_source()?;
    let rate = scenario.controller.rate_hz;
    let ticks_per_period = (scenario.plant.physics_rate_hz / rate) as usize;
    let dt_ctrl = 1.0 / f64::from(rate);
    let periods = (scenario.duration_s * f64::from(rate)).round() as usize;
    let pitch = model.aero().fine_pitch_deg();

    let bus = MemoryBus::new(8);
    let mut plant_bus = bus.endpoint();
    let mut node = ControllerNode {
        node: Node::new(Controller::new(coefficients)),
        bus: bus.endpoint(),
    };

    // Start at a steady operating point: the torque law's torque at the initial speed.
    let w0 = scenario.initial.rotor_speed_rpm * core::f64::consts::PI / 30.0;
    let n = model.gear_ratio();
    let t0 = model.aero().k_opt() * w0 * w0 / n;
    let mut state: PlantState = model.steady_state(w0, t0);
    let mut out = PlantOutputs {
        generator_speed_rad_s: model.generator_speed_rad_s(&state),
        rotor_speed_rad_s: model.rotor_speed_rad_s(&state),
        torque_em_nm: t0,
        lss_torque_nm: model.lss_torque_nm(&state),
        aero_torque_nm: t0 * n,
        ..PlantOutputs::default()
    };
    let mut power_w = t0 * out.generator_speed_rad_s;
    let mut torque_ref = t0;
    let mut comp = 0.0;
    let mut level = 0u8;
    let mut reference_check = AliveCounterCheck::new(CounterWidth::Alive4);
    let mut frames = FrameCounts::default();
    let mut trace = Trace {
        dt_s: dt_ctrl,
        ..Trace::default()
    };
    let progress_every = (rate as usize).max(1);
    let rpm = 30.0 / core::f64::consts::PI;
    // Pre-roll: the controller boots (supervisor start-up, filters, torque-law state) on the
    // initial operating point while the plant is held there, so t = 0 starts from a steady
    // operating point on both sides instead of a controller start-up transient.
    let preroll = preroll_periods(config);
    for k in 0..preroll + periods {
        let live = k >= preroll;
        let t = k.saturating_sub(preroll) as f64 * dt_ctrl;
        let seq = (k % 256) as u8;
        // 1. Measurement frame out.
        let m = Measurement::from_si(
            seq,
            out.generator_speed_rad_s,
            out.rotor_speed_rad_s,
            out.torque_em_nm,
        );
        if let Some(f) = Message::Measurement(m).to_frame::<Frame>()
            && plant_bus.send(&f).is_ok()
        {
            frames.sent += 1;
        }
        // 2. Controller period.
        if node.period() {
            frames.sent += 1;
        }
        // 3. Torque reference in.
        let mut fresh = false;
        while let Ok(Some(f)) = plant_bus.try_receive() {
            if let Ok(Message::TorqueReference(r)) = Message::from_frame(&f)
                && reference_check.check(r.alive.get()).is_ok()
                && r.echo_seq == seq
            {
                torque_ref = r.torque_ref_nm();
                comp = r.torque_comp_nm();
                level = r.status.vic_level as u8;
                fresh = true;
            }
        }
        if fresh {
            frames.references_accepted += 1;
        } else {
            frames.references_missing += 1;
        }
        if !live {
            continue;
        }
        let k = k - preroll;
        // The state at t_k, with the reference applied over [t_k, t_k + T).
        trace.time_s.push(t);
        trace.wind_m_s.push(wind.speed_m_s(t));
        trace.rotor_speed_rpm.push(out.rotor_speed_rad_s * rpm);
        trace.gen_speed_rpm.push(out.generator_speed_rad_s * rpm);
        trace.torque_lss_knm.push(out.lss_torque_nm * 1e-3);
        trace.torque_aero_knm.push(out.aero_torque_nm * 1e-3);
        trace.torque_em_nm.push(out.torque_em_nm);
        trace.torque_ref_nm.push(torque_ref);
        trace.torque_comp_nm.push(comp);
        trace.power_kw.push(power_w * 1e-3);
        trace.vic_level.push(level);
        // 4. Physics ticks with the reference held.
        let mut p_sum = 0.0;
        for j in 0..ticks_per_period {
            let tj = t + j as f64 * model.dt_s();
            out = model.step(
                &mut state,
                &PlantInputs {
                    torque_ref_nm: torque_ref,
                    wind_m_s: wind.speed_m_s(tj),
                    pitch_deg: pitch,
                },
            );
            p_sum += out.generator.grid_power_w;
        }
        power_w = p_sum / ticks_per_period as f64;
        if k.is_multiple_of(progress_every) {
            progress(k as f64 / periods as f64);
        }
    }
    progress(1.0);
    frames.measurements_accepted = u64::from(node.node.accepted());
    frames.controller_rejected = node.node.rejected().iter().map(|&n| u64::from(n)).sum();
    let metrics = compute_metrics(
        config.strategy,
        &trace,
        &scenario.windows(),
        scenario.metrics.mode_hz,
        frames,
    );
    Ok(RunResult {
        strategy: config.strategy,
        trace,
        metrics,
    })
}

/// Control periods the controller runs on the held initial operating point before t = 0: its
/// supervisor start-up plus one second for the torque law's rate limit and the filters.
pub fn preroll_periods(config: &Config) -> usize {
    config.supervisor.startup_periods as usize + config.control_rate_hz as usize
}

/// Run `scenario` with `strategy` and the default configuration ([`controller_config`]).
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
                lss_torque_knm: m,
            }
        })
        .collect();
    let engaged = trace.vic_level.iter().filter(|&&l| l > 0).count();
    RunMetrics {
        controller: strategy_name(strategy).to_string(),
        windows,
        frames,
        vic_engaged_fraction: engaged as f64 / trace.vic_level.len().max(1) as f64,
    }
}
