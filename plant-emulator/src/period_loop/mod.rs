//! The plant side's one pacing loop: every run, in-process or over a CAN bus, goes through
//! [`run`], with one of three [`Pacing`]s.
//!
//! Period `k` (control period `T`, deadline `d_k = start + k·T` of the [`Ticker`]):
//!
//! 1. real time only: wait for `d_k`; the lateness of the wake-up is the tick jitter;
//! 2. send measurement `k` (the state at `t_k`) through the [`Link`], which counts it, adds it
//!    to the bus load and logs it;
//! 3. collect the torque reference echoing `k` ([`PlantLoop::offer`] for each frame read):
//!    - [`Pacing::InProcess`]: the controller's period runs in this thread (the `peer`
//!      callback), then every frame pending on the bus is read; as fast as the CPU goes and
//!      deterministic;
//!    - [`Pacing::Lockstep`]: read frames until the fresh reference or the reference timeout;
//!      deterministic whenever no timeout fires;
//!    - [`Pacing::Realtime`]: first advance the physics (step 4) with the reference held from
//!      the previous period, then read frames until `d_{k+1}`: like a sampled plant, a
//!      reference takes effect at the period boundary after it arrived. A deadline miss is
//!      counted when the plant's own work ended after `d_{k+1}` (the next tick then fires
//!      late and ticks catch up back-to-back: no drift from wall time); waiting for a
//!      reference that does not come is not a miss;
//! 4. close the reference window (the period counts as accepted or missing) and advance the
//!    physics over `[t_k, t_k + T)` with the reference held.
//!
//! The round trip is measured from the send in step 2 to the read of the fresh reference (in
//! process on every [`IN_PROCESS_ROUND_TRIP_EVERY`]-th period only); in real time a reference
//! that arrived while step 4 was computing is read after it, so the figure includes up to one
//! period's physics compute time. [`Figures`] and the [`Link`]'s
//! counters make the run's [`BusReport`] ([`bus_report`]), the same figures for every pacing.

mod report;
pub mod timing;

pub use report::{BusReport, Mode};

use crate::{
    bus::Bus,
    plant_loop::{PlantLoop, Reception},
};
use can_transport::{
    link::Link,
    pacing::{Clock, Ticker},
};
use protocol::ClassicFrame;
use std::{
    sync::atomic::{AtomicBool, Ordering},
    time::{Duration, Instant},
};
use timing::DurationStats;

/// In process, the round trip is timed on every this-many-th period (period index a
/// multiple of it, the first included): two clock reads cost about as much as the controller
/// node's whole period, and the other pacings time every period.
pub const IN_PROCESS_ROUND_TRIP_EVERY: usize = 8;

/// How [`run`] paces the plant against the controller.
pub enum Pacing<'a> {
    /// The controller runs in this thread: `peer` runs its period on the other endpoint of an
    /// in-memory bus after each measurement is sent.
    InProcess(&'a mut dyn FnMut()),
    /// A period advances when its reference has arrived, or after `reference_timeout`
    /// (the last reference held).
    Lockstep {
        /// How long to wait for a period's reference.
        reference_timeout: Duration,
    },
    /// One period per tick of an absolute-deadline ticker on the clock.
    Realtime,
}

impl Pacing<'_> {
    /// The mode this pacing reports as.
    pub fn mode(&self) -> Mode {
        match self {
            Self::InProcess(_) => Mode::InProcess,
            Self::Lockstep { .. } => Mode::Lockstep,
            Self::Realtime => Mode::Realtime,
        }
    }
}

/// What the pacing loop measured.
#[derive(Debug, Clone, Default)]
pub struct Figures {
    /// Measurement sent to fresh reference read.
    pub round_trip: DurationStats,
    /// Lateness of each tick against its deadline (real time only).
    pub tick_jitter: Option<DurationStats>,
    /// Periods whose plant work ended after the next deadline (real time only).
    pub deadline_misses: u64,
}

/// Run `plant` to its end (or until `stop`) over `link`, paced by `pacing` on `clock`.
/// `after(plant, live)` is called after every period with the live period index just
/// simulated (`None` in the pre-roll).
pub fn run<B: Bus<Frame = ClassicFrame>, C: Clock>(
    plant: &mut PlantLoop<'_>,
    link: &mut Link<'_, B>,
    clock: &C,
    mut pacing: Pacing<'_>,
    stop: &AtomicBool,
    after: &mut dyn FnMut(&PlantLoop<'_>, Option<usize>),
) -> Figures {
    let period = Duration::from_secs_f64(plant.period_s());
    let mut ticker = Ticker::new(clock.now(), period);
    let mut figures = Figures {
        tick_jitter: matches!(pacing, Pacing::Realtime).then(DurationStats::new),
        ..Figures::default()
    };
    // In-process frames carry no wire time: the log stamps them on the simulated period grid
    // from the wall-clock start, µs since the Unix epoch.
    let log_start_us = matches!(pacing, Pacing::InProcess(_)).then(unix_time_us);
    let period_us = period.as_micros();
    while !plant.finished() && !stop.load(Ordering::Relaxed) {
        if let Some(jitter) = figures.tick_jitter.as_mut() {
            jitter.record(ticker.wait(clock).lateness);
        }
        if let Some(start) = log_start_us {
            let offset = period_us.saturating_mul(plant.period() as u128);
            link.set_log_time_us(Some(
                start.saturating_add(u64::try_from(offset).unwrap_or(u64::MAX)),
            ));
        }
        if let Some(f) = plant.measurement_frame::<ClassicFrame>() {
            link.send(&f);
        }
        let live = match &mut pacing {
            Pacing::InProcess(peer) => {
                // The clock costs about as much as the node's period here: sample it.
                let sent_at = plant
                    .period()
                    .is_multiple_of(IN_PROCESS_ROUND_TRIP_EVERY)
                    .then(|| clock.now());
                peer();
                while let Some(f) = link.receive(Duration::ZERO) {
                    if let (Reception::Fresh, Some(sent_at)) = (plant.offer(&f), sent_at) {
                        figures
                            .round_trip
                            .record(clock.now().saturating_duration_since(sent_at));
                    }
                }
                plant.close_reference_window();
                plant.step_period()
            }
            Pacing::Lockstep { reference_timeout } => {
                let sent_at = clock.now();
                let deadline = sent_at + *reference_timeout;
                wait_for_reference(plant, link, clock, sent_at, deadline, stop, &mut figures);
                plant.close_reference_window();
                plant.step_period()
            }
            Pacing::Realtime => {
                let sent_at = clock.now();
                let live = plant.step_period();
                let next = ticker.next_deadline();
                if clock.now() > next {
                    figures.deadline_misses += 1;
                }
                wait_for_reference(plant, link, clock, sent_at, next, stop, &mut figures);
                plant.close_reference_window();
                live
            }
        };
        after(plant, live);
    }
    figures
}

/// Reads frames until the fresh reference of the open window, `deadline`, or `stop`.
fn wait_for_reference<B: Bus<Frame = ClassicFrame>, C: Clock>(
    plant: &mut PlantLoop<'_>,
    link: &mut Link<'_, B>,
    clock: &C,
    sent_at: Instant,
    deadline: Instant,
    stop: &AtomicBool,
    figures: &mut Figures,
) {
    loop {
        let left = deadline.saturating_duration_since(clock.now());
        if let Some(f) = link.receive(left) {
            if plant.offer(&f) == Reception::Fresh {
                figures
                    .round_trip
                    .record(clock.now().saturating_duration_since(sent_at));
                return;
            }
        } else if left.is_zero() || stop.load(Ordering::Relaxed) {
            return;
        }
    }
}

fn unix_time_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX))
}

/// The bus report of a finished (or stopped) run: the [`Link`]'s counters, the plant's
/// reference counters and the pacing's [`Figures`]. The bus load refers to the wall-clock
/// span in real time and to the simulated span otherwise (the load the same traffic puts on
/// the bus at real-time pace).
pub fn bus_report<B: Bus<Frame = ClassicFrame>>(
    interface: &str,
    mode: Mode,
    plant: &PlantLoop<'_>,
    link: &Link<'_, B>,
    figures: &Figures,
    wall_s: f64,
) -> BusReport {
    let periods = plant.period() as u64;
    let counts = plant.counts();
    let span_s = match mode {
        Mode::Realtime => wall_s,
        Mode::Lockstep | Mode::InProcess => periods as f64 * plant.period_s(),
    };
    BusReport {
        interface: interface.to_string(),
        mode,
        tick_jitter_us: figures
            .tick_jitter
            .as_ref()
            .and_then(DurationStats::percentiles),
        deadline_misses: figures.deadline_misses,
        round_trip_us: figures.round_trip.percentiles(),
        bus_load_percent: link.load.percent(span_s),
        bitrate_bit_s: link.load.bitrate_bit_s(),
        bus_bits: link.load.bits(),
        frames_sent: link.sent,
        frames_received: link.received,
        frames_rejected: counts.frames_rejected + counts.references_stale,
        references_stale: counts.references_stale,
        references_missing: counts.references_missing,
        references_accepted: counts.references_accepted,
        max_torque_ref_step_nm: plant.max_torque_ref_step_nm(),
        send_errors: link.send_errors,
        receive_errors: link.receive_errors,
        periods,
        wall_s,
        interrupted: !plant.finished(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        bus::local::LocalBus,
        closed_loop,
        controller_seam::{Controller, Node, PeriodEnd, Strategy},
        scenario::Scenario,
    };
    use can_transport::pacing::MonotonicClock;
    use std::cell::Cell;

    /// The real clock, counting its reads.
    struct CountingClock(Cell<usize>);

    impl Clock for CountingClock {
        fn now(&self) -> Instant {
            self.0.set(self.0.get() + 1);
            MonotonicClock.now()
        }
        fn sleep_until(&self, deadline: Instant) {
            MonotonicClock.sleep_until(deadline);
        }
    }

    #[test]
    fn in_process_the_round_trip_is_timed_on_every_eighth_period_only() {
        let mut sc = Scenario::from_toml_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/const9.toml"
        ))
        .expect("shipped scenario");
        sc.duration_s = 1.0;
        let model = closed_loop::plant_model(&sc).expect("model");
        let config = closed_loop::controller_config(&sc, &model, Strategy::Vic);
        let mut plant = PlantLoop::new(&sc, &model, &config).expect("plant loop");
        let memory = LocalBus::new(8);
        let (mut plant_bus, mut node_bus) = (memory.endpoint(), memory.endpoint());
        let mut node = Node::new(Controller::new(config.try_build().expect("config")));
        let mut peer = || {
            let received = node_bus.try_receive().ok().flatten();
            if let Some(answer) = node.period(received.as_ref(), PeriodEnd::Tick) {
                let _ = node_bus.send(&answer);
            }
        };
        let mut link = Link::new(&mut plant_bus, None, 1_000_000);
        let clock = CountingClock(Cell::new(0));
        let figures = run(
            &mut plant,
            &mut link,
            &clock,
            Pacing::InProcess(&mut peer),
            &AtomicBool::new(false),
            &mut |_, _| {},
        );
        assert!(plant.finished());
        let periods = plant.period();
        let timed = periods.div_ceil(IN_PROCESS_ROUND_TRIP_EVERY);
        assert!(periods > 1000, "pre-roll and 1 s at 1 kHz: {periods}");
        // Every period has its reference back at once, so each timed period records one.
        assert_eq!(figures.round_trip.count(), timed as u64);
        // The ticker's start and two reads per timed period.
        assert_eq!(clock.0.get(), 1 + 2 * timed);
    }
}
