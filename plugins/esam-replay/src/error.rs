//! The crate's one error type. Every message names the file, then the item (an array, or a
//! viewpoint and a detection index), then what is wrong.

use std::path::PathBuf;

use thiserror::Error;
use vlnbound_plugin_sdk::core::ModuleError;

/// What can go wrong reading a recording or answering a call.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// A file exists but cannot be read.
    #[error("{}: cannot read: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// A JSON file is not JSON of the documented shape.
    #[error("{}: {item}: {detail}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// Where in the document (`viewpoints.vp1[2].score`, or `document`).
        item: String,
        /// serde's message, with line and column.
        detail: String,
    },
    /// A file is readable but ill-formed: a corrupt archive, an array of the wrong dtype or
    /// shape, a reversed or non-finite box, an index out of range.
    #[error("{}: {item}: {detail}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The item at fault (`array \`pred_bbox\` row 3`, `viewpoint \`vp1\` detection #2`).
        item: String,
        /// What is wrong with it.
        detail: String,
    },
    /// A file declares a vocabulary other than the plugin's `vocabulary` parameter.
    #[error("{}: vocabulary `{found}` differs from the parameter `vocabulary` = `{expected}`", path.display())]
    Vocabulary {
        /// The file.
        path: PathBuf,
        /// What the file says.
        found: String,
        /// What the parameter says.
        expected: String,
    },
    /// A scan has both a JSON and an NPZ recording.
    #[error("scan `{scan}`: both {} and {} exist; keep one", json.display(), npz.display())]
    Ambiguous {
        /// The scan.
        scan: String,
        /// The JSON file.
        json: PathBuf,
        /// The NPZ file.
        npz: PathBuf,
    },
    /// Nothing is recorded for a viewpoint and the parameter `missing` is `"error"`.
    #[error("scan `{scan}`, viewpoint `{viewpoint}`: {detail}")]
    Missing {
        /// The scan.
        scan: String,
        /// The viewpoint.
        viewpoint: String,
        /// What was looked for.
        detail: String,
    },
    /// A scan id that cannot name a file in the directory.
    #[error("scan `{scan}`: not a plain file name (empty, `.`, `..`, or holds a path separator)")]
    BadScan {
        /// The scan id as received.
        scan: String,
    },
}

impl ReplayError {
    /// An [`ReplayError::Invalid`] for `path` and `item`.
    pub fn invalid(path: impl Into<PathBuf>, item: impl Into<String>, detail: impl Into<String>) -> Self {
        ReplayError::Invalid { path: path.into(), item: item.into(), detail: detail.into() }
    }
}

impl From<ReplayError> for ModuleError {
    fn from(e: ReplayError) -> Self {
        match e {
            ReplayError::BadScan { .. } => ModuleError::incompatible(e.to_string()),
            _ => ModuleError::failed(e.to_string()),
        }
    }
}
