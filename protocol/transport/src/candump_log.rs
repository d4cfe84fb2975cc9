//! The emulator's own `candump -L` log of every frame it sent or received
//! (`--candump-log FILE`), one [`protocol::candump::format_line`] line per frame with the
//! wall-clock time it was sent or read.
//!
//! The log is written to `FILE.tmp` as the run goes and renamed to `FILE` when the run ends
//! (also after SIGINT/SIGTERM), like the other outputs ([`crate::output::write_atomic`]): a
//! `FILE` that exists is complete. `canlog decode FILE` and `plant-emulator decode FILE` read it.

use embedded_can::Frame;
use std::{
    fs::File,
    io::{self, BufWriter, Write},
    path::{Path, PathBuf},
    time::{SystemTime, UNIX_EPOCH},
};

/// A `candump -L` log being written.
#[derive(Debug)]
pub struct CandumpLog {
    path: PathBuf,
    tmp: PathBuf,
    interface: String,
    out: BufWriter<File>,
    lines: u64,
}

impl CandumpLog {
    /// Start a log at `path` for frames on `interface`.
    ///
    /// # Errors
    /// The temporary file cannot be created.
    pub fn create(path: &Path, interface: &str) -> io::Result<Self> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        let out = BufWriter::new(File::create(&tmp)?);
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            interface: interface.to_string(),
            out,
            lines: 0,
        })
    }

    /// Log `frame`, seen now.
    ///
    /// # Errors
    /// Writing failed.
    pub fn log<F: Frame>(&mut self, frame: &F) -> io::Result<()> {
        let us = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX));
        self.log_at(us, frame)
    }

    /// Log `frame` with the timestamp `timestamp_us` (µs since the Unix epoch).
    ///
    /// # Errors
    /// Writing failed.
    pub fn log_at<F: Frame>(&mut self, timestamp_us: u64, frame: &F) -> io::Result<()> {
        self.lines += 1;
        writeln!(
            self.out,
            "{}",
            protocol::candump::format_line(timestamp_us, &self.interface, frame)
        )
    }

    /// Lines written.
    pub fn lines(&self) -> u64 {
        self.lines
    }

    /// Flush, sync and rename into place; returns the final path.
    ///
    /// # Errors
    /// Flushing or renaming failed.
    pub fn finish(self) -> io::Result<PathBuf> {
        let file = self
            .out
            .into_inner()
            .map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&self.tmp, &self.path)?;
        Ok(self.path)
    }
}
