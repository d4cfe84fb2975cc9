//! Lock-step pacing: send measurement `k`, wait for the torque reference echoing it (up to
//! the reference timeout), then advance one control period. A timeout holds the last
//! reference and counts the period as missing. Deterministic whenever no timeout fires: the
//! plant sees exactly the reference sequence of the in-process run.

use super::{Pacing, timing::DurationStats};
use crate::{
    bus::Bus,
    closed_loop::{PlantLoop, Reception},
};
use can_transport::link::Link;
use protocol::ClassicFrame;
use std::{
    sync::atomic::{AtomicBool, Ordering},
    time::{Duration, Instant},
};

/// Run `plant` to its end (or until `stop`) in lock-step over `link`.
pub(crate) fn run<B: Bus<Frame = ClassicFrame>>(
    plant: &mut PlantLoop<'_>,
    link: &mut Link<'_, B>,
    reference_timeout: Duration,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&PlantLoop<'_>),
) -> Pacing {
    let mut round_trip = DurationStats::new();
    while !plant.finished() && !stop.load(Ordering::Relaxed) {
        if let Some(f) = plant.measurement_frame::<ClassicFrame>() {
            link.send(&f);
        }
        let sent_at = Instant::now();
        let deadline = sent_at + reference_timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if let Some(f) = link.receive(left) {
                if plant.offer(&f) == Reception::Fresh {
                    round_trip.record(sent_at.elapsed());
                    break;
                }
            } else if left.is_zero() || stop.load(Ordering::Relaxed) {
                break;
            }
        }
        plant.close_reference_window();
        plant.step_period();
        progress(plant);
    }
    Pacing {
        round_trip,
        tick_jitter: None,
        deadline_misses: 0,
    }
}
