//! The crate's one error type.

use std::path::PathBuf;

use thiserror::Error;

/// Errors of the sensor. Every variant names the setting, scene element or file at fault
/// (paths last, so that messages read well with `{:#}`).
#[derive(Debug, Error)]
pub enum SensorError {
    /// A setting of [`crate::SensorConfig`] is out of range.
    #[error("sensor config: `{field}` {detail}")]
    Config {
        /// The setting's name (as written in the config file).
        field: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// The scene is malformed (a non-finite box, a bad level, an unknown instance).
    #[error("sensor scene: {0}")]
    Scene(String),
    /// A turn or frame passed to a writer or helper is inconsistent (mismatched image sizes).
    #[error("sensor data: {0}")]
    Data(String),
    /// Real data could not be loaded.
    #[error("real data: {0}")]
    Real(#[from] vlnbound_r2r::R2rError),
    /// A file could not be read or written (the error names it).
    #[error(transparent)]
    File(#[from] vlnbound_io::IoError),
    /// An NPZ file could not be parsed (only archives this crate writes are understood).
    #[error("malformed npz: {detail}: {path}")]
    Npz {
        /// What is wrong.
        detail: String,
        /// The file.
        path: PathBuf,
    },
    /// The PNG encoder failed.
    #[error("cannot encode png: {detail}: {path}")]
    Png {
        /// The encoder's message.
        detail: String,
        /// The file.
        path: PathBuf,
    },
}

impl SensorError {
    pub(crate) fn config(field: &'static str, detail: impl Into<String>) -> Self {
        SensorError::Config { field, detail: detail.into() }
    }

    pub(crate) fn write(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        SensorError::File(vlnbound_io::IoError::Write { path: path.into(), error })
    }

    pub(crate) fn read(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        SensorError::File(vlnbound_io::IoError::Read { path: path.into(), error })
    }
}
