//! The CMSDK APB UART of QEMU's mps2-an386 (ARM CoreLink SDK-100; UART0 at `0x4000_4000`),
//! polled: one byte in, one byte out, no interrupts.
//!
//! Registers (CMSDK APB UART technical reference, and QEMU's `hw/char/cmsdk-apb-uart.c`):
//! `DATA` at +0, `STATE` at +4 (bit 0 TX buffer full, bit 1 RX buffer full), `CTRL` at +8
//! (bit 0 TX enable, bit 1 RX enable), `BAUDDIV` at +0x10 (at least 16). QEMU connects UART0
//! to the first `-serial` (a socket, a pty, stdio); it models no baud-rate delay, so a byte
//! moves as soon as the other side of the socket is ready.

use core::ptr::{read_volatile, write_volatile};

/// UART0 of mps2-an386.
pub const UART0_BASE: usize = 0x4000_4000;

const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const INTCLEAR: usize = 0x0C;
const BAUDDIV: usize = 0x10;

const STATE_TX_FULL: u32 = 1 << 0;
const STATE_RX_FULL: u32 = 1 << 1;
const CTRL_TX_EN: u32 = 1 << 0;
const CTRL_RX_EN: u32 = 1 << 1;
const CTRL_RX_INTEN: u32 = 1 << 3;
const INT_RX: u32 = 1 << 1;

/// NVIC interrupt set-enable and clear-pending registers for IRQ 0–31 (ARMv7-M ARM, B3.4).
const NVIC_ISER0: usize = 0xE000_E100;
const NVIC_ICPR0: usize = 0xE000_E280;
/// The an386's UART interrupt lines (UART0–4 RX/TX and their combined overflow, IRQ 0–12 in
/// QEMU's `hw/arm/mps2.c`).
const UART_IRQS: u32 = (1 << 13) - 1;

/// The an386 peripheral clock, Hz (25 MHz, as SysTick).
const PCLK_HZ: u32 = 25_000_000;

/// A polled CMSDK APB UART.
#[derive(Debug)]
pub struct Uart {
    base: usize,
}

impl Uart {
    /// Enables transmitter and receiver of the UART at `base` at `baud` bit/s (QEMU ignores the
    /// rate but requires a divider of at least 16).
    ///
    /// # Safety
    /// `base` must be a CMSDK APB UART that nothing else uses.
    pub unsafe fn new(base: usize, baud: u32) -> Self {
        let uart = Self { base };
        let div = (PCLK_HZ / baud.max(1)).max(16);
        uart.write(BAUDDIV, div);
        uart.write(CTRL, CTRL_TX_EN | CTRL_RX_EN | CTRL_RX_INTEN);
        // The RX interrupt only wakes `wait_for_byte`'s WFI: with PRIMASK set no handler runs.
        cortex_m::interrupt::disable();
        // SAFETY: enabling NVIC lines; with interrupts masked nothing is dispatched.
        unsafe { write_volatile(NVIC_ISER0 as *mut u32, UART_IRQS) };
        uart
    }

    /// Sleeps (WFI) until a byte is waiting. Under QEMU this leaves the host CPU to the
    /// other side of the socket instead of spinning on `STATE`.
    pub fn wait_for_byte(&mut self) {
        loop {
            self.write(INTCLEAR, INT_RX);
            // SAFETY: clearing pending NVIC lines of the UARTs; no handler depends on them.
            unsafe { write_volatile(NVIC_ICPR0 as *mut u32, UART_IRQS) };
            if self.read(STATE) & STATE_RX_FULL != 0 {
                return;
            }
            // A byte arriving from here on pends the interrupt, so WFI returns at once.
            cortex_m::asm::wfi();
        }
    }

    fn read(&self, offset: usize) -> u32 {
        // SAFETY: `new`'s contract: a UART register block at `base`.
        unsafe { read_volatile((self.base + offset) as *const u32) }
    }

    fn write(&self, offset: usize, value: u32) {
        // SAFETY: as in `read`.
        unsafe { write_volatile((self.base + offset) as *mut u32, value) }
    }

    /// The received byte, if one is waiting.
    #[inline]
    pub fn try_read(&mut self) -> Option<u8> {
        if self.read(STATE) & STATE_RX_FULL == 0 {
            return None;
        }
        Some(self.read(DATA) as u8)
    }

    /// Sends one byte, waiting while the transmit buffer is full.
    #[inline]
    pub fn write_byte(&mut self, byte: u8) {
        while self.read(STATE) & STATE_TX_FULL != 0 {}
        self.write(DATA, u32::from(byte));
    }

    /// Sends every byte of `bytes`.
    pub fn write_all(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_byte(b);
        }
    }
}
