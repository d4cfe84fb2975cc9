//! Run outputs: CSV time series ([`csv`]), metrics JSON ([`json`]) and plots ([`plot`]).
//!
//! A run's files form one set ([`set::OutputSet`]): written into a staging folder and swapped
//! into place when all are complete, so a killed or re-run run never leaves a mix of two
//! runs. Single files outside a set (`controller-config`, the Campbell diagram) are written
//! to `<name>.tmp` in the same directory and renamed into place when complete
//! ([`write_atomic`]): a file either is complete or is not there.

pub mod csv;
pub mod figures;
pub mod json;
pub mod openfast;
pub mod plot;
pub mod set;
pub mod summary;

use std::{
    fs,
    io::{self, BufWriter, Write},
    path::{Path, PathBuf},
};

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// File system error on `path`.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: io::Error,
    },
    /// The plotting backend failed.
    #[error("plot {path}: {message}")]
    Plot {
        /// The file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
}

/// Write `path` atomically: `write` fills a buffered temporary file next to it, which is
/// flushed, synced and renamed over `path`.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let err = |source| OutputError::Io {
        path: path.to_owned(),
        source,
    };
    let tmp = tmp_path(path);
    let file = fs::File::create(&tmp).map_err(err)?;
    let mut w = BufWriter::new(file);
    write(&mut w).map_err(err)?;
    let file = w.into_inner().map_err(|e| err(e.into_error()))?;
    file.sync_all().map_err(err)?;
    fs::rename(&tmp, path).map_err(err)
}

/// The temporary name used while `path` is being written (`<path>.tmp`).
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}
