//! Errors shared by several modules.

use std::path::{Path, PathBuf};

/// A file or folder that could not be read, created or written: its path and the I/O error. The
/// Display text is `path: error`, as every command prints it. The module errors carry it as their
/// `Io` variant (`CampaignError`, `ScenarioError`, `ResultsError`, the packager's and the
/// binaries' errors), so that it is defined once.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct PathError {
    /// The file or folder.
    pub path: PathBuf,
    /// The underlying error.
    #[source]
    pub source: std::io::Error,
}

impl PathError {
    /// The error of an I/O call on `path`, for `map_err`: `fs::read(p).map_err(PathError::at(p))?`.
    pub fn at(path: &Path) -> impl FnOnce(std::io::Error) -> PathError + '_ {
        move |source| PathError {
            path: path.to_path_buf(),
            source,
        }
    }
}
