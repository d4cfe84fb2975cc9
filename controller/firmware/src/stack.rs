//! Stack high-water mark from cortex-m-rt's `paint-stack`.
//!
//! At reset cortex-m-rt fills all RAM between `__sheap` (the end of `.bss`/`.uninit`) and
//! `_stack_start` (the initial stack pointer) with [`cortex_m_rt::STACK_PAINT_VALUE`]. The stack
//! grows down from `_stack_start`; the lowest word that no longer holds the paint is the deepest
//! the stack has been. A word the program wrote with exactly the paint value would hide depth,
//! which is why this is a high-water mark "at least this deep" to the next non-paint word.

use cortex_m_rt::STACK_PAINT_VALUE;

unsafe extern "C" {
    /// End of statically allocated RAM (cortex-m-rt `link.x`).
    static __sheap: u32;
    /// Initial stack pointer, top of the stack (cortex-m-rt `link.x`).
    static _stack_start: u32;
}

/// Bytes of stack used so far: from the top of the stack down to the lowest non-painted word.
pub fn high_water_bytes() -> u32 {
    // Only the addresses of the linker symbols are taken, never their values.
    let (bottom, top) = (
        core::ptr::addr_of!(__sheap) as usize,
        core::ptr::addr_of!(_stack_start) as usize,
    );
    let mut addr = bottom;
    while addr < top {
        // SAFETY: `addr` is word-aligned (link.x asserts __sheap % 4 == 0) and lies in RAM
        // between the heap start and the stack top, which is always mapped and initialised
        // (painted at reset).
        let word = unsafe { core::ptr::read_volatile(addr as *const u32) };
        if word != STACK_PAINT_VALUE {
            break;
        }
        addr += 4;
    }
    (top - addr) as u32
}

/// Address of the top of the stack (the initial stack pointer).
pub fn stack_top() -> u32 {
    core::ptr::addr_of!(_stack_start) as u32
}

/// Bytes below the current stack pointer that [`paint_window`] repaints and [`window_depth`]
/// scans. Deeper use than this saturates the reading at this value.
pub const WINDOW_BYTES: u32 = 4096;

/// Repaints the [`WINDOW_BYTES`] below the current stack pointer with the paint value, so that a
/// following call's depth can be read with [`window_depth`]. Returns the stack pointer the window
/// hangs from.
///
/// Written in assembly because it overwrites memory below the stack pointer: Rust code here would
/// have its own frame there. Nothing valid lives below the stack pointer (the harness runs with
/// interrupts off).
#[inline(always)]
pub fn paint_window() -> u32 {
    let sp: u32;
    // SAFETY: writes only the free stack below SP (word-aligned, inside RAM: the harness's own
    // depth plus the window is far from `__sheap`); uses no stack itself.
    unsafe {
        core::arch::asm!(
            "mov {sp}, sp",
            "sub {p}, {sp}, {window}",
            "2:",
            "cmp {p}, {sp}",
            "bhs 3f",
            "str {paint}, [{p}], #4",
            "b 2b",
            "3:",
            sp = out(reg) sp,
            p = out(reg) _,
            window = in(reg) WINDOW_BYTES,
            paint = in(reg) STACK_PAINT_VALUE,
            options(nostack),
        );
    }
    sp
}

/// Bytes of stack used below `sp` since [`paint_window`] returned `sp`: from the bottom of the
/// window up to the first word that lost its paint.
#[inline(always)]
pub fn window_depth(sp: u32) -> u32 {
    let mut addr = sp - WINDOW_BYTES;
    while addr < sp {
        // SAFETY: word-aligned address inside the window below `sp`, in RAM.
        let word = unsafe { core::ptr::read_volatile(addr as *const u32) };
        if word != STACK_PAINT_VALUE {
            break;
        }
        addr += 4;
    }
    sp - addr
}
