//! The crate's one error type: what can be wrong with a table file. Messages name the file,
//! then the line, then what is wrong; the module adds the parameter key when it reports one.

use std::path::PathBuf;

use thiserror::Error;
use vlnbound_plugin_sdk::bad_param;
use vlnbound_plugin_sdk::core::ModuleError;

use crate::params::PLUGIN_NAME;

/// A confusion or size table that cannot be used.
#[derive(Debug, Error)]
pub enum FalsePositivesError {
    /// The file cannot be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is read but ill-formed: a missing column, a bad number, a duplicate row.
    #[error("{}: line {line}: {detail}", path.display())]
    Table {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong there.
        detail: String,
    },
}

impl FalsePositivesError {
    /// A [`FalsePositivesError::Table`] at `line` of `path`.
    pub fn table(path: impl Into<PathBuf>, line: usize, detail: impl Into<String>) -> Self {
        FalsePositivesError::Table { path: path.into(), line, detail: detail.into() }
    }

    /// The `BadParameters` error of parameter `key` (the file's parameter), naming the plugin.
    pub fn for_param(self, key: &str) -> ModuleError {
        bad_param(PLUGIN_NAME, key, self)
    }
}
