//! Writable scratch folders for the HIL tests.
//!
//! Inside the `cargo xtask hil` VM the host's file system, `target/` included, is read-only;
//! only `/tmp` is writable (an overlay). So the files the spawned processes write (statistics,
//! metrics, configs) go into a fresh folder under [`std::env::temp_dir`], not under
//! `CARGO_TARGET_TMPDIR`.

use std::{
    path::PathBuf,
    sync::atomic::{AtomicU32, Ordering},
};

use crate::HilError;

/// A new empty folder `<tmp>/hil-<name>-<pid>-<n>` (removed first if a previous run of the same
/// process id left it).
///
/// # Errors
/// [`HilError::Pipe`] when it cannot be created.
pub fn fresh_dir(name: &str) -> Result<PathBuf, HilError> {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("hil-{name}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|source| HilError::Pipe {
        program: format!("mkdir {}", dir.display()),
        source,
    })?;
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_call_gives_a_new_empty_folder() -> Result<(), HilError> {
        let a = fresh_dir("t")?;
        let b = fresh_dir("t")?;
        assert_ne!(a, b);
        assert!(a.is_dir() && b.is_dir());
        assert_eq!(std::fs::read_dir(&a).map(Iterator::count).ok(), Some(0));
        let _ = std::fs::remove_dir_all(a);
        let _ = std::fs::remove_dir_all(b);
        Ok(())
    }
}
