//! `cargo xtask hack`: regenerates `xtask/workspace-hack` with cargo-hakari after a dependency
//! change (then `cargo xtask features` checks the result).
//!
//! cargo-hakari reads its settings only from `.config/hakari.toml` at the workspace root; they
//! live in `xtask/workspace-hack/hakari.toml` and are put there for the run. `cargo hakari
//! manage-deps` is not run: it would make `protocol` and `controller` depend on the crate on
//! every target, while they must not on the firmware's bare-metal one (their dependency is
//! written by hand, under `cfg(not(target_os = "none"))`).

use std::fs;

use anyhow::{Context, Result};

use crate::cmd::{output, root, run};

/// Copies the settings into place, runs `cargo hakari generate`, removes the copy.
pub fn hack() -> Result<()> {
    output("cargo", &["hakari", "--version"])
        .context("cargo-hakari is needed: cargo install cargo-hakari --locked")?;
    let root = root();
    let dir = root.join(".config");
    let existed = dir.exists();
    fs::create_dir_all(&dir)?;
    let settings = dir.join("hakari.toml");
    fs::copy(root.join("xtask/workspace-hack/hakari.toml"), &settings)
        .context("copying xtask/workspace-hack/hakari.toml")?;
    let result = run("cargo", &["hakari", "generate"]);
    fs::remove_file(&settings)?;
    if !existed {
        fs::remove_dir(&dir)?;
    }
    result
}
