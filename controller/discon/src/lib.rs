#![doc = include_str!("../README.md")]

mod discon;
mod error;
mod ffi;
pub mod swap;

pub use discon::Discon;
pub use error::DisconError;
pub use ffi::DISCON;
