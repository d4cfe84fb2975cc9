//! `cargo xtask dbc`: cantools reads `protocol/resonance-control.dbc` and decodes the golden
//! vectors (`protocol/testdata/golden.candump`) and the sample log
//! (`protocol/testdata/sample.candump`) to the values `canlog decode` prints
//! (`protocol/testdata/check_dbc.py`). Installs cantools with pip when it is missing.
//!
//! That the DBC is the protocol's own definitions is checked by `cargo test -p protocol
//! --test dbc`; this step checks that a third-party DBC reader agrees.

use std::time::Instant;

use anyhow::{Context, Result, bail};
use hil_binaries::Binary;

use crate::{
    cmd::{output, run},
    hil::build::build_binary,
    setup::pip_install,
};

/// cantools, pinned to the version checked on the project's machines.
pub const CANTOOLS: &str = "cantools==45.1.0";

/// Installs a pinned PyPI package with pip when `python3 -c "import MODULE"` fails.
pub fn ensure_pip(spec: &str, module: &str) -> Result<()> {
    let version = spec.split("==").nth(1).unwrap_or("");
    let probe = format!("import {module}, sys; sys.exit({module}.__version__ != {version:?})");
    if output("python3", &["-c", &probe]).is_some() {
        return Ok(());
    }
    pip_install(spec)?;
    if output("python3", &["-c", &probe]).is_none() {
        bail!("{spec} was installed but `import {module}` does not give that version");
    }
    Ok(())
}

/// The DBC check (see the module docs).
pub fn dbc() -> Result<()> {
    let started = Instant::now();
    ensure_pip(CANTOOLS, "cantools")?;
    // The same `canlog` the HIL tests run (`hil_binaries::Binary::Canlog`).
    let canlog = build_binary(Binary::Canlog)?;
    let canlog = canlog.to_str().context("target path is not UTF-8")?;
    run(
        "python3",
        &[
            "protocol/testdata/check_dbc.py",
            "protocol/resonance-control.dbc",
            canlog,
            "protocol/testdata/golden.candump",
            "protocol/testdata/sample.candump",
        ],
    )?;
    println!(
        "xtask dbc: done in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
