//! One run's outputs as one consistent set: written into a staging folder beside the output
//! folder and swapped into place when complete.
//!
//! ```text
//! out/.const9.partial-<pid>/   while the run writes (CSV, metrics.json, figures, manifest.json)
//! out/const9/                  after OutputSet::commit: the previous set moved away, the new
//!                              one renamed into place, the previous one deleted
//! ```
//!
//! A reader therefore sees the previous complete set, or (for the instant between the two
//! renames, or after a kill right there) no folder, never a mix of two runs. A run killed
//! while writing leaves only its staging folder; the next run into the same folder deletes
//! every staging or retired folder whose process is gone (`.const9.partial-<pid>`,
//! `.const9.old-<pid>`). Every set holds a `manifest.json` listing its files; an existing
//! folder without one is not an output set (perhaps the user's own files), so it is never
//! replaced: [`OutputSet::create`] refuses it unless it is empty.

use super::{OutputError, json};
use serde::Serialize;
use std::{
    fs, io,
    path::{Path, PathBuf},
};

/// The file that marks a folder as an output set and lists its files.
pub const MANIFEST: &str = "manifest.json";

/// The manifest of an output set.
#[derive(Debug, Clone, Serialize)]
struct Manifest<'a> {
    /// What wrote the set.
    tool: &'static str,
    /// The scenario's name.
    scenario: &'a str,
    /// The files of the set, relative to its folder, in the order written.
    files: Vec<String>,
}

/// An output set being written (see the module docs).
#[derive(Debug)]
pub struct OutputSet {
    dir: PathBuf,
    staging: PathBuf,
    files: Vec<String>,
    committed: bool,
}

impl Drop for OutputSet {
    /// A set dropped without [`OutputSet::commit`] (the run failed) removes its staging
    /// folder: nothing of it was ever visible.
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

fn io_err(path: &Path) -> impl Fn(io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_owned(),
        source,
    }
}

/// Whether the process `pid` still runs (Linux: `/proc/<pid>` exists; elsewhere every
/// staging folder counts as abandoned).
fn alive(pid: u32) -> bool {
    pid == std::process::id() || Path::new("/proc").join(pid.to_string()).exists()
}

impl OutputSet {
    /// Starts a set that will become `dir`: removes abandoned staging folders of `dir`,
    /// checks that an existing `dir` is an output set (or empty), and creates the staging
    /// folder.
    ///
    /// # Errors
    /// [`OutputError::Io`] on file-system errors, or when `dir` holds files but no manifest.
    pub fn create(dir: &Path) -> Result<Self, OutputError> {
        let name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| !n.is_empty() && *n != "." && *n != "..")
            .ok_or_else(|| OutputError::Io {
                path: dir.to_owned(),
                source: io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "the output folder needs a plain last component (not `.`, `..` or `/`)",
                ),
            })?
            .to_owned();
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => PathBuf::from("."),
        };
        fs::create_dir_all(&parent).map_err(io_err(&parent))?;
        Self::remove_abandoned(&parent, &name)?;
        if dir.is_dir() && !dir.join(MANIFEST).is_file() {
            let mut entries = fs::read_dir(dir).map_err(io_err(dir))?;
            if entries.next().is_some() {
                return Err(OutputError::Io {
                    path: dir.to_owned(),
                    source: io::Error::new(
                        io::ErrorKind::AlreadyExists,
                        "holds files but no manifest.json, so it is not an output set of \
                         this tool and is left alone; choose a new or empty --out folder",
                    ),
                });
            }
        }
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(io_err(&staging))?;
        }
        fs::create_dir(&staging).map_err(io_err(&staging))?;
        Ok(Self {
            dir: dir.to_owned(),
            staging,
            files: Vec::new(),
            committed: false,
        })
    }

    /// Deletes `.<name>.partial-<pid>` and `.<name>.old-<pid>` in `parent` whose process is
    /// gone.
    fn remove_abandoned(parent: &Path, name: &str) -> Result<(), OutputError> {
        let prefixes = [format!(".{name}.partial-"), format!(".{name}.old-")];
        for entry in fs::read_dir(parent).map_err(io_err(parent))? {
            let entry = entry.map_err(io_err(parent))?;
            let file_name = entry.file_name();
            let Some(file_name) = file_name.to_str() else {
                continue;
            };
            let pid = prefixes
                .iter()
                .find_map(|p| file_name.strip_prefix(p.as_str()))
                .and_then(|pid| pid.parse::<u32>().ok());
            if let Some(pid) = pid
                && !alive(pid)
            {
                let path = entry.path();
                fs::remove_dir_all(&path).map_err(io_err(&path))?;
            }
        }
        Ok(())
    }

    /// The staging path of the output file `file_name` (write it there, completely), and
    /// records it in the manifest.
    pub fn path(&mut self, file_name: &str) -> PathBuf {
        self.files.push(file_name.to_owned());
        self.staging.join(file_name)
    }

    /// The staging folder (for writers that choose their own file names; record each with
    /// [`OutputSet::record`]).
    pub fn staging_dir(&self) -> &Path {
        &self.staging
    }

    /// Records a file written into [`OutputSet::staging_dir`] by another writer.
    pub fn record(&mut self, path: &Path) {
        if let Some(name) = path.file_name().and_then(|n| n.to_str()) {
            self.files.push(name.to_owned());
        }
    }

    /// Records every file in the staging folder that is not recorded yet (files another
    /// program, e.g. a DISCON library, wrote there under names of its own choosing).
    ///
    /// # Errors
    /// [`OutputError::Io`] when the staging folder cannot be read.
    pub fn record_unlisted(&mut self) -> Result<(), OutputError> {
        let mut found: Vec<String> = Vec::new();
        for entry in fs::read_dir(&self.staging).map_err(io_err(&self.staging))? {
            let entry = entry.map_err(io_err(&self.staging))?;
            if let Some(name) = entry.file_name().to_str()
                && !self.files.iter().any(|f| f == name)
            {
                found.push(name.to_owned());
            }
        }
        found.sort();
        self.files.extend(found);
        Ok(())
    }

    /// The folder the set becomes.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes the manifest and swaps the set into place; returns the final paths of its
    /// files.
    ///
    /// # Errors
    /// [`OutputError::Io`] on file-system errors (the staging folder is then left for the
    /// next run to remove).
    pub fn commit(mut self, scenario: &str) -> Result<Vec<PathBuf>, OutputError> {
        let manifest = Manifest {
            tool: concat!("plant-emulator ", env!("CARGO_PKG_VERSION")),
            scenario,
            files: self.files.clone(),
        };
        json::write_json(&self.staging.join(MANIFEST), &manifest)?;
        let parent = self.staging.parent().unwrap_or(Path::new("."));
        let name = self
            .dir
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("out");
        if self.dir.exists() {
            let old = parent.join(format!(".{name}.old-{}", std::process::id()));
            fs::rename(&self.dir, &old).map_err(io_err(&self.dir))?;
            fs::rename(&self.staging, &self.dir).map_err(io_err(&self.dir))?;
            self.committed = true;
            fs::remove_dir_all(&old).map_err(io_err(&old))?;
        } else {
            fs::rename(&self.staging, &self.dir).map_err(io_err(&self.dir))?;
            self.committed = true;
        }
        Ok(self
            .files
            .iter()
            .chain(std::iter::once(&MANIFEST.to_owned()))
            .map(|f| self.dir.join(f))
            .collect())
    }
}
