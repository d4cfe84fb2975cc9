//! The VIC's frequency-selective detector. The shipped configuration engages on a small
//! oscillation at the mode and not on a smaller one; with a narrow selectivity band-pass
//! (ζ_sel = 0.08) the gate also rejects a ten times larger oscillation at 1.6 – 3.0 Hz, and the
//! plain magnitude detector (selectivity 0) engages there. (The shipped ζ_sel = 0.2 gate only
//! rejects far-off excitation: with the hub acceleration and the printed sign, engaging off the
//! mode does not raise the load, `closed_loop_two_mass.rs` and the closed-loop acceptance.)

use controller::{Config, Controller, Input, hysteresis::Level};

/// The shipped configuration with a narrow selectivity band-pass.
fn narrow_gate() -> Config {
    let mut cfg = Config::GRC;
    cfg.vic.selectivity_zeta = fixed::types::I16F16::from_num(0.08);
    cfg
}

fn highest_level(min_selectivity: &str, f_hz: f64, amplitude: f64) -> Level {
    highest_level_with(Config::GRC, min_selectivity, f_hz, amplitude)
}

fn highest_level_with(mut cfg: Config, min_selectivity: &str, f_hz: f64, amplitude: f64) -> Level {
    cfg.vic.min_selectivity = fixed::types::I16F16::from_str(min_selectivity).expect("number");
    let mut c = Controller::new(cfg.try_build().expect("valid"));
    let mut highest = Level::Zero;
    for n in 0..40_000u32 {
        let t = f64::from(n) / 1000.0;
        let w = 200.0 + amplitude * (2.0 * std::f64::consts::PI * f_hz * t).sin();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let o = c.step(&Input {
            gen_speed_raw: (w * 128.0).round() as u16,
            rotor_speed_raw: 0,
            torque_em_raw: 0,
        });
        if o.status.level.code() > highest.code() {
            highest = o.status.level;
        }
    }
    highest
}

#[test]
fn small_oscillation_at_the_mode_engages() {
    // GRC: on at 0.06 rad/s for both levels (Zero -> High directly; Medium is the step down).
    let l = highest_level("0.85", 2.24, 0.08);
    assert_eq!(l, Level::High, "0.08 rad/s at 2.24 Hz gave {l:?}");
    let l = highest_level("0.85", 2.24, 0.04);
    assert_eq!(l, Level::Zero, "0.04 rad/s at 2.24 Hz gave {l:?}");
    let l = highest_level("0.85", 2.2, 0.3);
    assert_eq!(l, Level::High, "0.3 rad/s at 2.2 Hz gave {l:?}");
}

#[test]
fn narrow_gate_rejects_large_off_mode_oscillation() {
    for f in [1.6, 1.8, 2.0, 2.6, 3.0] {
        let l = highest_level_with(narrow_gate(), "0.85", f, 1.0);
        assert_eq!(l, Level::Zero, "1 rad/s at {f} Hz engaged {l:?}");
    }
}

#[test]
fn plain_magnitude_detector_engages_off_mode() {
    let l = highest_level_with(narrow_gate(), "0", 1.8, 1.0);
    assert_eq!(l, Level::High, "selectivity 0 at 1.8 Hz gave {l:?}");
}
