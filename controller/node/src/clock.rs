//! Time for the node loop ([`Clock`]).

use std::time::{Duration, Instant};

/// A monotonic clock: time since an arbitrary fixed epoch. The loop keeps absolute deadlines
/// on it (`next = anchor + k·period`), never `sleep(period)`.
pub trait Clock {
    /// Now, since the clock's epoch.
    fn now(&self) -> Duration;
}

/// The OS monotonic clock (`CLOCK_MONOTONIC` through [`Instant`]); the epoch is its creation.
#[derive(Debug, Clone, Copy)]
pub struct MonotonicClock {
    epoch: Instant,
}

impl MonotonicClock {
    /// A clock whose epoch is now.
    #[must_use]
    pub fn new() -> Self {
        Self {
            epoch: Instant::now(),
        }
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MonotonicClock {
    fn now(&self) -> Duration {
        self.epoch.elapsed()
    }
}
