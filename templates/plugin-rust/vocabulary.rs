//! `{{name}}`: a vlnbound vocabulary plugin. It maps a detector's labels (and instruction
//! words, vocabulary `"instruction"`) onto the navigation vocabulary the planner matches. As
//! scaffolded it normalises labels (lower case, `_` as space) and drops those in `drop`;
//! replace `map` with your table.
#![deny(missing_docs)]

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::{ModuleError, VocabularyMapper};
use vlnbound_plugin_sdk::{Manifest, PluginInfo, export_vocabulary, parse_params};

/// The plugin's name in manifests, experiment files and errors.
pub const NAME: &str = "{{name}}";

/// Parameters (doc comments become the manifest's docs, `Default` its defaults).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Labels to drop (after normalising), e.g. `["wall", "floor"]`.
    pub drop: Vec<String>,
}

/// The module.
#[derive(Debug, Clone)]
pub struct Module {
    params: Params,
}

impl PluginInfo for Module {
    fn manifest() -> Manifest {
        Manifest::new(NAME, env!("CARGO_PKG_VERSION"), "Normalises labels, dropping some.").params_from::<Params>()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Ok(Self { params: parse_params(NAME, params)? })
    }
}

impl VocabularyMapper for Module {
    fn map(&self, _vocabulary: &str, label: &str) -> Option<String> {
        let key = label.trim().to_lowercase().replace('_', " ");
        (!key.is_empty() && !self.params.drop.contains(&key)).then_some(key)
    }
}

export_vocabulary!(Module);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_normalised_and_dropped_as_asked() {
        let m = Module::from_params(&serde_json::json!({"drop": ["wall"]})).unwrap();
        assert_eq!(m.map("matterport-raw", "Kitchen_Table"), Some("kitchen table".into()));
        assert_eq!(m.map("matterport-raw", "wall"), None);
    }
}
