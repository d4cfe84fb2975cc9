//! The plant side of the closed loop, one control period at a time ([`PlantLoop`]): the
//! measurement frame out, the torque-reference frames in with their checks, the physics ticks
//! with the reference held, the trace. Every pacing of [`crate::period_loop`] drives it; the
//! results it ends in are [`crate::closed_loop`]'s.

use crate::{
    controller_seam::Config,
    plant::{PlantInputs, PlantModel, PlantOutputs, PlantState},
    scenario::{Scenario, ScenarioError},
    sensors::Sensors,
    trace::Trace,
    wind::WindSource,
};
use protocol::{AliveCounterCheck, CounterWidth, Measurement, Message};
use serde::Serialize;

/// Largest accepted step of the torque reference's 4-bit alive counter: up to 3 lost
/// references between two accepted ones (AUTOSAR E2E `MaxDeltaCounter`). With a gap-free
/// check one lost reference would also reject the next good one as a counter jump, so a single
/// lost frame cost two periods; freshness is decided by the echoed sequence number anyway.
/// The protocol's value for the TorqueReference stream, which `canlog` applies too.
pub const REFERENCE_MAX_DELTA: u8 = protocol::MessageKind::TorqueReference.max_delta();

/// A plant output that stopped being finite (NaN or ±inf), and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFinite {
    /// The quantity, as named in the trace (`gen_speed`, `torque_lss`, ...).
    pub quantity: &'static str,
    /// Its value (NaN or ±inf).
    pub value: f64,
    /// Simulated time at the end of the period that produced it, s.
    pub time_s: f64,
}

impl core::fmt::Display for NonFinite {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "the plant's {} became {} at t = {:.4} s; the run stopped (check the scenario's \
             wind and initial state)",
            self.quantity, self.value, self.time_s
        )
    }
}

impl std::error::Error for NonFinite {}

/// Control periods the controller runs on the held initial operating point before t = 0: its
/// supervisor start-up plus one second for the torque law's rate limit and the filters.
pub fn preroll_periods(config: &Config) -> usize {
    config.supervisor.startup_periods as usize + config.control_rate_hz as usize
}

/// What the plant made of one received frame ([`PlantLoop::offer`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reception {
    /// The torque reference for the measurement just sent, with a good alive counter: it is
    /// applied (zero-order hold) from now on.
    Fresh,
    /// A torque reference with a good alive counter that echoes another measurement (late,
    /// or delayed past the next measurement): ignored.
    Stale,
    /// A frame that fails decoding (id, length, CRC, ranges) or a torque reference whose
    /// alive counter repeats or jumps: ignored.
    Rejected(protocol::ErrorKind),
    /// A valid frame of another message (heartbeat, fault report, measurement): ignored.
    Other,
}

/// Counters of the plant side of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct PlantCounts {
    /// Periods whose torque reference arrived fresh ([`Reception::Fresh`]).
    pub references_accepted: u64,
    /// Periods without a fresh reference (the previous one was held).
    pub references_missing: u64,
    /// Valid references that echoed another measurement ([`Reception::Stale`]).
    pub references_stale: u64,
    /// Frames rejected by decoding or the alive-counter check ([`Reception::Rejected`]).
    pub frames_rejected: u64,
    /// Valid frames of other messages ([`Reception::Other`]).
    pub frames_other: u64,
}

/// The plant side of the closed loop, one control period at a time: the measurement frame
/// out, the torque-reference frames in with their checks, the physics ticks with the
/// reference held, the trace. The in-process run ([`crate::closed_loop::run_with_config`]) and the HIL runs
/// over SocketCAN ([`crate::on_bus`]) drive the same object; only the transport and the order
/// of the calls differ:
///
/// - lock-step (in-process and `--mode lockstep`): [`PlantLoop::measurement`], then
///   [`PlantLoop::offer`] for each received frame until the fresh reference is there,
///   [`PlantLoop::close_reference_window`], [`PlantLoop::step_period`] (the reference for
///   measurement `k` is applied over `[t_k, t_k + T)`);
/// - real time: [`PlantLoop::measurement`], [`PlantLoop::step_period`] with the reference
///   held from the previous period, then the offers until the next deadline and
///   [`PlantLoop::close_reference_window`] (a reference is applied from the period boundary
///   after it arrived, as a sampled plant would).
///
/// The first [`preroll_periods`] periods hold the plant at its initial operating point while
/// the controller boots; their frames are exchanged but no physics runs and nothing is traced.
#[derive(Debug)]
pub struct PlantLoop<'m> {
    model: &'m PlantModel,
    wind: WindSource,
    state: PlantState,
    out: PlantOutputs,
    power_w: f64,
    torque_ref: f64,
    comp: f64,
    level: u8,
    reference_check: AliveCounterCheck,
    counts: PlantCounts,
    trace: Trace,
    preroll: usize,
    periods: usize,
    ticks_per_period: usize,
    pitch: f64,
    k: usize,
    expected_seq: u8,
    fresh: bool,
    previous_applied_nm: f64,
    max_ref_step_nm: f64,
    sensors: Sensors,
    /// The measured `[generator, rotor]` speeds the next measurement frame carries, rad/s.
    measured_rad_s: [f64; 2],
    non_finite: Option<NonFinite>,
}

impl<'m> PlantLoop<'m> {
    /// The plant of `scenario` on `model`, at its initial operating point (the torque law's
    /// torque at the initial speed against the aerodynamic torque at t = 0, quasi-static), with
    /// the pre-roll of `config`.
    ///
    /// # Errors
    /// [`ScenarioError`] when the scenario's wind cannot be built.
    pub fn new(
        scenario: &Scenario,
        model: &'m PlantModel,
        config: &Config,
    ) -> Result<Self, ScenarioError> {
        let wind: WindSource = scenario.wind_source()?;
        let rate = scenario.controller.rate_hz;
        let ticks_per_period = (scenario.plant.physics_rate_hz / rate) as usize;
        let dt_ctrl = 1.0 / f64::from(rate);
        let periods = (scenario.duration_s * f64::from(rate)).round() as usize;
        let pitch = model.aero().fine_pitch_deg();
        // Start where the scenario says: at the initial speed with the torque law's torque on
        // the generator and the wind's azimuth-averaged aerodynamic torque on the rotor at t = 0.
        // They need not balance (const9 starts below its optimum and accelerates), so the
        // drivetrain starts at the quasi-static accelerating solution for those two torques:
        // every twist carries the torque that accelerates what is behind it, and no elastic
        // mode rings from t = 0 ([`PlantModel::quasi_static_state`]).
        let w0 = scenario.initial.rotor_speed_rpm * core::f64::consts::PI / 30.0;
        let n = model.gear_ratio();
        let t0 = model.aero().k_opt() * w0 * w0 / n;
        let aero0 = model.aero().mean_torque_nm(wind.speed_m_s(0.0), w0, pitch);
        let state: PlantState = model.quasi_static_state(w0, aero0, t0);
        let out = PlantOutputs {
            generator_speed_rad_s: model.generator_speed_rad_s(&state),
            rotor_speed_rad_s: model.rotor_speed_rad_s(&state),
            torque_em_nm: t0,
            lss_torque_nm: model.lss_torque_nm(&state),
            aero_torque_nm: aero0,
            ..PlantOutputs::default()
        };
        let power_w = t0 * out.generator_speed_rad_s;
        let speeds0 = [out.generator_speed_rad_s, out.rotor_speed_rad_s];
        let sensors = Sensors::new(&scenario.sensors, dt_ctrl, scenario.seed, speeds0);
        Ok(Self {
            sensors,
            measured_rad_s: speeds0,
            model,
            wind,
            state,
            out,
            power_w,
            torque_ref: t0,
            comp: 0.0,
            level: 0,
            reference_check: AliveCounterCheck::with_max_delta(
                CounterWidth::Alive4,
                REFERENCE_MAX_DELTA,
            ),
            counts: PlantCounts::default(),
            trace: Trace::with_capacity(dt_ctrl, periods),
            preroll: preroll_periods(config),
            periods,
            ticks_per_period,
            pitch,
            k: 0,
            expected_seq: 0,
            fresh: false,
            previous_applied_nm: t0,
            max_ref_step_nm: 0.0,
            non_finite: None,
        })
    }

    /// Periods of the run including the pre-roll.
    pub fn total_periods(&self) -> usize {
        self.preroll + self.periods
    }

    /// Live (traced) periods of the run: the scenario's duration times the control rate.
    pub fn live_periods(&self) -> usize {
        self.periods
    }

    /// The index of the next period to step (pre-roll included).
    pub fn period(&self) -> usize {
        self.k
    }

    /// True once every period has been stepped, or the plant stopped on a non-finite value
    /// ([`PlantLoop::non_finite`]).
    pub fn finished(&self) -> bool {
        self.k >= self.total_periods() || self.non_finite.is_some()
    }

    /// The first plant output that was not finite, if any: the loop then counts as finished
    /// and the run is an error ([`crate::closed_loop::RunError::NonFinite`]), not a result.
    pub fn non_finite(&self) -> Option<NonFinite> {
        self.non_finite
    }

    /// The control period, s.
    pub fn period_s(&self) -> f64 {
        self.trace.dt_s
    }

    /// Hub-height wind speed at the start of the next period, m/s (the wind of the first live
    /// period during the pre-roll).
    pub fn wind_m_s(&self) -> f64 {
        let live = self.k.saturating_sub(self.preroll);
        self.wind.speed_m_s(live as f64 * self.trace.dt_s)
    }

    /// The measurement of the current state (sequence number `k mod 256` of the next period
    /// `k`); opens that period's reference window: [`PlantLoop::offer`] now waits for the
    /// reference echoing this sequence number.
    pub fn measurement(&mut self) -> Measurement {
        let seq = (self.k % 256) as u8;
        self.expected_seq = seq;
        self.fresh = false;
        Measurement::from_si(
            seq,
            self.measured_rad_s[0],
            self.measured_rad_s[1],
            self.out.torque_em_nm,
        )
    }

    /// [`PlantLoop::measurement`] as a protocol frame (postcard + CRC-8).
    pub fn measurement_frame<F: embedded_can::Frame>(&mut self) -> Option<F> {
        Message::Measurement(self.measurement()).to_frame::<F>()
    }

    /// Handle one received frame: a torque reference with a good alive counter that echoes
    /// the measurement of the open window becomes the applied reference.
    pub fn offer<F: embedded_can::Frame>(&mut self, frame: &F) -> Reception {
        let r = match Message::from_frame(frame) {
            Ok(Message::TorqueReference(r)) => r,
            Ok(_) => {
                self.counts.frames_other += 1;
                return Reception::Other;
            }
            Err(e) => {
                self.counts.frames_rejected += 1;
                return Reception::Rejected(e.kind());
            }
        };
        if let Err(e) = self.reference_check.check(r.alive.get()) {
            self.counts.frames_rejected += 1;
            return Reception::Rejected(e.kind());
        }
        if r.echo_seq != self.expected_seq {
            self.counts.references_stale += 1;
            return Reception::Stale;
        }
        self.torque_ref = r.torque_ref_nm();
        self.comp = r.torque_comp_nm();
        self.level = r.status.vic_level as u8;
        self.fresh = true;
        Reception::Fresh
    }

    /// End the reference window of the last measurement: counts it accepted or missing.
    /// Returns whether a fresh reference arrived.
    pub fn close_reference_window(&mut self) -> bool {
        if self.fresh {
            self.counts.references_accepted += 1;
        } else {
            self.counts.references_missing += 1;
        }
        self.fresh
    }

    /// Step period `k`: in the pre-roll nothing moves; afterwards the state at `t_k` is
    /// traced and the plant advances `physics_rate / control_rate` ticks with the current
    /// reference held. Returns the live period index just simulated (`None` in the
    /// pre-roll or after the end).
    pub fn step_period(&mut self) -> Option<usize> {
        if self.finished() {
            return None;
        }
        let k = self.k;
        self.k += 1;
        if k < self.preroll {
            return None;
        }
        let k = k - self.preroll;
        let rpm = 30.0 / core::f64::consts::PI;
        let t = k as f64 * self.trace.dt_s;
        let (out, trace) = (&self.out, &mut self.trace);
        // The state at t_k, with the reference applied over [t_k, t_k + T).
        trace.time_s.push(t);
        trace.wind_m_s.push(self.wind.speed_m_s(t));
        trace.rotor_speed_rpm.push(out.rotor_speed_rad_s * rpm);
        trace.gen_speed_rpm.push(out.generator_speed_rad_s * rpm);
        trace.torque_lss_knm.push(out.lss_torque_nm * 1e-3);
        trace.torque_aero_knm.push(out.aero_torque_nm * 1e-3);
        trace.torque_em_nm.push(out.torque_em_nm);
        trace.torque_ref_nm.push(self.torque_ref);
        trace.torque_comp_nm.push(self.comp);
        trace.power_kw.push(self.power_w * 1e-3);
        trace.vic_level.push(self.level);
        self.max_ref_step_nm = self
            .max_ref_step_nm
            .max((self.torque_ref - self.previous_applied_nm).abs());
        self.previous_applied_nm = self.torque_ref;
        // Physics ticks with the reference held; the shaft angles for the encoders
        // (trapezoidal per tick). The ticks work on locals and store the outputs into `self`
        // once, after the last tick, rather than every output of every tick.
        let (model, wind, state) = (self.model, &self.wind, &mut self.state);
        let (torque_ref_nm, pitch_deg) = (self.torque_ref, self.pitch);
        let mut out = self.out;
        let mut p_sum = 0.0;
        let mut d_angle = [0.0; 2];
        let dt_s = model.dt_s();
        let h = 0.5 * dt_s;
        for j in 0..self.ticks_per_period {
            let tj = t + j as f64 * dt_s;
            let w0 = [out.generator_speed_rad_s, out.rotor_speed_rad_s];
            out = model.step(
                state,
                &PlantInputs {
                    torque_ref_nm,
                    wind_m_s: wind.speed_m_s(tj),
                    pitch_deg,
                },
            );
            p_sum += out.generator.grid_power_w;
            d_angle[0] += h * (w0[0] + out.generator_speed_rad_s);
            d_angle[1] += h * (w0[1] + out.rotor_speed_rad_s);
        }
        self.out = out;
        self.power_w = p_sum / self.ticks_per_period as f64;
        self.measured_rad_s = self.sensors.measure(
            d_angle,
            [self.out.generator_speed_rad_s, self.out.rotor_speed_rad_s],
        );
        let end_s = t + self.trace.dt_s;
        let o = &self.out;
        self.non_finite = [
            ("gen_speed", o.generator_speed_rad_s),
            ("rotor_speed", o.rotor_speed_rad_s),
            ("torque_em", o.torque_em_nm),
            ("torque_lss", o.lss_torque_nm),
            ("torque_aero", o.aero_torque_nm),
            ("power", self.power_w),
        ]
        .into_iter()
        .find(|(_, v)| !v.is_finite())
        .map(|(quantity, value)| NonFinite {
            quantity,
            value,
            time_s: end_s,
        });
        Some(k)
    }

    /// The plant's counters so far.
    pub fn counts(&self) -> PlantCounts {
        self.counts
    }

    /// Largest change of the applied torque reference between consecutive live periods
    /// (the first against the initial operating point's torque), N·m.
    pub fn max_torque_ref_step_nm(&self) -> f64 {
        self.max_ref_step_nm
    }

    /// The trace so far.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// The plant state now (after the last stepped period), e.g. for element torques
    /// ([`PlantModel::element_torques_nm`]).
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// The trace, taking it (the end of the run).
    pub fn into_trace(self) -> Trace {
        self.trace
    }
}
