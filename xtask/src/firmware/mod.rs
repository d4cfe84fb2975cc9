//! `cargo xtask firmware`: the Cortex-M4F timing, stack and size gate.
//!
//! 1. Installs what is missing: `qemu-system-arm` and `llvm` (Debian), the rustup target.
//! 2. Checks formatting and clippy of `controller/firmware` (its own workspace) and builds its
//!    release images: the QEMU harness, the NUCLEO-G474RE board image and the control loop. The
//!    `control-loop` image links only when no panic path is reachable from the control loop (see
//!    the firmware README), so a panic path fails this step, and the panic sites are printed
//!    ([`disasm`]); the control path is then checked for floating point ([`disasm`]).
//! 3. Runs the `qemu` image under QEMU mps2-an386 with `-icount shift=0` and reads the
//!    `figure NAME VALUE` lines it prints ([`qemu`]).
//! 4. Reads the section sizes of the ELFs with `llvm-size -A` ([`size`]): the `control-loop`
//!    image's are the budgeted flash and RAM; the harness's and the board image's are printed
//!    for information.
//! 5. Prints every figure beside its budget from `controller/firmware/budgets.toml`
//!    ([`budgets`]), writes the same table as JSON when asked (`--json PATH`, for CI
//!    dashboards, written before the verdict so an over-budget run is recorded too), and fails
//!    when any figure is over.

pub mod budgets;
mod disasm;
pub mod qemu;
mod size;

use std::{
    env, fs,
    path::{Path, PathBuf},
};

use anyhow::{Context, Result, bail};

use self::{
    budgets::{Budgets, checks, report, to_json},
    disasm::{check_no_float, explain_panics},
    qemu::{parse_figures, run_qemu},
    size::image_sizes,
};
use crate::{
    cmd::{root, run_in},
    setup::{EMBEDDED_TARGET, ensure_apt, ensure_rust_pieces},
};

/// The firmware crate, relative to the workspace root.
pub const FIRMWARE_DIR: &str = "controller/firmware";

/// The images: the control loop (budgeted size, panic-freedom check), the QEMU timing harness
/// and the NUCLEO-G474RE board image (their sizes are information: the harness carries the
/// measuring instrumentation, the board image its HAL and executor).
const IMAGES: [(&str, bool); 3] = [
    ("control-loop", true),
    ("qemu", false),
    ("nucleo-g474", false),
];

/// The image whose link proves panic-freedom.
const PANIC_CHECK_IMAGE: &str = "control-loop";

/// Where cargo puts the firmware's build output.
pub fn target_dir(firmware: &Path) -> PathBuf {
    env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map_or_else(|| firmware.join("target"), |p| firmware.join(p))
}

/// The command-line options of `cargo xtask firmware`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Options {
    /// `--json PATH`: write the budget table as JSON there (relative to the working directory).
    pub json: Option<PathBuf>,
}

impl Options {
    /// Parses `[--json PATH | --json=PATH]`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut options = Self::default();
        let mut args = args.iter();
        while let Some(arg) = args.next() {
            let path = if arg == "--json" {
                args.next()
                    .context("`--json` needs a path: cargo xtask firmware --json PATH")?
                    .clone()
            } else if let Some(path) = arg.strip_prefix("--json=") {
                path.to_owned()
            } else {
                bail!("unknown argument `{arg}`; usage: cargo xtask firmware [--json PATH]");
            };
            if path.is_empty() {
                bail!("`--json` needs a non-empty path");
            }
            options.json = Some(PathBuf::from(path));
        }
        Ok(options)
    }
}

/// The `firmware` subcommand (see the module docs); `args` as [`Options::parse`] reads them.
pub fn firmware(args: &[String]) -> Result<()> {
    let options = Options::parse(args)?;
    ensure_rust_pieces()?;
    ensure_apt(&["qemu-system-arm", "llvm"])?;
    let firmware = root().join(FIRMWARE_DIR);
    let budgets_path = firmware.join("budgets.toml");
    let budgets = Budgets::parse(
        &std::fs::read_to_string(&budgets_path)
            .with_context(|| format!("could not read {}", budgets_path.display()))?,
    )
    .with_context(|| format!("in {}", budgets_path.display()))?;

    // Named packages only: `--all` would also walk the path dependencies (controller, protocol
    // and their dev-dependencies), which the workspace's own `cargo fmt --check` covers.
    run_in(
        &firmware,
        "cargo",
        &[
            "fmt",
            "--check",
            "--package",
            "firmware",
            "--package",
            "nucleo-g474",
        ],
    )?;
    run_in(
        &firmware,
        "cargo",
        &["clippy", "--release", "--workspace", "--", "-D", "warnings"],
    )?;
    run_in(&firmware, "cargo", &["build", "--release", "--bin", "qemu"])?;
    run_in(
        &firmware,
        "cargo",
        &["build", "--release", "--package", "nucleo-g474"],
    )?;
    let elf_dir = target_dir(&firmware).join(EMBEDDED_TARGET).join("release");
    if let Err(e) = run_in(
        &firmware,
        "cargo",
        &["build", "--release", "--bin", PANIC_CHECK_IMAGE],
    ) {
        let sites = explain_panics(&firmware, &elf_dir.join(PANIC_CHECK_IMAGE))
            .unwrap_or_else(|e| format!("(could not locate the panic sites: {e:#})"));
        bail!(
            "{e}\nthe panic-freedom check failed: if the linker reports an undefined \
             `control_path_can_panic`, a panic path is reachable from the control loop \
             (method: controller/firmware/README.md). Panic call sites with their inlining \
             chains:\n{sites}"
        );
    }
    check_no_float(&elf_dir.join(PANIC_CHECK_IMAGE))?;
    let output = run_qemu(&elf_dir.join("qemu"))?;
    let figures = parse_figures(&output)?;

    let sizes = image_sizes(&elf_dir, &IMAGES)?;

    let checks = checks(&figures, &sizes, &budgets)?;
    println!("\nfirmware budgets ({})", budgets_path.display());
    print!("{}", report(&checks));
    if let Some(path) = &options.json {
        let json = to_json(&checks, &format!("{FIRMWARE_DIR}/budgets.toml"));
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            fs::create_dir_all(dir)
                .with_context(|| format!("could not create {}", dir.display()))?;
        }
        fs::write(path, format!("{json:#}\n"))
            .with_context(|| format!("could not write {}", path.display()))?;
        println!("budget table written as JSON to {}", path.display());
    }
    let over: Vec<String> = checks
        .iter()
        .filter(|c| c.over())
        .map(|c| format!("{} = {} > {}", c.name, c.value, c.budget.unwrap_or(0)))
        .collect();
    if !over.is_empty() {
        bail!("firmware over budget: {}", over.join(", "));
    }
    println!("xtask firmware: every figure within budget");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_read_the_json_path_and_refuse_anything_else() {
        let parse = |args: &[&str]| {
            Options::parse(&args.iter().map(|a| (*a).to_owned()).collect::<Vec<_>>())
        };
        assert_eq!(parse(&[]).unwrap(), Options::default());
        let expected = Options {
            json: Some(PathBuf::from("out/fw.json")),
        };
        assert_eq!(parse(&["--json", "out/fw.json"]).unwrap(), expected);
        assert_eq!(parse(&["--json=out/fw.json"]).unwrap(), expected);
        for bad in [&["--json"][..], &["--json="], &["--jsn", "x"], &["x.json"]] {
            let err = parse(bad).unwrap_err().to_string();
            assert!(err.contains("--json"), "{bad:?} gave: {err}");
        }
    }

    #[test]
    fn the_repository_budgets_file_parses() {
        let text = std::fs::read_to_string(root().join(FIRMWARE_DIR).join("budgets.toml"))
            .expect("budgets.toml exists");
        let b = Budgets::parse(&text).unwrap();
        assert_eq!(b.step_worst_instructions, 400, "parsed {b:?}");
        assert_eq!(b.stack_max_bytes, 2048, "parsed {b:?}");
    }
}
