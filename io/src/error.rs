use std::path::PathBuf;

use thiserror::Error;

/// A file operation that failed, naming the file (and for JSON the position).
#[derive(Debug, Error)]
pub enum IoError {
    /// The file could not be read.
    #[error("cannot read {path}: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message, so not also exposed as the error's source: a chain
        /// printed with `{:#}` would repeat it).
        error: std::io::Error,
    },
    /// The file could not be written (or renamed into place).
    #[error("cannot write {path}: {error}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message only, as for `Read`).
        error: std::io::Error,
    },
    /// The file is not valid JSON or does not have the expected shape.
    #[error("{path}:{line}:{column}: {message}")]
    Json {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What serde_json said, without its own position suffix.
        message: String,
    },
    /// A value could not be serialised for writing.
    #[error("{path}: cannot serialise JSON: {message}")]
    Serialize {
        /// The file it was meant for.
        path: PathBuf,
        /// What serde_json said.
        message: String,
    },
}

impl IoError {
    /// Wraps a serde_json parse error with the file it came from.
    pub fn json(path: impl Into<PathBuf>, e: &serde_json::Error) -> Self {
        // serde_json appends " at line L column C"; the variant carries them already.
        let full = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let message = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
        IoError::Json { path: path.into(), line: e.line(), column: e.column(), message }
    }

    /// The file the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            IoError::Read { path, .. }
            | IoError::Write { path, .. }
            | IoError::Json { path, .. }
            | IoError::Serialize { path, .. } => path,
        }
    }
}
