//! `{{name}}`: a vlnbound navigator plugin. As scaffolded it executes a MoveTo subgoal in one
//! move when its viewpoint is navigable and leaves every other subgoal to the planner; replace
//! `step` with your navigator (box skills: Approach, Through).
#![deny(missing_docs)]

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::modules::{NavigatorInput, NavigatorOutput, PlanReason};
use vlnbound_plugin_sdk::core::{EpisodeContext, ModuleError, Navigator, Skill};
use vlnbound_plugin_sdk::{Manifest, PluginInfo, export_navigator, parse_params};

/// The plugin's name in manifests, experiment files and errors.
pub const NAME: &str = "{{name}}";

/// Parameters (doc comments become the manifest's docs, `Default` its defaults).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Stop the episode when a subgoal asks for it (`stop_after`) once it is reached.
    pub honour_stop_after: bool,
}

/// The module.
#[derive(Debug, Clone)]
pub struct Module {
    params: Params,
}

impl PluginInfo for Module {
    fn manifest() -> Manifest {
        Manifest::new(NAME, env!("CARGO_PKG_VERSION"), "Executes MoveTo subgoals; leaves the rest to the planner.")
            .params_from::<Params>()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Ok(Self { params: parse_params(NAME, params)? })
    }
}

impl Navigator for Module {
    fn reset(&mut self, _ctx: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(())
    }

    fn step(&mut self, input: &NavigatorInput) -> Result<NavigatorOutput, ModuleError> {
        let Some(goal) = &input.subgoal else {
            let reason = if input.t == 0 { PlanReason::Start } else { PlanReason::SubgoalDone };
            return Ok(NavigatorOutput::NeedPlan(reason));
        };
        let target = goal.target_viewpoint.as_deref();
        if goal.skill != Skill::MoveTo || !input.navigable.iter().any(|v| Some(v.viewpoint.as_str()) == target) {
            return Ok(NavigatorOutput::NeedPlan(PlanReason::Infeasible));
        }
        if target == Some(input.viewpoint.as_str()) {
            return Ok(if goal.stop_after && self.params.honour_stop_after {
                NavigatorOutput::Stop
            } else {
                NavigatorOutput::Arrived
            });
        }
        let to = target.unwrap_or_default().to_string();
        Ok(NavigatorOutput::Move { to, skill: Skill::MoveTo, target_point: None, subgoal_done: true })
    }
}

export_navigator!(Module);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_parameters_are_refused_naming_the_key() {
        let e = Module::from_params(&serde_json::json!({"honour": true})).unwrap_err();
        assert!(e.message.contains("honour"), "{}", e.message);
    }
}
