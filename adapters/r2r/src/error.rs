use std::path::PathBuf;

use thiserror::Error;
use vlnbound_core::CoreError;
use vlnbound_io::IoError;

/// Errors of the real-data adapter. Every variant names the file and, where there is one,
/// the item (scan, viewpoint, instr_id) at fault.
#[derive(Debug, Error)]
pub enum R2rError {
    /// The file could not be read.
    #[error("cannot read {path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message only, not as the error's source: a chain printed
        /// with `{:#}` would repeat it).
        error: std::io::Error,
    },
    /// The file could not be written.
    #[error("cannot write {path}: {error}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message only, as for `Io`).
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
    /// A split names a scan that has no connectivity file.
    #[error("{path}: {item} is in scan `{scan}`, which has no connectivity file ({connectivity} is missing)")]
    UnknownScan {
        /// The split file.
        path: PathBuf,
        /// The scan id.
        scan: String,
        /// The first item naming it (`path_id 4332`).
        item: String,
        /// Where its connectivity file was looked for.
        connectivity: PathBuf,
    },
    /// A viewpoint that the scan's navigation graph does not contain.
    #[error("{path}: {item}: viewpoint `{viewpoint}` is not an included viewpoint of scan `{scan}`")]
    UnknownViewpoint {
        /// The file naming the viewpoint (split or predictions).
        path: PathBuf,
        /// The item naming it (`path_id 4332`, `instr_id 4332_0`).
        item: String,
        /// The scan id.
        scan: String,
        /// The viewpoint id.
        viewpoint: String,
    },
    /// A submission that does not cover every instruction of the split.
    #[error(
        "{path}: trajectories missing for {missing} of {total} instruction ids of split `{split}` \
         (the official evaluation requires all of them), e.g. {}",
        examples.join(", ")
    )]
    MissingInstrIds {
        /// The predictions file.
        path: PathBuf,
        /// The split scored against.
        split: String,
        /// How many are missing.
        missing: usize,
        /// How many the split has.
        total: usize,
        /// The first few missing ids, sorted.
        examples: Vec<String>,
    },
    /// A trajectory the official evaluation rejects (wrong start, move without an edge, empty,
    /// malformed point).
    #[error("{path}: {error}")]
    Trajectory {
        /// The predictions file.
        path: PathBuf,
        /// What is wrong, naming the instr_id and the viewpoints (in the message only, not
        /// as the error's source, so a `{:#}` chain does not repeat it).
        error: CoreError,
    },
    /// A split without goals (the R2R test split) cannot be scored locally.
    #[error(
        "split `{split}` has no goal viewpoints (R2R withholds the test paths), so it cannot be \
         scored locally; submit test predictions to the R2R leaderboard, or score val_seen / val_unseen"
    )]
    NoGoals {
        /// The split.
        split: String,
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
        IoError::json(path, &e).into()
    }

    /// Wraps an I/O error with the file it came from.
    pub fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        R2rError::Io { path: path.into(), error }
    }

    /// A semantic error in `path`.
    pub fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        R2rError::Invalid { path: path.into(), message: message.into() }
    }
}

impl From<IoError> for R2rError {
    fn from(e: IoError) -> Self {
        match e {
            IoError::Read { path, error } => R2rError::Io { path, error },
            IoError::Write { path, error } => R2rError::Write { path, error },
            IoError::Json { path, line, column, message } => R2rError::Json { path, line, column, message },
            IoError::Serialize { path, message } => {
                R2rError::Invalid { path, message: format!("cannot serialise JSON: {message}") }
            }
        }
    }
}
