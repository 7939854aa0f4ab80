//! `{{name}}`: a vlnbound planner plugin. As scaffolded it walks towards the neighbour in whose
//! direction the most objects are observed, not going back, for `moves` moves, then stops;
//! replace `plan` with your planner (an LLM client, a learned policy, ...).
#![deny(missing_docs)]

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::modules::{PlanOutput, PlanUsage};
use vlnbound_plugin_sdk::core::{
    Decision, EpisodeContext, ModuleError, Planner, PlannerInput, Skill, Subgoal,
};
use vlnbound_plugin_sdk::{Manifest, PluginInfo, bad_param, export_planner, parse_params};

/// The plugin's name in manifests, experiment files and errors.
pub const NAME: &str = "{{name}}";

/// Parameters (doc comments become the manifest's docs, `Default` its defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Moves before stopping (at least 1).
    pub moves: u32,
}

impl Default for Params {
    fn default() -> Self {
        Self { moves: 5 }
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
        if params.moves == 0 {
            return Err(bad_param(NAME, "moves", "must be at least 1"));
        }
        Ok(Self { params })
    }

    /// The decision for `input`.
    pub fn decide(&self, input: &PlannerInput) -> Decision {
        if input.visited.len() as u32 > self.params.moves {
            return Decision::Stop;
        }
        // Unvisited first, then the most objects that way; ties by order, so runs repeat.
        let best = input
            .candidates
            .iter()
            .enumerate()
            .max_by_key(|(i, c)| (!input.visited.contains(&c.viewpoint), c.objects.len(), usize::MAX - i));
        match best {
            Some((_, c)) => Decision::Go(Subgoal {
                skill: Skill::MoveTo,
                target_label: None,
                target_viewpoint: Some(c.viewpoint.clone()),
                stop_after: false,
            }),
            None => Decision::Stop,
        }
    }
}

impl PluginInfo for Module {
    fn manifest() -> Manifest {
        Manifest::new(NAME, env!("CARGO_PKG_VERSION"), "Walks towards the most objects for `moves` moves.")
            .params_from::<Params>()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(parse_params(NAME, params)?)
    }
}

impl Planner for Module {
    fn reset(&mut self, _ctx: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(())
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        Ok(PlanOutput { decision: self.decide(input), usage: PlanUsage::default() })
    }
}

export_planner!(Module);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_parameters_are_refused_naming_the_key() {
        let e = Module::from_params(&serde_json::json!({"moves": 0})).unwrap_err();
        assert!(e.message.contains("`moves`"), "{}", e.message);
    }

    #[test]
    fn the_manifest_lists_the_parameters() {
        assert!(Module::manifest().params.iter().any(|p| p.name == "moves"));
    }
}
