//! Fixed-point converter controller for wind-turbine drivetrains.
#![no_std]
