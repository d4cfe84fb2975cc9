#![doc = include_str!("../README.md")]
#![no_std]

pub mod config;
pub mod controller;
pub mod envelope;
mod error;
pub mod filter;
pub mod grc;
pub mod hysteresis;
pub mod node;
pub mod q;
pub mod sdc;
pub mod supervisor;
pub mod torque;
pub mod vic;

pub use config::{Coefficients, Config, Strategy};
pub use controller::{Controller, Input, Output, State, Status};
pub use error::ConfigError;
pub use node::Node;
