#![doc = include_str!("../README.md")]

pub mod mock;
pub mod node_loop;
pub mod settings;
pub mod stats;

// The bus and the clock are the host transport layer's (one `Bus` trait, one `Clock`).
#[cfg(target_os = "linux")]
pub use can_transport::bus::socketcan::SocketCanBus;
pub use can_transport::{
    bus::Bus,
    pacing::{Clock, MonotonicClock},
};
// The configuration file format is its own crate (no SocketCAN), re-exported here.
pub use controller_config::{ConfigFile, ConfigFileError, config_file, number};
pub use node_loop::NodeLoop;
pub use settings::Settings;
pub use stats::Stats;
