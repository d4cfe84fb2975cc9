//! One control period on the wire: the frame received in the period (if any) in, the frame to
//! send out.
//!
//! This is the code the budget covers. It is [`controller::Node`] driven the way a board drives
//! it: [`Node::period`] on the period tick with the period's frame (decode: id, length, CRC,
//! fields; sequence counter; [`controller::Controller::step`]; encode of the
//! `TorqueReference`; a period without a valid measurement runs the supervisor's comm-loss path
//! and answers too), the same call the emulator's in-process harness and the Linux node make.
//! Integer-only, allocation-free and panic-free (the `control-loop` image proves the last at
//! link time).

use controller::{Controller, Node, PeriodEnd};
use embedded_can::Frame;
use protocol::ErrorKind;

/// The control path's state: the controller node.
#[derive(Debug, Clone)]
pub struct ControlPath {
    node: Node,
}

impl ControlPath {
    /// A control path around `controller`.
    pub fn new(controller: Controller) -> Self {
        Self {
            node: Node::new(controller),
        }
    }

    /// The node (controller, counters).
    pub const fn node(&self) -> &Node {
        &self.node
    }

    /// One control period: `rx` is the frame received in this period, if any. Returns the frame
    /// to transmit: the answer to a valid measurement, or the tick's answer when the period had
    /// none.
    #[inline]
    pub fn period<F: Frame>(&mut self, rx: Option<&F>) -> Option<F> {
        self.node.period(rx, PeriodEnd::Tick)
    }
}

/// What happened to the frame of a period, read from the node's counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reception {
    /// A valid, in-sequence measurement was used.
    Used,
    /// No frame arrived.
    Nothing,
    /// A valid frame that is not a measurement: not a control input.
    Ignored,
    /// The frame was rejected for this reason.
    Rejected(ErrorKind),
}

/// The node's frame counters at one moment, to classify a period afterwards (outside the
/// measured code).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    accepted: u32,
    rejected: [u32; ErrorKind::COUNT],
}

impl Counts {
    /// The counters of `node` now.
    pub fn of(node: &Node) -> Self {
        Self {
            accepted: node.accepted(),
            rejected: *node.rejected(),
        }
    }

    /// What happened to the period's frame, from the counters before (`self`) and after it.
    pub fn reception(&self, after: &Counts, received: bool) -> Reception {
        let rejected = ErrorKind::ALL.into_iter().find(|k| {
            let i = k.index();
            after.rejected.get(i) != self.rejected.get(i)
        });
        match (received, rejected) {
            (false, _) => Reception::Nothing,
            (true, Some(kind)) => Reception::Rejected(kind),
            (true, None) if after.accepted != self.accepted => Reception::Used,
            (true, None) => Reception::Ignored,
        }
    }
}
