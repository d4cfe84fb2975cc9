//! The `controller-node` command line without a CAN bus: help, and clear failures on bad
//! arguments, config files and interfaces (exit code non-zero, message naming the problem).

use std::process::{Command, Output};

fn node(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_controller-node"))
        .args(args)
        .output()
        .expect("the controller-node binary runs")
}

fn grc() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/grc.toml").to_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn help_lists_every_flag_and_an_example() {
    let o = node(&["--help"]);
    assert!(o.status.success(), "{o:?}");
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "--can <IFACE>",
        "--config <CTRL.toml>",
        "--node-id <N>",
        "--missing-after-ms <MS>",
        "--stats <FILE.json>",
        "sudo modprobe vcan",
        "controller-node: ready on",
    ] {
        assert!(text.contains(needle), "help lacks `{needle}`:\n{text}");
    }
}

#[test]
fn a_missing_interface_is_named() {
    let o = node(&["--can", "nosuchcan7", "--config", &grc()]);
    assert!(!o.status.success(), "{o:?}");
    let err = stderr(&o);
    assert!(err.contains("nosuchcan7"), "{err}");
    assert!(o.stdout.is_empty(), "no ready line without a socket: {o:?}");
}

#[test]
fn a_bad_config_names_the_file_and_field() {
    let dir = std::env::temp_dir().join(format!("controller-node-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    let text: String = std::fs::read_to_string(grc())
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("j_ramp_s = ") {
                "j_ramp_s = 600.0\n".to_owned()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert!(text.contains("j_ramp_s = 600.0"), "{text}");
    std::fs::write(&bad, text).unwrap();
    let o = node(&["--can", "vcan0", "--config", bad.to_str().unwrap()]);
    assert!(!o.status.success(), "{o:?}");
    let err = stderr(&o);
    assert!(
        err.contains("vic.j_ramp_s") && err.contains("bad.toml"),
        "{err}"
    );

    let o = node(&["--can", "vcan0", "--config", "/nonexistent/x.toml"]);
    assert!(!o.status.success(), "{o:?}");
    assert!(stderr(&o).contains("/nonexistent/x.toml"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_numbers_on_the_command_line_are_refused() {
    for (flag, value) in [
        ("--missing-after-ms", "0"),
        ("--missing-after-ms", "abc"),
        ("--node-id", "0"),
        ("--node-id", "200"),
    ] {
        let o = node(&["--can", "vcan0", "--config", &grc(), flag, value]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {o:?}");
        assert!(stderr(&o).contains(flag), "{flag} {value}: {}", stderr(&o));
    }
}

#[test]
fn a_stats_path_in_a_missing_folder_is_refused_before_running() {
    let o = node(&[
        "--can",
        "vcan0",
        "--config",
        &grc(),
        "--stats",
        "/nonexistent/dir/s.json",
    ]);
    assert!(!o.status.success(), "{o:?}");
    assert!(stderr(&o).contains("/nonexistent/dir"), "{}", stderr(&o));
}
