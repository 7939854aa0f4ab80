use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::config::ConfigError;

/// Errors of the harness library.
#[derive(Debug, Error)]
pub enum HarnessError {
    /// A bad experiment file.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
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
    /// Anything else, with its message.
    #[error("{0}")]
    Other(String),
}

impl HarnessError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        HarnessError::Io { path: path.to_path_buf(), source }
    }
}
