use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::config::ConfigError;

/// Errors of the harness library.
#[derive(Debug, Error)]
pub enum HarnessError {
    /// A bad experiment file.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A file or directory could not be read.
    #[error("cannot read {path}: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What failed (in the message only, not as the error's source: a chain printed with
        /// `{:#}` would repeat it).
        error: std::io::Error,
    },
    /// A file or directory could not be written (created, truncated, appended to, renamed).
    #[error("cannot write {path}: {error}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What failed (in the message only, as for `Read`).
        error: std::io::Error,
    },
    /// A damaged results journal.
    #[error("{path}: line {line}: {message}")]
    Journal {
        /// The journal.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The data adapter failed.
    #[error(transparent)]
    Data(#[from] vlnbound_r2r::R2rError),
    /// Reading, parsing or writing a file through the shared helpers failed (the error names it).
    #[error(transparent)]
    File(#[from] vlnbound_io::IoError),
    /// A plugin could not be loaded or instantiated.
    #[error("{0}")]
    Plugin(String),
    /// A run directory that does not fit the request (other experiment, missing files).
    #[error("{path}: {message}")]
    RunDir {
        /// The directory.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The run directory is locked by another process (or the lock could not be taken).
    #[error(transparent)]
    Locked(#[from] vlnbound_io::LockError),
    /// Anything else, with its message.
    #[error("{0}")]
    Other(String),
}

impl HarnessError {
    /// Reading `path` failed.
    pub fn read(path: &Path, error: std::io::Error) -> Self {
        HarnessError::Read { path: path.to_path_buf(), error }
    }

    /// Writing `path` (or creating it, or a directory) failed.
    pub fn write(path: &Path, error: std::io::Error) -> Self {
        HarnessError::Write { path: path.to_path_buf(), error }
    }
}
