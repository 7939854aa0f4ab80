//! What a plugin says about itself (JSON): the hello handshake, its kind and its manifest;
//! and strict parameter parsing, where an unknown or mistyped key is an error naming the
//! plugin and the key.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::abi::ABI_VERSION;
use crate::core::ModuleError;

/// The features this SDK implements; the other side tolerates names it does not know.
pub const SDK_FEATURES: &[&str] = &["postcard-calls", "log-callback", "strict-params"];

/// The kind of module a plugin provides, one per core trait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PluginKind {
    /// [`crate::core::Perception`].
    Perception,
    /// [`crate::core::Planner`].
    Planner,
    /// [`crate::core::Navigator`].
    Navigator,
    /// [`crate::core::VocabularyMapper`].
    Vocabulary,
}

impl PluginKind {
    /// The kind's name as written in manifests (`"perception"`).
    pub fn name(self) -> &'static str {
        match self {
            PluginKind::Perception => "perception",
            PluginKind::Planner => "planner",
            PluginKind::Navigator => "navigator",
            PluginKind::Vocabulary => "vocabulary",
        }
    }
}

impl std::fmt::Display for PluginKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The type of a parameter, as documented in the manifest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamType {
    /// `true` / `false`.
    Bool,
    /// A whole number.
    Integer,
    /// A number.
    Float,
    /// A string.
    String,
    /// An array.
    List,
    /// A table (JSON object).
    Table,
}

impl ParamType {
    /// Whether `value` has this type (an integer is also a valid float).
    pub fn admits(self, value: &serde_json::Value) -> bool {
        use serde_json::Value;
        match self {
            ParamType::Bool => value.is_boolean(),
            ParamType::Integer => value.is_i64() || value.is_u64(),
            ParamType::Float => matches!(value, Value::Number(_)),
            ParamType::String => value.is_string(),
            ParamType::List => value.is_array(),
            ParamType::Table => value.is_object(),
        }
    }
}

/// One parameter of a plugin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamSpec {
    /// Key in the parameter table.
    pub name: String,
    /// Its type.
    #[serde(rename = "type")]
    pub ty: ParamType,
    /// Default value; `None` means the parameter is required.
    pub default: Option<serde_json::Value>,
    /// One-line documentation (unit included).
    pub doc: String,
}

impl ParamSpec {
    /// A parameter with a default.
    pub fn new(name: &str, ty: ParamType, default: impl Into<serde_json::Value>, doc: &str) -> Self {
        Self { name: name.into(), ty, default: Some(default.into()), doc: doc.into() }
    }

    /// A required parameter (no default).
    pub fn required(name: &str, ty: ParamType, doc: &str) -> Self {
        Self { name: name.into(), ty, default: None, doc: doc.into() }
    }
}

/// What a plugin author writes about the plugin (see [`crate::PluginInfo::manifest`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Unique name by which experiment files and the CLI refer to the plugin (`"ideal-drift"`).
    pub name: String,
    /// The plugin's version (usually `env!("CARGO_PKG_VERSION")`).
    pub version: String,
    /// One-sentence description.
    pub description: String,
    /// Parameters, in the order they are documented.
    pub params: Vec<ParamSpec>,
}

impl Manifest {
    /// A manifest without parameters.
    pub fn new(name: &str, version: &str, description: &str) -> Self {
        Self { name: name.into(), version: version.into(), description: description.into(), params: Vec::new() }
    }

    /// Adds a parameter.
    pub fn param(mut self, spec: ParamSpec) -> Self {
        self.params.push(spec);
        self
    }

    /// The parameter table made of the declared defaults (required parameters left out).
    pub fn defaults(&self) -> serde_json::Map<String, serde_json::Value> {
        self.params.iter().filter_map(|p| Some((p.name.clone(), p.default.clone()?))).collect()
    }
}

/// The first thing each side says: versions and features (unknown features are tolerated).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Hello {
    /// ABI version spoken.
    pub abi_version: u32,
    /// Version of the SDK (plugin side) or of the host crate (host side).
    pub version: String,
    /// Optional features implemented.
    #[serde(default)]
    pub features: Vec<String>,
}

impl Hello {
    /// The hello of this SDK.
    pub fn sdk() -> Self {
        Self {
            abi_version: ABI_VERSION,
            version: env!("CARGO_PKG_VERSION").into(),
            features: SDK_FEATURES.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// What `describe` returns: the plugin's hello, its kind and its manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PluginDescriptor {
    /// The plugin side of the handshake.
    pub hello: Hello,
    /// The kind the library exports (set by the export macro, not by the author).
    pub kind: PluginKind,
    /// The author's manifest.
    pub manifest: Manifest,
}

/// What `create` receives (JSON): the host's hello and the parameter table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CreateRequest {
    /// The host side of the handshake.
    pub host: Hello,
    /// The parameter table (a JSON object; the host converts the experiment file's TOML).
    pub params: serde_json::Value,
}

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
    // The key path names the parameter even when serde's own message does not ("invalid type").
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if path.is_empty() || path == "." {
            ModuleError::bad_parameters(format!("plugin `{plugin}`: bad parameters: {inner}"))
        } else {
            ModuleError::bad_parameters(format!("plugin `{plugin}`: parameter `{path}`: {inner}"))
        }
    })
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
