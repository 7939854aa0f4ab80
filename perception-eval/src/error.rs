//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong reading or checking the evaluation files.
///
/// Each variant names the file; semantic errors also name the item (scene id, prediction
/// index, field) so a bad entry can be found without bisecting the file.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionEvalError {
    /// The file could not be read.
    #[error("cannot read {}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said (in the message, so not also exposed as the error's source).
        error: std::io::Error,
    },
    /// The file is not valid JSON or does not have the documented shape (unknown field,
    /// wrong type, missing field); serde's message gives line and column.
    #[error("malformed JSON: {error} (in {file})")]
    Json {
        /// The file's name as given to the parser.
        file: String,
        /// serde_json's error (in the message, so not also exposed as the error's source).
        error: serde_json::Error,
    },
    /// The file parsed but one item breaks a semantic rule.
    #[error("{item}: {reason} (in {file})")]
    Invalid {
        /// The file's name as given to the parser.
        file: String,
        /// Which item: scene id, prediction index, field.
        item: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl PerceptionEvalError {
    pub(crate) fn invalid(file: &str, item: impl Into<String>, reason: impl Into<String>) -> Self {
        PerceptionEvalError::Invalid { file: file.to_owned(), item: item.into(), reason: reason.into() }
    }
}
