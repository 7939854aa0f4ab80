use std::path::PathBuf;

use thiserror::Error;

/// Errors of the real-data adapter. Every variant names the file and, where there is one,
/// the item (scan, viewpoint, instr_id) at fault.
#[derive(Debug, Error)]
pub enum R2rError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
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
        /// What serde_json said.
        message: String,
    },
    /// A semantic error in a file's content.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the item.
        message: String,
    },
    /// No data directory was given.
    #[error(
        "no data directory: pass --data DIR or set VLNBOUND_DATA. The real data (R2R, Matterport \
         connectivity, REVERIE/NavGPT objects, label tables) is public; see the README's Data section. \
         The synthetic world needs no data: try `vlnbound run configs/quickstart.toml`"
    )]
    NoDataDir,
}

impl R2rError {
    /// Wraps a serde_json error with the file it came from.
    pub fn json(path: impl Into<PathBuf>, e: serde_json::Error) -> Self {
        R2rError::Json { path: path.into(), line: e.line(), column: e.column(), message: e.to_string() }
    }

    /// Wraps an I/O error with the file it came from.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        R2rError::Io { path: path.into(), source }
    }

    /// A semantic error in `path`.
    pub fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        R2rError::Invalid { path: path.into(), message: message.into() }
    }
}
