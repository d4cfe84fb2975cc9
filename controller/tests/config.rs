//! Configuration validation: every bad value is a typed error naming its field.

use controller::{Config, ConfigError, supervisor::CommLossAction};
use fixed::types::{I16F16, I32F32};

fn field_of(c: &Config) -> &'static str {
    match c.try_build() {
        Err(e) => {
            // Display names the field too.
            let text = e.to_string();
            assert!(text.contains(e.field()), "message {text:?} lacks the field");
            e.field()
        }
        Ok(_) => panic!("config accepted: {c:?}"),
    }
}

#[test]
fn grc_default_is_valid_at_every_allowed_rate() {
    for rate in [100, 250, 500, 1000, 2000, 5000, 10_000] {
        let c = Config::GRC.at_rate(rate);
        assert!(
            c.try_build().is_ok(),
            "rate {rate}: {:?}",
            c.try_build().err()
        );
    }
}

/// Edits one field of a valid config.
type Edit = fn(&mut Config);

#[test]
fn each_bad_field_is_named() {
    let cases: Vec<(&str, Edit)> = vec![
        ("control_rate_hz", |c| c.control_rate_hz = 99),
        ("control_rate_hz", |c| c.control_rate_hz = 10_001),
        ("torque.cut_in_speed_rad_s", |c| {
            c.torque.cut_in_speed_rad_s = I16F16::lit("-1")
        }),
        ("torque.k_opt_nm_s2_per_rad2", |c| {
            c.torque.k_opt_nm_s2_per_rad2 = I32F32::ZERO
        }),
        ("torque.max_torque_nm", |c| {
            c.torque.max_torque_nm = c.torque.min_torque_nm
        }),
        ("torque.max_torque_nm", |c| {
            c.torque.max_torque_nm = I16F16::lit("20000")
        }),
        ("torque.rated_torque_nm", |c| {
            c.torque.rated_torque_nm = I16F16::lit("5000")
        }),
        ("torque.max_rate_nm_per_s", |c| {
            c.torque.max_rate_nm_per_s = I32F32::ZERO
        }),
        ("sdc.center_hz", |c| c.sdc.center_hz = I16F16::lit("0.01")),
        ("sdc.zeta", |c| c.sdc.zeta = I16F16::ZERO),
        ("vic.center_hz", |c| c.vic.center_hz = I16F16::lit("200")),
        ("vic.selectivity_zeta", |c| {
            c.vic.selectivity_zeta = I16F16::lit("0.3")
        }),
        ("vic.min_selectivity", |c| {
            c.vic.min_selectivity = I16F16::ONE
        }),
        ("vic.envelope_corner_hz", |c| {
            c.vic.envelope_corner_hz = I16F16::lit("3")
        }),
        ("vic.medium_off_rad_s", |c| {
            c.vic.medium_off_rad_s = c.vic.medium_on_rad_s
        }),
        ("vic.high_off_rad_s", |c| {
            c.vic.high_off_rad_s = c.vic.high_on_rad_s
        }),
        ("vic.high_on_rad_s", |c| {
            c.vic.high_on_rad_s = I16F16::lit("0.015");
            c.vic.high_off_rad_s = I16F16::lit("0.012");
        }),
        ("vic.high_off_rad_s", |c| {
            c.vic.high_off_rad_s = I16F16::lit("0.004")
        }),
        ("vic.dwell_up_s", |c| c.vic.dwell_up_s = I16F16::lit("-0.1")),
        ("vic.dwell_down_s", |c| {
            c.vic.dwell_down_s = I16F16::lit("-1")
        }),
        ("vic.j_high_kg_m2", |c| {
            c.vic.j_high_kg_m2 = I32F32::lit("-1")
        }),
        ("vic.j_ramp_s", |c| c.vic.j_ramp_s = I16F16::ZERO),
        ("vic.accel_corner_hz", |c| {
            c.vic.accel_corner_hz = I16F16::lit("600")
        }),
        ("vic.inertia_band_zeta", |c| {
            c.vic.inertia_band_zeta = I16F16::lit("0.01")
        }),
        ("vic.inertia_band_zeta", |c| {
            c.vic.inertia_band_zeta = I16F16::lit("3")
        }),
        ("vic.campbell_half_width", |c| {
            c.vic.campbell_half_width = I16F16::lit("0.5")
        }),
        ("vic.campbell_half_width", |c| {
            c.vic.campbell_half_width = I16F16::lit("-0.1")
        }),
        ("vic.excitation_orders", |c| {
            c.vic.excitation_orders = [0, 0]
        }),
        ("vic.rotor_per_generator", |c| {
            c.vic.rotor_per_generator = I16F16::lit("5")
        }),
        ("vic.detector_decimation", |c| c.vic.detector_decimation = 3),
        ("vic.detector_decimation", |c| {
            c.vic.detector_decimation = 64
        }),
        ("vic.detector_decimation", |c| {
            c.control_rate_hz = 250;
        }),
        ("supervisor.comm_loss_periods", |c| {
            c.supervisor.comm_loss_periods = 0
        }),
        ("supervisor.recovery_periods", |c| {
            c.supervisor.recovery_periods = 0
        }),
        ("supervisor.comm_loss_fault_periods", |c| {
            c.supervisor.comm_loss_fault_periods = 5
        }),
        ("supervisor.overspeed_rad_s", |c| {
            c.supervisor.overspeed_rad_s = I16F16::ZERO
        }),
        // At or above the measurement's 512 rad/s range the limit could never trip.
        ("supervisor.overspeed_rad_s", |c| {
            c.supervisor.overspeed_rad_s = I16F16::from_num(512)
        }),
    ];
    for (want, edit) in cases {
        let mut c = Config::GRC;
        edit(&mut c);
        assert_eq!(field_of(&c), want, "config {c:?}");
    }
}

#[test]
fn error_kinds_are_distinguished() {
    let mut c = Config::GRC;
    c.vic.medium_off_rad_s = c.vic.medium_on_rad_s;
    assert!(matches!(
        c.try_build(),
        Err(ConfigError::Inconsistent { .. })
    ));
    let mut c = Config::GRC;
    c.control_rate_hz = 50;
    assert!(matches!(c.try_build(), Err(ConfigError::OutOfRange { .. })));
    let mut c = Config::GRC;
    c.supervisor.comm_loss_action = CommLossAction::RampToZero;
    c.supervisor.comm_loss_fault_periods = 0;
    assert!(c.try_build().is_ok());
}
