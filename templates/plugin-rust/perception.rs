//! `{{name}}`: a vlnbound perception plugin. As scaffolded it keeps the first `keep` ideal
//! objects of each viewpoint (a toy detector that misses the rest); replace `observe` with
//! your detector. A detector reads `input.frames` (declare it with `.inputs(Inputs::FRAMES)` on
//! the manifest) and reports `Detection`s in its own vocabulary.
#![deny(missing_docs)]

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::{Detection, EpisodeContext, ModuleError, Observation, Perception, PerceptionInput};
use vlnbound_plugin_sdk::{Manifest, PluginInfo, bad_param, export_perception, parse_params};

/// The plugin's name in manifests, experiment files and errors.
pub const NAME: &str = "{{name}}";

/// Parameters. The manifest's parameter list is derived from this struct: doc comments are
/// its docs, `Default` its defaults; unknown keys are refused, naming the key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// How many ideal objects to keep per viewpoint (at least 1).
    pub keep: usize,
}

impl Default for Params {
    fn default() -> Self {
        Self { keep: 5 }
    }
}

/// The module.
#[derive(Debug, Clone)]
pub struct Module {
    params: Params,
}

impl Module {
    /// A module with checked parameters.
    pub fn new(params: Params) -> Result<Self, ModuleError> {
        if params.keep == 0 {
            return Err(bad_param(NAME, "keep", "must be at least 1"));
        }
        Ok(Self { params })
    }
}

impl PluginInfo for Module {
    fn manifest() -> Manifest {
        Manifest::new(NAME, env!("CARGO_PKG_VERSION"), "Keeps the first `keep` ideal objects of each viewpoint.")
            .params_from::<Params>()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(parse_params(NAME, params)?)
    }
}

impl Perception for Module {
    fn reset(&mut self, _ctx: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(())
    }

    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let detections = input.ideal.iter().take(self.params.keep).map(Detection::ideal).collect();
        Ok(Observation { vocabulary: "matterport-raw".into(), detections })
    }
}

export_perception!(Module);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_parameters_are_refused_naming_the_key() {
        let e = Module::from_params(&serde_json::json!({"keep": 0})).unwrap_err();
        assert!(e.message.contains("`keep`"), "{}", e.message);
        let e = Module::from_params(&serde_json::json!({"kepe": 3})).unwrap_err();
        assert!(e.message.contains("kepe"), "{}", e.message);
    }

    #[test]
    fn the_manifest_lists_the_parameters() {
        let m = Module::manifest();
        assert_eq!(m.name, NAME);
        assert!(m.params.iter().any(|p| p.name == "keep"));
    }
}
