//! Parameter file loading: provenance, unknown fields, typed errors naming the field.

use plant_emulator::{ParamsError, PlantParams, Source, params::GRC750_TOML};

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(
        text.contains(from),
        "test fixture: `{from}` not in the file"
    );
    text.replacen(from, to, 1)
}

#[test]
fn shipped_file_loads_and_every_number_is_tagged() {
    let p = PlantParams::grc750().expect("grc750.toml must load");
    let qs = p.quantities();
    assert!(qs.len() >= 60, "only {} quantities visited", qs.len());
    for prefix in [
        "turbine.",
        "drivetrain.",
        "aero.",
        "generator.dfig.",
        "generator.torque_lag.",
    ] {
        assert!(
            qs.iter().any(|(f, _)| f.starts_with(prefix)),
            "no quantity under {prefix}"
        );
    }
    for (field, q) in &qs {
        assert!(!q.note.trim().is_empty(), "{field} has an empty note");
    }
    let calibrated: Vec<_> = qs
        .iter()
        .filter(|(_, q)| q.source == Source::Calibrated)
        .map(|(f, _)| f.as_str())
        .collect();
    assert!(
        calibrated
            .iter()
            .filter(|f| f.starts_with("drivetrain."))
            .eq(["drivetrain.lss.stiffness_nm_per_rad"].iter()),
        "exactly one calibrated drivetrain number expected, got {calibrated:?}"
    );
}

#[test]
fn user_file_loads_the_same_way() {
    let dir = std::env::temp_dir().join(format!("plant-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mine.toml");
    std::fs::write(&path, GRC750_TOML).unwrap();
    let from_file = PlantParams::from_toml_file(&path).expect("user file loads");
    assert_eq!(from_file, PlantParams::grc750().unwrap());
    std::fs::remove_file(&path).unwrap();
    let missing = PlantParams::from_toml_file(&path).unwrap_err();
    assert!(
        matches!(missing, ParamsError::Io { .. }),
        "missing file gave {missing}"
    );
}

#[test]
fn negative_stiffness_is_rejected_naming_the_field() {
    let text = GRC750_TOML.replace(
        "stiffness_nm_per_rad = { value = 3.0495e7",
        "stiffness_nm_per_rad = { value = -3",
    );
    let err = PlantParams::from_toml_str(&text).unwrap_err();
    assert_eq!(
        err.to_string(),
        "drivetrain.lss.stiffness_nm_per_rad must be > 0, got -3"
    );
}

#[test]
fn unknown_field_is_rejected() {
    let text = replace_once(
        GRC750_TOML,
        "[drivetrain.lss]\n",
        "[drivetrain.lss]\nlength_m = { value = 2.0, source = \"assumed\", note = \"x\" }\n",
    );
    let err = PlantParams::from_toml_str(&text).unwrap_err().to_string();
    assert!(
        err.contains("length_m"),
        "error does not name the field: {err}"
    );
}

#[test]
fn bare_number_without_provenance_is_rejected() {
    let text = replace_once(
        GRC750_TOML,
        "inertia_kg_m2 = { value = 20, source = \"assumed\", note = \"rotor of a 4-pole",
        "inertia_kg_m2 = 20\nx = { note = \"",
    );
    let err = PlantParams::from_toml_str(&text).unwrap_err().to_string();
    assert!(
        err.contains("inertia_kg_m2") || err.contains("generator"),
        "error does not locate the bare number: {err}"
    );
}

#[test]
fn unknown_source_tag_is_rejected() {
    let text = replace_once(
        GRC750_TOML,
        "{ value = 20, source = \"assumed\"",
        "{ value = 20, source = \"guessed\"",
    );
    let err = PlantParams::from_toml_str(&text).unwrap_err().to_string();
    assert!(
        err.contains("guessed"),
        "error does not name the tag: {err}"
    );
}

#[test]
fn empty_note_is_rejected() {
    let text = replace_once(
        GRC750_TOML,
        "note = \"GRC high-speed stage pinion\"",
        "note = \" \"",
    );
    let err = PlantParams::from_toml_str(&text).unwrap_err();
    assert_eq!(
        err.to_string(),
        "drivetrain.hss.pinion_teeth has no provenance note (note must explain the Published value)"
    );
}

#[test]
fn fractional_tooth_count_and_inconsistent_ring_are_rejected() {
    let text = replace_once(
        GRC750_TOML,
        "sun_teeth = { value = 21,",
        "sun_teeth = { value = 21.5,",
    );
    let err = PlantParams::from_toml_str(&text).unwrap_err().to_string();
    assert_eq!(
        err,
        "drivetrain.planetary.sun_teeth must be a whole number >= 1, got 21.5"
    );
    let text = replace_once(
        GRC750_TOML,
        "ring_teeth = { value = 99,",
        "ring_teeth = { value = 101,",
    );
    let err = PlantParams::from_toml_str(&text).unwrap_err().to_string();
    assert!(
        err.starts_with("drivetrain.planetary.ring_teeth must be sun_teeth + 2 * planet_teeth"),
        "{err}"
    );
}

#[test]
fn damping_ratio_out_of_range_is_rejected() {
    let text = replace_once(
        GRC750_TOML,
        "modal_damping_ratio = { value = 0.01,",
        "modal_damping_ratio = { value = 1.5,",
    );
    let err = PlantParams::from_toml_str(&text).unwrap_err().to_string();
    assert_eq!(
        err,
        "drivetrain.damping.modal_damping_ratio must be in [0, 1), got 1.5"
    );
}

#[test]
fn bad_aero_value_is_rejected_at_load_naming_the_field() {
    let text = replace_once(
        GRC750_TOML,
        "air_density_kg_m3 = { value = 1.225,",
        "air_density_kg_m3 = { value = -1,",
    );
    let err = PlantParams::from_toml_str(&text).unwrap_err().to_string();
    assert!(err.starts_with("aero.air_density_kg_m3"), "{err}");
}
