//! Runs N control periods of the GRC controller for instruction counting under callgrind.
//!
//! ```text
//! cargo build --release -p controller --example step_count
//! valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.out \
//!     target/release/examples/step_count frame 100000
//! ```
//! Modes: `frame` (decode measurement frame + step + encode torque-reference frame, i.e.
//! `Node::period` on a tick), `core` (`Controller::step` only). Run once with N = 0 and once with N and
//! divide the difference of the totals by N; `--toggle-collect=*one_period*` gives the same
//! directly.

use controller::{Config, Controller, Input, Node, PeriodEnd, Strategy};
use embedded_can::{Frame, Id};
use protocol::{Measurement, Message};
use std::hint::black_box;

#[derive(Debug, Clone)]
struct F {
    id: Id,
    len: usize,
    data: [u8; 8],
}

impl Frame for F {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        let mut d = [0; 8];
        d.get_mut(..data.len())?.copy_from_slice(data);
        Some(Self {
            id: id.into(),
            len: data.len(),
            data: d,
        })
    }
    fn new_remote(_id: impl Into<Id>, _dlc: usize) -> Option<Self> {
        None
    }
    fn is_extended(&self) -> bool {
        matches!(self.id, Id::Extended(_))
    }
    fn is_remote_frame(&self) -> bool {
        false
    }
    fn id(&self) -> Id {
        self.id
    }
    fn dlc(&self) -> usize {
        self.len
    }
    fn data(&self) -> &[u8] {
        &self.data[..self.len]
    }
}

#[inline(never)]
fn one_period_frame(node: &mut Node, f: &F) -> Option<F> {
    node.period(Some(f), PeriodEnd::Tick)
}

#[inline(never)]
fn one_period_core(c: &mut Controller, i: &Input) -> i32 {
    c.step(i).torque_ref_q16
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_else(|| "frame".into());
    let n: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let strategy = match args.next().as_deref() {
        Some("sdc") => Strategy::Sdc,
        Some("none") => Strategy::None,
        _ => Strategy::Vic,
    };
    let mut cfg = Config::GRC;
    cfg.strategy = strategy;
    let coeffs = cfg.try_build().expect("GRC default is valid");
    // Pre-build inputs (start-up already passed: warm-up outside the counted loop is not
    // possible with the difference method, so the warm-up runs in both N = 0 and N runs).
    let warm = cfg.supervisor.startup_periods + 100;
    let speed =
        |k: u32| 200.0 + 1.0 * (2.0 * std::f64::consts::PI * 2.24 * f64::from(k) / 1000.0).sin();
    let frames: Vec<F> = (0..warm + n)
        .map(|k| {
            #[allow(clippy::cast_possible_truncation)]
            let m = Measurement::from_si((k % 256) as u8, speed(k), speed(k) / 81.49, 1500.0);
            Message::Measurement(m).to_frame().expect("frame")
        })
        .collect();
    let mut acc = 0i64;
    match mode.as_str() {
        "core" => {
            let mut c = Controller::new(coeffs);
            let inputs: Vec<Input> = frames
                .iter()
                .map(|f| match Message::from_frame(f) {
                    Ok(Message::Measurement(m)) => Input::from(&m),
                    _ => Input::default(),
                })
                .collect();
            for i in &inputs[..warm as usize] {
                c.step(i);
            }
            for i in &inputs[warm as usize..] {
                acc += i64::from(one_period_core(&mut c, black_box(i)));
            }
        }
        _ => {
            let mut node = Node::new(Controller::new(coeffs));
            for f in &frames[..warm as usize] {
                node.period(Some(f), PeriodEnd::Tick);
            }
            for f in &frames[warm as usize..] {
                if let Some(a) = one_period_frame(&mut node, black_box(f)) {
                    acc += i64::from(a.data[1]);
                }
            }
        }
    }
    println!("{mode} {strategy:?}: {n} periods, checksum {acc}");
}
