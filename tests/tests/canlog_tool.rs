//! The `canlog` decode tool as the HIL tests find it (host test, no vcan needed): through
//! `$HIL_CANLOG` when `cargo xtask hil` set it, else built once with cargo into the test scratch
//! folder, which is what a hand run of `cargo test -p system-tests --features vcan` relies on.

use std::{path::Path, process::Command};

use system_tests::{HilError, canlog_binary};

#[test]
fn the_located_canlog_decodes_the_shipped_sample_log() -> Result<(), HilError> {
    let canlog = canlog_binary(Path::new(env!("CARGO_TARGET_TMPDIR")))?;
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../protocol/testdata/sample.candump");
    let out = Command::new(&canlog)
        .arg("decode")
        .arg(&sample)
        .output()
        .map_err(|source| HilError::Spawn {
            program: canlog.display().to_string(),
            source,
            hint: "the protocol crate's decode tool",
        })?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "canlog exited {}: {stdout}",
        out.status
    );
    let summary = stdout.lines().find(|l| l.starts_with("summary: "));
    // The sample's own test (protocol/tests) pins the exact counts; here it is enough that
    // the tool found is the decoder and it both decodes and rejects.
    let counts: Vec<u32> = summary
        .unwrap_or_default()
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|n| n.parse().ok())
        .collect();
    assert!(
        matches!(counts.as_slice(), [total, decoded, rejected] if *decoded > 0 && *rejected > 0 && decoded + rejected == *total),
        "summary line {summary:?} of {}",
        canlog.display()
    );
    Ok(())
}
