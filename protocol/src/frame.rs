//! A plain classic CAN frame implementing [`embedded_can::Frame`].
//!
//! For code that has no driver frame type of its own: the in-process bus of the plant
//! emulator, the QEMU firmware images and tests. Under Linux, socketcan's `CanFrame` is used
//! instead, on a board the CAN driver's frame; the protocol's `to_frame` / `from_frame` are
//! generic over all of them.
//!
//! ```
//! use embedded_can::{Frame as _, StandardId};
//! use protocol::ClassicFrame;
//! let f = ClassicFrame::new(StandardId::new(0x110).unwrap(), &[1, 2, 3]).unwrap();
//! assert_eq!(f.data(), &[1, 2, 3]);
//! assert!(ClassicFrame::new(StandardId::ZERO, &[0; 9]).is_none()); // classic CAN: 8 bytes at most
//! ```

use embedded_can::{Frame, Id};

/// Classic CAN frame: id, up to 8 data bytes, data or remote. Construction never panics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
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

    /// A remote frame; `None` when `dlc` is above 8.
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
