//! Supervisor: start-up, running, communication loss, fault latch and recovery.
//!
//! ```text
//!            startup_periods valid            comm_loss_periods missing
//!  Startup ─────────────────────────▶ Running ─────────────────────────▶ CommLoss
//!     ▲  ▲                              │                                  │  │
//!     │  └──────── recovery_periods consecutive valid measurements ───────┘  │
//!     │                                 │ overspeed / remote fault             │ comm_loss_fault_periods
//!     │                                 ▼                                      ▼
//!     └──────────── clear_fault() (speed below limit) ────────────────── Fault (latched)
//! ```
//! * **Startup**: filters primed with the first measurement, τ_comp = 0; the torque rate
//!   limit starts from that measurement's electromagnetic torque (bumpless restart) and the
//!   reference moves from there to the region-2 torque at the rate limit.
//! * **CommLoss**: τ_comp = 0; the torque reference is held at the last region-2 value or
//!   ramped to zero ([`CommLossAction`]), always through the rate limit.
//! * **Fault**: torque reference ramps to zero and stays there until [`crate::Controller::clear_fault`].

use crate::{
    ConfigError,
    error::{inconsistent, range},
    q::MAX_GEN_SPEED_Q16,
};
use fixed::types::I16F16;

/// What the torque reference does while the measurement stream is lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommLossAction {
    /// Hold the last region-2 torque (τ_comp removed through the rate limit).
    Hold,
    /// Ramp to zero at the torque rate limit.
    RampToZero,
}

/// Supervisor configuration (times in control periods).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorConfig {
    /// Valid measurements after (re)start before compensation is enabled (filters settle).
    pub startup_periods: u32,
    /// Periods without a valid measurement that declare communication loss (N ≥ 1).
    pub comm_loss_periods: u32,
    /// Behaviour during communication loss.
    pub comm_loss_action: CommLossAction,
    /// Periods without a valid measurement that latch a fault (0: never). Must exceed
    /// `comm_loss_periods` when set.
    pub comm_loss_fault_periods: u32,
    /// Consecutive valid measurements that end communication loss.
    pub recovery_periods: u32,
    /// Generator overspeed that latches a fault, rad/s; below 512 rad/s (the measurement's
    /// range). GRC default 313 rad/s = 1.2 × rated (261 rad/s).
    pub overspeed_rad_s: I16F16,
}

/// Integer supervisor settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SupervisorSettings {
    /// See [`SupervisorConfig`].
    pub config: SupervisorConfigInt,
    /// Overspeed limit (Q16.16 rad/s).
    pub overspeed_q16: i32,
}

/// [`SupervisorConfig`] without its `fixed` field (integer only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SupervisorConfigInt {
    /// See [`SupervisorConfig::startup_periods`].
    pub startup_periods: u32,
    /// See [`SupervisorConfig::comm_loss_periods`].
    pub comm_loss_periods: u32,
    /// See [`SupervisorConfig::comm_loss_action`].
    pub comm_loss_action: CommLossAction,
    /// See [`SupervisorConfig::comm_loss_fault_periods`].
    pub comm_loss_fault_periods: u32,
    /// See [`SupervisorConfig::recovery_periods`].
    pub recovery_periods: u32,
}

impl SupervisorConfig {
    /// Validates the configuration into integer settings (configuration time only).
    ///
    /// # Errors
    /// A zero `comm_loss_periods` or `recovery_periods`, a `comm_loss_fault_periods` that is
    /// set but not above `comm_loss_periods`, an overspeed limit outside (0, 512) rad/s.
    pub fn try_build(&self) -> Result<SupervisorSettings, ConfigError> {
        let c = self;
        if c.comm_loss_periods == 0 {
            return Err(range("supervisor.comm_loss_periods", "must be >= 1"));
        }
        if c.recovery_periods == 0 {
            return Err(range("supervisor.recovery_periods", "must be >= 1"));
        }
        if c.comm_loss_fault_periods != 0 && c.comm_loss_fault_periods <= c.comm_loss_periods {
            return Err(inconsistent(
                "supervisor.comm_loss_fault_periods",
                "must be 0 (never) or greater than supervisor.comm_loss_periods",
            ));
        }
        if c.overspeed_rad_s <= I16F16::ZERO {
            return Err(range("supervisor.overspeed_rad_s", "must be > 0"));
        }
        if c.overspeed_rad_s >= I16F16::from_bits(MAX_GEN_SPEED_Q16) {
            return Err(range(
                "supervisor.overspeed_rad_s",
                "must be below 512 rad/s, the measurement's generator-speed range (it could never trip)",
            ));
        }
        Ok(SupervisorSettings {
            config: SupervisorConfigInt {
                startup_periods: c.startup_periods,
                comm_loss_periods: c.comm_loss_periods,
                comm_loss_action: c.comm_loss_action,
                comm_loss_fault_periods: c.comm_loss_fault_periods,
                recovery_periods: c.recovery_periods,
            },
            overspeed_q16: c.overspeed_rad_s.to_bits(),
        })
    }
}

/// Operating mode reported in the status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Waiting for the filters to settle; no compensation.
    Startup,
    /// Normal operation.
    Running,
    /// No valid measurement for `comm_loss_periods`.
    CommLoss,
    /// A fault is latched.
    Fault,
}

/// Why a fault was latched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultCode {
    /// Generator speed above `overspeed_rad_s`.
    Overspeed,
    /// No valid measurement for `comm_loss_fault_periods`.
    CommLossTimeout,
    /// Another node reported a fault.
    Remote,
}

/// Supervisor state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Supervisor {
    mode: Mode,
    fault: Option<FaultCode>,
    /// Consecutive valid measurements in the current mode.
    valid_in_row: u32,
    /// Consecutive periods without a valid measurement.
    missing_in_row: u32,
}

impl Default for Supervisor {
    fn default() -> Self {
        Self {
            mode: Mode::Startup,
            fault: None,
            valid_in_row: 0,
            missing_in_row: 0,
        }
    }
}

/// What the controller must do this period, decided by the supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Action {
    /// Prime filter states with this sample, no compensation.
    Prime,
    /// Run the filters, no compensation yet.
    Settle,
    /// Normal control.
    Control,
    /// Hold the last output (a measurement is late but comm loss is not declared yet).
    Repeat,
    /// Communication loss / recovery: τ_comp = 0, hold or ramp.
    Safe,
    /// Fault: ramp to zero.
    Shutdown,
}

impl Supervisor {
    /// Current mode.
    pub const fn mode(&self) -> Mode {
        self.mode
    }

    /// The latched fault, if any.
    pub const fn fault(&self) -> Option<FaultCode> {
        self.fault
    }

    pub(crate) fn latch(&mut self, code: FaultCode) {
        if self.fault.is_none() {
            self.fault = Some(code);
        }
        self.mode = Mode::Fault;
    }

    /// A valid measurement arrived (overspeed already checked by the caller).
    pub(crate) fn on_valid(&mut self, cfg: &SupervisorConfigInt) -> Action {
        self.missing_in_row = 0;
        let first = self.valid_in_row == 0;
        self.valid_in_row = self.valid_in_row.saturating_add(1);
        match self.mode {
            Mode::Fault => Action::Shutdown,
            Mode::Startup => {
                if first {
                    Action::Prime
                } else if self.valid_in_row > cfg.startup_periods {
                    self.mode = Mode::Running;
                    Action::Control
                } else {
                    Action::Settle
                }
            }
            Mode::Running => Action::Control,
            Mode::CommLoss => {
                if self.valid_in_row >= cfg.recovery_periods {
                    self.mode = Mode::Startup;
                    self.valid_in_row = 1;
                    Action::Prime
                } else {
                    Action::Safe
                }
            }
        }
    }

    /// A period passed without a valid measurement.
    pub(crate) fn on_missing(&mut self, cfg: &SupervisorConfigInt) -> Action {
        self.missing_in_row = self.missing_in_row.saturating_add(1);
        if cfg.comm_loss_fault_periods != 0 && self.missing_in_row >= cfg.comm_loss_fault_periods {
            self.latch(FaultCode::CommLossTimeout);
        }
        match self.mode {
            Mode::Fault => Action::Shutdown,
            Mode::CommLoss => {
                self.valid_in_row = 0;
                Action::Safe
            }
            Mode::Startup | Mode::Running => {
                if self.missing_in_row >= cfg.comm_loss_periods {
                    self.mode = Mode::CommLoss;
                    self.valid_in_row = 0;
                    Action::Safe
                } else {
                    Action::Repeat
                }
            }
        }
    }

    /// Clears a latched fault; the controller restarts through Startup. Returns whether a
    /// fault was cleared.
    pub(crate) fn clear(&mut self) -> bool {
        if self.mode == Mode::Fault {
            *self = Self::default();
            true
        } else {
            false
        }
    }
}
