//! The avrSWAP array: record numbers (1-based, as the Bladed manual and OpenFAST's
//! `BladedInterface.f90` number them) and a bounds-checked view.

/// Record numbers of the entries this library reads or writes (1-based).
pub mod record {
    /// Status: 0 first call, 1 time step, -1 final call (-8/-9 checkpoint/restart).
    pub const STATUS: usize = 1;
    /// Current time, s.
    pub const TIME: usize = 2;
    /// Communication interval (the call period), s.
    pub const COMM_INTERVAL: usize = 3;
    /// Blade 1 pitch angle, rad.
    pub const PITCH_BLADE_1: usize = 4;
    /// Measured generator speed, rad/s (high-speed shaft).
    pub const GEN_SPEED: usize = 20;
    /// Measured rotor speed, rad/s (low-speed shaft).
    pub const ROTOR_SPEED: usize = 21;
    /// Measured generator torque, N·m (high-speed shaft).
    pub const GEN_TORQUE: usize = 23;
    /// Blade 2 pitch angle, rad.
    pub const PITCH_BLADE_2: usize = 33;
    /// Blade 3 pitch angle, rad.
    pub const PITCH_BLADE_3: usize = 34;
    /// Generator contactor (output): 1 = main generator on.
    pub const GEN_CONTACTOR: usize = 35;
    /// Shaft brake status (output): 0 = off.
    pub const SHAFT_BRAKE: usize = 36;
    /// Demanded pitch angle of blade 1 (output, individual pitch), rad.
    pub const PITCH_DEMAND_BLADE_1: usize = 42;
    /// Demanded pitch angle of blade 2 (output), rad.
    pub const PITCH_DEMAND_BLADE_2: usize = 43;
    /// Demanded pitch angle of blade 3 (output), rad.
    pub const PITCH_DEMAND_BLADE_3: usize = 44;
    /// Demanded collective pitch angle (output), rad.
    pub const PITCH_DEMAND: usize = 45;
    /// Demanded generator torque (output), N·m.
    pub const TORQUE_DEMAND: usize = 47;
    /// Demanded nacelle yaw rate (output), rad/s.
    pub const YAW_RATE_DEMAND: usize = 48;
    /// Size of the `avcMSG` buffer, characters (OpenFAST includes the terminating NUL).
    pub const MSG_LEN: usize = 49;
    /// Length of `accINFILE`, characters (OpenFAST counts the NUL, ROSCO's Python client not).
    pub const INFILE_LEN: usize = 50;
    /// Pitch override (output): 0 = the controller's demand is used.
    pub const PITCH_OVERRIDE: usize = 55;
    /// Torque override (output): 0 = the controller's demand is used.
    pub const TORQUE_OVERRIDE: usize = 56;
    /// Number of logging channels returned (output).
    pub const LOG_COUNT: usize = 65;
    /// The highest record this library touches: the array must be at least this long.
    pub const MAX_USED: usize = LOG_COUNT;
}

/// A view of avrSWAP addressed by 1-based record number.
#[derive(Debug)]
pub struct Swap<'a>(&'a mut [f32]);

impl<'a> Swap<'a> {
    /// The view of `array` (`array[0]` is record 1). `None` when it is shorter than
    /// [`record::MAX_USED`].
    pub fn new(array: &'a mut [f32]) -> Option<Self> {
        (array.len() >= record::MAX_USED).then_some(Self(array))
    }

    /// Record `n` (1-based); NaN for a record past the end (never for those in [`record`]).
    pub fn get(&self, n: usize) -> f32 {
        n.checked_sub(1)
            .and_then(|i| self.0.get(i))
            .copied()
            .unwrap_or(f32::NAN)
    }

    /// Sets record `n` (1-based); a record past the end is ignored.
    pub fn set(&mut self, n: usize, value: f32) {
        if let Some(slot) = n.checked_sub(1).and_then(|i| self.0.get_mut(i)) {
            *slot = value;
        }
    }
}
