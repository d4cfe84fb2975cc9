#![doc = include_str!("../README.md")]

pub mod clock;
pub mod mock;
pub mod node_loop;
pub mod port;
pub mod settings;
pub mod socket;
pub mod stats;

pub use clock::{Clock, MonotonicClock};
// The configuration file format is its own crate (no SocketCAN), re-exported here.
pub use controller_config::{ConfigFile, ConfigFileError, config_file, number};
pub use node_loop::NodeLoop;
pub use port::Port;
pub use settings::Settings;
pub use socket::SocketCanPort;
pub use stats::Stats;
