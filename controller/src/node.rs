//! CAN node: frames in, frames out, generic over `embedded_can`.
//!
//! [`Node::on_frame`] decodes one received frame; a valid measurement runs one control period
//! and returns the torque-reference frame to transmit. Rejected frames are counted by
//! [`protocol::ErrorKind`]. [`Node::on_period`] is called by the period timer: when no valid
//! measurement arrived since the previous call it runs a period without measurement (the
//! supervisor's comm-loss path) and returns the frame to transmit. [`Node::step`] is the pure
//! core (`&Measurement → TorqueReference`) that the in-process bus and the firmware call directly.
//! [`Node::poll`] (non-blocking, `embedded_can::nb::Can`) and [`Node::serve_blocking`]
//! (`embedded_can::blocking::Can`) wire a CAN driver (socketcan on Linux, an MCU peripheral).

use crate::{Controller, Input, Output, Strategy, hysteresis::Level, supervisor};
use embedded_can::Frame;
use protocol::{
    ActiveController, AliveCounter, AliveCounterCheck, CounterWidth, DecodeError, ErrorKind,
    Measurement, Message, NodeId, Status, TorqueReference, VicLevel,
};

/// Largest accepted step of the measurement sequence counter (up to 7 lost frames tolerated;
/// a larger jump is counted as `CounterJump` and the check re-synchronises): the protocol's
/// value for the Measurement stream, which `canlog` applies too.
pub const MAX_SEQ_DELTA: u8 = protocol::MessageKind::Measurement.max_delta();

/// The controller node.
#[derive(Debug, Clone)]
pub struct Node {
    controller: Controller,
    seq_check: AliveCounterCheck,
    alive: AliveCounter,
    rejected: [u32; ErrorKind::COUNT],
    accepted: u32,
    measured_this_period: bool,
    last_seq: u8,
    last_gen_speed_q16: i32,
}

impl From<&Measurement> for Input {
    fn from(m: &Measurement) -> Self {
        Self {
            gen_speed_raw: m.gen_speed_raw,
            rotor_speed_raw: m.rotor_speed_raw,
            torque_em_raw: m.torque_em_raw,
        }
    }
}

/// Maps the controller's status to the protocol's status byte.
pub fn protocol_status(o: &Output) -> Status {
    let s = o.status;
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

impl Node {
    /// A node around a controller.
    pub fn new(controller: Controller) -> Self {
        Self {
            controller,
            seq_check: AliveCounterCheck::with_max_delta(CounterWidth::Seq8, MAX_SEQ_DELTA),
            alive: AliveCounter::ZERO,
            rejected: [0; ErrorKind::COUNT],
            accepted: 0,
            measured_this_period: false,
            last_seq: 0,
            last_gen_speed_q16: 0,
        }
    }

    /// The controller (coefficients and state).
    pub const fn controller(&self) -> &Controller {
        &self.controller
    }

    /// Mutable access to the controller (strategy switch, fault clearing).
    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.controller
    }

    /// Rejected frames by reason, indexed by [`ErrorKind::index`].
    pub const fn rejected(&self) -> &[u32; ErrorKind::COUNT] {
        &self.rejected
    }

    /// Rejected frames of one kind.
    pub const fn rejected_count(&self, kind: ErrorKind) -> u32 {
        self.rejected[kind.index()]
    }

    /// Valid measurements accepted.
    pub const fn accepted(&self) -> u32 {
        self.accepted
    }

    /// Clears a latched fault (see [`Controller::clear_fault`]).
    pub fn clear_fault(&mut self) -> bool {
        let cleared = self.controller.clear_fault(self.last_gen_speed_q16);
        if cleared {
            self.seq_check.reset();
        }
        cleared
    }

    fn reject(&mut self, e: &DecodeError) {
        let slot = &mut self.rejected[e.kind().index()];
        *slot = slot.saturating_add(1);
    }

    fn reference(&mut self, out: &Output) -> TorqueReference {
        let r = TorqueReference {
            echo_seq: self.last_seq,
            torque_ref_raw: out.torque_ref_raw(),
            torque_comp_raw: out.torque_comp_raw(),
            status: protocol_status(out),
            alive: self.alive,
        };
        self.alive = self.alive.next();
        r
    }

    /// One control period with a measurement that already passed decoding (the in-process
    /// path). The sequence counter is checked here; a repeated or far-jumping `seq` is
    /// rejected (counted) and the period runs as "no measurement".
    #[inline(always)]
    pub fn step(&mut self, m: &Measurement) -> TorqueReference {
        let out = match self.seq_check.check(m.seq) {
            Ok(_) => {
                self.accepted = self.accepted.saturating_add(1);
                self.last_seq = m.seq;
                let input = Input::from(m);
                self.last_gen_speed_q16 = input.gen_speed_q16();
                self.controller.step(&input)
            }
            Err(e) => {
                self.reject(&e);
                self.controller.step_missing()
            }
        };
        self.measured_this_period = true;
        self.reference(&out)
    }

    /// One control period without a measurement (the timer fired first).
    pub fn step_missing(&mut self) -> TorqueReference {
        let out = self.controller.step_missing();
        self.reference(&out)
    }

    /// Handles one received frame. Returns the torque-reference frame to send when the frame
    /// was a valid measurement; `None` otherwise (other messages, rejected frames).
    /// A fault report from another node with `active = true` latches a remote fault.
    ///
    /// A standard data frame on the measurement id takes a direct path
    /// ([`Measurement::decode_payload`], then [`TorqueReference::encode_payload`]) with the same
    /// checks and results as [`Message::from_frame`] / [`Message::to_frame`], without their
    /// dispatch over every message kind (the control period's instruction budget,
    /// `controller/firmware/budgets.toml`).
    pub fn on_frame<F: Frame>(&mut self, frame: &F) -> Option<F> {
        if !frame.is_remote_frame() && frame.id() == Measurement::ID.id() {
            return match Measurement::decode_payload(frame.data()) {
                Ok(m) => {
                    let r = self.step(&m);
                    Self::answer_frame(&r)
                }
                Err(e) => {
                    self.reject(&e);
                    None
                }
            };
        }
        match Message::from_frame(frame) {
            Ok(Message::Measurement(m)) => {
                let r = self.step(&m);
                Self::answer_frame(&r)
            }
            Ok(Message::FaultReport(f)) => {
                if f.active && f.node != NodeId::CONTROLLER {
                    self.controller.latch_fault(supervisor::FaultCode::Remote);
                }
                None
            }
            Ok(Message::Heartbeat(_) | Message::TorqueReference(_)) => None,
            Err(e) => {
                self.reject(&e);
                None
            }
        }
    }

    /// Called once per control period by the period timer, after the period's frames were
    /// handled. Returns a frame to send when no measurement arrived in this period (the
    /// comm-loss path); `None` when [`Node::on_frame`] already answered.
    pub fn on_period<F: Frame>(&mut self) -> Option<F> {
        if core::mem::replace(&mut self.measured_this_period, false) {
            return None;
        }
        let r = self.step_missing();
        Self::answer_frame(&r)
    }

    /// The frame of a torque reference (the same bytes as [`Message::to_frame`]).
    #[inline]
    fn answer_frame<F: Frame>(r: &TorqueReference) -> Option<F> {
        let mut buf = [0u8; protocol::FRAME_LEN];
        let len = r.encode_payload(&mut buf);
        F::new(TorqueReference::ID.id(), buf.get(..len)?)
    }

    /// Non-blocking service: receives at most one frame and transmits the answer if any.
    /// Returns `WouldBlock` when no frame is waiting, and also when the transmit mailbox is
    /// full; in that case this period's answer is dropped (the plant sees a stale `echo_seq`),
    /// it is never queued behind newer ones.
    pub fn poll<C: embedded_can::nb::Can>(&mut self, can: &mut C) -> nb::Result<(), C::Error> {
        let frame = can.receive()?;
        if let Some(answer) = self.on_frame::<C::Frame>(&frame) {
            // The answer replaces any older pending frame (the driver may hand one back).
            can.transmit(&answer)?;
        }
        Ok(())
    }

    /// Blocking service: waits for one frame and transmits the answer if any.
    pub fn serve_blocking<C: embedded_can::blocking::Can>(
        &mut self,
        can: &mut C,
    ) -> Result<(), C::Error> {
        let frame = can.receive()?;
        if let Some(answer) = self.on_frame::<C::Frame>(&frame) {
            can.transmit(&answer)?;
        }
        Ok(())
    }
}
