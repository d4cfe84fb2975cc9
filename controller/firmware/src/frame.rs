//! A plain classic CAN frame implementing `embedded_can::Frame`, for images without a CAN driver
//! (the QEMU harness, the control-loop image). On a board the driver's own frame type is used.

use embedded_can::{Frame, Id};

/// Classic CAN frame: id, up to 8 data bytes, data or remote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClassicFrame {
    id: Id,
    len: u8,
    data: [u8; 8],
    remote: bool,
}

impl Frame for ClassicFrame {
    /// A data frame; `None` when `data` is longer than 8 bytes.
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        let mut bytes = [0u8; 8];
        bytes.get_mut(..data.len())?.copy_from_slice(data);
        Some(Self {
            id: id.into(),
            len: data.len() as u8,
            data: bytes,
            remote: false,
        })
    }

    fn new_remote(id: impl Into<Id>, dlc: usize) -> Option<Self> {
        (dlc <= 8).then(|| Self {
            id: id.into(),
            len: dlc as u8,
            data: [0; 8],
            remote: true,
        })
    }

    fn is_extended(&self) -> bool {
        matches!(self.id, Id::Extended(_))
    }

    fn is_remote_frame(&self) -> bool {
        self.remote
    }

    fn id(&self) -> Id {
        self.id
    }

    fn dlc(&self) -> usize {
        usize::from(self.len)
    }

    fn data(&self) -> &[u8] {
        if self.remote {
            return &[];
        }
        self.data.get(..usize::from(self.len)).unwrap_or(&[])
    }
}
