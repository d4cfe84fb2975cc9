//! The pure control core: one measurement in, one torque reference out.

use crate::{
    Strategy,
    config::Coefficients,
    hysteresis::Level,
    q::SIGNAL_FRAC_BITS,
    sdc::SdcState,
    supervisor::{Action, CommLossAction, FaultCode, Mode, Supervisor},
    torque::TorqueLawState,
    vic::VicState,
};
use fixed::types::I16F16;

/// One measurement in the protocol's raw scaling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Input {
    /// Generator speed, rad/s × 2⁷ (0 – 512 rad/s), as in protocol version 3.
    pub gen_speed_raw: u16,
    /// Rotor speed, rad/s × 2¹³ (0 – 8 rad/s), as in protocol version 3.
    pub rotor_speed_raw: u16,
    /// Measured electromagnetic torque, generator-side N·m × 2. Used at each (re)start
    /// (the supervisor's prime period): the torque rate limit starts from it.
    pub torque_em_raw: i16,
}

impl Input {
    /// Generator speed in Q16.16 rad/s (the wire's Q9.7 shifted left by 9; at most 2²⁵).
    #[inline]
    pub const fn gen_speed_q16(&self) -> i32 {
        (self.gen_speed_raw as i32) << (16 - protocol::scale::GEN_SPEED_FRAC_BITS)
    }

    /// Rotor speed in Q16.16 rad/s (the wire's Q3.13 shifted left by 3; at most 2¹⁹).
    #[inline]
    pub const fn rotor_speed_q16(&self) -> i32 {
        (self.rotor_speed_raw as i32) << (16 - protocol::scale::ROTOR_SPEED_FRAC_BITS)
    }
}

/// Status reported with every torque reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Status {
    /// Configured compensating controller.
    pub strategy: Strategy,
    /// VIC level (zero unless the VIC runs).
    pub level: Level,
    /// Supervisor mode.
    pub mode: Mode,
    /// The torque reference was limited (output saturation or rate limit).
    pub saturated: bool,
}

impl Status {
    /// Communication loss is active.
    pub const fn comm_loss(&self) -> bool {
        matches!(self.mode, Mode::CommLoss)
    }

    /// A fault is latched.
    pub const fn fault_latched(&self) -> bool {
        matches!(self.mode, Mode::Fault)
    }
}

/// One period's output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Output {
    /// Torque reference, generator-side N·m (Q16.16 bits).
    pub torque_ref_q16: i32,
    /// The compensating part τ_comp actually commanded (Q16.16 N·m).
    pub torque_comp_q16: i32,
    /// Status.
    pub status: Status,
}

impl Output {
    /// Torque reference in N·m.
    pub const fn torque_ref_nm(&self) -> I16F16 {
        I16F16::from_bits(self.torque_ref_q16)
    }

    /// Compensating torque in N·m.
    pub const fn torque_comp_nm(&self) -> I16F16 {
        I16F16::from_bits(self.torque_comp_q16)
    }

    /// Torque reference in the protocol's scaling (N·m × 2, rounded, saturated).
    pub const fn torque_ref_raw(&self) -> i16 {
        q16_to_raw(self.torque_ref_q16)
    }

    /// τ_comp in the protocol's scaling (N·m × 2, rounded, saturated).
    pub const fn torque_comp_raw(&self) -> i16 {
        q16_to_raw(self.torque_comp_q16)
    }
}

/// Q16.16 N·m → N·m × 2 in `i16`, round to nearest, saturating (`QADD`, `ASR`, `SSAT` on the
/// M4). The rounding add saturates in `i32`: only values within ½ LSB of `i32::MAX` are
/// affected, and they saturate to `i16::MAX` either way.
const fn q16_to_raw(v: i32) -> i16 {
    let r = v.saturating_add(1 << (SIGNAL_FRAC_BITS - 2)) >> (SIGNAL_FRAC_BITS - 1);
    if r > i16::MAX as i32 {
        i16::MAX
    } else if r < i16::MIN as i32 {
        i16::MIN
    } else {
        r as i16
    }
}

/// Mutable state of every block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct State {
    /// Torque-law state (last reference).
    pub torque: TorqueLawState,
    /// SDC state.
    pub sdc: SdcState,
    /// VIC state.
    pub vic: VicState,
    /// Supervisor.
    pub supervisor: Supervisor,
    /// Last region-2 torque (Q16.16), the value held on communication loss.
    pub last_base_q16: i32,
    /// Last compensating torque commanded (Q16.16).
    pub last_comp_q16: i32,
    /// Whether the last output was limited.
    pub last_saturated: bool,
    /// The last valid measurement.
    pub last_input: Input,
}

/// The controller: validated coefficients plus state. `step` is panic-free, allocation-free
/// and integer-only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Controller {
    coefficients: Coefficients,
    state: State,
}

impl Controller {
    /// A controller in Startup with the given coefficients.
    pub fn new(coefficients: Coefficients) -> Self {
        Self {
            coefficients,
            state: State::default(),
        }
    }

    /// The coefficients.
    pub const fn coefficients(&self) -> &Coefficients {
        &self.coefficients
    }

    /// The state (for logging and tests).
    pub const fn state(&self) -> &State {
        &self.state
    }

    /// Switches the compensating controller at run time (bumpless: τ_comp passes through the
    /// torque rate limit).
    ///
    /// The newly active compensator's filters are primed at the last measured speeds (at rest,
    /// VIC level zero, J = 0), so it starts from τ_comp = 0.
    pub fn set_strategy(&mut self, strategy: Strategy) {
        if strategy != self.coefficients.strategy {
            self.coefficients.strategy = strategy;
            let last = self.state.last_input;
            self.prime(&last);
        }
    }

    /// Latches a fault (for example on a remote fault report).
    pub fn latch_fault(&mut self, code: FaultCode) {
        self.state.supervisor.latch(code);
    }

    /// Clears a latched fault when the last generator speed is below the overspeed limit.
    /// Returns whether the controller restarted.
    pub fn clear_fault(&mut self, gen_speed_q16: i32) -> bool {
        gen_speed_q16 < self.coefficients.supervisor.overspeed_q16 && self.state.supervisor.clear()
    }

    /// The VIC's current (ramped) virtual inertia per unit measured acceleration (Q16.16
    /// N·m per rad/s²; 0 unless the VIC is engaged). For logging and tests.
    pub fn vic_j_q16(&self) -> i32 {
        self.coefficients.vic.j_q16(&self.state.vic)
    }

    /// The VIC detector metric of its last gate slice, as an amplitude of generator speed at
    /// the mode (Q16.16 rad/s; 0 when the selectivity gate rejected it). For logging and tests.
    pub fn vic_metric_q16(&self) -> i32 {
        self.coefficients.vic.metric_q16(&self.state.vic)
    }

    /// The VIC's filtered acceleration of the last period (Q16.16 rad/s² of the measured
    /// speed). For logging and tests.
    pub fn vic_accel_q16(&self) -> i32 {
        self.coefficients.vic.accel_q16(&self.state.vic)
    }

    /// Current status without stepping.
    pub fn status(&self) -> Status {
        Status {
            strategy: self.coefficients.strategy,
            level: self.level(),
            mode: self.state.supervisor.mode(),
            saturated: self.state.last_saturated,
        }
    }

    fn level(&self) -> Level {
        match self.coefficients.strategy {
            Strategy::Vic => self.state.vic.level(),
            _ => Level::Zero,
        }
    }

    fn prime(&mut self, input: &Input) {
        let c = &self.coefficients;
        let w = input.gen_speed_q16();
        // Only the active compensator's state (the other is primed when switched to).
        match c.strategy {
            Strategy::None => {}
            Strategy::Sdc => self.state.sdc = SdcState::at_rest(w),
            Strategy::Vic => {
                c.vic.prime(
                    &mut self.state.vic,
                    w,
                    c.vic.accel_speed(w, input.rotor_speed_q16()),
                );
            }
        }
    }

    fn output(&mut self, target_q16: i32, comp_q16: i32) -> Output {
        let out = self
            .coefficients
            .torque
            .limit(&mut self.state.torque, target_q16);
        self.state.last_comp_q16 = comp_q16;
        self.state.last_saturated = out.saturated;
        Output {
            torque_ref_q16: out.torque_q16,
            torque_comp_q16: comp_q16,
            status: self.status(),
        }
    }

    fn safe_target(&self) -> i32 {
        match self.coefficients.supervisor.config.comm_loss_action {
            CommLossAction::Hold => self.state.last_base_q16,
            CommLossAction::RampToZero => 0,
        }
    }

    /// One control period with a valid measurement.
    pub fn step(&mut self, input: &Input) -> Output {
        let w = input.gen_speed_q16();
        // Stored before any action: the over-speed fault report carries the speed that
        // tripped it, and a shut-down controller still knows what it last measured.
        self.state.last_input = *input;
        if w > self.coefficients.supervisor.overspeed_q16 {
            self.state.supervisor.latch(FaultCode::Overspeed);
        }
        let action = self
            .state
            .supervisor
            .on_valid(&self.coefficients.supervisor.config);
        match action {
            Action::Shutdown => self.output(0, 0),
            Action::Safe | Action::Repeat => {
                let t = self.safe_target();
                self.output(t, 0)
            }
            Action::Prime | Action::Settle | Action::Control => {
                let comp = if action == Action::Prime {
                    // The compensator is put at rest on this measurement, which it has thereby
                    // consumed (a step on it would leave it at rest): no step this period.
                    self.prime(input);
                    // Bumpless (re)start: the rate limit starts from the torque the converter
                    // produces now, so a node restarted mid-run never steps the reference.
                    let start = self.coefficients.torque.start_q16(input.torque_em_raw);
                    self.state.torque = TorqueLawState::starting_at(start);
                    0
                } else {
                    let c = &self.coefficients;
                    let st = &mut self.state;
                    // Only the active compensator runs (its state is primed on a strategy switch).
                    let comp = match c.strategy {
                        Strategy::None => 0,
                        Strategy::Sdc => c.sdc.step(&mut st.sdc, w),
                        Strategy::Vic => c.vic.step(&mut st.vic, w, input.rotor_speed_q16()),
                    };
                    if action == Action::Control { comp } else { 0 }
                };
                let c = &self.coefficients;
                let st = &mut self.state;
                let base = c.torque.base_q16(w);
                st.last_base_q16 = base;
                self.output(base.saturating_add(comp), comp)
            }
        }
    }

    /// One control period in which no valid measurement arrived.
    pub fn step_missing(&mut self) -> Output {
        match self
            .state
            .supervisor
            .on_missing(&self.coefficients.supervisor.config)
        {
            Action::Shutdown => self.output(0, 0),
            Action::Repeat => {
                let t = self.state.torque.last_q16();
                let comp = self.state.last_comp_q16;
                self.output(t, comp)
            }
            _ => {
                let t = self.safe_target();
                self.output(t, 0)
            }
        }
    }
}
