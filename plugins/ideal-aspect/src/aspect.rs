//! The `ideal-aspect` perception module: every input box with distorted proportions.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vlnbound_plugin_sdk::core::hash::stable_hash;
use vlnbound_plugin_sdk::core::{
    Detection, EpisodeContext, ModuleError, Observation, OrientedBox, Perception, PerceptionInput,
};
use vlnbound_plugin_sdk::{Manifest, PluginInfo};

use crate::distort::{DistortedBox, axis_index, distort_box};
use crate::params::AspectParams;

/// Ideal perception with aspect-ratio errors (what the paper names as the remaining gap of the
/// fast navigator: thickness and width estimated alike, or swapped).
///
/// Input: whatever objects arrive in [`PerceptionInput::ideal`] (in a chain, the boxes of the
/// stage before, e.g. drifted ones); output: one detection per object in the same order, in the
/// `matterport-raw` vocabulary, with the distorted box and `achieved_iou` against the input box.
#[derive(Debug, Clone)]
pub struct IdealAspect {
    params: AspectParams,
    /// The factor of the chosen axis, resolved once: it does not depend on the box.
    factor: f64,
    episode_seed: u64,
}

impl IdealAspect {
    /// A module with checked parameters.
    pub fn new(params: AspectParams) -> Result<Self, ModuleError> {
        let factor = params.factor()?;
        Ok(Self { params, factor, episode_seed: 0 })
    }

    /// The parameters.
    pub fn params(&self) -> &AspectParams {
        &self.params
    }

    /// The factor applied to the chosen axis (given, or solved from `target_iou`).
    pub fn factor(&self) -> f64 {
        self.factor
    }

    /// The distortion of one object of `scan`, as this module applies it. The `random` axis is
    /// drawn from a stable hash of (scan, object id, seed, episode seed), so an object keeps
    /// its axis at every viewpoint of an episode.
    pub fn distort_object(&self, scan: &str, object_id: &str, ideal: &OrientedBox) -> DistortedBox {
        let axis = axis_index(&ideal.size, self.params.axis, || {
            let key = stable_hash(&[
                b"ideal-aspect",
                scan.as_bytes(),
                object_id.as_bytes(),
                &self.params.seed.to_le_bytes(),
                &self.episode_seed.to_le_bytes(),
            ]);
            ChaCha8Rng::seed_from_u64(key).random_range(0..3)
        });
        distort_box(ideal, axis, self.factor)
    }
}

impl Perception for IdealAspect {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.episode_seed = ctx.seed;
        Ok(())
    }

    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let detections = input
            .ideal
            .iter()
            .map(|o| {
                let d = self.distort_object(&input.scan, &o.id, &o.bbox);
                Detection { bbox: d.bbox, achieved_iou: d.achieved_iou, ..Detection::ideal(o) }
            })
            .collect();
        Ok(Observation { vocabulary: "matterport-raw".into(), detections })
    }
}

impl PluginInfo for IdealAspect {
    fn manifest() -> Manifest {
        crate::params::manifest()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(AspectParams::from_table(params)?)
    }
}
