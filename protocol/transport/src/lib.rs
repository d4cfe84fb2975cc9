//! The host side of the CAN bus, shared by `controller-node`, `plant-emulator` and the system
//! tests:
//!
//! - [`bus`]: the [`bus::Bus`] trait and its buses, in memory ([`bus::memory`]) and Linux
//!   SocketCAN (`bus::socketcan`, compiled on Linux only);
//! - [`link`]: a bus with its frame counters, bus load ([`bus_load`]) and optional
//!   `candump -L` log ([`candump_log`]);
//! - [`pacing`]: the one clock trait and the deadline ticker (`next += period`, late ticks
//!   counted);
//! - [`report`]: an error and its causes as one line, each cause once (the host binaries'
//!   `error:` line; the transport's OS errors are the causes most often repeated).

pub mod bus;
pub mod bus_load;
pub mod candump_log;
pub mod link;
pub mod pacing;
pub mod report;
