//! The `ideal-false-positives` perception module: the input detections plus invented ones.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vlnbound_plugin_sdk::core::hash::stable_hash;
use vlnbound_plugin_sdk::core::{Detection, EpisodeContext, ModuleError, Observation, Perception, PerceptionInput};
use vlnbound_plugin_sdk::{Manifest, PluginInfo};

use crate::draw::{Labels, ViewpointLabels, count};
use crate::params::{FalsePositiveParams, LabelSource, Rate};
use crate::place::{Ground, Obstacles, base_size, jittered, place, spot};
use crate::tables::{ConfusionTable, SizeTable};

/// Ideal perception with false positives (what the paper names as the slow planner's remaining
/// gap: invented objects mislead the LLM where missing ones barely do).
///
/// Input: whatever objects arrive in [`PerceptionInput::ideal`] (in a chain, the objects kept by
/// `ideal-masking` with the boxes of `ideal-drift` or `ideal-aspect`). Output: one detection per
/// input object, in order, with its input box, then the false positives of the viewpoint: no
/// `object_id`, `achieved_iou = None`, score `score`, in the `matterport-raw` vocabulary.
#[derive(Debug, Clone)]
pub struct IdealFalsePositives {
    params: FalsePositiveParams,
    rate: Rate,
    labels: Labels,
    sizes: Option<SizeTable>,
    episode_seed: u64,
}

impl IdealFalsePositives {
    /// A module with checked parameters; reads the table files the parameters name (relative
    /// paths from the working directory). A file's error names the parameter.
    pub fn new(params: FalsePositiveParams) -> Result<Self, ModuleError> {
        params.validate()?;
        let confusion = match &params.confusion_table {
            Some(p) => Some(ConfusionTable::load(Path::new(p)).map_err(|e| e.for_param("confusion_table"))?),
            None => None,
        };
        let sizes = match &params.size_table {
            Some(p) => Some(SizeTable::load(Path::new(p)).map_err(|e| e.for_param("size_table"))?),
            None => None,
        };
        Self::with_tables(params, confusion, sizes)
    }

    /// A module with tables already parsed (in place of the files the parameters name; the
    /// table parameters must still say which tables are used).
    pub fn with_tables(
        params: FalsePositiveParams,
        confusion: Option<ConfusionTable>,
        sizes: Option<SizeTable>,
    ) -> Result<Self, ModuleError> {
        params.validate()?;
        let rate = params.rate()?;
        let missing = |key: &str| vlnbound_plugin_sdk::bad_param(crate::PLUGIN_NAME, key, "table not given");
        let labels = match params.labels {
            LabelSource::Scene => Labels::Scene,
            LabelSource::Uniform => Labels::Uniform(params.vocabulary.clone()),
            LabelSource::Confusion => Labels::Confusion(confusion.ok_or_else(|| missing("confusion_table"))?),
        };
        if params.size_table.is_some() && sizes.is_none() {
            return Err(missing("size_table"));
        }
        Ok(Self { params, rate, labels, sizes, episode_seed: 0 })
    }

    /// The parameters.
    pub fn params(&self) -> &FalsePositiveParams {
        &self.params
    }

    /// The RNG seed of one viewpoint: a stable hash of the scan, the viewpoint, the plugin's
    /// seed and the episode's seed, so a revisit invents the same objects.
    pub fn viewpoint_key(&self, scan: &str, viewpoint: &str) -> u64 {
        stable_hash(&[
            b"ideal-false-positives",
            scan.as_bytes(),
            viewpoint.as_bytes(),
            &self.params.seed.to_le_bytes(),
            &self.episode_seed.to_le_bytes(),
        ])
    }

    /// The false positives of `input`, in the order drawn.
    pub fn false_positives(&self, input: &PerceptionInput) -> Vec<Detection> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.viewpoint_key(&input.scan, &input.viewpoint));
        let n = count(&mut rng, self.rate, input.ideal.len());
        let labels = ViewpointLabels::new(&self.labels, &input.ideal);
        let true_boxes = Obstacles::new(input.ideal.iter().map(|o| o.bbox));
        let mut invented = Obstacles::default();
        let ground = Ground {
            camera_in_world: input.position_in_world,
            floor_z_m: input.position_in_world.z - self.params.camera_height_m,
            floor_distance_m: self.params.floor_distance_m,
        };
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let Some(draw) = labels.draw(&mut rng) else { break };
            let size = base_size(&mut rng, self.params.sizes, self.sizes.as_ref(), draw.label, &input.ideal);
            let size = jittered(&mut rng, size, self.params.size_jitter);
            let anchor = draw.anchor.map(|i| &true_boxes.boxes()[i]);
            let at = spot(&mut rng, self.params.support, anchor, true_boxes.boxes());
            let bbox = place(&mut rng, at, &size, &ground, &true_boxes, &invented);
            invented.push(bbox);
            out.push(Detection {
                object_id: None,
                label: draw.label.to_string(),
                score: self.params.score as f32,
                bbox,
                achieved_iou: None,
            });
        }
        out
    }
}

impl Perception for IdealFalsePositives {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.episode_seed = ctx.seed;
        Ok(())
    }

    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let mut detections: Vec<Detection> = input.ideal.iter().map(Detection::ideal).collect();
        detections.extend(self.false_positives(input));
        Ok(Observation { vocabulary: "matterport-raw".into(), detections })
    }
}

impl PluginInfo for IdealFalsePositives {
    fn manifest() -> Manifest {
        crate::params::manifest()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(FalsePositiveParams::from_table(params)?)
    }
}
