#![doc = include_str!("../README.md")]

pub mod config_file;
mod error;
pub mod number;

pub use config_file::ConfigFile;
pub use error::ConfigFileError;
