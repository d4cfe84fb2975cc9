//! The controller configuration as a TOML file ([`ConfigFile`]): read by `controller-node`,
//! written by `plant-emulator controller-config`, usable by any host that runs the controller.
//! Numbers convert to and from the controller's fixed-point types exactly ([`number`]).

pub mod config_file;
mod error;
pub mod number;

pub use config_file::ConfigFile;
pub use error::ConfigFileError;
