//! In-memory CAN bus: broadcast between endpoints of one process, bounded queues, no kernel.
//!
//! ```
//! use embedded_can::{Frame as _, Id, StandardId};
//! use can_transport::bus::{Bus, memory::{Frame, MemoryBus}};
//! let bus = MemoryBus::new(16);
//! let (mut plant, mut controller) = (bus.endpoint(), bus.endpoint());
//! let f = Frame::new(Id::Standard(StandardId::new(0x110).unwrap()), &[1, 2, 3]).unwrap();
//! plant.send(&f)?;
//! assert_eq!(controller.try_receive()?, Some(f));
//! assert_eq!(plant.try_receive()?, None); // the sender does not hear itself
//! # Ok::<(), can_transport::bus::memory::BusError>(())
//! ```
//!
//! Endpoints are `Send` (`Arc<Mutex<..>>` and a `Condvar`): the HIL loop's host tests put the
//! controller in a thread of its own and wait for its answers with
//! [`Bus::receive_timeout`](super::Bus::receive_timeout), as over SocketCAN. The in-process
//! closed loop runs plant and controller in one thread, in lock-step; it uses the same
//! queues without the lock ([`super::local`]).

use std::{
    collections::VecDeque,
    sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError},
    time::{Duration, Instant},
};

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

/// The broadcast queues of an in-memory bus, one per endpoint: the part [`MemoryBus`] keeps
/// behind a mutex and [`super::local::LocalBus`] in a `RefCell`.
#[derive(Debug)]
pub(crate) struct Queues {
    capacity: usize,
    queues: Vec<VecDeque<Frame>>,
    sent: u64,
}

impl Queues {
    /// No endpoint yet; each will buffer up to `capacity` received frames (at least 1).
    pub(crate) fn new(capacity: usize) -> Self {
        Self {
            capacity: capacity.max(1),
            queues: Vec::new(),
            sent: 0,
        }
    }

    /// A new endpoint's queue; returns its index.
    pub(crate) fn add_endpoint(&mut self) -> usize {
        self.queues.push(VecDeque::with_capacity(self.capacity));
        self.queues.len() - 1
    }

    /// Queue `frame` for every endpoint but `from`; nothing is queued when one of their
    /// queues is full.
    pub(crate) fn send(&mut self, from: usize, frame: &Frame) -> Result<(), BusError> {
        let capacity = self.capacity;
        if let Some(full) = self
            .queues
            .iter()
            .enumerate()
            .position(|(i, q)| i != from && q.len() >= capacity)
        {
            return Err(BusError::QueueFull {
                endpoint: full,
                capacity,
            });
        }
        for (i, q) in self.queues.iter_mut().enumerate() {
            if i != from {
                q.push_back(*frame);
            }
        }
        self.sent += 1;
        Ok(())
    }

    /// The oldest frame queued for endpoint `at`.
    pub(crate) fn pop(&mut self, at: usize) -> Option<Frame> {
        self.queues.get_mut(at)?.pop_front()
    }

    /// Frames successfully sent so far.
    pub(crate) fn sent(&self) -> u64 {
        self.sent
    }
}

#[derive(Debug)]
struct Shared {
    queues: Queues,
    /// Endpoints blocked in `receive_timeout`: a send notifies only when one waits (a
    /// `Condvar` notify is a futex system call even with nobody waiting, which made the
    /// lock-step in-process loop spend about a third of its time in the kernel).
    waiters: usize,
}

#[derive(Debug)]
struct Inner {
    state: Mutex<Shared>,
    /// Notified whenever a frame is queued.
    queued: Condvar,
}

impl Inner {
    fn lock(&self) -> MutexGuard<'_, Shared> {
        // The queues stay consistent even if a holder panicked: every update is one push/pop.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The bus: hands out endpoints that share it.
#[derive(Debug, Clone)]
pub struct MemoryBus {
    shared: Arc<Inner>,
}

impl MemoryBus {
    /// A bus whose endpoints each buffer up to `capacity` received frames (at least 1).
    pub fn new(capacity: usize) -> Self {
        Self {
            shared: Arc::new(Inner {
                state: Mutex::new(Shared {
                    queues: Queues::new(capacity),
                    waiters: 0,
                }),
                queued: Condvar::new(),
            }),
        }
    }

    /// A new endpoint; it receives every frame sent after this call by any other endpoint.
    pub fn endpoint(&self) -> Endpoint {
        let index = self.shared.lock().queues.add_endpoint();
        Endpoint {
            shared: Arc::clone(&self.shared),
            index,
        }
    }

    /// Frames successfully sent on the bus so far.
    pub fn frames_sent(&self) -> u64 {
        self.shared.lock().queues.sent()
    }
}

/// One node's connection to a [`MemoryBus`].
#[derive(Debug)]
pub struct Endpoint {
    shared: Arc<Inner>,
    index: usize,
}

impl super::Bus for Endpoint {
    type Frame = Frame;
    type Error = BusError;

    fn send(&mut self, frame: &Frame) -> Result<(), BusError> {
        let mut s = self.shared.lock();
        s.queues.send(self.index, frame)?;
        let waiting = s.waiters > 0;
        drop(s);
        if waiting {
            self.shared.queued.notify_all();
        }
        Ok(())
    }

    fn try_receive(&mut self) -> Result<Option<Frame>, BusError> {
        Ok(self.shared.lock().queues.pop(self.index))
    }

    fn receive_timeout(&mut self, timeout: Duration) -> Result<Option<Frame>, BusError> {
        let deadline = Instant::now().checked_add(timeout);
        let mut s = self.shared.lock();
        loop {
            if let Some(f) = s.queues.pop(self.index) {
                return Ok(Some(f));
            }
            let left = match deadline {
                Some(d) => d.saturating_duration_since(Instant::now()),
                None => Duration::MAX,
            };
            if left.is_zero() {
                return Ok(None);
            }
            s.waiters += 1;
            s = self
                .shared
                .queued
                .wait_timeout(s, left)
                .unwrap_or_else(PoisonError::into_inner)
                .0;
            s.waiters -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::Bus as _;
    use embedded_can::{Frame as _, Id, StandardId};

    fn frame() -> Frame {
        let id = StandardId::new(0x110).expect("11-bit id");
        Frame::new(Id::Standard(id), &[1, 2, 3]).expect("classic frame")
    }

    #[test]
    fn a_waiting_receiver_is_woken_by_a_send() {
        // The receiver blocks with a 60 s timeout; the sender waits until it is registered as a
        // waiter, then sends. A lost wake-up would return only at the timeout: the frame must
        // arrive long before it (a liveness check with a 60x margin, not a timing figure).
        let bus = MemoryBus::new(4);
        let (mut tx, mut rx) = (bus.endpoint(), bus.endpoint());
        let waiter = std::thread::spawn(move || {
            let start = Instant::now();
            let got = rx.receive_timeout(Duration::from_secs(60));
            (got, start.elapsed())
        });
        while bus.shared.lock().waiters == 0 {
            std::thread::yield_now();
        }
        tx.send(&frame()).expect("queued");
        let (got, waited) = waiter.join().expect("receiver thread");
        assert_eq!(got, Ok(Some(frame())));
        assert!(waited < Duration::from_secs(1), "woken after {waited:?}");
        assert_eq!(bus.shared.lock().waiters, 0);
    }

    #[test]
    fn a_send_without_waiters_still_queues() {
        let bus = MemoryBus::new(4);
        let (mut tx, mut rx) = (bus.endpoint(), bus.endpoint());
        tx.send(&frame()).expect("queued");
        assert_eq!(rx.receive_timeout(Duration::ZERO), Ok(Some(frame())));
        assert_eq!(rx.try_receive(), Ok(None));
    }
}
