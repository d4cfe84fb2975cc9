//! Where the binaries of other packages that the HIL tests spawn are.
//!
//! `CARGO_BIN_EXE_*` covers only this package's own binaries (`can-fault-proxy`: use
//! `env!("CARGO_BIN_EXE_can-fault-proxy")`), so the controller node, the plant emulator and the
//! `canlog` decode tool are found through an environment variable each, which `cargo xtask hil`
//! sets to the binaries it built on the host (see [`Binary::env_var`]). A hand run of
//! `cargo test -p system-tests --features vcan` without them builds the missing ones here with
//! cargo, once per test binary, into `<scratch>/hil-build` (a target folder of its own: the
//! outer `cargo test` holds the lock of its own one). The plant emulator is built with the
//! release profile, as it is far too slow unoptimised; the others with the dev profile.

use std::{
    env,
    path::{Path, PathBuf},
    process::Command,
    sync::{Mutex, PoisonError},
};

use crate::HilError;

/// A binary of another workspace package that the HIL tests run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Binary {
    /// `controller-node` (package `controller-node`): the controller on a SocketCAN bus.
    ControllerNode,
    /// `plant-emulator` (package `plant-emulator`): the plant, in-process or on SocketCAN.
    PlantEmulator,
    /// `canlog` (package `protocol`, feature `std`): the frame decode tool.
    Canlog,
}

impl Binary {
    /// Every binary, in a fixed order.
    pub const ALL: [Self; 3] = [Self::ControllerNode, Self::PlantEmulator, Self::Canlog];

    /// The executable's name (`controller-node`, `plant-emulator`, `canlog`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::ControllerNode => "controller-node",
            Self::PlantEmulator => "plant-emulator",
            Self::Canlog => "canlog",
        }
    }

    /// The environment variable that names a built executable: `HIL_CONTROLLER_NODE`,
    /// `HIL_PLANT_EMULATOR`, `HIL_CANLOG`.
    #[must_use]
    pub const fn env_var(self) -> &'static str {
        match self {
            Self::ControllerNode => "HIL_CONTROLLER_NODE",
            Self::PlantEmulator => "HIL_PLANT_EMULATOR",
            Self::Canlog => "HIL_CANLOG",
        }
    }

    /// The cargo arguments after `build` that build it (without `--target-dir`).
    #[must_use]
    pub fn cargo_args(self) -> Vec<&'static str> {
        let mut args = match self {
            Self::ControllerNode => vec!["--package", "controller-node"],
            Self::PlantEmulator => vec!["--package", "plant-emulator", "--release"],
            Self::Canlog => vec!["--package", "protocol", "--features", "std"],
        };
        args.extend(["--bin", self.name()]);
        args
    }

    /// The index of `self` in [`Binary::ALL`].
    const fn index(self) -> usize {
        match self {
            Self::ControllerNode => 0,
            Self::PlantEmulator => 1,
            Self::Canlog => 2,
        }
    }
}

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
    static BUILT: Mutex<[Option<PathBuf>; 3]> = Mutex::new([None, None, None]);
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
        .current_dir(workspace_root())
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
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|line| executable_of(line, binary.name()))
        .ok_or_else(|| HilError::Cargo {
            command,
            reason: format!("no executable `{}` in its JSON messages", binary.name()),
        })
}

/// The `executable` of a cargo `compiler-artifact` message for the bin target `name`.
fn executable_of(line: &str, name: &str) -> Option<PathBuf> {
    let message: serde_json::Value = serde_json::from_str(line).ok()?;
    let target = message.get("target")?;
    let is_bin = target
        .get("kind")?
        .as_array()?
        .iter()
        .any(|k| k.as_str() == Some("bin"));
    (message.get("reason")?.as_str()? == "compiler-artifact"
        && is_bin
        && target.get("name")?.as_str()? == name)
        .then(|| message.get("executable")?.as_str().map(PathBuf::from))
        .flatten()
}

/// The workspace root: the parent of this crate's folder.
#[must_use]
pub fn workspace_root() -> &'static Path {
    let manifest_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest_dir.parent().unwrap_or(manifest_dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_executable_of_a_bin_artifact_is_read_and_others_are_not() {
        let bin = r#"{"reason":"compiler-artifact","target":{"kind":["bin"],"name":"plant-emulator","src_path":"/w/plant-emulator/src/main.rs"},"executable":"/t/release/plant-emulator","fresh":true}"#;
        assert_eq!(
            executable_of(bin, "plant-emulator"),
            Some(PathBuf::from("/t/release/plant-emulator"))
        );
        assert_eq!(executable_of(bin, "canlog"), None);
        let lib = r#"{"reason":"compiler-artifact","target":{"kind":["lib"],"name":"plant-emulator"},"executable":null}"#;
        assert_eq!(executable_of(lib, "plant-emulator"), None);
        assert_eq!(executable_of("not json", "canlog"), None);
    }

    #[test]
    fn every_binary_builds_its_own_bin_and_has_its_own_variable() {
        for binary in Binary::ALL {
            let args = binary.cargo_args();
            assert_eq!(
                args.get(args.len() - 2..),
                Some(&["--bin", binary.name()][..]),
                "{args:?}"
            );
            assert!(binary.env_var().starts_with("HIL_"), "{}", binary.env_var());
            assert_eq!(Binary::ALL[binary.index()], binary);
        }
    }
}
