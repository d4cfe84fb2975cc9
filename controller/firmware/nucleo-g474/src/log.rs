//! The board's log: defmt over RTT, events only.
//!
//! What is logged: start-up (image identity, the configuration and the control rate), every
//! change of the supervisor's mode and of its latched fault, every `FaultReport` received from
//! another node, deadline misses (rate-limited, see [`MISS_LOG_PERIODS`]) and panics. Nothing is
//! logged for an ordinary period: the per-period cost is two compares, after the period's answer
//! has been sent and outside its cycle count.
//!
//! defmt sends an index into the ELF's `.defmt` string table plus the arguments' raw bytes; the
//! host (`probe-rs run`, or `defmt-print` on a captured RTT stream) formats the text, so a log
//! line costs the target a few dozen bytes of RTT buffer and no formatting code.

use controller::{
    Config,
    supervisor::{FaultCode, Mode},
};
use defmt::{error, info, warn};
use firmware::board::{Board, HEARTBEAT_PERIODS};
use protocol::{FaultReport, NodeId};

// Every line carries the time since boot, µs (embassy-time's driver, the 1 MHz tick of the
// `time-driver-any` timer).
defmt::timestamp!("{=u64:us}", embassy_time::Instant::now().as_micros());

/// Shortest spacing of two deadline-miss lines, control periods (one heartbeat period, 100 ms at
/// 1 kHz). A board that misses every period would otherwise write a line per period and, with a
/// host attached in blocking RTT mode, let the log pace the control loop; misses in between are
/// counted and reported with the next line.
pub const MISS_LOG_PERIODS: u32 = HEARTBEAT_PERIODS;

/// Name of a supervisor mode as logged.
const fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Startup => "start-up",
        Mode::Running => "running",
        Mode::CommLoss => "comm loss",
        Mode::Fault => "fault",
    }
}

/// Name of a latched fault as logged.
const fn fault_name(code: FaultCode) -> &'static str {
    match code {
        FaultCode::Overspeed => "overspeed",
        FaultCode::CommLossTimeout => "comm-loss timeout",
        FaultCode::Remote => "remote fault report",
    }
}

/// Logs the image's identity and the configuration it runs (once, at start-up).
///
/// `period_timeout_us` is the wait for a measurement before a period runs without one, µs;
/// `cycle_budget` the DWT cycles above which a period is a deadline miss.
pub fn startup(config: &Config, period_timeout_us: u64, cycle_budget: u32) {
    info!(
        "{=str} {=str}: converter controller, node {=u8}, Config::GRC",
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_VERSION"),
        NodeId::CONTROLLER.get()
    );
    info!(
        "control: strategy {=str}, rate {=u32} Hz, measurement timeout {=u64} us, budget {=u32} cycles per period",
        config.strategy.name(),
        config.control_rate_hz,
        period_timeout_us,
        cycle_budget
    );
    let t = &config.torque;
    info!(
        "torque law: cut-in {=f32} rad/s, rated {=f32} N*m, limits {=f32} .. {=f32} N*m, rate limit {=f32} N*m/s",
        t.cut_in_speed_rad_s.to_num::<f32>(),
        t.rated_torque_nm.to_num::<f32>(),
        t.min_torque_nm.to_num::<f32>(),
        t.max_torque_nm.to_num::<f32>(),
        t.max_rate_nm_per_s.to_num::<f32>()
    );
    let s = &config.supervisor;
    info!(
        "supervisor: start-up {=u32} periods, comm loss after {=u32}, fault after {=u32} (0: never), recovery {=u32}, overspeed {=f32} rad/s",
        s.startup_periods,
        s.comm_loss_periods,
        s.comm_loss_fault_periods,
        s.recovery_periods,
        s.overspeed_rad_s.to_num::<f32>()
    );
}

/// Logs a configuration that does not validate (the board then stays silent).
pub fn config_rejected(field: &'static str) {
    error!(
        "configuration rejected at `{=str}`: no torque references will be sent",
        field
    );
}

/// Logs a fault report received from another node (the control path ignores it).
pub fn fault_report_received(report: &FaultReport) {
    warn!(
        "fault report from node {=u8}: {=str}, active {=bool}, value {=i32}",
        report.node.get(),
        report.code.name(),
        report.active,
        report.value
    );
}

/// What was last logged, to log changes only.
#[derive(Debug)]
pub struct EventLog {
    mode: Mode,
    fault: Option<FaultCode>,
    /// The period of the last deadline-miss line, if any.
    last_miss_line: Option<u32>,
    /// Misses since that line that were not logged.
    misses_not_logged: u32,
}

impl EventLog {
    /// A log that starts from the board's current state (nothing to report yet).
    pub fn new(board: &Board) -> Self {
        Self {
            mode: board.path().node().controller().status().mode,
            fault: None,
            last_miss_line: None,
            misses_not_logged: 0,
        }
    }

    /// After a period that cost `cycles` (`missed`: it was over `budget`): logs a deadline
    /// miss (rate-limited) and any change of the supervisor's mode or latched fault.
    pub fn after_period(&mut self, board: &Board, cycles: u32, budget: u32, missed: bool) {
        let periods = board.periods();
        if missed {
            let due = self
                .last_miss_line
                .is_none_or(|p| periods.wrapping_sub(p) >= MISS_LOG_PERIODS);
            if due {
                warn!(
                    "deadline miss: period {=u32} took {=u32} cycles > {=u32} (worst {=u32}, {=i32} misses since reset, {=u32} not logged since the last line)",
                    periods,
                    cycles,
                    budget,
                    board.worst(),
                    board.overruns(),
                    self.misses_not_logged
                );
                self.last_miss_line = Some(periods);
                self.misses_not_logged = 0;
            } else {
                self.misses_not_logged = self.misses_not_logged.saturating_add(1);
            }
        }

        let controller = board.path().node().controller();
        let fault = controller.state().supervisor.fault();
        if fault != self.fault {
            match fault {
                Some(code) => error!(
                    "fault latched: {=str} at period {=u32}; torque ramps to zero",
                    fault_name(code),
                    periods
                ),
                None => info!("fault cleared at period {=u32}", periods),
            }
            self.fault = fault;
        }
        let mode = controller.status().mode;
        if mode != self.mode {
            info!(
                "mode {=str} -> {=str} at period {=u32}",
                mode_name(self.mode),
                mode_name(mode),
                periods
            );
            self.mode = mode;
        }
    }
}

/// Logs a panic's message and location (what a panic handler can say without `core::fmt`).
pub fn panic(info: &core::panic::PanicInfo) {
    let message = info.message().as_str().unwrap_or("(formatted message)");
    match info.location() {
        Some(at) => error!(
            "panic: {=str} at {=str}:{=u32}",
            message,
            at.file(),
            at.line()
        ),
        None => error!("panic: {=str}", message),
    }
}
