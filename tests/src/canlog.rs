//! Where the protocol crate's `canlog` decode tool is: [`crate::bins::locate`] for
//! [`Binary::Canlog`], kept under its first name for the tests that use it.

use std::path::{Path, PathBuf};

use crate::{
    HilError,
    bins::{Binary, locate},
};

/// Environment variable with the path of a built `canlog` binary.
pub const CANLOG_ENV: &str = Binary::Canlog.env_var();

/// The `canlog` binary: `$HIL_CANLOG`, or one built with cargo under `scratch_dir`.
///
/// Pass `env!("CARGO_TARGET_TMPDIR")` as `scratch_dir` (cargo sets it for integration tests).
///
/// # Errors
/// As [`locate`].
pub fn canlog_binary(scratch_dir: &Path) -> Result<PathBuf, HilError> {
    locate(Binary::Canlog, scratch_dir)
}
