//! Strict parameter parsing: an unknown or mistyped key is an error naming the plugin and key.

use serde::de::DeserializeOwned;

use crate::core::ModuleError;

/// Parses a parameter table into `P`, which should be `#[serde(deny_unknown_fields)]` with
/// `#[serde(default)]` where the manifest declares defaults.
///
/// The error is a [`ModuleError`] of kind `BadParameters` whose message names the plugin and,
/// via serde, the key at fault: ``plugin `ideal-drift`: bad parameters: unknown field `fo`,
/// expected `iou` or `seed_offset` ``.
pub fn parse_params<P: DeserializeOwned>(plugin: &str, params: &serde_json::Value) -> Result<P, ModuleError> {
    let value = match params {
        // An absent table means "all defaults".
        serde_json::Value::Null => serde_json::Value::Object(serde_json::Map::new()),
        serde_json::Value::Object(_) => params.clone(),
        other => {
            return Err(ModuleError::bad_parameters(format!(
                "plugin `{plugin}`: bad parameters: expected a table, got `{other}`"
            )));
        }
    };
    serde_json::from_value(value)
        .map_err(|e| ModuleError::bad_parameters(format!("plugin `{plugin}`: bad parameters: {e}")))
}

/// A parameter check failed: builds the `BadParameters` error naming the plugin and key.
pub fn bad_param(plugin: &str, key: &str, why: impl std::fmt::Display) -> ModuleError {
    ModuleError::bad_parameters(format!("plugin `{plugin}`: parameter `{key}`: {why}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::modules::ModuleErrorKind;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct P {
        #[serde(default)]
        k: u32,
        #[serde(default)]
        name: String,
    }

    #[test]
    fn unknown_key_names_plugin_and_key() {
        let e = parse_params::<P>("demo", &serde_json::json!({"k": 2, "kk": 1})).unwrap_err();
        assert_eq!(e.kind, ModuleErrorKind::BadParameters);
        assert!(e.message.contains("plugin `demo`"), "{}", e.message);
        assert!(e.message.contains("`kk`"), "{}", e.message);
    }

    #[test]
    fn wrong_type_is_an_error_and_null_means_defaults() {
        let e = parse_params::<P>("demo", &serde_json::json!({"k": "two"})).unwrap_err();
        assert!(e.message.contains("plugin `demo`"), "{}", e.message);
        let p = parse_params::<P>("demo", &serde_json::Value::Null).unwrap();
        assert_eq!(p, P { k: 0, name: String::new() });
        let e = parse_params::<P>("demo", &serde_json::json!([1])).unwrap_err();
        assert!(e.message.contains("expected a table"), "{}", e.message);
    }
}
