//! `cargo xtask hil`: the HIL tests over SocketCAN, on the host's vcan or in a throwaway VM.
//!
//! 1. Decides where the tests run. The host, when it has SocketCAN: `vcan0` exists already, or
//!    (as root) the vcan module loads and `ip link add dev vcanprobe0 type vcan` works. Otherwise
//!    (this project's CI machines and GitHub's hosted runners have no `CONFIG_CAN`) a VM:
//!    virtme-ng boots Debian's stock kernel, which has vcan, on a read-only 9p snapshot of the
//!    host file system, so the binaries built here run there unchanged. `--vm` forces the VM.
//! 2. Installs what is missing (VM case, [`vm`]): the Debian packages QEMU, a kernel with vcan,
//!    can-utils) and virtme-ng (`vng`) with pip; stops with a clear message when it cannot (not
//!    root, no pip).
//! 3. Builds on the host ([`build`]): the binaries the tests spawn ([`hil_binaries::Binary`]: the
//!    protocol crate's `canlog` decode tool, `controller-node`, `plant-emulator`, `discon-node`,
//!    all in the workspace's optimised `test` profile, and the `qemu-slcan` firmware image in
//!    `controller/firmware`), and the `vcan_*`
//!    and `slcand_*` test binaries of `system-tests` (`--features vcan --no-run`, which also
//!    builds its `can-fault-proxy`), taking every path from cargo's JSON messages. The
//!    binaries' paths go to the tests in the environment (`HIL_CANLOG`, `HIL_CONTROLLER_NODE`,
//!    `HIL_PLANT_EMULATOR`, `HIL_QEMU_SLCAN`; see `system_tests::bins`).
//! 4. Runs `tests/hil/run.sh` with every test binary (or those `--test NAME` names): in ONE VM boot, with a timeout, streaming
//!    the guest's output; or directly on the host. The exit status of the tests is this
//!    command's. Prints the time of each phase (the VM's boot is timed to the `hil: vcan ready`
//!    line of `run.sh`).

pub(crate) mod build;
mod vm;

use std::{
    path::PathBuf,
    process::{Command, Stdio},
    time::Instant,
};

use anyhow::{Context, Result, bail};

use self::{
    build::{build_binaries, build_hil_tests},
    vm::{ensure_vm_pieces, run_in_vm},
};
use crate::{
    cmd::{root, step},
    setup::ensure_apt,
};

/// The script that sets up vcan and runs the test binaries, relative to the workspace root.
const RUN_SCRIPT: &str = "tests/hil/run.sh";

/// Debian packages the tests need on a host with SocketCAN: can-utils (`candump`, `cansend`,
/// `slcand`) and QEMU for Arm (the firmware image that `slcand` attaches).
const HOST_APT_PACKAGES: [&str; 2] = ["can-utils", "qemu-system-arm"];

/// `(variable, path)` of every built [`hil_binaries::Binary`].
pub(crate) type BinaryEnv = Vec<(&'static str, PathBuf)>;

/// Where the tests run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    /// The host's own SocketCAN.
    Host,
    /// A throwaway virtme-ng VM.
    Vm,
}

/// `cargo xtask hil [--vm] [--test NAME]...`: `--test` runs only the named test binaries
/// (`vcan_e2e`, `slcand_fil`), in one boot, after the same install and build steps.
pub fn hil(args: &[String]) -> Result<()> {
    let mut force_vm = false;
    let mut only = Vec::new();
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--vm" => force_vm = true,
            "--test" => only.push(
                it.next()
                    .context("--test needs a test binary's name (vcan_e2e, slcand_fil...)")?
                    .clone(),
            ),
            other => bail!(
                "unknown argument `{other}` to `cargo xtask hil` (accepted: --vm, --test NAME)"
            ),
        }
    }
    let started = Instant::now();
    let place = if force_vm || !host_has_vcan() {
        Place::Vm
    } else {
        Place::Host
    };
    println!(
        "HIL tests over SocketCAN: {}",
        match place {
            Place::Host => "on the host's vcan",
            Place::Vm if force_vm => "in a VM (--vm)",
            Place::Vm => "in a VM (the host kernel has no SocketCAN vcan)",
        }
    );

    let install_started = Instant::now();
    match place {
        Place::Host => ensure_apt(&HOST_APT_PACKAGES)?,
        Place::Vm => ensure_vm_pieces()?,
    }
    // `vcan_discon` runs ROSCO's library from its wheel (the VM sees the host's files).
    crate::discon::ensure_rosco()?;
    let install = install_started.elapsed();

    let build_started = Instant::now();
    let mut binaries = build_binaries()?;
    binaries.push((
        crate::discon::ROSCO_LIBRARY_VAR,
        crate::discon::rosco_library()?,
    ));
    let tests = build_hil_tests(&only)?;
    let build = build_started.elapsed();

    let run_started = Instant::now();
    let boot = match place {
        Place::Host => {
            run_on_host(&binaries, &tests)?;
            None
        }
        Place::Vm => Some(run_in_vm(&binaries, &tests)?),
    };
    let tests_time = run_started.elapsed();
    let boot_text = boot.map_or_else(String::new, |b| {
        format!(
            " (VM boot to vcan ready {:.1} s, tests {:.1} s)",
            b.as_secs_f64(),
            tests_time.saturating_sub(b).as_secs_f64()
        )
    });
    println!(
        "\nxtask hil: {} test binaries passed; install check {:.1} s, build {:.1} s, run {:.1} s{}, \
         total {:.1} s",
        tests.len(),
        install.as_secs_f64(),
        build.as_secs_f64(),
        tests_time.as_secs_f64(),
        boot_text,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// True when an interface of that name exists and is a CAN interface (ARPHRD_CAN = 280).
fn is_can_interface(name: &str) -> bool {
    std::fs::read_to_string(format!("/sys/class/net/{name}/type")).is_ok_and(|t| t.trim() == "280")
}

/// True when the host kernel can carry the tests: `vcan0` is there, or we may create it.
fn host_has_vcan() -> bool {
    if is_can_interface("vcan0") {
        return true;
    }
    let quiet = |program: &str, args: &[&str]| {
        Command::new(program)
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    // Needs root; on a kernel without CONFIG_CAN both fail ("Unknown device type").
    let _ = quiet("modprobe", &["vcan"]);
    if quiet("ip", &["link", "add", "dev", "vcanprobe0", "type", "vcan"]) {
        let _ = quiet("ip", &["link", "delete", "vcanprobe0"]);
        return true;
    }
    false
}

/// Runs the tests on the host's vcan (creating `vcan0` needs root; it is left in place).
fn run_on_host(binaries: &BinaryEnv, tests: &[PathBuf]) -> Result<()> {
    step(
        &format!("sh {RUN_SCRIPT} ({} test binaries)", tests.len()),
        || {
            let status = Command::new("sh")
                .arg(RUN_SCRIPT)
                .args(tests)
                .envs(binaries.iter().map(|(k, v)| (k, v)))
                .current_dir(root())
                .status()
                .with_context(|| format!("could not start `sh {RUN_SCRIPT}`"))?;
            if !status.success() {
                bail!("HIL tests failed on the host's vcan ({status}); see the output above");
            }
            Ok(())
        },
    )
}
