//! Timing harness for QEMU mps2-an386 (`cargo run --release --bin qemu` in this folder).
//!
//! Runs the deterministic [`Scenario`] through the control path one period at a time and, for
//! every period, counts the instructions of the whole period (decode + counter check + controller
//! step + encode, the budgeted figure) and, on the same inputs and the same state copies, of each
//! block on its own. Checks that every damaged frame is rejected for its reason, that comm loss is
//! flagged during the gap and cleared after it, that the VIC engages at the resonance, and that
//! every answer decodes with the right echo. Prints `figure NAME VALUE` lines for
//! `cargo xtask firmware` and exits through semihosting: 0 when every check passed, 1 otherwise.
#![no_std]
#![no_main]

use core::hint::black_box;

use controller::{Config, Controller, Input, Strategy, hysteresis::Level};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use embedded_can::{Frame, Id, StandardId};
use firmware::{
    control_path::{ControlPath, Counts, Reception},
    frame::ClassicFrame,
    meter::{Meter, RESOLUTION_INSTRUCTIONS},
    scenario::{self, Damage, Event, Sample, Scenario},
    stack,
    stats::Series,
};
use protocol::{
    ErrorKind, FRAME_LEN, Measurement, Message, MessageId, Status, TorqueReference, VicLevel,
};

/// An id no node uses (the unknown-id damage).
const UNKNOWN_ID: u16 = 0x123;

/// Series indices.
const STEP: usize = 0;
const DECODE: usize = 1;
const TORQUE_LAW: usize = 2;
const SDC_FILTER: usize = 3;
const VIC_DETECT: usize = 4;
const VIC_ACCEL: usize = 5;
const VIC: usize = 6;
const ENCODE: usize = 7;
const CONTROLLER: usize = 8;
const SERIES: usize = 9;

/// Figure names and what they cover, in [`SERIES`] order.
const NAMES: [(&str, &str); SERIES] = [
    (
        "step",
        "whole period: decode + counter check + controller + encode",
    ),
    (
        "decode",
        "frame decode: measurement id direct, others protocol::decode",
    ),
    ("torque_law", "region-2 k_opt w^2, limits, rate limit"),
    ("sdc_filter", "SDC band-pass biquad and gain"),
    (
        "vic_detect",
        "VIC band-passes, envelopes, hysteresis, J ramp",
    ),
    (
        "vic_accel",
        "VIC acceleration estimate (derivative + low-pass)",
    ),
    ("vic", "VIC step: detect + accel + tau_comp"),
    ("encode", "TorqueReference::encode_payload (bytes + CRC)"),
    (
        "controller",
        "Controller::step: supervisor, SDC, VIC, torque law, output",
    ),
];

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("harness: panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

/// Stops the harness with a failure message.
fn fail(args: core::fmt::Arguments<'_>) -> ! {
    hprintln!("harness: FAILED: {}", args);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

/// The frame of a period: the encoded measurement, then the damage.
fn frame(sample: Sample, damage: Damage, buf: &mut [u8; FRAME_LEN]) -> (Id, usize) {
    let m = Measurement {
        seq: sample.seq,
        gen_speed_raw: sample.gen_speed_raw,
        rotor_speed_raw: sample.rotor_speed_raw,
        torque_em_raw: sample.torque_em_raw,
    };
    let (id, len) = Message::Measurement(m).encode(buf);
    match damage {
        Damage::None | Damage::CounterRepeat => (id.id(), len),
        Damage::WrongLength => (id.id(), len - 1),
        Damage::BadCrc => {
            buf[2] ^= 0x10;
            (id.id(), len)
        }
        Damage::UnknownId => match StandardId::new(UNKNOWN_ID) {
            Some(unknown) => (Id::Standard(unknown), len),
            None => fail(format_args!("0x{UNKNOWN_ID:x} is not a standard id")),
        },
    }
}

/// What the control path must do with a period's frame.
fn expected(damage: Damage, first_after_gap: bool) -> Reception {
    match damage {
        Damage::None if first_after_gap => Reception::Rejected(ErrorKind::CounterJump),
        Damage::None => Reception::Used,
        Damage::WrongLength => Reception::Rejected(ErrorKind::WrongLength),
        Damage::BadCrc => Reception::Rejected(ErrorKind::BadCrc),
        Damage::CounterRepeat => Reception::Rejected(ErrorKind::CounterRepeat),
        Damage::UnknownId => Reception::Rejected(ErrorKind::UnknownId),
    }
}

/// The measured pieces, each a non-inlined function so its code exists once in the image and each
/// figure includes one call (`bl`, register saves, return), as a real call site would.
mod block {
    use controller::{
        Controller, Input, Output,
        sdc::{Sdc, SdcState},
        torque::{TorqueLaw, TorqueLawState, TorqueOutput},
        vic::{Vic, VicState},
    };
    use embedded_can::Id;
    use firmware::{control_path::ControlPath, frame::ClassicFrame};
    use protocol::{DecodeError, FRAME_LEN, Measurement, Message, TorqueReference};

    /// The controller core alone.
    #[inline(never)]
    pub fn controller(c: &mut Controller, input: &Input) -> Output {
        c.step(input)
    }

    /// Frame decode as the node does it: the measurement id straight to
    /// `Measurement::decode_payload`, any other id through `protocol::decode`.
    #[inline(never)]
    pub fn decode(id: Id, data: &[u8]) -> Result<Message, DecodeError> {
        if id == Measurement::ID.id() {
            Measurement::decode_payload(data).map(Message::Measurement)
        } else {
            protocol::decode(id, data)
        }
    }

    /// SDC band-pass and gain.
    #[inline(never)]
    pub fn sdc(c: &Sdc, s: &mut SdcState, w: i32) -> i32 {
        c.step(s, w)
    }

    /// VIC detector and level logic.
    #[inline(never)]
    pub fn vic_detect(c: &Vic, s: &mut VicState, w: i32, wr: i32) -> controller::hysteresis::Level {
        c.detect(s, w, wr)
    }

    /// VIC acceleration estimate.
    #[inline(never)]
    pub fn vic_accel(c: &Vic, s: &mut VicState, speed: i32) -> i32 {
        c.accel(s, speed)
    }

    /// Whole VIC step.
    #[inline(never)]
    pub fn vic(c: &Vic, s: &mut VicState, w: i32, wr: i32) -> i32 {
        c.step(s, w, wr)
    }

    /// Torque law: region-2 torque plus compensation through the limits.
    #[inline(never)]
    pub fn torque_law(c: &TorqueLaw, s: &mut TorqueLawState, w: i32, comp: i32) -> TorqueOutput {
        let base = c.base_q16(w);
        c.limit(s, base.saturating_add(comp))
    }

    /// Torque reference encode (the node's direct path).
    #[inline(never)]
    pub fn encode(m: &TorqueReference, buf: &mut [u8; FRAME_LEN]) -> usize {
        m.encode_payload(buf)
    }

    /// The whole period.
    #[inline(never)]
    pub fn period(path: &mut ControlPath, rx: Option<&ClassicFrame>) -> Option<ClassicFrame> {
        path.period(rx)
    }
}

/// A reception outcome in words.
fn describe(r: Reception) -> &'static str {
    match r {
        Reception::Used => "used",
        Reception::Nothing => "absent",
        Reception::Ignored => "ignored",
        Reception::Rejected(kind) => kind.name(),
    }
}

/// Things seen in the answers, checked at the end.
#[derive(Default)]
struct Seen {
    used: u32,
    rejected: u32,
    silent: u32,
    comm_loss_in_gap: bool,
    comm_loss_at_end: bool,
    vic_engaged_periods: u32,
    vic_high: bool,
}

#[entry]
fn main() -> ! {
    // In `.bss` (all zero), not on the stack: the stack figure is the control path's.
    static mut STATS: [Series; SERIES] = [const { Series::new() }; SERIES];
    let stats: &mut [Series; SERIES] = STATS;

    let Some(cp) = cortex_m::Peripherals::take() else {
        fail(format_args!("core peripherals already taken"))
    };
    let meter = Meter::new(cp.SYST);
    if let Err(e) = meter.self_test() {
        fail(format_args!("{e}"));
    }
    let coefficients = match Config::GRC.try_build() {
        Ok(c) => c,
        Err(e) => fail(format_args!("Config::GRC does not build: {e}")),
    };
    if coefficients.strategy != Strategy::Vic {
        fail(format_args!(
            "the harness expects the GRC default to run the VIC"
        ));
    }
    let mut path = ControlPath::new(Controller::new(coefficients));

    let mut seen = Seen::default();
    let mut rx = [0u8; FRAME_LEN];
    let mut last_used_seq = None;
    let mut prev_period_silent = false;
    let mut path_stack_bytes = 0u32;
    for (period, event) in Scenario::new().enumerate() {
        let period = period as u32;
        let in_ramp = period < scenario::RAMP_PERIODS;
        let (frame_in, want, sample) = match event {
            Event::Silence => (None, Reception::Nothing, None),
            Event::Frame(sample, damage) => {
                let (id, len) = frame(sample, damage, &mut rx);
                let want = expected(damage, prev_period_silent);
                let Some(f) = rx.get(..len).and_then(|data| ClassicFrame::new(id, data)) else {
                    fail(format_args!("period {period}: could not build the frame"))
                };
                (Some(f), want, Some(sample))
            }
        };
        prev_period_silent = frame_in.is_none();

        // Blocks, on copies of the state the real step starts from.
        let c = *path.node().controller().coefficients();
        let before = *path.node().controller().state();
        if let Some(f) = &frame_in {
            let (_, n) = meter.measure(|| block::decode(black_box(f.id()), black_box(f.data())));
            stats[DECODE].record(period, n);
        }
        if let (Some(s), Reception::Used) = (sample, want) {
            let mut ctl = *path.node().controller();
            let input = Input {
                gen_speed_raw: s.gen_speed_raw,
                rotor_speed_raw: s.rotor_speed_raw,
                torque_em_raw: s.torque_em_raw,
            };
            let w = input.gen_speed_q16();
            let wr = input.rotor_speed_q16();
            let (_, n) =
                meter.measure(|| block::controller(black_box(&mut ctl), black_box(&input)));
            stats[CONTROLLER].record(period, n);
            let mut sdc = before.sdc;
            let (comp, n) = meter.measure(|| block::sdc(&c.sdc, black_box(&mut sdc), black_box(w)));
            stats[SDC_FILTER].record(period, n);
            let mut vic = before.vic;
            let (_, n) = meter.measure(|| {
                block::vic_detect(&c.vic, black_box(&mut vic), black_box(w), black_box(wr))
            });
            stats[VIC_DETECT].record(period, n);
            let speed = c.vic.accel_speed(w, wr);
            let (_, n) =
                meter.measure(|| block::vic_accel(&c.vic, black_box(&mut vic), black_box(speed)));
            stats[VIC_ACCEL].record(period, n);
            let mut vic = before.vic;
            let (_, n) = meter
                .measure(|| block::vic(&c.vic, black_box(&mut vic), black_box(w), black_box(wr)));
            stats[VIC].record(period, n);
            let mut torque = before.torque;
            let (_, n) = meter.measure(|| {
                block::torque_law(
                    &c.torque,
                    black_box(&mut torque),
                    black_box(w),
                    black_box(comp),
                )
            });
            stats[TORQUE_LAW].record(period, n);
        }
        {
            let reference = TorqueReference {
                echo_seq: period as u8,
                torque_ref_raw: (before.last_base_q16 >> 15) as i16,
                ..TorqueReference::default()
            };
            let mut buf = [0u8; FRAME_LEN];
            let (_, n) =
                meter.measure(|| block::encode(black_box(&reference), black_box(&mut buf)));
            stats[ENCODE].record(period, n);
        }

        // The budgeted figures: the whole period's instructions and stack depth.
        let counts = Counts::of(path.node());
        let sp = stack::paint_window();
        let (sent, n) =
            meter.measure(|| block::period(black_box(&mut path), black_box(frame_in.as_ref())));
        path_stack_bytes = path_stack_bytes.max(stack::window_depth(sp));
        stats[STEP].record(period, n);
        let got = counts.reception(&Counts::of(path.node()), frame_in.is_some());

        // Checks.
        if got != want {
            fail(format_args!(
                "period {period}: the frame was {}, expected {}",
                describe(got),
                describe(want)
            ));
        }
        match got {
            Reception::Used => {
                seen.used += 1;
                last_used_seq = sample.map(|s| s.seq);
            }
            Reception::Rejected(_) => seen.rejected += 1,
            Reception::Nothing => seen.silent += 1,
            Reception::Ignored => {}
        }
        let Some(sent) = sent else {
            fail(format_args!("period {period}: no answer"))
        };
        if sent.id() != MessageId::TORQUE_REFERENCE.id() || sent.dlc() != FRAME_LEN {
            fail(format_args!(
                "period {period}: the answer is not an 8-byte frame on 0x{:03x}",
                MessageId::TORQUE_REFERENCE.raw()
            ));
        }
        let answer = match Message::from_frame(&sent) {
            Ok(Message::TorqueReference(r)) => r,
            Ok(_) => fail(format_args!(
                "period {period}: the answer is not a torque reference"
            )),
            Err(e) => fail(format_args!(
                "period {period}: the answer does not decode: {}",
                e.kind().name()
            )),
        };
        if let Some(seq) = last_used_seq
            && answer.echo_seq != seq
        {
            fail(format_args!(
                "period {period}: echo_seq {} but the last used seq is {seq}",
                answer.echo_seq
            ));
        }
        let status: Status = answer.status;
        if !in_ramp && period == scenario::RAMP_PERIODS + scenario::GAP_PERIODS - 1 {
            seen.comm_loss_in_gap = status.comm_loss;
        }
        if period == scenario::TOTAL_PERIODS - 1 {
            seen.comm_loss_at_end = status.comm_loss;
        }
        if in_ramp && status.vic_level != VicLevel::Zero {
            seen.vic_engaged_periods += 1;
        }
        seen.vic_high |= path.node().controller().state().vic.level() == Level::High;
    }
    // Read before printing: the figure covers start-up, the meter and the whole scenario.
    let harness_stack_bytes = stack::high_water_bytes();

    hprintln!(
        "firmware harness: mps2-an386, qemu -icount shift=0: counts are instructions \
         (±{} from the SysTick vernier; meter overhead {} calibrated out, self-test passed)",
        RESOLUTION_INSTRUCTIONS,
        meter.overhead_instructions()
    );
    hprintln!(
        "scenario: {} periods at 1 kHz: {} crossing the 6P resonance (22.4 rpm) with a \
         2.24 Hz mode, then {} silent periods (comm loss), then {} of recovery; a damaged frame \
         every {} periods of the ramp",
        scenario::TOTAL_PERIODS,
        scenario::RAMP_PERIODS,
        scenario::GAP_PERIODS,
        scenario::RECOVERY_PERIODS,
        scenario::MALFORMED_EVERY
    );
    hprintln!(
        "frames: {} used, {} rejected, {} silent periods; VIC engaged {} periods of the ramp",
        seen.used,
        seen.rejected,
        seen.silent,
        seen.vic_engaged_periods
    );
    for kind in ErrorKind::ALL {
        let n = path.node().rejected_count(kind);
        if n > 0 {
            hprintln!("  rejected {}: {}", kind.name(), n);
        }
    }
    hprintln!("block         count    min  median   mean  worst  @period  what");
    for (s, (name, what)) in stats.iter().zip(NAMES) {
        // Pad by hand: `{:<12}` on a string links core's 1.5 KB `Formatter::pad`.
        let pad = "            ".get(name.len()..).unwrap_or("");
        hprintln!(
            "{}{} {:>6} {:>6} {:>7} {:>6} {:>6} {:>8}  {}",
            name,
            pad,
            s.count(),
            s.min().unwrap_or(0),
            s.median().unwrap_or(0),
            s.mean().unwrap_or(0),
            s.max().unwrap_or(0),
            s.max_index(),
            what
        );
    }
    for (s, (name, _)) in stats.iter().zip(NAMES) {
        hprintln!(
            "figure {}.worst_instructions {}",
            name,
            s.max().unwrap_or(0)
        );
        hprintln!(
            "figure {}.median_instructions {}",
            name,
            s.median().unwrap_or(0)
        );
    }
    hprintln!("figure stack.control_path_bytes {}", path_stack_bytes);
    hprintln!(
        "figure stack.harness_high_water_bytes {}",
        harness_stack_bytes
    );

    let checks = [
        (
            seen.comm_loss_in_gap,
            "comm loss flagged at the end of the gap",
        ),
        (!seen.comm_loss_at_end, "comm loss cleared after recovery"),
        (seen.vic_engaged_periods > 0, "VIC engaged at the resonance"),
        (seen.vic_high, "VIC reached the high level"),
        (seen.used > scenario::TOTAL_PERIODS / 2, "most frames used"),
        (
            path_stack_bytes > 0 && path_stack_bytes < stack::WINDOW_BYTES,
            "control-path stack depth read inside the painted window",
        ),
    ];
    let mut ok = true;
    for (passed, what) in checks {
        hprintln!("check {}: {}", if passed { "ok" } else { "FAILED" }, what);
        ok &= passed;
    }
    for (s, (name, _)) in stats.iter().zip(NAMES) {
        if s.count() == 0 {
            hprintln!("check FAILED: no samples of {}", name);
            ok = false;
        }
    }
    if ok {
        hprintln!("harness: all checks passed");
        debug::exit(debug::EXIT_SUCCESS);
    } else {
        hprintln!("harness: FAILED");
        debug::exit(debug::EXIT_FAILURE);
    }
    loop {
        cortex_m::asm::wfi();
    }
}
