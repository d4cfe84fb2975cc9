//! Shared helpers for the end-to-end and HIL tests in `tests/tests/`.
//!
//! With the `vcan` feature, [`vcan`] gives the HIL tests their SocketCAN plumbing: opening the
//! bus, sending frames with can-utils, and the `candump -L | canlog decode` pipe. Those tests
//! live in `tests/tests/vcan_*.rs` and need a `vcan0` interface; `cargo xtask hil` runs them on
//! the host's vcan when it has one and inside a throwaway VM otherwise (see `tests/hil/README.md`).

mod canlog;
mod error;
pub mod messages;

pub use canlog::{CANLOG_ENV, canlog_binary};
pub use error::HilError;
#[cfg(feature = "vcan")]
pub mod vcan;
