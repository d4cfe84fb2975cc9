//! The `plant-emulator` binary: help, run (files written, CSV header, JSON), modal, campbell,
//! decode, and a bad scenario's error.

use std::{
    path::{Path, PathBuf},
    process::Command,
};

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_plant-emulator"))
}

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("plant-emulator-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn help_lists_the_commands() {
    let out = exe().arg("--help").output().expect("run --help");
    assert!(out.status.success(), "status {:?}", out.status);
    let text = String::from_utf8_lossy(&out.stdout);
    for word in [
        "run",
        "modal",
        "campbell",
        "decode",
        "scenarios/const9.toml",
    ] {
        assert!(text.contains(word), "--help lacks `{word}`:\n{text}");
    }
    let out = exe().args(["run", "--help"]).output().expect("run --help");
    let text = String::from_utf8_lossy(&out.stdout);
    for word in [
        "--controller",
        "--model",
        "--duration",
        "--seed",
        "--out",
        "none",
        "sdc",
        "vic",
        "all",
    ] {
        assert!(text.contains(word), "run --help lacks `{word}`:\n{text}");
    }
}

#[test]
fn run_writes_csv_json_and_plots() {
    let dir = scratch("run");
    let out = exe()
        .arg("run")
        .arg(manifest().join("scenarios/dwell.toml"))
        .args(["--controller", "all", "--duration", "3", "--out"])
        .arg(&dir)
        .output()
        .expect("run");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "status {:?}\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("outputs in"),
        "no output listing:\n{stdout}"
    );
    assert!(
        stdout.contains("LSS DEL m=4"),
        "no summary table:\n{stdout}"
    );
    for c in ["none", "sdc", "vic"] {
        let csv = std::fs::read_to_string(dir.join(format!("dwell_{c}.csv"))).expect("csv");
        let mut lines = csv.lines();
        assert_eq!(
            lines.next(),
            Some(
                "time_s,wind_m_s,rotor_speed_rpm,gen_speed_rpm,torque_lss_knm,torque_aero_knm,torque_em_nm,torque_ref_nm,torque_comp_nm,power_kw,vic_level"
            )
        );
        // 3 s at 100 Hz.
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 300, "{c}: {} rows", rows.len());
        assert!(
            rows.iter()
                .all(|r| r.split(',').count() == 11
                    && r.split(',').all(|v| v.parse::<f64>().is_ok())),
            "{c}: a row is not 11 numbers"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).expect("json"))
            .expect("valid JSON");
    assert_eq!(json["runs"].as_array().map(Vec::len), Some(3), "{json}");
    assert!(json["runs"][0]["windows"][0]["lss_torque_knm"]["whole"]["del"]["m4"].is_number());
    for stem in ["fig16a_rotor_speed", "fig16b_power", "fig16c_lss_torque"] {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).expect("png");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is not a PNG");
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).expect("svg");
        assert!(
            svg.contains("<svg") && svg.contains("time [s]"),
            "{stem}.svg lacks axis label"
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().contains("tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_scenario_fails_naming_the_field() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).expect("dir");
    let f = dir.join("bad.toml");
    std::fs::write(
        &f,
        "name = \"b\"\nduration_s = 5.0\n[wind]\nkind = \"constant\"\nspeed_m_s = 9.0\n[initial]\nrotor_speed_rpm = -3.0\n",
    )
    .expect("write");
    let out = exe().arg("run").arg(&f).output().expect("run");
    assert!(!out.status.success(), "bad scenario accepted");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("initial.rotor_speed_rpm"), "stderr: {err}");
    let out = exe()
        .arg("run")
        .arg(manifest().join("scenarios/dwell.toml"))
        .args(["--controller", "fast"])
        .output()
        .expect("run");
    assert!(!out.status.success(), "unknown controller accepted");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn modal_prints_table_iii() {
    let out = exe().arg("modal").output().expect("modal");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("TABLE III"), "{text}");
    // The first elastic mode is the calibrated 2.24 Hz.
    let first = text
        .lines()
        .find(|l| l.trim_start().starts_with("1 |"))
        .expect("mode 1 row");
    let hz: f64 = first
        .split('|')
        .nth(1)
        .and_then(|c| c.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("free frequency");
    assert!((hz - 2.24).abs() < 0.03, "first mode {hz} Hz");
}

#[test]
fn campbell_writes_the_diagram_and_finds_r() {
    let dir = scratch("campbell");
    let out = exe()
        .arg("campbell")
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("campbell");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    let row = text
        .lines()
        .find(|l| l.contains("R (paper)"))
        .expect("R row");
    assert!(row.contains("6P") && row.contains("22.4"), "R row: {row}");
    for f in ["campbell.csv", "campbell.png", "campbell.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn decode_reads_the_sample_log() {
    let log = manifest().join("../protocol/testdata/sample.candump");
    let out = exe().arg("decode").arg(&log).output().expect("decode");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("Measurement"), "{text}");
    assert!(text.contains("REJECTED"), "{text}");
}
