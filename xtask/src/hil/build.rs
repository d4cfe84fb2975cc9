//! Building what the HIL tests run, on the host: the binaries they spawn
//! ([`hil_binaries::Binary`]) and the `vcan_*` test binaries of `system-tests`, every path read
//! from cargo's JSON messages ([`hil_binaries::executables`]).

use std::{
    path::PathBuf,
    process::{Command, Stdio},
};

use anyhow::{Context, Result, bail};
use hil_binaries::{Artifact, Binary, Kind};

use super::BinaryEnv;
use crate::cmd::{root, step};

/// Runs `cargo ARGS --message-format=json-render-diagnostics` in the workspace root as a step
/// and returns the artifacts that have an executable. Compiler diagnostics still go to the
/// terminal.
fn cargo_executables(args: &[&str]) -> Result<Vec<Artifact>> {
    step(&format!("cargo {}", args.join(" ")), || {
        let out = Command::new("cargo")
            .args(args)
            .arg("--message-format=json-render-diagnostics")
            .current_dir(root())
            .stderr(Stdio::inherit())
            .output()
            .context("could not start cargo")?;
        if !out.status.success() {
            bail!("`cargo {}` failed ({})", args.join(" "), out.status);
        }
        Ok(hil_binaries::executables(&out.stdout))
    })
}

/// Builds every [`Binary`] and returns the variables to pass to the tests.
pub fn build_binaries() -> Result<BinaryEnv> {
    let mut env = Vec::new();
    for binary in Binary::ALL {
        let mut args = vec!["build"];
        args.extend(binary.cargo_args());
        let path = cargo_executables(&args)?
            .into_iter()
            .find(|a| a.name == binary.name() && a.kind == Kind::Bin)
            .map(|a| a.executable)
            .with_context(|| format!("cargo built no `{}` executable", binary.name()))?;
        println!("    {}={}", binary.env_var(), path.display());
        env.push((binary.env_var(), path));
    }
    Ok(env)
}

/// True for the integration tests `tests/tests/vcan*.rs` of `system-tests`.
fn is_vcan_test(artifact: &Artifact) -> bool {
    artifact.kind == Kind::Test
        && artifact.name.starts_with("vcan")
        && artifact
            .src_path
            .parent()
            .is_some_and(|dir| dir.ends_with("tests/tests"))
}

/// Builds the `vcan_*` test binaries and returns their paths.
pub fn build_vcan_tests() -> Result<Vec<PathBuf>> {
    let artifacts = cargo_executables(&[
        "test",
        "--package",
        "system-tests",
        "--features",
        "vcan",
        "--no-run",
    ])?;
    let tests: Vec<PathBuf> = artifacts
        .into_iter()
        .filter(is_vcan_test)
        .map(|a| a.executable)
        .collect();
    if tests.is_empty() {
        bail!("cargo built no tests/tests/vcan*.rs test binary: there is nothing to run");
    }
    for test in &tests {
        println!("    {}", test.display());
    }
    Ok(tests)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_vcan_integration_tests_are_run() {
        let artifact = |name: &str, src: &str, kind| Artifact {
            name: name.to_owned(),
            src_path: PathBuf::from(src),
            kind,
            executable: PathBuf::from("/t/deps/x-1"),
        };
        assert!(is_vcan_test(&artifact(
            "vcan_frames",
            "/w/tests/tests/vcan_frames.rs",
            Kind::Test
        )));
        assert!(!is_vcan_test(&artifact(
            "system_tests",
            "/w/tests/src/lib.rs",
            Kind::Other
        )));
        assert!(!is_vcan_test(&artifact(
            "vcan_helper",
            "/w/tests/src/bin/vcan_helper.rs",
            Kind::Bin
        )));
    }
}
