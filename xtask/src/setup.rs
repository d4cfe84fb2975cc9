//! Installing what the checks need: rustup targets and components, Debian packages.

use anyhow::{Context, Result, bail};

use crate::cmd::{output, run};

/// The Cortex-M4F target the controller firmware is built for.
pub const EMBEDDED_TARGET: &str = "thumbv7em-none-eabihf";

/// Host targets other than Linux that the plant emulator, the controller, the protocol, the
/// plant model and the host transport must build for (`cargo check`, no linker needed).
pub const CROSS_TARGETS: [&str; 2] = ["x86_64-pc-windows-gnu", "aarch64-apple-darwin"];

/// Installs the rustup target and components the checks need, when missing.
pub fn ensure_rust_pieces() -> Result<()> {
    let targets = output("rustup", &["target", "list", "--installed"])
        .context("`rustup` is needed to add the cross-compilation targets")?;
    for target in [EMBEDDED_TARGET].into_iter().chain(CROSS_TARGETS) {
        if !targets.lines().any(|t| t.trim() == target) {
            run("rustup", &["target", "add", target])
                .with_context(|| format!("could not install the rustup target {target}"))?;
        }
    }
    let components = output("rustup", &["component", "list", "--installed"]).unwrap_or_default();
    for component in ["rustfmt", "clippy"] {
        if !components.lines().any(|c| c.starts_with(component)) {
            run("rustup", &["component", "add", component])
                .with_context(|| format!("could not install the rustup component {component}"))?;
        }
    }
    Ok(())
}

/// Installs Debian packages that are missing (needs root and apt-get).
pub fn ensure_apt(packages: &[&str]) -> Result<()> {
    let missing: Vec<&str> = packages
        .iter()
        .copied()
        .filter(|p| {
            output("dpkg-query", &["-W", "-f=${Status}", p])
                .is_none_or(|s| !s.contains("install ok installed"))
        })
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let is_root = output("id", &["-u"]).is_some_and(|u| u.trim() == "0");
    if !is_root {
        bail!(
            "missing Debian packages: {}; install them with `sudo apt-get install {}` \
             or run this command as root",
            missing.join(" "),
            missing.join(" ")
        );
    }
    run("apt-get", &["update", "-q"])?;
    let mut args = vec!["install", "-y", "-q", "--no-install-recommends"];
    args.extend(&missing);
    run("apt-get", &args).context("apt-get could not install the packages")
}

/// Installs one pinned PyPI package (`spec`, e.g. `cantools==45.1.0`) with pip and its
/// dependencies ([`pip_install_args`]).
pub fn pip_install(spec: &str) -> Result<()> {
    pip_install_args(&[spec])
}

/// `pip install ARGS` (pinned specs and pip options such as `--no-deps`), bringing pip itself
/// from Debian first when it is missing. A virtualenv or pyenv python installs as is; Debian's
/// own python refuses pip installs (PEP 668) unless told otherwise, and then scripts land in
/// /usr/local/bin. Callers check with their own probe whether the packages are usable.
pub fn pip_install_args(args: &[&str]) -> Result<()> {
    if output("python3", &["-m", "pip", "--version"]).is_none() {
        ensure_apt(&["python3", "python3-pip"])?;
    }
    let mut pip = vec!["-m", "pip", "install", "--quiet"];
    pip.extend(args);
    if run("python3", &pip).is_err() {
        pip.push("--break-system-packages");
        run("python3", &pip)
            .with_context(|| format!("could not install {} with pip", args.join(" ")))?;
    }
    Ok(())
}

/// Installs everything the full test run needs.
pub fn setup() -> Result<()> {
    ensure_rust_pieces()?;
    // plant-emulator's DEL cross-check runs pCrunch itself.
    crate::pcrunch::ensure_pcrunch()?;
    // controller-discon's hosted tests run ROSCO's library (`libdiscon.so` of its wheel).
    crate::discon::ensure_rosco()
}
