//! Experiment files: TOML, parsed in two phases.
//!
//! Phase one ([`raw`]) deserializes the file with `deny_unknown_fields` everywhere, tracking
//! the key path of any failure. Phase two ([`validate`]) checks meaning (ranges, names,
//! sweeps) and expands sweeps into the list of arms that will actually run. Every error
//! carries `file:line:col`, the key path and what was expected. Plugin parameters are
//! validated by the plugins themselves when the harness instantiates them.

mod error;
mod finite;
pub mod raw;
mod sensor;
mod spec;
mod validate;

use std::path::Path;

pub use error::{ConfigError, Location};
pub use sensor::SensorSpec;
pub use spec::{
    ArmSpec, DatasetSpec, Experiment, ModuleSource, ModuleSpec, PairedSettings, Placement, Role, StageSpec,
};
pub use validate::{
    BUILTIN_NAVIGATORS, BUILTIN_PLANNERS, BUILTIN_VOCABULARIES, CONTROLS, DEFAULT_CALL_TIMEOUT, toml_to_json,
};

/// Reads, parses and validates an experiment file.
pub fn load(path: &Path) -> Result<Experiment, ConfigError> {
    let error =
        |location, message| ConfigError { file: path.to_path_buf(), location, key_path: String::new(), message };
    let bytes = std::fs::read(path).map_err(|e| error(None, format!("cannot read the file: {e}")))?;
    let source = String::from_utf8(bytes).map_err(|e| {
        // Point at the first byte that is not UTF-8 (the text before it is valid).
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let before = std::str::from_utf8(valid).unwrap_or_default();
        error(Some(Location::of_offset(before, before.len())), "not UTF-8 text; experiment files are UTF-8".into())
    })?;
    parse(path, &source)
}

/// Parses and validates experiment `source` as if read from `path`.
pub fn parse(path: &Path, source: &str) -> Result<Experiment, ConfigError> {
    let raw = parse_raw(path, source)?;
    validate::validate(path, source, raw)
}

/// Phase one only.
pub fn parse_raw(path: &Path, source: &str) -> Result<raw::RawExperiment, ConfigError> {
    finite::check(path, source)?;
    let de = toml::de::Deserializer::parse(source).map_err(|e| toml_error(path, source, String::new(), &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        // Spanned<T> shows up as a private field in serde's path: drop it.
        let key_path = e.path().to_string().replace(".$__serde_spanned_private_value", "");
        let key_path = if key_path == "." { String::new() } else { key_path };
        toml_error(path, source, key_path, e.inner())
    })
}

/// The JSON Schema of experiment files, for editors (`vlnbound config schema`).
pub fn json_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(raw::RawExperiment)).unwrap_or(serde_json::Value::Null)
}

fn toml_error(path: &Path, source: &str, key_path: String, e: &toml::de::Error) -> ConfigError {
    ConfigError {
        file: path.to_path_buf(),
        location: e.span().map(|s| Location::of_offset(source, s.start)),
        key_path,
        message: e.message().trim().to_string(),
    }
}
