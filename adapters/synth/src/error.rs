use std::path::PathBuf;

use thiserror::Error;

/// Errors of the synthetic world. Every variant names the setting, house or file at fault.
#[derive(Debug, Error)]
pub enum SynthError {
    /// A setting of [`crate::SynthConfig`] is out of range.
    #[error("synth config: `{field}` {detail}")]
    Config {
        /// The setting's name.
        field: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// A house could not be generated (the generator gave up after its retries).
    #[error("synthetic house `{scan}`: {detail}")]
    Generation {
        /// The scan id of the house.
        scan: String,
        /// Why it failed.
        detail: String,
    },
    /// The embedded size table is malformed (a build defect, reported rather than panicking).
    #[error("embedded category_sizes.json: {0}")]
    Sizes(String),
    /// An output file could not be written.
    #[error("cannot write {path}: {error}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// A value could not be serialised.
    #[error("cannot serialise {path}: {error}")]
    Json {
        /// The file being written.
        path: PathBuf,
        /// The serde_json error.
        error: serde_json::Error,
    },
}

impl SynthError {
    pub(crate) fn generation(scan: &str, detail: impl Into<String>) -> Self {
        SynthError::Generation { scan: scan.to_string(), detail: detail.into() }
    }
}
