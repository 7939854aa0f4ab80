//! The experiment's `[sensor]` table: the ray-cast sensor's settings (the keys of
//! `vlnbound_sensor::SensorConfig`) plus `cache_mb`, the frame cache's size. Checked here, with
//! the position of the offending key, so a bad value fails before anything runs.

use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::Spanned;
use vlnbound_sensor::{SensorConfig, SensorError};

use super::{ConfigError, Location};

/// The validated `[sensor]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorSpec {
    /// The sensor's settings.
    pub config: SensorConfig,
    /// Frame cache size, megabytes.
    pub cache_mb: usize,
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self { config: SensorConfig::default(), cache_mb: crate::run::frames::DEFAULT_CACHE_MB }
    }
}

/// The position of `key` written inside the table that starts at `table_start` (the table's
/// own position when the key is not found, e.g. in an inline table).
fn key_location(source: &str, table_start: usize, key: &str) -> Location {
    let start = table_start.min(source.len());
    let mut offset = start;
    for (n, line) in source[start..].split_inclusive('\n').enumerate() {
        let trimmed = line.trim_start();
        // The next table header ends this table (the first line may be this table's own).
        if n > 0 && trimmed.starts_with('[') {
            break;
        }
        if let Some(rest) = trimmed.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            return Location::of_offset(source, offset + (line.len() - trimmed.len()));
        }
        offset += line.len();
    }
    Location::of_offset(source, start)
}

/// Validates the raw `[sensor]` table.
pub(super) fn validate(file: &Path, source: &str, raw: &Spanned<toml::Table>) -> Result<SensorSpec, ConfigError> {
    let start = raw.span().start;
    let err = |key: &str, message: String| ConfigError {
        file: file.to_path_buf(),
        location: Some(if key.is_empty() {
            Location::of_offset(source, start)
        } else {
            key_location(source, start, key)
        }),
        key_path: if key.is_empty() { "sensor".into() } else { format!("sensor.{key}") },
        message,
    };
    let mut table = raw.get_ref().clone();
    let cache_mb = match table.remove("cache_mb") {
        None => crate::run::frames::DEFAULT_CACHE_MB,
        Some(toml::Value::Integer(n)) if (1..=65_536).contains(&n) => n as usize,
        Some(_) => return Err(err("cache_mb", "expected an integer number of megabytes in 1..=65536".into())),
    };
    let config: SensorConfig = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(
        |e: serde_path_to_error::Error<toml::de::Error>| {
            // The path names a mistyped value's key (`width = -5`, issue 25); serde's message
            // names an unknown key.
            let path = e.path().to_string();
            let message = e.inner().message().trim().to_string();
            let top = path.split('.').next().filter(|k| raw.get_ref().contains_key(*k)).map(str::to_string);
            let key = top
                .or_else(|| raw.get_ref().keys().find(|k| message.contains(&format!("`{k}`"))).cloned())
                .unwrap_or_default();
            err(&key, message)
        },
    )?;
    config.validate().map_err(|e| match &e {
        SensorError::Config { field, .. } => {
            let top = field.split('.').next().unwrap_or_default().to_string();
            err(&top, e.to_string())
        }
        _ => err("", e.to_string()),
    })?;
    Ok(SensorSpec { config, cache_mb })
}
