//! Real-time pacing: one control period per tick of an absolute-deadline [`Ticker`] on the
//! monotonic clock.
//!
//! Period `k` (deadline `d_k = start + k·T`):
//! 1. wait for `d_k`; the lateness of the wake-up is the tick jitter;
//! 2. send measurement `k` (the state at `t_k`);
//! 3. advance the physics over `[t_k, t_k + T)` with the reference the plant holds, which
//!    is the one that arrived for measurement `k − 1` (or an older one when that was late
//!    or missing): like a sampled plant, a reference takes effect at the period boundary
//!    after it arrived;
//! 4. read frames until `d_{k+1}`; the reference echoing `k` is taken when it comes in time,
//!    otherwise the period counts as missing and the last reference holds. A reference
//!    arriving after `d_{k+1}` is stale (counted, ignored);
//! 5. a deadline miss is counted when the plant's own work, steps 1–3, ended after
//!    `d_{k+1}` (the next tick then fires late, and ticks catch up back-to-back: no drift
//!    from wall time). Waiting for a reference that does not come is not a miss: the wait
//!    ends at `d_{k+1}` by construction.
//!
//! The round trip is measured from the send in step 2 to the read of the reference; a
//! reference that arrived while step 3 was computing is read after it, so the figure
//! includes up to one period's physics compute time.

use super::{
    Pacing,
    pacing::{Clock, Ticker},
    timing::DurationStats,
};
use crate::{
    bus::Bus,
    closed_loop::{PlantLoop, Reception},
};
use can_transport::link::Link;
use protocol::ClassicFrame;
use std::{
    sync::atomic::{AtomicBool, Ordering},
    time::Duration,
};

/// Run `plant` to its end (or until `stop`) paced by `clock`.
pub(crate) fn run<B: Bus<Frame = ClassicFrame>>(
    plant: &mut PlantLoop<'_>,
    link: &mut Link<'_, B>,
    clock: &impl Clock,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&PlantLoop<'_>),
) -> Pacing {
    let period = Duration::from_secs_f64(plant.period_s());
    let mut ticker = Ticker::new(clock.now(), period);
    let mut round_trip = DurationStats::new();
    let mut jitter = DurationStats::new();
    let mut deadline_misses = 0;
    while !plant.finished() && !stop.load(Ordering::Relaxed) {
        let tick = ticker.wait(clock);
        jitter.record(tick.lateness);
        if let Some(f) = plant.measurement_frame::<ClassicFrame>() {
            link.send(&f);
        }
        let sent_at = clock.now();
        plant.step_period();
        let next = ticker.next_deadline();
        if clock.now() > next {
            deadline_misses += 1;
        }
        loop {
            let left = next.saturating_duration_since(clock.now());
            if let Some(f) = link.receive(left) {
                if plant.offer(&f) == Reception::Fresh {
                    round_trip.record(clock.now().saturating_duration_since(sent_at));
                    break;
                }
            } else if left.is_zero() || stop.load(Ordering::Relaxed) {
                break;
            }
        }
        plant.close_reference_window();
        progress(plant);
    }
    Pacing {
        round_trip,
        tick_jitter: Some(jitter),
        deadline_misses,
    }
}
