//! The `onnx-detector` perception module: frames -> points and features -> the model's class
//! per point -> per-frame instances -> merged across the turn -> merged across time nodes.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use vlnbound_plugin_sdk::core::{
    Detection, Frames, ModuleError, Observation, OrientedBox, Perception, PerceptionInput,
};
use vlnbound_plugin_sdk::{Inputs, Manifest, PluginInfo, bad_param};

use crate::cache::{DiskCache, fingerprint};
use crate::features::{FEATURE_COUNT, frame_points};
use crate::instances::{Instance, InstanceSettings, consolidate, frame_instances, merge_into};
use crate::model::{Model, OpenError, library_path};
use crate::params::{DetectorParams, PLUGIN_NAME};

/// Viewpoints kept in memory per instance (a few hundred KB each at most).
const MEMORY_ENTRIES: usize = 4096;

/// The detector: one model session, its caches, and the current episode's object map.
pub struct OnnxDetector {
    params: DetectorParams,
    settings: InstanceSettings,
    model: Model,
    key_prefix: String,
    memory: HashMap<u64, Arc<Vec<Instance>>>,
    disk: Option<DiskCache>,
    episode: Option<EpisodeMap>,
    /// The last turn's cache key by the turn's identity: a revisit hands the plugin the very
    /// same frames (the host's frame slots), so the key is not hashed again.
    last_key: Option<(Frames, String, String, u64)>,
}

/// The objects of the episode so far (ESAM's scene map, built online over time nodes).
struct EpisodeMap {
    scan: String,
    instances: Vec<Instance>,
}

/// The manifest.
pub fn manifest() -> Manifest {
    Manifest::new(
        PLUGIN_NAME,
        env!("CARGO_PKG_VERSION"),
        "An ESAM-shaped detector: a per-point ONNX classifier on sensor frames, per-frame instances, \
         online merging across frames and time nodes.",
    )
    .params_from::<DetectorParams>()
    .inputs(Inputs::Frames)
}

impl PluginInfo for OnnxDetector {
    fn manifest() -> Manifest {
        manifest()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        let params = DetectorParams::from_table(params)?;
        OnnxDetector::new(params)
    }
}

impl OnnxDetector {
    /// Opens the model (errors name the file and what breaks the contract) and the cache.
    pub fn new(params: DetectorParams) -> Result<Self, ModuleError> {
        let library = library_path(params.ort_library.as_deref().map(Path::new))
            .map_err(|e| bad_param(PLUGIN_NAME, "ort_library", e))?;
        let model = Model::open(Path::new(&params.model), &library, params.threads).map_err(|e| match e {
            OpenError::Library(e) => bad_param(PLUGIN_NAME, "ort_library", e),
            OpenError::Model(e) => bad_param(PLUGIN_NAME, "model", e),
        })?;
        let disk = match &params.cache_dir {
            Some(dir) => Some(DiskCache::open(PathBuf::from(dir)).map_err(|e| bad_param(PLUGIN_NAME, "cache_dir", e))?),
            None => None,
        };
        let key_prefix = format!("{} {}", model.sha256, params.prediction_key());
        Ok(Self {
            settings: params.instance_settings(),
            params,
            model,
            key_prefix,
            memory: HashMap::new(),
            disk,
            episode: None,
            last_key: None,
        })
    }

    /// Objects in the current episode's map (every instance merged over its time nodes).
    pub fn episode_objects(&self) -> usize {
        self.episode.as_ref().map_or(0, |e| e.instances.len())
    }

    /// The model's vocabulary and classes.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The instances of one viewpoint's turn, from the caches or computed.
    pub fn viewpoint_instances(&mut self, input: &PerceptionInput) -> Result<Arc<Vec<Instance>>, String> {
        let key = match &self.last_key {
            Some((frames, scan, vp, key))
                if frames.same_as(&input.frames) && *scan == input.scan && *vp == input.viewpoint =>
            {
                *key
            }
            _ => {
                let key = fingerprint(&self.key_prefix, &input.scan, &input.viewpoint, &input.frames);
                self.last_key = Some((input.frames.clone(), input.scan.clone(), input.viewpoint.clone(), key));
                key
            }
        };
        if let Some(hit) = self.memory.get(&key) {
            return Ok(hit.clone());
        }
        let cached = self.disk.as_ref().and_then(|d| d.get(key));
        let instances = match cached {
            Some(v) => Arc::new(v),
            None => {
                let v = self.predict(input)?;
                if let Some(d) = &self.disk {
                    // A cache that cannot be written costs speed, not results.
                    let _ = d.put(key, &v);
                }
                Arc::new(v)
            }
        };
        if self.memory.len() >= MEMORY_ENTRIES {
            self.memory.clear();
        }
        self.memory.insert(key, instances.clone());
        Ok(instances)
    }

    /// The instances of one viewpoint's turn, computed (no cache): features, the model,
    /// per-frame instances, the merge across frames. What a cold viewpoint costs.
    pub fn predict(&mut self, input: &PerceptionInput) -> Result<Vec<Instance>, String> {
        let mut frames = Vec::with_capacity(input.frames.len());
        let mut batch: Vec<f32> = Vec::new();
        for (i, f) in input.frames.iter().enumerate() {
            let points = frame_points(f, self.params.stride).map_err(|e| format!("frame {i}: {e}"))?;
            batch.extend_from_slice(&points.features);
            frames.push(points);
        }
        self.model.contract.standardise(&mut batch);
        let (labels, scores) = self.model.classify(batch)?;
        let mut map: Vec<Instance> = Vec::new();
        let mut offset = 0;
        for points in &frames {
            let n = points.len();
            let found = frame_instances(
                points,
                &labels[offset..offset + n],
                &scores[offset..offset + n],
                &self.model.contract.is_void,
                &self.settings,
            );
            offset += n;
            merge_into(&mut map, found, &self.settings);
        }
        debug_assert_eq!(offset * FEATURE_COUNT, frames.iter().map(|p| p.features.len()).sum::<usize>());
        consolidate(&mut map, &self.settings);
        map.retain(|m| m.merges >= self.params.min_frames);
        // Highest score first; ties by position, so the order never depends on hashing.
        map.sort_by(|a, b| {
            b.score.total_cmp(&a.score).then(a.min.partial_cmp(&b.min).unwrap_or(std::cmp::Ordering::Equal))
        });
        map.truncate(self.params.top_k);
        Ok(map)
    }

    /// A detection of `inst`, without `object_id` (which names ground-truth objects only).
    fn detection(&self, inst: &Instance) -> Detection {
        let (lo, hi) = (Point3::from(inst.min.map(f64::from)), Point3::from(inst.max.map(f64::from)));
        Detection {
            object_id: None,
            label: self.model.contract.classes[inst.class as usize].clone(),
            score: inst.score,
            bbox: OrientedBox::axis_aligned(nalgebra::center(&lo, &hi), Vector3::from(hi - lo)),
            achieved_iou: None,
        }
    }
}

impl Perception for OnnxDetector {
    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        if input.frames.is_empty() {
            return Err(ModuleError::incompatible(format!(
                "{PLUGIN_NAME} reads sensor frames, and {}/{} came without any (give the experiment a [sensor] table)",
                input.scan, input.viewpoint
            )));
        }
        let here = self
            .viewpoint_instances(input)
            .map_err(|e| ModuleError::failed(format!("{PLUGIN_NAME}: {}/{}: {e}", input.scan, input.viewpoint)))?;
        let vocabulary = self.model.contract.vocabulary.clone();
        if !self.params.merge_time_nodes {
            let detections = here.iter().map(|i| self.detection(i)).collect();
            return Ok(Observation { vocabulary, detections });
        }
        let fresh = input.t == 0 || self.episode.as_ref().is_none_or(|e| e.scan != input.scan);
        if fresh {
            self.episode = Some(EpisodeMap { scan: input.scan.clone(), instances: Vec::new() });
        }
        let mut episode = self.episode.take().unwrap_or(EpisodeMap { scan: input.scan.clone(), instances: Vec::new() });
        let slots = merge_into(&mut episode.instances, here.as_ref().clone(), &self.settings);
        let detections = slots.iter().map(|&s| self.detection(&episode.instances[s])).collect();
        self.episode = Some(episode);
        Ok(Observation { vocabulary, detections })
    }
}
