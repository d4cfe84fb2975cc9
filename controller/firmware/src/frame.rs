//! The frame type of images without a CAN driver (the QEMU harness, the control-loop image):
//! the protocol crate's plain classic frame. On a board the driver's own frame type is used.

pub use protocol::ClassicFrame;
