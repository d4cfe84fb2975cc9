//! Where the binaries of other packages that the HIL tests spawn are.
//!
//! `CARGO_BIN_EXE_*` covers only this package's own binaries (`can-fault-proxy`: use
//! `env!("CARGO_BIN_EXE_can-fault-proxy")`), so the controller node, the plant emulator, the
//! `canlog` decode tool and the `qemu-slcan` firmware image are found through an environment
//! variable each, which `cargo xtask hil` sets to the binaries it built on the host (see
//! [`Binary::env_var`]). A hand run of `cargo test -p system-tests --features vcan` without them
//! builds the missing ones here with cargo, once per test binary, into `<scratch>/hil-build` (a
//! target folder of its own: the outer `cargo test` holds the lock of its own one). The host
//! binaries are built with the workspace's optimised `test` profile (the emulator is far too
//! slow unoptimised), the firmware image with the release profile (in its own workspace
//! `controller/firmware`, which needs `rustup target add thumbv7em-none-eabihf`). The list of binaries is
//! [`hil_binaries::Binary`], shared with `cargo xtask hil`.

use std::{
    env,
    path::{Path, PathBuf},
    process::Command,
    sync::{Mutex, PoisonError},
};

use crate::HilError;

pub use hil_binaries::Binary;

/// The executable of `binary`: the file its environment variable names, or one built with
/// cargo into `<scratch_dir>/hil-build`.
///
/// Pass `env!("CARGO_TARGET_TMPDIR")` as `scratch_dir` (cargo sets it for integration tests).
///
/// # Errors
/// [`HilError::Spawn`] when the variable names no file or cargo cannot start,
/// [`HilError::Failed`] when the build fails, [`HilError::Cargo`] when cargo reports no such
/// executable.
pub fn locate(binary: Binary, scratch_dir: &Path) -> Result<PathBuf, HilError> {
    static BUILT: Mutex<[Option<PathBuf>; Binary::ALL.len()]> =
        Mutex::new([const { None }; Binary::ALL.len()]);
    if let Ok(path) = env::var(binary.env_var()) {
        let path = PathBuf::from(path);
        if !path.is_file() {
            return Err(HilError::Spawn {
                program: path.display().to_string(),
                source: std::io::ErrorKind::NotFound.into(),
                hint: "the HIL_* variables must name built executables (cargo xtask hil sets them)",
            });
        }
        return Ok(path);
    }
    // Held over the build: tests of one binary asking at once build it once.
    let mut built = BUILT.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(path) = &built[binary.index()] {
        return Ok(path.clone());
    }
    let path = cargo_build(binary, &scratch_dir.join("hil-build"))?;
    built[binary.index()] = Some(path.clone());
    Ok(path)
}

/// `cargo build <binary's args> --target-dir <target_dir>`: the path of the executable, taken
/// from cargo's JSON messages (so the profile's folder need not be guessed).
fn cargo_build(binary: Binary, target_dir: &Path) -> Result<PathBuf, HilError> {
    let cargo = env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let mut args = vec!["build", "--quiet", "--message-format=json"];
    args.extend(binary.cargo_args());
    args.push("--target-dir");
    let command = format!("{cargo} {} {}", args.join(" "), target_dir.display());
    let out = Command::new(&cargo)
        .args(&args)
        .arg(target_dir)
        .current_dir(workspace_root().join(binary.dir()))
        .output()
        .map_err(|source| HilError::Spawn {
            program: cargo.clone(),
            source,
            hint: "cargo builds the HIL binaries whose HIL_* variable is not set",
        })?;
    if !out.status.success() {
        return Err(HilError::Failed {
            command,
            status: out.status,
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        });
    }
    hil_binaries::bin_executable(&out.stdout, binary.name()).ok_or_else(|| HilError::Cargo {
        command,
        reason: format!("no executable `{}` in its JSON messages", binary.name()),
    })
}

/// The workspace root: the parent of this crate's folder.
#[must_use]
pub fn workspace_root() -> &'static Path {
    let manifest_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest_dir.parent().unwrap_or(manifest_dir)
}
