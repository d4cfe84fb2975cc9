//! Stress damper controller (5): `τ_comp = G · BPF(ω_gen)`.
//!
//! Sign: with τ_em the braking torque on the generator, a positive `G` adds damping. The
//! band-pass has zero phase at ω₀, so at the mode the compensating torque is in phase with the
//! generator speed deviation: more braking torque when the generator runs fast, i.e. a viscous
//! damper on the generator. The closed-loop analysis in `tests/sign_convention.rs` confirms that
//! the first-mode damping ratio rises with `G > 0`.

use crate::{
    ConfigError,
    filter::{Bandpass, BiquadState},
    q::{SIGNAL_FRAC_BITS, mul_shift},
    validate::check_filter,
};
use fixed::types::I16F16;

/// SDC configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdcConfig {
    /// Centre frequency of the band-pass, Hz (the first drivetrain eigenfrequency, 2.24 Hz).
    pub center_hz: I16F16,
    /// Damping ratio ζ of the band-pass (paper: 0.25).
    pub zeta: I16F16,
    /// Gain G, generator-side N·m per rad/s of generator speed. See the tuning note.
    pub gain_nm_s_per_rad: I16F16,
}

impl SdcConfig {
    /// Validates every field and builds the coefficients at the control rate
    /// `control_rate_hz` (configuration time). Any value outside its range is an error naming
    /// the field (`"sdc.…"`).
    pub fn try_build(&self, control_rate_hz: u32) -> Result<Sdc, ConfigError> {
        let c = self;
        let fs = f64::from(control_rate_hz);
        let f0 = c.center_hz.to_num::<f64>();
        let zeta = c.zeta.to_num::<f64>();
        check_filter(f0, zeta, fs, "sdc.center_hz", "sdc.zeta")?;
        let bpf = Bandpass::new(f0, zeta, fs).ok_or(ConfigError::CoefficientRange {
            field: "sdc.center_hz",
        })?;
        Ok(Sdc {
            bpf,
            gain_q16: c.gain_nm_s_per_rad.to_bits(),
        })
    }
}

/// SDC coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sdc {
    bpf: Bandpass,
    gain_q16: i32,
}

/// SDC state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SdcState {
    bpf: BiquadState,
}

impl SdcState {
    /// Primed for a constant generator speed (Q16.16 rad/s).
    pub const fn at_rest(speed_q16: i32) -> Self {
        Self {
            bpf: BiquadState::at_rest(speed_q16, 0),
        }
    }
}

impl Sdc {
    /// One step: generator speed (Q16.16 rad/s) → compensating torque (Q16.16 N·m).
    #[inline]
    pub fn step(&self, s: &mut SdcState, speed_q16: i32) -> i32 {
        let y = self.bpf.step(&mut s.bpf, speed_q16);
        mul_shift(y, self.gain_q16, SIGNAL_FRAC_BITS)
    }

    /// The band-pass used.
    pub const fn bandpass(&self) -> &Bandpass {
        &self.bpf
    }
}
