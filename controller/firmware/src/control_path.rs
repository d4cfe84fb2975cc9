//! One control period on the wire: frame in, frame out.
//!
//! This is the code the budget covers: decode the received frame (id, length, CRC, fields),
//! check the measurement's sequence counter, run [`controller::Controller::step`] (or
//! [`step_missing`](controller::Controller::step_missing) when no valid measurement arrived), and
//! encode the [`protocol::TorqueReference`] answer. Rejected frames are counted per
//! [`ErrorKind`]. It is integer-only, allocation-free and panic-free (the `control-loop` image
//! proves the last at link time).

use controller::{Controller, Input, Output, Strategy, hysteresis::Level};
use embedded_can::Id;
use protocol::{
    ActiveController, AliveCounter, AliveCounterCheck, CounterWidth, DecodeError, ErrorKind,
    FRAME_LEN, Message, MessageId, Status, TorqueReference, VicLevel,
};

/// Largest accepted step of the measurement sequence counter: up to three lost frames in a row
/// still count as in sequence (a damaged frame is a lost frame); a larger step is a
/// [`DecodeError::CounterJump`] and re-synchronises.
pub const MAX_SEQ_DELTA: u8 = 4;

/// What happened to the received frame of a period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reception {
    /// A valid, in-sequence measurement was used.
    Used,
    /// No frame arrived.
    Nothing,
    /// A valid frame that is not a measurement (heartbeat, fault report, …): not used.
    Ignored,
    /// The frame was rejected.
    Rejected(ErrorKind),
}

/// The control path's state: controller, counter check, rejection counters, own alive counter.
#[derive(Debug, Clone)]
pub struct ControlPath {
    /// The controller core.
    pub controller: Controller,
    seq_check: AliveCounterCheck,
    rejected: [u32; ErrorKind::COUNT],
    alive: AliveCounter,
    last_seq: u8,
}

impl ControlPath {
    /// A control path around `controller`.
    pub const fn new(controller: Controller) -> Self {
        Self {
            controller,
            seq_check: AliveCounterCheck::with_max_delta(CounterWidth::Seq8, MAX_SEQ_DELTA),
            rejected: [0; ErrorKind::COUNT],
            alive: AliveCounter::ZERO,
            last_seq: 0,
        }
    }

    /// Rejected frames so far, indexed by [`ErrorKind::index`].
    pub const fn rejected(&self) -> &[u32; ErrorKind::COUNT] {
        &self.rejected
    }

    /// Validates a received frame: decode, then the sequence counter of a measurement.
    #[inline]
    pub fn receive(&mut self, id: Id, data: &[u8]) -> Result<Option<Input>, DecodeError> {
        match protocol::decode(id, data)? {
            Message::Measurement(m) => {
                self.seq_check.check(m.seq)?;
                self.last_seq = m.seq;
                Ok(Some(Input {
                    gen_speed_raw: m.gen_speed_raw,
                    rotor_speed_raw: m.rotor_speed_raw,
                    torque_em_raw: m.torque_em_raw,
                }))
            }
            _ => Ok(None),
        }
    }

    /// Encodes the answer to the last measurement; returns the id and length to send.
    #[inline]
    pub fn answer(&mut self, out: &Output, tx: &mut [u8; FRAME_LEN]) -> (MessageId, usize) {
        let reference = TorqueReference {
            echo_seq: self.last_seq,
            torque_ref_raw: out.torque_ref_raw(),
            torque_comp_raw: out.torque_comp_raw(),
            status: wire_status(out),
            alive: self.alive,
        };
        self.alive = self.alive.next();
        Message::TorqueReference(reference).encode(tx)
    }

    /// One control period: `rx` is the frame received this period, if any. Writes the torque
    /// reference into `tx` and returns its id and length, with what happened to `rx`.
    #[inline]
    pub fn period(
        &mut self,
        rx: Option<(Id, &[u8])>,
        tx: &mut [u8; FRAME_LEN],
    ) -> (MessageId, usize, Reception) {
        let (input, reception) = match rx {
            None => (None, Reception::Nothing),
            Some((id, data)) => match self.receive(id, data) {
                Ok(Some(input)) => (Some(input), Reception::Used),
                Ok(None) => (None, Reception::Ignored),
                Err(e) => {
                    let kind = e.kind();
                    if let Some(n) = self.rejected.get_mut(kind.index()) {
                        *n = n.saturating_add(1);
                    }
                    (None, Reception::Rejected(kind))
                }
            },
        };
        let out = match input {
            Some(input) => self.controller.step(&input),
            None => self.controller.step_missing(),
        };
        let (id, len) = self.answer(&out, tx);
        (id, len, reception)
    }
}

/// The controller's status in the protocol's status byte.
#[inline]
pub fn wire_status(out: &Output) -> Status {
    let s = out.status;
    Status {
        controller: match s.strategy {
            Strategy::None => ActiveController::None,
            Strategy::Sdc => ActiveController::Sdc,
            Strategy::Vic => ActiveController::Vic,
        },
        vic_level: match s.level {
            Level::Zero => VicLevel::Zero,
            Level::Medium => VicLevel::Medium,
            Level::High => VicLevel::High,
        },
        comm_loss: s.comm_loss(),
        fault_latched: s.fault_latched(),
        saturated: s.saturated,
    }
}
