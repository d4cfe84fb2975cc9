//! In-memory CAN bus: broadcast between endpoints of one process, bounded queues, no kernel.
//!
//! ```
//! use embedded_can::{Frame as _, Id, StandardId};
//! use plant_emulator::bus::{Bus, memory::{Frame, MemoryBus}};
//! let bus = MemoryBus::new(16);
//! let (mut plant, mut controller) = (bus.endpoint(), bus.endpoint());
//! let f = Frame::new(Id::Standard(StandardId::new(0x110).unwrap()), &[1, 2, 3]).unwrap();
//! plant.send(&f)?;
//! assert_eq!(controller.try_receive()?, Some(f));
//! assert_eq!(plant.try_receive()?, None); // the sender does not hear itself
//! # Ok::<(), plant_emulator::bus::memory::BusError>(())
//! ```
//!
//! Single-threaded by design (`Rc<RefCell<..>>`): the in-process closed loop runs plant and
//! controller in one thread, in lock-step, which is what makes it deterministic.

use std::{cell::RefCell, collections::VecDeque, rc::Rc};

use embedded_can::ErrorKind;

/// The bus carries the protocol crate's plain classic frame.
pub use protocol::ClassicFrame as Frame;

/// Why a bus operation failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BusError {
    /// A receiver's queue is full (it has not polled): the frame was not queued anywhere.
    #[error("receive queue of endpoint {endpoint} is full ({capacity} frames)")]
    QueueFull {
        /// The endpoint whose queue is full.
        endpoint: usize,
        /// Its capacity, frames.
        capacity: usize,
    },
}

impl embedded_can::Error for BusError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::QueueFull { .. } => ErrorKind::Overrun,
        }
    }
}

#[derive(Debug)]
struct Shared {
    capacity: usize,
    queues: Vec<VecDeque<Frame>>,
    sent: u64,
}

/// The bus: hands out endpoints that share it.
#[derive(Debug, Clone)]
pub struct MemoryBus {
    shared: Rc<RefCell<Shared>>,
}

impl MemoryBus {
    /// A bus whose endpoints each buffer up to `capacity` received frames (at least 1).
    pub fn new(capacity: usize) -> Self {
        Self {
            shared: Rc::new(RefCell::new(Shared {
                capacity: capacity.max(1),
                queues: Vec::new(),
                sent: 0,
            })),
        }
    }

    /// A new endpoint; it receives every frame sent after this call by any other endpoint.
    pub fn endpoint(&self) -> Endpoint {
        let mut s = self.shared.borrow_mut();
        let capacity = s.capacity;
        s.queues.push(VecDeque::with_capacity(capacity));
        Endpoint {
            shared: Rc::clone(&self.shared),
            index: s.queues.len() - 1,
        }
    }

    /// Frames successfully sent on the bus so far.
    pub fn frames_sent(&self) -> u64 {
        self.shared.borrow().sent
    }
}

/// One node's connection to a [`MemoryBus`].
#[derive(Debug)]
pub struct Endpoint {
    shared: Rc<RefCell<Shared>>,
    index: usize,
}

impl super::Bus for Endpoint {
    type Frame = Frame;
    type Error = BusError;

    fn send(&mut self, frame: &Frame) -> Result<(), BusError> {
        let mut s = self.shared.borrow_mut();
        let capacity = s.capacity;
        if let Some(full) = s
            .queues
            .iter()
            .enumerate()
            .position(|(i, q)| i != self.index && q.len() >= capacity)
        {
            return Err(BusError::QueueFull {
                endpoint: full,
                capacity,
            });
        }
        for (i, q) in s.queues.iter_mut().enumerate() {
            if i != self.index {
                q.push_back(*frame);
            }
        }
        s.sent += 1;
        Ok(())
    }

    fn try_receive(&mut self) -> Result<Option<Frame>, BusError> {
        Ok(self.shared.borrow_mut().queues[self.index].pop_front())
    }
}
