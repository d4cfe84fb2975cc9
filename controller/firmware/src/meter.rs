//! Instruction counting with SysTick under QEMU `-icount shift=0`.
//!
//! # Method
//!
//! With `-icount shift=0` QEMU's virtual clock advances exactly 1 ns per executed instruction, and
//! the an386 SysTick runs from the 25 MHz core clock, so one SysTick tick is
//! [`INSTRUCTIONS_PER_TICK`] = 40 instructions. A tick alone is too coarse for a 400-instruction
//! budget, so [`Meter::measure`] uses a vernier:
//!
//! 1. spin until the counter changes (we are now at a tick edge, within one spin iteration);
//! 2. run the code under test;
//! 3. spin again until the next edge, counting the iterations `m` of a loop of exactly
//!    [`SPIN_LOOP_INSTRUCTIONS`] instructions.
//!
//! Between the two edges `ticks * 40 = overhead + n + m * 4` instructions, so
//! `n = ticks * 40 - m * 4 - overhead`. The overhead (the measuring code itself and the call of an
//! empty `#[inline(never)]` function) is calibrated at start-up with [`Meter::calibrate`], and
//! [`Meter::self_test`] checks the method against blocks of exactly known length. The result is
//! exact up to the phase of the edge inside one spin iteration: ±[`RESOLUTION_INSTRUCTIONS`].
//!
//! This is an instruction count, not a cycle count (QEMU does not model pipeline stalls, flash
//! wait states or DWT CYCCNT). On a board, DWT CYCCNT gives cycles.

use core::arch::asm;

use cortex_m::peripheral::{SYST, syst::SystClkSource};

/// Instructions per SysTick tick on mps2-an386 under `-icount shift=0` (1 ns per instruction,
/// 25 MHz SysTick clock: 40 ns per tick). Derived from QEMU's board model; checked at run time by
/// [`Meter::self_test`].
pub const INSTRUCTIONS_PER_TICK: u32 = 40;

/// Length of the counting spin loop in instructions (`adds`, `ldr`, `cmp`, `beq`).
pub const SPIN_LOOP_INSTRUCTIONS: u32 = 4;

/// Uncertainty of one measurement in instructions (the edge falls somewhere inside one spin
/// iteration, at the start and at the end).
pub const RESOLUTION_INSTRUCTIONS: u32 = 4;

/// The SysTick current value register (ARMv7-M architecture reference manual, B3.3.2).
const SYST_CVR: usize = 0xE000_E018;

/// The 24-bit mask of the SysTick counter.
const SYST_MASK: u32 = 0x00FF_FFFF;

/// Errors of the measuring set-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum MeterError {
    /// A block of known length measured wrong: the machine is not running with
    /// `-icount shift=0` (or SysTick is not clocked at 25 MHz).
    SelfTest {
        /// Exact length of the test block in instructions.
        expected: u32,
        /// What the meter measured.
        measured: u32,
    },
}

impl core::fmt::Display for MeterError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::SelfTest { expected, measured } => write!(
                f,
                "meter self-test: a block of {expected} instructions measured {measured} \
                 (is QEMU running with -icount shift=0?)"
            ),
        }
    }
}

impl core::error::Error for MeterError {}

/// Counts instructions of a piece of code with SysTick (see the module docs for the method).
pub struct Meter {
    /// Measured cost of the measuring itself, subtracted from every raw figure.
    overhead_instructions: u32,
    /// The SysTick peripheral, owned so nothing else reconfigures it.
    _syst: SYST,
}

impl core::fmt::Debug for Meter {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Meter")
            .field("overhead_instructions", &self.overhead_instructions)
            .finish_non_exhaustive()
    }
}

impl Meter {
    /// Starts SysTick free-running from the core clock, interrupt off, and calibrates the
    /// overhead.
    pub fn new(mut syst: SYST) -> Self {
        syst.disable_interrupt();
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(SYST_MASK);
        syst.clear_current();
        syst.enable_counter();
        let mut meter = Self {
            overhead_instructions: 0,
            _syst: syst,
        };
        meter.calibrate();
        meter
    }

    /// Measures the cost of measuring an empty non-inlined call and keeps it as the overhead.
    /// Takes the minimum over 40 runs, so every phase of the tick edge is seen.
    pub fn calibrate(&mut self) {
        self.overhead_instructions = 0;
        let mut min = u32::MAX;
        for _ in 0..40 {
            let (_, raw) = self.measure(empty);
            min = min.min(raw);
        }
        self.overhead_instructions = min;
    }

    /// The calibrated overhead in instructions.
    pub fn overhead_instructions(&self) -> u32 {
        self.overhead_instructions
    }

    /// Runs `f` once and returns its result and its instruction count (see the module docs).
    #[inline(always)]
    pub fn measure<R>(&self, f: impl FnOnce() -> R) -> (R, u32) {
        let start = wait_edge();
        let r = core::hint::black_box(f());
        let (end, spins) = count_to_edge();
        let ticks = start.wrapping_sub(end) & SYST_MASK;
        let raw = (ticks * INSTRUCTIONS_PER_TICK).saturating_sub(spins * SPIN_LOOP_INSTRUCTIONS);
        (r, raw.saturating_sub(self.overhead_instructions))
    }

    /// Measures `nop` blocks of 100 and 400 instructions (the calibration call plus the block)
    /// and checks the figures are within [`RESOLUTION_INSTRUCTIONS`] of the truth.
    pub fn self_test(&self) -> Result<(), MeterError> {
        let cases: [(fn(), u32); 2] = [(nops_100, 100), (nops_400, 400)];
        for (block, expected) in cases {
            for _ in 0..40 {
                let ((), measured) = self.measure(block);
                if measured.abs_diff(expected) > RESOLUTION_INSTRUCTIONS {
                    return Err(MeterError::SelfTest { expected, measured });
                }
            }
        }
        Ok(())
    }
}

/// Spins until the SysTick counter changes; returns the new value.
#[inline(always)]
fn wait_edge() -> u32 {
    let value: u32;
    // SAFETY: reads the always-present SysTick CVR register; touches no memory of ours.
    unsafe {
        asm!(
            "ldr {start}, [{cvr}]",
            "2:",
            "ldr {value}, [{cvr}]",
            "cmp {value}, {start}",
            "beq 2b",
            cvr = in(reg) SYST_CVR,
            start = out(reg) _,
            value = out(reg) value,
            options(nostack),
        );
    }
    value
}

/// Spins until the SysTick counter changes, counting iterations of a loop of exactly
/// [`SPIN_LOOP_INSTRUCTIONS`] instructions; returns the new value and the count.
#[inline(always)]
fn count_to_edge() -> (u32, u32) {
    let value: u32;
    let spins: u32;
    // SAFETY: reads the always-present SysTick CVR register; touches no memory of ours.
    unsafe {
        asm!(
            "movs {spins}, #0",
            "ldr {start}, [{cvr}]",
            "2:",
            "adds {spins}, #1",
            "ldr {value}, [{cvr}]",
            "cmp {value}, {start}",
            "beq 2b",
            cvr = in(reg) SYST_CVR,
            start = out(reg) _,
            value = out(reg) value,
            spins = out(reg) spins,
            options(nostack),
        );
    }
    (value, spins)
}

/// The calibration target: a call that does nothing.
#[inline(never)]
fn empty() {
    // SAFETY: an empty asm block keeps the call from being optimised away.
    unsafe { asm!("", options(nomem, nostack, preserves_flags)) }
}

/// Exactly 100 `nop` instructions more than [`empty`].
#[inline(never)]
fn nops_100() {
    // SAFETY: `nop`s only.
    unsafe {
        asm!(
            ".rept 100",
            "nop",
            ".endr",
            options(nomem, nostack, preserves_flags)
        )
    }
}

/// Exactly 400 `nop` instructions more than [`empty`].
#[inline(never)]
fn nops_400() {
    // SAFETY: `nop`s only.
    unsafe {
        asm!(
            ".rept 400",
            "nop",
            ".endr",
            options(nomem, nostack, preserves_flags)
        )
    }
}
