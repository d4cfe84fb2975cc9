//! The emulator's side of the bus in every run (in-process or over a CAN bus): every frame
//! sent or received goes through here to be counted, added to the bus load and written to the
//! candump log.

use crate::{bus::Bus, bus_load::BusLoad, candump_log::CandumpLog};
use protocol::ClassicFrame;
use std::{io, time::Duration};

/// A bus with the run's counters, bus load and optional `candump -L` log.
pub struct Link<'a, B: Bus<Frame = ClassicFrame>> {
    bus: &'a mut B,
    log: Option<&'a mut CandumpLog>,
    /// Timestamp for the log's lines, µs since the Unix epoch; `None`: the wall clock.
    log_time_us: Option<u64>,
    /// The first log write error (logging stops there; the run goes on).
    pub log_error: Option<io::Error>,
    /// Bits of every frame sent or received ([`BusLoad`]).
    pub load: BusLoad,
    /// Frames sent.
    pub sent: u64,
    /// Frames received.
    pub received: u64,
    /// Sends that failed (the frame was not sent).
    pub send_errors: u64,
    /// Receives that failed.
    pub receive_errors: u64,
}

impl<'a, B: Bus<Frame = ClassicFrame>> Link<'a, B> {
    /// A link over `bus`, logging to `log` when given; the bus load refers to `bitrate_bit_s`.
    pub fn new(bus: &'a mut B, log: Option<&'a mut CandumpLog>, bitrate_bit_s: u32) -> Self {
        Self {
            bus,
            log,
            log_time_us: None,
            log_error: None,
            load: BusLoad::new(bitrate_bit_s),
            sent: 0,
            received: 0,
            send_errors: 0,
            receive_errors: 0,
        }
    }

    /// Stamp the following log lines with `timestamp_us` (µs since the Unix epoch) instead
    /// of the wall clock (`None`): a bus without wire time, such as the in-process one, logs
    /// on its simulated time.
    pub fn set_log_time_us(&mut self, timestamp_us: Option<u64>) {
        self.log_time_us = timestamp_us;
    }

    fn record(&mut self, frame: &ClassicFrame) {
        self.load.add(frame);
        if let Some(log) = self.log.as_deref_mut()
            && self.log_error.is_none()
        {
            let written = match self.log_time_us {
                Some(us) => log.log_at(us, frame),
                None => log.log(frame),
            };
            if let Err(e) = written {
                self.log_error = Some(e);
            }
        }
    }

    /// Send `frame`; a failure is counted, not fatal (the period goes on without it).
    pub fn send(&mut self, frame: &ClassicFrame) -> bool {
        match self.bus.send(frame) {
            Ok(()) => {
                self.sent += 1;
                self.record(frame);
                true
            }
            Err(_) => {
                self.send_errors += 1;
                false
            }
        }
    }

    /// The next frame within `timeout` (zero: only what is pending); errors are counted and
    /// give `None`.
    pub fn receive(&mut self, timeout: Duration) -> Option<ClassicFrame> {
        let r = if timeout.is_zero() {
            self.bus.try_receive()
        } else {
            self.bus.receive_timeout(timeout)
        };
        match r {
            Ok(Some(f)) => {
                self.received += 1;
                self.record(&f);
                Some(f)
            }
            Ok(None) => None,
            Err(_) => {
                self.receive_errors += 1;
                None
            }
        }
    }
}
