//! One DISCON controller instance: the avrSWAP protocol around [`controller::Node`].

use crate::{
    DisconError,
    swap::{Swap, record},
};
use controller::{Controller, Node};
use controller_config::ConfigFile;
use protocol::{
    Measurement,
    scale::{GEN_SPEED_FRAC_BITS, ROTOR_SPEED_FRAC_BITS, TORQUE_FRAC_BITS},
};
use std::path::Path;

/// avrSWAP(1) values.
mod status {
    pub const FIRST_CALL: f32 = 0.0;
    pub const TIME_STEP: f32 = 1.0;
    pub const FINAL_CALL: f32 = -1.0;
}

/// Largest distance of avrSWAP(2) from the expected time, in control periods. Half a period
/// tells a call at another rate from f32 rounding of the time (its step is 2⁻¹³ s at 1000 s;
/// half of a 1 ms period is 2⁻¹¹ s).
const TIME_TOLERANCE_PERIODS: f64 = 0.5;

/// Largest relative difference of avrSWAP(3) from the configured period (f32 rounding of the
/// period is 6·10⁻⁸).
const PERIOD_TOLERANCE: f64 = 1e-5;

/// A running controller: the same [`Node`] the firmware runs, fed by avrSWAP.
#[derive(Debug)]
struct Running {
    node: Node,
    control_rate_hz: u32,
    period_s: f64,
    /// Time of the first time step, s (set by it).
    first_step_s: Option<f64>,
    /// Time steps since the first.
    steps: u64,
    /// Measurement sequence number (each call is one fresh measurement).
    seq: u8,
    /// The last torque demand written, N·m.
    torque_demand_nm: f32,
}

/// The DISCON protocol of one library instance: parses avrSWAP, runs the controller, writes
/// the demands. [`crate::DISCON`] holds one behind a mutex; Rust hosts and tests can own theirs.
///
/// - status 0 (first call): reads the configuration named by `accINFILE`, checks that the
///   call period avrSWAP(3) is the configured control period, and returns the measured torque
///   avrSWAP(23) as the demand (no control period runs: hosts fill this call's measurements
///   with placeholders);
/// - status 1 (time step): one control period ([`Node::step`]) on avrSWAP(20), (21), (23)
///   quantised exactly as the plant's measurement frame ([`Measurement::from_si`]); the demand
///   is the torque reference frame's value ([`protocol::TorqueReference::torque_ref_nm`]);
/// - status -1 (final call): drops the controller.
///
/// Every call, failed ones included, writes a finite torque demand (the last one; the measured
/// torque, or 0, before the first control period), holds the pitch at the measured blade pitch
/// and returns the generator contactor on, brake off, no overrides, yaw rate 0, no log channels.
#[derive(Debug, Default)]
pub struct Discon {
    running: Option<Running>,
}

impl Discon {
    /// An instance before its first call.
    #[must_use]
    pub const fn new() -> Self {
        Self { running: None }
    }

    /// Whether the controller is initialised.
    #[must_use]
    pub const fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// One DISCON call on `swap` (avrSWAP, at least [`record::MAX_USED`] records) with the
    /// `accINFILE` text `infile` (read on the first call only).
    ///
    /// # Errors
    /// [`DisconError`] naming the record or file at fault; the demands are written anyway.
    pub fn call(&mut self, swap: &mut [f32], infile: &str) -> Result<(), DisconError> {
        let Some(mut swap) = Swap::new(swap) else {
            // The FFI always passes MAX_USED records; a Rust caller's short slice is a bug.
            return Err(DisconError::Panic(format!(
                "avrSWAP has fewer than {} records",
                record::MAX_USED
            )));
        };
        let result = self.dispatch(&swap, infile);
        let torque = match (&result, &self.running) {
            (Ok(t), _) => *t,
            (Err(_), Some(r)) => r.torque_demand_nm,
            (Err(_), None) => finite_or_zero(swap.get(record::GEN_TORQUE)),
        };
        if let Some(r) = &mut self.running {
            r.torque_demand_nm = torque;
        }
        if swap.get(record::STATUS) == status::FINAL_CALL && result.is_ok() {
            self.running = None;
        }
        write_demands(&mut swap, torque);
        result.map(|_| ())
    }

    /// The torque demand of this call, N·m.
    fn dispatch(&mut self, swap: &Swap<'_>, infile: &str) -> Result<f32, DisconError> {
        let status = swap.get(record::STATUS);
        #[allow(clippy::float_cmp)] // status values are small integers, exact in f32
        if status == status::FIRST_CALL {
            let running = Running::start(swap, infile)?;
            self.running = Some(running);
            return Ok(finite_or_zero(swap.get(record::GEN_TORQUE)));
        }
        let Some(running) = &mut self.running else {
            return match status {
                // A final call after a failed first call has nothing to end.
                status::FINAL_CALL => Ok(finite_or_zero(swap.get(record::GEN_TORQUE))),
                status::TIME_STEP => Err(DisconError::NotInitialised { status }),
                _ => Err(DisconError::Status { status }),
            };
        };
        #[allow(clippy::float_cmp)]
        if status == status::TIME_STEP {
            running.step(swap)
        } else if status == status::FINAL_CALL {
            Ok(running.torque_demand_nm)
        } else {
            Err(DisconError::Status { status })
        }
    }
}

impl Running {
    fn start(swap: &Swap<'_>, infile: &str) -> Result<Self, DisconError> {
        let path = infile.trim();
        if path.is_empty() {
            return Err(DisconError::InfileName);
        }
        let config = ConfigFile::load(Path::new(path)).map_err(|error| DisconError::Infile {
            path: path.to_owned(),
            error,
        })?;
        // `load` validated the configuration; building it again cannot fail, but the error
        // is reported rather than assumed away.
        let coefficients = config.try_build().map_err(|e| DisconError::Infile {
            path: path.to_owned(),
            error: e.into(),
        })?;
        let running = Self {
            node: Node::new(Controller::new(coefficients)),
            control_rate_hz: config.control_rate_hz,
            period_s: 1.0 / f64::from(config.control_rate_hz),
            first_step_s: None,
            steps: 0,
            seq: 0,
            torque_demand_nm: finite_or_zero(swap.get(record::GEN_TORQUE)),
        };
        running.check_period(swap)?;
        Ok(running)
    }

    fn check_period(&self, swap: &Swap<'_>) -> Result<(), DisconError> {
        let dt = swap.get(record::COMM_INTERVAL);
        if (f64::from(dt) - self.period_s).abs() <= PERIOD_TOLERANCE * self.period_s {
            Ok(())
        } else {
            Err(DisconError::CommInterval {
                got_s: dt,
                expected_s: self.period_s,
                control_rate_hz: self.control_rate_hz,
            })
        }
    }

    fn check_time(&mut self, swap: &Swap<'_>) -> Result<(), DisconError> {
        let t = f64::from(swap.get(record::TIME));
        let first = *self.first_step_s.get_or_insert(t);
        let expected = first + self.steps as f64 * self.period_s;
        // NaN fails the comparison and is reported.
        if (t - expected).abs() <= TIME_TOLERANCE_PERIODS * self.period_s {
            Ok(())
        } else {
            Err(DisconError::Time {
                got_s: swap.get(record::TIME),
                expected_s: expected,
                period_s: self.period_s,
            })
        }
    }

    fn step(&mut self, swap: &Swap<'_>) -> Result<f32, DisconError> {
        self.check_period(swap)?;
        self.check_time(swap)?;
        let gen_speed = measured(
            swap,
            record::GEN_SPEED,
            "generator speed",
            0.0,
            GEN_SPEED_FRAC_BITS,
        )?;
        let rotor = measured(
            swap,
            record::ROTOR_SPEED,
            "rotor speed",
            0.0,
            ROTOR_SPEED_FRAC_BITS,
        )?;
        let torque = measured_torque(swap)?;
        self.steps += 1;
        let m = Measurement::from_si(self.seq, gen_speed, rotor, torque);
        self.seq = self.seq.wrapping_add(1);
        let r = self.node.step(&m);
        // N·m × 2 in i16: exact in f32.
        #[allow(clippy::cast_possible_truncation)]
        let demand = r.torque_ref_nm() as f32;
        Ok(demand)
    }
}

/// Highest value of an unsigned protocol field with `bits` fraction bits.
fn u16_max(bits: u32) -> f64 {
    f64::from(u16::MAX) / f64::from(1u32 << bits)
}

/// A speed record, checked against the protocol's range.
fn measured(
    swap: &Swap<'_>,
    record: usize,
    name: &'static str,
    min: f64,
    bits: u32,
) -> Result<f64, DisconError> {
    let value = swap.get(record);
    let max = u16_max(bits);
    let v = f64::from(value);
    if (min..=max).contains(&v) {
        Ok(v)
    } else {
        Err(DisconError::Measurement {
            record,
            name,
            value,
            min,
            max,
            unit: "rad/s",
        })
    }
}

/// The measured generator torque, checked against the protocol's range.
fn measured_torque(swap: &Swap<'_>) -> Result<f64, DisconError> {
    let value = swap.get(record::GEN_TORQUE);
    let scale = f64::from(1u32 << TORQUE_FRAC_BITS);
    let (min, max) = (f64::from(i16::MIN) / scale, f64::from(i16::MAX) / scale);
    let v = f64::from(value);
    if (min..=max).contains(&v) {
        Ok(v)
    } else {
        Err(DisconError::Measurement {
            record: record::GEN_TORQUE,
            name: "measured generator torque",
            value,
            min,
            max,
            unit: "N·m",
        })
    }
}

fn finite_or_zero(v: f32) -> f32 {
    if v.is_finite() { v } else { 0.0 }
}

/// The outputs of every call: torque demand, pitch held at the measured blade pitch, the rest
/// at their neutral values.
fn write_demands(swap: &mut Swap<'_>, torque_nm: f32) {
    let pitch = [
        record::PITCH_BLADE_1,
        record::PITCH_BLADE_2,
        record::PITCH_BLADE_3,
    ]
    .map(|r| finite_or_zero(swap.get(r)));
    swap.set(record::TORQUE_DEMAND, torque_nm);
    swap.set(record::PITCH_DEMAND, pitch[0]);
    swap.set(record::PITCH_DEMAND_BLADE_1, pitch[0]);
    swap.set(record::PITCH_DEMAND_BLADE_2, pitch[1]);
    swap.set(record::PITCH_DEMAND_BLADE_3, pitch[2]);
    swap.set(record::GEN_CONTACTOR, 1.0);
    swap.set(record::SHAFT_BRAKE, 0.0);
    swap.set(record::YAW_RATE_DEMAND, 0.0);
    swap.set(record::PITCH_OVERRIDE, 0.0);
    swap.set(record::TORQUE_OVERRIDE, 0.0);
    swap.set(record::LOG_COUNT, 0.0);
}
