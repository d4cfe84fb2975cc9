//! Integer filters of the periodic path and their `f64` design functions.

mod bandpass;
mod bandpass_biquad;
mod biquad;
mod lowpass;

pub use bandpass::{bandpass, bandpass_f64};
pub use bandpass_biquad::Bandpass;
pub use biquad::{Biquad, BiquadState};
pub use lowpass::{Lowpass, LowpassState};
