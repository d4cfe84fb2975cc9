//! NREL's pCrunch for the DEL cross-check (`plant-emulator/tests/counting_pcrunch.rs` runs
//! it on a shared CSV): installed with pip when `import pCrunch` fails.

use anyhow::{Context, Result};

use crate::{cmd::output, setup::pip_install};

/// The pinned pCrunch release (its fatpack dependency is resolved by pip).
pub const PCRUNCH: &str = "pcrunch==2.1.5";

/// Installs python3, pip and the pinned pCrunch when `python3 -c "import pCrunch"` fails.
pub fn ensure_pcrunch() -> Result<()> {
    let import = ["-c", "import pCrunch.fatigue"];
    if output("python3", &import).is_some() {
        return Ok(());
    }
    pip_install(PCRUNCH)?;
    output("python3", &import)
        .map(|_| ())
        .context("pCrunch is installed but `import pCrunch` still fails")
}
