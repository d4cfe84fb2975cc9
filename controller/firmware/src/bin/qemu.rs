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

use controller::{Config, Controller, Strategy, hysteresis::Level};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use embedded_can::{Id, StandardId};
use firmware::{
    control_path::{ControlPath, Reception},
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
const SERIES: usize = 8;

/// Figure names and what they cover, in [`SERIES`] order.
const NAMES: [(&str, &str); SERIES] = [
    (
        "step",
        "whole period: decode + counter check + controller + encode",
    ),
    ("decode", "protocol::decode of the received frame"),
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
    ("encode", "TorqueReference encode (postcard + CRC)"),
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
    static mut STATS: [Series; SERIES] = [
        Series::new(NAMES[0].0),
        Series::new(NAMES[1].0),
        Series::new(NAMES[2].0),
        Series::new(NAMES[3].0),
        Series::new(NAMES[4].0),
        Series::new(NAMES[5].0),
        Series::new(NAMES[6].0),
        Series::new(NAMES[7].0),
    ];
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
    let loop_sp = cortex_m::register::msp::read();

    let mut seen = Seen::default();
    let mut rx = [0u8; FRAME_LEN];
    let mut tx = [0u8; FRAME_LEN];
    let mut last_used_seq = None;
    let mut prev_period_silent = false;
    for (period, event) in Scenario::new().enumerate() {
        let period = period as u32;
        let in_ramp = period < scenario::RAMP_PERIODS;
        let (frame_in, want, sample) = match event {
            Event::Silence => (None, Reception::Nothing, None),
            Event::Frame(sample, damage) => {
                let (id, len) = frame(sample, damage, &mut rx);
                let want = expected(damage, prev_period_silent);
                (Some((id, len)), want, Some(sample))
            }
        };
        prev_period_silent = frame_in.is_none();

        // Blocks, on copies of the state the real step starts from.
        let c = *path.controller.coefficients();
        let before = *path.controller.state();
        if let Some((id, len)) = frame_in {
            let (_, n) = meter.measure(|| protocol::decode(black_box(id), black_box(&rx[..len])));
            stats[DECODE].record(period, n);
        }
        if let (Some(s), Reception::Used) = (sample, want) {
            let w = i32::from(s.gen_speed_raw) << 8;
            let wr = i32::from(s.rotor_speed_raw) << 4;
            let mut sdc = before.sdc;
            let (comp, n) = meter.measure(|| c.sdc.step(black_box(&mut sdc), black_box(w)));
            stats[SDC_FILTER].record(period, n);
            let mut vic = before.vic;
            let (_, n) = meter.measure(|| c.vic.detect(black_box(&mut vic), black_box(w)));
            stats[VIC_DETECT].record(period, n);
            let speed = c.vic.accel_speed(w, wr);
            let (_, n) = meter.measure(|| c.vic.accel(black_box(&mut vic), black_box(speed)));
            stats[VIC_ACCEL].record(period, n);
            let mut vic = before.vic;
            let (_, n) =
                meter.measure(|| c.vic.step(black_box(&mut vic), black_box(w), black_box(wr)));
            stats[VIC].record(period, n);
            let mut torque = before.torque;
            let (_, n) = meter.measure(|| {
                let base = c.torque.base_q16(black_box(w));
                c.torque
                    .limit(black_box(&mut torque), base.saturating_add(black_box(comp)))
            });
            stats[TORQUE_LAW].record(period, n);
        }
        {
            let reference = Message::TorqueReference(TorqueReference {
                echo_seq: period as u8,
                torque_ref_raw: (before.last_base_q16 >> 15) as i16,
                ..TorqueReference::default()
            });
            let mut buf = [0u8; FRAME_LEN];
            let (_, n) = meter.measure(|| black_box(&reference).encode(black_box(&mut buf)));
            stats[ENCODE].record(period, n);
        }

        // The budgeted figure: the whole period.
        let ((id, len, got), n) = meter.measure(|| {
            let input = frame_in.map(|(id, len)| (id, &rx[..len]));
            path.period(black_box(input), black_box(&mut tx))
        });
        stats[STEP].record(period, n);

        // Checks.
        if got != want {
            fail(format_args!(
                "period {period}: frame {event:?} gave {got:?}, expected {want:?}"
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
        if id != MessageId::TORQUE_REFERENCE || len != FRAME_LEN {
            fail(format_args!(
                "period {period}: answer id {id:?} length {len}"
            ));
        }
        let answer = match protocol::decode(id.id(), &tx[..len]) {
            Ok(Message::TorqueReference(r)) => r,
            other => fail(format_args!("period {period}: answer decodes as {other:?}")),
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
        seen.vic_high |= path.controller.state().vic.level() == Level::High;
    }
    // Read before printing: the figure covers start-up, the meter and the whole scenario.
    let stack_bytes = stack::high_water_bytes();
    let top = stack::stack_top();
    let loop_depth = top.saturating_sub(loop_sp);

    hprintln!(
        "firmware harness: mps2-an386, qemu -icount shift=0: counts are instructions \
         (±{} from the SysTick vernier; meter overhead {} calibrated out, self-test passed)",
        RESOLUTION_INSTRUCTIONS,
        meter.overhead_instructions()
    );
    hprintln!(
        "scenario: {} periods at 1 kHz: resonance ramp {}..{} rpm with a 2.24 Hz mode, \
         {} silent periods (comm loss), damaged frames every {} periods",
        scenario::TOTAL_PERIODS,
        scenario::RAMP_START_RPM,
        scenario::RAMP_END_RPM,
        scenario::GAP_PERIODS,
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
        let n = path.rejected()[kind.index()];
        if n > 0 {
            hprintln!("  rejected {}: {}", kind.name(), n);
        }
    }
    hprintln!(
        "{:<12} {:>6} {:>6} {:>7} {:>6} {:>6} {:>8}  what",
        "block",
        "count",
        "min",
        "median",
        "mean",
        "worst",
        "@period"
    );
    for (s, (_, what)) in stats.iter().zip(NAMES) {
        hprintln!(
            "{:<12} {:>6} {:>6} {:>7} {:>6} {:>6} {:>8}  {}",
            s.name,
            s.count(),
            s.min().unwrap_or(0),
            s.median().unwrap_or(0),
            s.mean().unwrap_or(0),
            s.max().unwrap_or(0),
            s.max_index(),
            what
        );
    }
    for s in stats.iter() {
        hprintln!(
            "figure {}.worst_instructions {}",
            s.name,
            s.max().unwrap_or(0)
        );
        hprintln!(
            "figure {}.median_instructions {}",
            s.name,
            s.median().unwrap_or(0)
        );
    }
    hprintln!("figure stack.high_water_bytes {}", stack_bytes);
    hprintln!(
        "figure stack.control_loop_bytes {}",
        stack_bytes.saturating_sub(loop_depth)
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
    ];
    let mut ok = true;
    for (passed, what) in checks {
        hprintln!("check {}: {}", if passed { "ok" } else { "FAILED" }, what);
        ok &= passed;
    }
    for s in stats.iter() {
        if s.count() == 0 {
            hprintln!("check FAILED: no samples of {}", s.name);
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
