//! Cortex-M4F images of the converter controller and the pieces of their timing harness.
//!
//! See `README.md` for the images, the figures and the CI gate.
#![no_std]

pub mod board;
pub mod control_path;
pub mod frame;
pub mod meter;
pub mod scenario;
pub mod stack;
pub mod stats;
pub mod uart;
