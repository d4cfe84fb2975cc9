//! `ConfigFile`: exact round trips, the shipped `grc.toml`, errors naming the field.

use controller::{
    Config, Strategy,
    supervisor::CommLossAction,
    vic::{AccelSource, InertiaSign},
};
use controller_config::{ConfigFile, ConfigFileError};
use fixed::types::{I16F16, I32F32};

fn round_trip(c: &Config) -> Config {
    let text = ConfigFile::from_config(c).to_toml_string();
    ConfigFile::parse(&text).unwrap_or_else(|e| panic!("{e}\n--- file:\n{text}"))
}

/// Bit-level comparison of every fixed-point field (`==` on `fixed` compares bits too; this
/// names the field that differs).
fn assert_bits_equal(a: &Config, b: &Config) {
    let pairs: [(&str, i64, i64); 8] = [
        (
            "k_opt",
            a.torque.k_opt_nm_s2_per_rad2.to_bits(),
            b.torque.k_opt_nm_s2_per_rad2.to_bits(),
        ),
        (
            "max_rate",
            a.torque.max_rate_nm_per_s.to_bits(),
            b.torque.max_rate_nm_per_s.to_bits(),
        ),
        (
            "j_high",
            a.vic.j_high_kg_m2.to_bits(),
            b.vic.j_high_kg_m2.to_bits(),
        ),
        (
            "vic.center_hz",
            a.vic.center_hz.to_bits().into(),
            b.vic.center_hz.to_bits().into(),
        ),
        (
            "sdc.center_hz",
            a.sdc.center_hz.to_bits().into(),
            b.sdc.center_hz.to_bits().into(),
        ),
        (
            "sdc.gain",
            a.sdc.gain_nm_s_per_rad.to_bits().into(),
            b.sdc.gain_nm_s_per_rad.to_bits().into(),
        ),
        (
            "medium_on",
            a.vic.medium_on_rad_s.to_bits().into(),
            b.vic.medium_on_rad_s.to_bits().into(),
        ),
        (
            "overspeed",
            a.supervisor.overspeed_rad_s.to_bits().into(),
            b.supervisor.overspeed_rad_s.to_bits().into(),
        ),
    ];
    for (name, x, y) in pairs {
        assert_eq!(x, y, "{name}: bits {x:#x} came back as {y:#x}");
    }
    assert_eq!(a, b);
}

fn variants() -> Vec<(&'static str, Config)> {
    let grc = Config::GRC;
    let mut none = grc.at_rate(500);
    none.strategy = Strategy::None;
    let mut sdc = grc.at_rate(2000);
    sdc.strategy = Strategy::Sdc;
    sdc.sdc.gain_nm_s_per_rad = I16F16::from_bits(0x0097_9999);
    let mut vic = grc.at_rate(250);
    vic.vic.accel_source = AccelSource::Rotor;
    vic.vic.sign = InertiaSign::Remove;
    vic.supervisor.comm_loss_action = CommLossAction::RampToZero;
    vic.supervisor.comm_loss_fault_periods = 0;
    // Odd bit patterns in the wide fields (all 32 fraction bits set).
    vic.torque.k_opt_nm_s2_per_rad2 = I32F32::from_bits(0x0000_0000_ffff_ffff);
    vic.torque.max_rate_nm_per_s = I32F32::from_bits((12_345 << 32) | 0x8000_0001);
    vic.vic.j_high_kg_m2 = I32F32::from_bits((15_000 << 32) | 0x1234_5677);
    vic.vic.center_hz = I16F16::from_bits(0x0002_3d71);
    let mut fast = grc.at_rate(10_000);
    fast.vic.dwell_up_s = I16F16::from_bits(1);
    vec![
        ("GRC", grc),
        ("none at 500 Hz", none),
        ("sdc at 2 kHz", sdc),
        ("vic at 250 Hz, rotor accel, remove, ramp to zero", vic),
        ("vic at 10 kHz", fast),
    ]
}

#[test]
fn grc_and_variants_round_trip_exactly() {
    for (name, c) in variants() {
        c.try_build()
            .unwrap_or_else(|e| panic!("variant {name} invalid: {e}"));
        let back = round_trip(&c);
        assert_bits_equal(&c, &back);
        // A second pass writes the same text (the file is a fixed point).
        let t1 = ConfigFile::from_config(&c).to_toml_string();
        let t2 = ConfigFile::from_config(&back).to_toml_string();
        assert_eq!(t1, t2, "variant {name}");
    }
}

#[test]
fn shipped_grc_toml_is_current() {
    let shipped = include_str!("../../node/grc.toml");
    let generated = ConfigFile::from_config(&Config::GRC).to_toml_string();
    assert_eq!(
        shipped, generated,
        "controller/node/grc.toml is stale: regenerate with \
         `cargo run -p controller-node --example print_grc > controller/node/grc.toml`"
    );
    assert_eq!(ConfigFile::parse(shipped).unwrap(), Config::GRC);
}

#[test]
fn file_shows_short_human_values() {
    let mut c = Config::GRC;
    c.strategy = Strategy::Vic;
    c.sdc.center_hz = I16F16::from_num(2.24);
    c.torque.rated_torque_nm = I16F16::from_num(3000);
    let text = ConfigFile::from_config(&c).to_toml_string();
    for line in [
        "center_hz = 2.24",
        "strategy = \"vic\"",
        "rated_torque_nm = 3000.0",
    ] {
        assert!(text.contains(line), "missing `{line}` in\n{text}");
    }
}

fn grc_text() -> String {
    ConfigFile::from_config(&Config::GRC).to_toml_string()
}

/// `text` with the first line `key = ...` replaced by `key = value` (whatever the GRC value).
fn set_key(text: &str, key: &str, value: &str) -> String {
    let prefix = format!("{key} = ");
    let mut done = false;
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if !done && l.starts_with(&prefix) {
                done = true;
                format!("{prefix}{value}")
            } else {
                l.to_owned()
            }
        })
        .collect();
    assert!(done, "no `{key}` line in\n{text}");
    lines.join("\n") + "\n"
}

#[test]
fn unknown_field_is_named() {
    let text = grc_text().replace("[sdc]\n", "[sdc]\ncentre_hz = 2.0\n");
    let e = ConfigFile::parse(&text).unwrap_err();
    assert!(matches!(e, ConfigFileError::Syntax(_)), "{e:?}");
    assert!(e.to_string().contains("centre_hz"), "{e}");
}

#[test]
fn missing_field_is_named() {
    let text = grc_text().replace("gain_nm_s_per_rad", "# gain_nm_s_per_rad");
    let e = ConfigFile::parse(&text).unwrap_err();
    assert!(e.to_string().contains("gain_nm_s_per_rad"), "{e}");
}

#[test]
fn wrong_type_is_named() {
    let text = set_key(&grc_text(), "strategy", "\"pid\"");
    let e = ConfigFile::parse(&text).unwrap_err();
    assert!(e.to_string().contains("pid"), "{e}");
    let text = set_key(&grc_text(), "dwell_up_s", "\"fast\"");
    let e = ConfigFile::parse(&text).unwrap_err();
    assert!(e.to_string().contains("dwell_up_s"), "{e}");
}

#[test]
fn out_of_range_uses_the_controller_validation() {
    let text = set_key(&grc_text(), "control_rate_hz", "50");
    let e = ConfigFile::parse(&text).unwrap_err();
    assert_eq!(e.field(), Some("control_rate_hz"), "{e}");
    let text = set_key(&grc_text(), "zeta", "5.0");
    let e = ConfigFile::parse(&text).unwrap_err();
    assert_eq!(e.field(), Some("sdc.zeta"), "{e}");
    assert!(e.to_string().contains("[0.01, 2]"), "{e}");
}

#[test]
fn number_outside_fixed_point_is_named() {
    let text = set_key(&grc_text(), "overspeed_rad_s", "1e9");
    let e = ConfigFile::parse(&text).unwrap_err();
    assert_eq!(e.field(), Some("supervisor.overspeed_rad_s"), "{e}");
}

#[test]
fn integers_are_accepted_for_numbers() {
    let text = set_key(&grc_text(), "rated_torque_nm", "2999");
    let c = ConfigFile::parse(&text).unwrap();
    assert_eq!(c.torque.rated_torque_nm, I16F16::from_num(2999), "{c:?}");
}

#[test]
fn load_names_the_missing_path() {
    let e = ConfigFile::load(std::path::Path::new("/nonexistent/ctrl.toml")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/ctrl.toml"), "{e}");
}
