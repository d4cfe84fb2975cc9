//! Shared helpers for the end-to-end and HIL tests in `tests/tests/`.
//!
//! - [`bins`]: where the controller node, the plant emulator and `canlog` are (built by
//!   `cargo xtask hil` and passed in `HIL_*` variables, or built here with cargo);
//! - [`process`]: a spawned child with a ready line, SIGTERM/SIGKILL and a typed error;
//! - [`faults`]: the seeded fault model of the `can-fault-proxy` binary (drop, duplicate,
//!   corrupt, delay, silence), pure and host-tested;
//! - [`rig`]: the emulator + node pair as the HIL tests run it, and the torque-step bound;
//! - [`json`], [`scratch`]: the processes' JSON files, and writable folders for them;
//! - [`slcand`]: the `qemu-slcan` firmware image under QEMU, attached by Linux's `slcand` as a
//!   SocketCAN interface (the `slcand_fil` HIL test).
//!
//! With the `vcan` feature, [`vcan`] gives the HIL tests their SocketCAN plumbing: opening the
//! bus (can-transport's `SocketCanBus`, as the node and the emulator do), sending frames with can-utils, and the `candump -L | canlog decode` pipe. Those tests
//! live in `tests/tests/vcan_*.rs` and need `vcan0`/`vcan1`; `cargo xtask hil` runs them on
//! the host's vcan when it has one and inside a throwaway VM otherwise (see `tests/hil/README.md`).

pub mod bins;
mod canlog;
mod error;
pub mod faults;
pub mod json;
pub mod messages;
pub mod process;
pub mod rig;
pub mod scratch;
pub mod slcand;

pub use canlog::{CANLOG_ENV, canlog_binary};
pub use error::HilError;
#[cfg(feature = "vcan")]
pub mod vcan;
