//! The crate's error type.

use std::path::PathBuf;

use thiserror::Error;
use vlnbound_core::ModuleError;

/// Errors of the LLM client and planner. Messages never contain an API key.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LlmError {
    /// A configuration value outside its valid domain.
    #[error("invalid llm config `{key}`: {detail}")]
    BadConfig {
        /// The key at fault (`client.timeout_s`, ...).
        key: &'static str,
        /// Why it is invalid.
        detail: String,
    },
    /// `api_key_env` names a variable that is not set.
    #[error("environment variable `{var}` (named by llm config `api_key_env`) is not set")]
    MissingApiKey {
        /// The variable's name.
        var: String,
    },
    /// The HTTP client could not be built.
    #[error("cannot build the HTTP client: {0}")]
    Client(String),
    /// Every attempt failed with a retryable error (timeout, 429, 5xx, connection, bad body).
    #[error("{url}: gave up after {attempts} attempts; last error: {last}")]
    RetriesExhausted {
        /// The endpoint.
        url: String,
        /// Attempts made (1 + retries).
        attempts: u32,
        /// The last error.
        last: String,
    },
    /// The server answered with a status that retrying cannot fix (400, 401, 404, ...).
    #[error("{url}: HTTP {status}: {body}")]
    Status {
        /// The endpoint.
        url: String,
        /// HTTP status code.
        status: u16,
        /// The start of the response body.
        body: String,
    },
    /// The on-disk cache could not be read or written.
    #[error("llm cache: {detail}: {path}")]
    Cache {
        /// What failed.
        detail: String,
        /// The file or directory.
        path: PathBuf,
    },
}

impl LlmError {
    pub(crate) fn bad(key: &'static str, detail: impl Into<String>) -> Self {
        LlmError::BadConfig { key, detail: detail.into() }
    }
}

impl From<LlmError> for ModuleError {
    fn from(e: LlmError) -> Self {
        match e {
            LlmError::BadConfig { .. } | LlmError::MissingApiKey { .. } => ModuleError::bad_parameters(e.to_string()),
            _ => ModuleError::failed(format!("llm planner: {e}")),
        }
    }
}
