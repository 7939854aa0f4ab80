//! An example third-party perception plugin built against the SDK only: `nearest-k` keeps
//! the `k` ideal objects nearest to the camera within `max_distance_m`, optionally only those of
//! some mpcat40 categories, and reports them with a score that falls with distance.
//!
//! It is also what the plugin host's benchmark and conformance tests load.
#![deny(missing_docs)]

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::{Detection, EpisodeContext, ModuleError, Observation, Perception, PerceptionInput};
use vlnbound_plugin_sdk::{Manifest, PluginInfo, bad_param, export_perception, parse_params};

/// The plugin's name in manifests, experiment files and errors.
pub const NAME: &str = "nearest-k";

/// Parameters of `nearest-k`. The manifest's parameter list is derived from this struct: the
/// doc comments are the manifest's docs, `Default` its defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// How many objects to keep (at least 1).
    #[serde(default = "default_k")]
    pub k: usize,
    /// Drop objects farther than this from the camera, metres.
    #[serde(default = "default_max_distance_m")]
    pub max_distance_m: f64,
    /// Keep only these mpcat40 categories; empty keeps all.
    #[serde(default)]
    pub categories: Vec<String>,
}

fn default_k() -> usize {
    10
}

fn default_max_distance_m() -> f64 {
    3.0
}

impl Default for Params {
    fn default() -> Self {
        Self { k: default_k(), max_distance_m: default_max_distance_m(), categories: Vec::new() }
    }
}

impl Params {
    /// Semantic checks that serde cannot express.
    pub fn validate(&self) -> Result<(), ModuleError> {
        if self.k == 0 {
            return Err(bad_param(NAME, "k", "must be at least 1"));
        }
        if !(self.max_distance_m.is_finite() && self.max_distance_m > 0.0) {
            return Err(bad_param(
                NAME,
                "max_distance_m",
                format!("must be a positive number, got {}", self.max_distance_m),
            ));
        }
        Ok(())
    }
}

/// The `nearest-k` perception module.
#[derive(Debug, Clone)]
pub struct NearestK {
    params: Params,
    episode: Option<String>,
}

impl NearestK {
    /// A module with checked parameters.
    pub fn new(params: Params) -> Result<Self, ModuleError> {
        params.validate()?;
        Ok(Self { params, episode: None })
    }
}

impl PluginInfo for NearestK {
    fn manifest() -> Manifest {
        Manifest::new(
            NAME,
            env!("CARGO_PKG_VERSION"),
            "The k ideal objects nearest to the camera, optionally of some categories only.",
        )
        .params_from::<Params>()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(parse_params(NAME, params)?)
    }
}

impl Perception for NearestK {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.episode = Some(ctx.instr_id.clone());
        vlnbound_plugin_sdk::log::debug(&format!("reset for episode {}", ctx.instr_id));
        Ok(())
    }

    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        if self.episode.is_none() {
            return Err(ModuleError::failed(format!("plugin `{NAME}`: observe before reset")));
        }
        let keep_category =
            |c: &str| self.params.categories.is_empty() || self.params.categories.iter().any(|k| k == c);
        let mut near: Vec<(f64, usize)> = input
            .ideal
            .iter()
            .enumerate()
            .filter(|(_, o)| keep_category(&o.category))
            .map(|(i, o)| ((o.bbox.center - input.position_in_world).norm(), i))
            .filter(|(d, _)| *d <= self.params.max_distance_m)
            .collect();
        // Ties broken by table order, so the output is deterministic.
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let detections = near
            .into_iter()
            .take(self.params.k)
            .map(|(d, i)| Detection {
                score: (1.0 - d / self.params.max_distance_m).clamp(0.0, 1.0) as f32,
                ..Detection::ideal(&input.ideal[i])
            })
            .collect();
        Ok(Observation { vocabulary: "matterport-raw".into(), detections })
    }
}

export_perception!(NearestK);

#[cfg(test)]
mod tests;
