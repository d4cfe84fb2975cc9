//! The controller's GRC numbers (`controller/src/grc.rs`) are copies: this test checks each
//! copied number against the plant's parameter file, each "≈" figure written in its doc
//! comment against the constant it describes, and the constants against `Config::GRC`.

use controller::{Config, config::GRC_J_HIGH_KG_M2, grc};
use plant_emulator::{PlantParams, model::grc::kinematic_ratio};

/// The source of `controller/src/grc.rs`.
const GRC_RS: &str = include_str!("../../controller/src/grc.rs");

/// Every constant of `grc.rs` whose doc comment quotes a value with "≈", with its value.
const APPROXIMATED: [(&str, f64); 4] = [
    ("K_OPT_LSS", grc::K_OPT_LSS),
    ("K_OPT_GEN", grc::K_OPT_GEN),
    ("TOTAL_INERTIA_LSS_KG_M2", grc::TOTAL_INERTIA_LSS_KG_M2),
    (
        "FIRST_MODE_ROTOR_PER_GENERATOR",
        grc::FIRST_MODE_ROTOR_PER_GENERATOR,
    ),
];

/// `(name, doc comment)` of every `pub const` in `source`.
fn documented_constants(source: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut doc = String::new();
    for line in source.lines() {
        let line = line.trim_start();
        if let Some(text) = line.strip_prefix("///") {
            doc.push_str(text);
            doc.push('\n');
        } else if let Some(rest) = line.strip_prefix("pub const ") {
            let name = rest.split(':').next().unwrap_or_default().trim().to_owned();
            out.push((name, std::mem::take(&mut doc)));
        } else {
            doc.clear();
        }
    }
    out
}

/// The number after "≈ " in `doc` and half a unit of its last written digit.
fn approximation(doc: &str) -> Option<(f64, f64)> {
    // The docs write a negative figure with the Unicode minus sign.
    let text = doc.split_once('≈')?.1.trim_start().replace('−', "-");
    let number: String = text
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == 'e' || *c == '-')
        .collect();
    let number = number.trim_end_matches('.');
    let (mantissa, exponent) = number.split_once('e').unwrap_or((number, "0"));
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len());
    let exponent: i32 = exponent.parse().ok()?;
    let decimals = i32::try_from(decimals).ok()?;
    Some((number.parse().ok()?, 0.5 * 10f64.powi(exponent - decimals)))
}

#[test]
fn every_approximate_figure_in_grc_rs_matches_its_constant() {
    let constants = documented_constants(GRC_RS);
    let quoted: Vec<&(String, String)> =
        constants.iter().filter(|(_, d)| d.contains('≈')).collect();
    assert_eq!(
        quoted.len(),
        APPROXIMATED.len(),
        "constants quoting a value with ≈: {:?}",
        quoted.iter().map(|(n, _)| n).collect::<Vec<_>>()
    );
    for (name, doc) in quoted {
        let value = APPROXIMATED
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{name} quotes ≈ but is not in APPROXIMATED"))
            .1;
        let (written, half_unit) =
            approximation(doc).unwrap_or_else(|| panic!("{name}: no number after ≈ in {doc:?}"));
        assert!(
            (written - value).abs() <= half_unit,
            "{name}: the doc says ≈ {written}, the constant is {value}"
        );
    }
}

#[test]
fn the_rated_torque_note_matches_the_region_2_law() {
    // "k·ω_gen² at the rated 11.7 m/s (30.6 rpm rotor, 261 rad/s generator) is 2913 N·m".
    let rotor_rad_s = grc::LAMBDA_OPT * 11.7 / grc::ROTOR_RADIUS_M;
    let rpm = rotor_rad_s * 60.0 / std::f64::consts::TAU;
    let gen_rad_s = rotor_rad_s * grc::GEAR_RATIO;
    let torque = grc::K_OPT_GEN * gen_rad_s * gen_rad_s;
    assert!((rpm - 30.6).abs() < 0.05, "rated rotor speed {rpm} rpm");
    assert!(
        (gen_rad_s - 261.0).abs() < 0.5,
        "rated generator speed {gen_rad_s} rad/s"
    );
    assert!((torque - 2913.0).abs() < 1.0, "k·ω² at rated {torque} N·m");
    assert!(grc::RATED_TORQUE_GEN_NM > torque);
}

#[test]
fn the_copied_numbers_equal_the_parameter_file() {
    let p = PlantParams::grc750().expect("grc750.toml loads");
    let same = |name: &str, copied: f64, file: f64| {
        assert!(
            (copied - file).abs() <= 1e-12 * file.abs(),
            "{name}: grc.rs has {copied}, the parameter file {file}"
        );
    };
    same(
        "ROTOR_RADIUS_M",
        grc::ROTOR_RADIUS_M,
        p.turbine.rotor_radius_m.value,
    );
    same(
        "RATED_POWER_W",
        grc::RATED_POWER_W,
        p.turbine.rated_power_w.value,
    );
    same(
        "FIRST_EIGENFREQUENCY_HZ",
        grc::FIRST_EIGENFREQUENCY_HZ,
        p.turbine.first_eigenfrequency_hz.value,
    );
    same(
        "AIR_DENSITY_KG_M3",
        grc::AIR_DENSITY_KG_M3,
        p.aero.air_density_kg_m3.value,
    );
    same("LAMBDA_OPT", grc::LAMBDA_OPT, p.aero.lambda_opt.value);
    same("CP_MAX", grc::CP_MAX, p.aero.cp_max.value);
    same(
        "GENERATOR_INERTIA_KG_M2",
        grc::GENERATOR_INERTIA_KG_M2,
        p.drivetrain.generator.inertia_kg_m2.value,
    );
    same(
        "CONVERTER_LAG_S",
        grc::CONVERTER_LAG_S,
        p.generator.torque_lag.time_constant_s.value,
    );
    // 81.4907 is the kinematic ratio rounded to four decimals.
    let ratio = kinematic_ratio(&p.drivetrain);
    assert!(
        (grc::GEAR_RATIO - ratio).abs() < 5e-5,
        "GEAR_RATIO {} vs the tooth counts' {ratio}",
        grc::GEAR_RATIO
    );
    // Rotor inertia from the file's masses and geometry: blades on the hub radius with the
    // file's gyration fraction (0.408 ≈ 1/√6, the taper grc.rs writes exactly), hub as a disc.
    let r = &p.drivetrain.rotor;
    let blade_m = r.blade_mass_kg.value;
    let hub_m = r.rotor_mass_kg.value - 3.0 * blade_m;
    let r_h = r.hub_radius_m.value;
    let l = p.turbine.rotor_radius_m.value - r_h;
    let g = r.blade_gyration_fraction.value * l;
    let j_rotor = 3.0 * blade_m * (g * g + 2.0 * r_h * l / 3.0 + r_h * r_h)
        + hub_m * (r.hub_gyration_fraction.value * r_h).powi(2);
    let rel = (grc::ROTOR_INERTIA_KG_M2 - j_rotor).abs() / j_rotor;
    assert!(
        rel < 1e-3,
        "ROTOR_INERTIA_KG_M2 {} vs {j_rotor} from the file ({rel:e} apart)",
        grc::ROTOR_INERTIA_KG_M2
    );
}

#[test]
fn config_grc_uses_the_grc_numbers() {
    let t = &Config::GRC.torque;
    let k = t.k_opt_nm_s2_per_rad2.to_num::<f64>();
    assert!(
        (k - grc::K_OPT_GEN).abs() <= 2f64.powi(-32),
        "Config::GRC k_opt {k} vs grc::K_OPT_GEN {}",
        grc::K_OPT_GEN
    );
    // Exact: 3000 N·m is an integer, J_high is defined from the constant.
    assert_eq!(
        t.rated_torque_nm.to_num::<f64>().to_bits(),
        grc::RATED_TORQUE_GEN_NM.to_bits()
    );
    assert_eq!(
        GRC_J_HIGH_KG_M2.to_bits(),
        (0.0015 * grc::TOTAL_INERTIA_LSS_KG_M2).to_bits()
    );
}
