//! The control-loop image: the budgeted flash/RAM figure and the panic-freedom check.
//!
//! This image is the control loop a board runs (build the coefficients once, then one
//! [`ControlPath::period`] per received frame) with the CAN peripheral replaced by volatile
//! mailboxes, so the optimiser can assume nothing about the frames. Its panic handler calls a
//! function that does not exist, `control_path_can_panic`. After LTO and dead-code elimination the
//! handler is linked only if some panic remains reachable; then the link fails with
//! `undefined symbol: control_path_can_panic`, and `cargo xtask firmware` fails with it (in the
//! style of the `panic-never` crate). Its `llvm-size` figures are the image's flash and RAM
//! against `budgets.toml`: everything a board needs except its peripheral drivers, and none of
//! the QEMU harness's instrumentation. The image is never run.
#![no_std]
#![no_main]

use core::{
    panic::PanicInfo,
    ptr::{addr_of, addr_of_mut},
};

use controller::{Config, Controller};
use cortex_m_rt::entry;
use embedded_can::{Frame, Id, StandardId};
use firmware::{control_path::ControlPath, frame::ClassicFrame};
use protocol::FRAME_LEN;

/// Receive mailbox: standard id, 0 when empty.
static mut RX_ID: u16 = 0;
/// Receive mailbox: data length code.
static mut RX_LEN: u8 = 0;
/// Receive mailbox: data bytes.
static mut RX_DATA: [u8; FRAME_LEN] = [0; FRAME_LEN];
/// Transmit mailbox: standard id.
static mut TX_ID: u16 = 0;
/// Transmit mailbox: data length code.
static mut TX_LEN: u8 = 0;
/// Transmit mailbox: data bytes.
static mut TX_DATA: [u8; FRAME_LEN] = [0; FRAME_LEN];

#[entry]
fn main() -> ! {
    let Ok(coefficients) = Config::GRC.try_build() else {
        // The built-in configuration is validated by the controller's tests; a board would
        // report a fault here and never drive torque.
        loop {
            cortex_m::asm::wfi();
        }
    };
    let mut path = ControlPath::new(Controller::new(coefficients));
    loop {
        cortex_m::asm::wfi();
        // SAFETY: single-threaded; the mailboxes are only accessed here, volatile, by value.
        let (raw_id, len, data) = unsafe {
            (
                addr_of!(RX_ID).read_volatile(),
                addr_of!(RX_LEN).read_volatile(),
                addr_of!(RX_DATA).read_volatile(),
            )
        };
        let rx = StandardId::new(raw_id)
            .filter(|_| raw_id != 0)
            .and_then(|id| ClassicFrame::new(id, data.get(..usize::from(len))?));
        let Some(answer) = control_period(&mut path, rx.as_ref()) else {
            continue;
        };
        let mut tx = [0u8; FRAME_LEN];
        let payload = answer.data();
        // Sliced by the payload's own length, so the copy cannot mismatch (no panic path).
        if let Some(slot) = tx.get_mut(..payload.len()) {
            slot.copy_from_slice(payload);
        }
        let tx_id = match answer.id() {
            Id::Standard(id) => id.as_raw(),
            Id::Extended(_) => 0,
        };
        // SAFETY: as above.
        unsafe {
            addr_of_mut!(TX_ID).write_volatile(tx_id);
            addr_of_mut!(TX_LEN).write_volatile(payload.len() as u8);
            addr_of_mut!(TX_DATA).write_volatile(tx);
        }
    }
}

/// One control period, kept out of line so that `cargo xtask firmware` can find the periodic
/// path in the linked image and check that it and everything it calls use no floating point
/// (the start-up above designs the filters in `f64`).
#[inline(never)]
fn control_period(path: &mut ControlPath, rx: Option<&ClassicFrame>) -> Option<ClassicFrame> {
    path.period(rx)
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    unsafe extern "C" {
        /// Deliberately undefined: referencing it makes any reachable panic a link error.
        fn control_path_can_panic() -> !;
    }
    // SAFETY: never executed — if this handler is reachable, the image does not link.
    unsafe { control_path_can_panic() }
}
