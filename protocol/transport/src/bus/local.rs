//! In-memory CAN bus for endpoints of one thread: [`super::memory`]'s broadcast queues
//! without the mutex and condition variable.
//!
//! The in-process closed loop runs plant and controller in one thread, one after the other,
//! so nothing ever waits for another thread's frame: a lock per send and per poll (two atomic
//! read-modify-writes each, four or five bus operations per control period) would be spent
//! for nothing. [`Bus::receive_timeout`](super::Bus::receive_timeout) cannot wait here (no
//! other thread can send meanwhile): it returns what is pending, or `None` at once.
//!
//! ```
//! use embedded_can::{Frame as _, Id, StandardId};
//! use can_transport::bus::{Bus, local::LocalBus, memory::Frame};
//! let bus = LocalBus::new(16);
//! let (mut plant, mut controller) = (bus.endpoint(), bus.endpoint());
//! let f = Frame::new(Id::Standard(StandardId::new(0x110).unwrap()), &[1, 2, 3]).unwrap();
//! plant.send(&f)?;
//! assert_eq!(controller.try_receive()?, Some(f));
//! assert_eq!(plant.try_receive()?, None); // the sender does not hear itself
//! assert_eq!(bus.frames_sent(), 1);
//! # Ok::<(), can_transport::bus::memory::BusError>(())
//! ```

use std::{cell::RefCell, rc::Rc, time::Duration};

use super::memory::{BusError, Frame, Queues};

/// The bus: hands out endpoints that share it (in one thread: neither is `Send`).
#[derive(Debug, Clone)]
pub struct LocalBus {
    queues: Rc<RefCell<Queues>>,
}

impl LocalBus {
    /// A bus whose endpoints each buffer up to `capacity` received frames (at least 1).
    pub fn new(capacity: usize) -> Self {
        Self {
            queues: Rc::new(RefCell::new(Queues::new(capacity))),
        }
    }

    /// A new endpoint; it receives every frame sent after this call by any other endpoint.
    pub fn endpoint(&self) -> LocalEndpoint {
        let index = self.queues.borrow_mut().add_endpoint();
        LocalEndpoint {
            queues: Rc::clone(&self.queues),
            index,
        }
    }

    /// Frames successfully sent on the bus so far.
    pub fn frames_sent(&self) -> u64 {
        self.queues.borrow().sent()
    }
}

/// One node's connection to a [`LocalBus`].
#[derive(Debug)]
pub struct LocalEndpoint {
    queues: Rc<RefCell<Queues>>,
    index: usize,
}

impl super::Bus for LocalEndpoint {
    type Frame = Frame;
    type Error = BusError;

    fn send(&mut self, frame: &Frame) -> Result<(), BusError> {
        self.queues.borrow_mut().send(self.index, frame)
    }

    fn try_receive(&mut self) -> Result<Option<Frame>, BusError> {
        Ok(self.queues.borrow_mut().pop(self.index))
    }

    /// What is pending, at once: in one thread no frame can arrive while this waits.
    fn receive_timeout(&mut self, _timeout: Duration) -> Result<Option<Frame>, BusError> {
        self.try_receive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::Bus as _;
    use embedded_can::{Frame as _, Id, StandardId};

    fn frame(byte: u8) -> Frame {
        let id = StandardId::new(0x110).expect("11-bit id");
        Frame::new(Id::Standard(id), &[byte]).expect("classic frame")
    }

    #[test]
    fn broadcast_in_order_and_bounded_like_the_memory_bus() {
        let bus = LocalBus::new(2);
        let (mut a, mut b, mut c) = (bus.endpoint(), bus.endpoint(), bus.endpoint());
        a.send(&frame(1)).expect("queued");
        a.send(&frame(2)).expect("queued");
        // b's and c's queues are full: the third frame is queued nowhere.
        assert_eq!(
            a.send(&frame(3)),
            Err(BusError::QueueFull {
                endpoint: 1,
                capacity: 2
            })
        );
        assert_eq!(b.try_receive(), Ok(Some(frame(1))));
        assert_eq!(
            b.receive_timeout(Duration::from_secs(1)),
            Ok(Some(frame(2)))
        );
        assert_eq!(b.receive_timeout(Duration::from_secs(1)), Ok(None));
        assert_eq!(c.try_receive(), Ok(Some(frame(1))));
        assert_eq!(a.try_receive(), Ok(None));
        assert_eq!(bus.frames_sent(), 2);
    }
}
