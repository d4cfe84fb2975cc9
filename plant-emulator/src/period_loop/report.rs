//! The `"bus"` object of a run's metrics JSON (in-process or over a CAN bus), also printed at
//! the end of a run over a CAN bus.

use super::timing::Percentiles;
use serde::Serialize;
use std::fmt;

/// How the plant is paced against the controller ([`super::Pacing`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The controller in the same thread on an in-memory bus, one period after each
    /// measurement: deterministic, as fast as the CPU goes.
    InProcess,
    /// The plant advances a control period only when that period's torque reference arrived
    /// (or its timeout passed): deterministic, as fast as the bus and the controller go.
    Lockstep,
    /// A fixed tick on the monotonic clock with absolute deadlines; late or missing
    /// references hold the last one.
    Realtime,
}

impl Mode {
    /// `in_process` / `lockstep` / `realtime`.
    pub fn name(self) -> &'static str {
        match self {
            Self::InProcess => "in_process",
            Self::Lockstep => "lockstep",
            Self::Realtime => "realtime",
        }
    }
}

/// Bus and timing figures of a run (the metrics JSON's `"bus"` objects).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BusReport {
    /// CAN interface (e.g. `vcan0`; `memory` for the in-memory bus of an in-process run).
    pub interface: String,
    /// Pacing mode.
    pub mode: Mode,
    /// Lateness of each period's measurement send against its absolute deadline, µs
    /// (real time only; `null` in lock-step, which has no deadlines).
    pub tick_jitter_us: Option<Percentiles>,
    /// Periods whose plant work (measurement out, physics, frame handling) was not done by
    /// the next deadline (real time only; 0 in lock-step).
    pub deadline_misses: u64,
    /// Speed → torque round trip: measurement sent to its torque reference read, µs
    /// (`null` when no reference came back); in process timed on every
    /// [`IN_PROCESS_ROUND_TRIP_EVERY`](super::IN_PROCESS_ROUND_TRIP_EVERY)-th period.
    pub round_trip_us: Option<Percentiles>,
    /// Bus load, percent of `bitrate_bit_s`: the bits of every frame the emulator sent or
    /// received, with the worst-case stuffing bound ([`can_transport::bus_load`]), over the
    /// wall-clock span of the run (real time) or its simulated span (lock-step and
    /// in-process: the load the same traffic puts on the bus at real-time pace).
    pub bus_load_percent: f64,
    /// Bit rate the load refers to, bit/s.
    pub bitrate_bit_s: u32,
    /// Bits counted for the load.
    pub bus_bits: u64,
    /// Frames the emulator sent.
    pub frames_sent: u64,
    /// Frames the emulator received (every id).
    pub frames_received: u64,
    /// Received frames the plant rejected (decode errors, alive-counter errors) or ignored
    /// as stale (a valid reference echoing another measurement).
    pub frames_rejected: u64,
    /// Of `frames_rejected`: valid references echoing another measurement.
    pub references_stale: u64,
    /// Periods in which no fresh reference arrived in time (the last one was held).
    pub references_missing: u64,
    /// Periods whose fresh reference arrived in time.
    pub references_accepted: u64,
    /// Largest change of the torque reference between consecutive periods as the plant
    /// applied it, N·m.
    pub max_torque_ref_step_nm: f64,
    /// Sends that failed (transmit queue full, socket error).
    pub send_errors: u64,
    /// Receive errors (socket errors, error frames).
    pub receive_errors: u64,
    /// Control periods run, pre-roll included.
    pub periods: u64,
    /// Wall-clock duration of the run, s.
    pub wall_s: f64,
    /// True when the run was stopped by SIGINT/SIGTERM before its end (the outputs hold
    /// what was simulated until then).
    pub interrupted: bool,
}

impl fmt::Display for BusReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = |x: &Option<Percentiles>| match x {
            Some(p) => format!("p50 {:.1} / p99 {:.1} / max {:.1} µs", p.p50, p.p99, p.max),
            None => "n/a".to_string(),
        };
        writeln!(
            f,
            "bus {} ({}): {} periods in {:.2} s wall{}",
            self.interface,
            self.mode.name(),
            self.periods,
            self.wall_s,
            if self.interrupted {
                ", INTERRUPTED"
            } else {
                ""
            }
        )?;
        writeln!(
            f,
            "  tick jitter      {} ; deadline misses {}",
            p(&self.tick_jitter_us),
            self.deadline_misses
        )?;
        writeln!(f, "  round trip       {}", p(&self.round_trip_us))?;
        writeln!(
            f,
            "  bus load         {:.2} % of {} kbit/s (worst-case stuffing)",
            self.bus_load_percent,
            self.bitrate_bit_s / 1000
        )?;
        writeln!(
            f,
            "  frames           {} sent, {} received, {} rejected ({} stale), {} send errors, {} receive errors",
            self.frames_sent,
            self.frames_received,
            self.frames_rejected,
            self.references_stale,
            self.send_errors,
            self.receive_errors
        )?;
        write!(
            f,
            "  references       {} accepted, {} missing (held); max applied step {:.1} N·m",
            self.references_accepted, self.references_missing, self.max_torque_ref_step_nm
        )
    }
}
