//! Per-frame handling cost of the node loop on the host: `NodeLoop::handle_frame` for a valid
//! measurement (decode, control period, encode, transmit to a null port, timer re-arm, state
//! check), with the real monotonic clock. Prints the best 10 000-frame block and the mean.
//!
//! `cargo bench -p controller-node --bench handle_frame`

use controller::{Config, Controller, Node};
use controller_node::{Bus, MonotonicClock, NodeLoop, Settings};
use protocol::{ClassicFrame, Measurement, Message};
use std::{hint::black_box, time::Duration, time::Instant};

/// A bus that drops what it is given and never has a frame.
struct NullBus;

/// [`NullBus`] never fails.
#[derive(Debug, thiserror::Error)]
#[error("never")]
struct Never;

impl embedded_can::Error for Never {
    fn kind(&self) -> embedded_can::ErrorKind {
        embedded_can::ErrorKind::Other
    }
}

impl Bus for NullBus {
    type Frame = ClassicFrame;
    type Error = Never;

    fn send(&mut self, frame: &ClassicFrame) -> Result<(), Never> {
        black_box(frame);
        Ok(())
    }

    fn try_receive(&mut self) -> Result<Option<ClassicFrame>, Never> {
        Ok(None)
    }

    fn receive_timeout(&mut self, _: Duration) -> Result<Option<ClassicFrame>, Never> {
        Ok(None)
    }
}

fn main() {
    const BLOCK: u32 = 10_000;
    const BLOCKS: u32 = 50;
    let config = Config::GRC;
    let node = Node::new(Controller::new(config.try_build().expect("GRC is valid")));
    let mut l = NodeLoop::new(
        NullBus,
        MonotonicClock,
        node,
        Settings::for_rate(config.control_rate_hz),
    );
    // Pre-encoded frames with a slowly varying speed (the detector and filters do real work).
    let frames: Vec<ClassicFrame> = (0..256u32)
        .map(|k| {
            let w = 150.0 + 2.0 * (f64::from(k) * 0.05).sin();
            #[allow(clippy::cast_possible_truncation)]
            let m = Measurement::from_si(k as u8, w, w / 81.49, 1200.0);
            Message::Measurement(m).to_frame().expect("8-byte frame")
        })
        .collect();
    let mut best = f64::INFINITY;
    let total = Instant::now();
    let mut k = 0usize;
    for _ in 0..BLOCKS {
        let t = Instant::now();
        for _ in 0..BLOCK {
            l.handle_frame(&frames[k % 256]);
            k += 1;
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / f64::from(BLOCK));
    }
    let mean = total.elapsed().as_secs_f64() * 1e9 / f64::from(BLOCK * BLOCKS);
    let s = l.stats();
    assert_eq!(s.accepted, u64::from(BLOCK * BLOCKS), "{s:?}");
    println!(
        "handle_frame (valid measurement, GRC VIC config, null port): best block {best:.0} ns/frame, \
         mean {mean:.0} ns/frame over {} frames (supervisor {})",
        BLOCK * BLOCKS,
        s.supervisor_state
    );
}
