//! CAN protocol shared by the controller firmware and the plant emulator.
#![no_std]
