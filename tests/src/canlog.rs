//! Where the protocol crate's `canlog` decode tool is.
//!
//! `canlog` is a binary of another package, so cargo does not hand its path to these tests
//! (`CARGO_BIN_EXE_*` covers only this package's binaries). `cargo xtask hil` builds it and
//! passes the path in [`CANLOG_ENV`]; a hand run of `cargo test -p system-tests --features vcan`
//! without that variable builds it here, once per test binary, into the tests' scratch folder.

use std::{
    env,
    path::{Path, PathBuf},
    process::Command,
    sync::OnceLock,
};

use crate::HilError;

/// Environment variable with the path of a built `canlog` binary.
pub const CANLOG_ENV: &str = "HIL_CANLOG";

/// The `canlog` binary: `$HIL_CANLOG`, or one built with cargo into `scratch_dir`.
///
/// Pass `env!("CARGO_TARGET_TMPDIR")` as `scratch_dir` (cargo sets it for integration tests).
///
/// # Errors
/// [`HilError::Spawn`] when `$HIL_CANLOG` names no file or cargo cannot start,
/// [`HilError::Failed`] when the build fails.
pub fn canlog_binary(scratch_dir: &Path) -> Result<PathBuf, HilError> {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    if let Ok(path) = env::var(CANLOG_ENV) {
        let path = PathBuf::from(path);
        if !path.is_file() {
            return Err(HilError::Spawn {
                program: path.display().to_string(),
                source: std::io::ErrorKind::NotFound.into(),
                hint: "HIL_CANLOG must name the built `canlog` binary",
            });
        }
        return Ok(path);
    }
    if let Some(path) = BUILT.get() {
        return Ok(path.clone());
    }
    let target_dir = scratch_dir.join("canlog-build");
    let cargo = env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let args = [
        "build",
        "--quiet",
        "--package",
        "protocol",
        "--features",
        "std",
        "--bin",
        "canlog",
        "--target-dir",
    ];
    let out = Command::new(&cargo)
        .args(args)
        .arg(&target_dir)
        .current_dir(workspace_root())
        .output()
        .map_err(|source| HilError::Spawn {
            program: cargo.clone(),
            source,
            hint: "cargo builds `canlog` when HIL_CANLOG is not set",
        })?;
    if !out.status.success() {
        return Err(HilError::Failed {
            command: format!("{cargo} {} {}", args.join(" "), target_dir.display()),
            status: out.status,
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        });
    }
    let path = target_dir.join("debug").join("canlog");
    Ok(BUILT.get_or_init(|| path).clone())
}

/// The workspace root: the parent of this crate's folder.
fn workspace_root() -> &'static Path {
    let manifest_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest_dir.parent().unwrap_or(manifest_dir)
}
