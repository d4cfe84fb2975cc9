//! Timing and identity of the node loop ([`Settings`]).

use protocol::NodeId;
use std::time::Duration;

/// Heartbeat period: 10 Hz (protocol SPEC, "suggested 100 ms").
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(100);

/// How the node loop runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Settings {
    /// Control rate, Hz (from the controller configuration). One period = 1/rate.
    pub control_rate_hz: u32,
    /// Grace after the expected measurement time: the period timer runs a comm-loss period
    /// when no measurement was answered for one period plus this (then one every period).
    /// Default: one control period (the first timer period comes two periods after the last
    /// measurement).
    pub missing_after: Duration,
    /// This node's id (heartbeat `0x700 + id`, fault report `0x180 + id`). Default 2.
    pub node_id: NodeId,
    /// Heartbeat period (default [`HEARTBEAT_PERIOD`]).
    pub heartbeat_period: Duration,
}

impl Settings {
    /// Defaults for a control rate: a grace of one period, node 2, 10 Hz heartbeat.
    #[must_use]
    pub fn for_rate(control_rate_hz: u32) -> Self {
        let mut s = Self {
            control_rate_hz,
            missing_after: Duration::ZERO,
            node_id: NodeId::CONTROLLER,
            heartbeat_period: HEARTBEAT_PERIOD,
        };
        s.missing_after = s.period_k(1);
        s
    }

    /// The time of `k` control periods, exact to the nanosecond (`k·10⁹ / rate`, no
    /// accumulated rounding).
    #[must_use]
    pub fn period_k(&self, k: u64) -> Duration {
        let rate = u128::from(self.control_rate_hz.max(1));
        let ns = u128::from(k) * 1_000_000_000 / rate;
        Duration::from_nanos(u64::try_from(ns).unwrap_or(u64::MAX))
    }
}
