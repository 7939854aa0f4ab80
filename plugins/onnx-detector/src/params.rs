//! The parameter table of `onnx-detector`, parsed strictly and then checked.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::{bad_param, parse_params};

use crate::instances::InstanceSettings;

/// The plugin's name in manifests, experiment files and error messages.
pub const PLUGIN_NAME: &str = "onnx-detector";

/// The parameters, as written in the experiment file (the manifest's list is derived from
/// this struct; `Default` gives the defaults, its `model` is a placeholder: the key is required).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DetectorParams {
    /// Path of the ONNX model (the vlnbound-point-classifier contract, CONTRACT.md).
    pub model: String,
    /// The ONNX Runtime library (default: $ORT_DYLIB_PATH).
    #[serde(default)]
    pub ort_library: Option<String>,
    /// Intra-op threads of ONNX Runtime (the harness already runs one episode per core).
    #[serde(default = "default_threads")]
    pub threads: usize,
    /// Sample every `stride`-th pixel of each frame in both directions.
    #[serde(default = "default_stride")]
    pub stride: usize,
    /// Per-frame instances need at least this many sampled points.
    #[serde(default = "default_min_points")]
    pub min_points: usize,
    /// Per-frame instances need at least this mean score (ESAM: 0.21 on ScanNet, 0.3 on ScanNet200).
    #[serde(default = "default_score_threshold")]
    pub score_threshold: f32,
    /// Voxel size of the merge overlap test, metres.
    #[serde(default = "default_voxel_m")]
    pub voxel_m: f64,
    /// Instances of one class merge (across frames and time nodes) at this overlap or more.
    #[serde(default = "default_merge_threshold")]
    pub merge_threshold: f64,
    /// A viewpoint keeps instances seen in at least this many frames.
    #[serde(default = "default_min_frames")]
    pub min_frames: u32,
    /// At most this many instances per viewpoint, by score (ESAM keeps 100).
    #[serde(default = "default_top_k")]
    pub top_k: usize,
    /// Merge each viewpoint's instances into the episode's map, so an object keeps one id
    /// across time nodes and its box gathers every view.
    #[serde(default = "default_true")]
    pub merge_time_nodes: bool,
    /// A directory for per-viewpoint predictions shared by runs (none: memory only).
    #[serde(default)]
    pub cache_dir: Option<String>,
}

fn default_threads() -> usize {
    1
}
fn default_stride() -> usize {
    4
}
fn default_min_points() -> usize {
    6
}
fn default_score_threshold() -> f32 {
    0.3
}
fn default_voxel_m() -> f64 {
    0.05
}
fn default_merge_threshold() -> f64 {
    0.02
}
fn default_min_frames() -> u32 {
    3
}
fn default_top_k() -> usize {
    100
}
fn default_true() -> bool {
    true
}

impl Default for DetectorParams {
    fn default() -> Self {
        Self {
            model: String::new(),
            ort_library: None,
            threads: default_threads(),
            stride: default_stride(),
            min_points: default_min_points(),
            score_threshold: default_score_threshold(),
            voxel_m: default_voxel_m(),
            merge_threshold: default_merge_threshold(),
            min_frames: default_min_frames(),
            top_k: default_top_k(),
            merge_time_nodes: default_true(),
            cache_dir: None,
        }
    }
}

impl DetectorParams {
    /// Parses and checks a parameter table; errors name the plugin and the key.
    pub fn from_table(table: &serde_json::Value) -> Result<Self, ModuleError> {
        let p: DetectorParams = parse_params(PLUGIN_NAME, table)?;
        p.validate()?;
        Ok(p)
    }

    /// Semantic checks that serde cannot express.
    pub fn validate(&self) -> Result<(), ModuleError> {
        let bad = |key: &str, why: String| Err(bad_param(PLUGIN_NAME, key, why));
        if self.model.trim().is_empty() {
            return bad("model", "must name an ONNX file".into());
        }
        if !(1..=64).contains(&self.stride) {
            return bad("stride", format!("must be in 1..=64, got {}", self.stride));
        }
        if !(1..=64).contains(&self.threads) {
            return bad("threads", format!("must be in 1..=64, got {}", self.threads));
        }
        if !(0.0..=1.0).contains(&self.score_threshold) {
            return bad("score_threshold", format!("must be in [0, 1], got {}", self.score_threshold));
        }
        if !(self.voxel_m > 0.0 && self.voxel_m <= 1.0) {
            return bad("voxel_m", format!("must be in (0, 1] metres, got {}", self.voxel_m));
        }
        if !(self.merge_threshold > 0.0 && self.merge_threshold <= 1.0) {
            return bad("merge_threshold", format!("must be in (0, 1], got {}", self.merge_threshold));
        }
        if self.top_k == 0 {
            return bad("top_k", "must be at least 1".into());
        }
        Ok(())
    }

    /// The instance settings these parameters give.
    pub fn instance_settings(&self) -> InstanceSettings {
        InstanceSettings {
            stride: self.stride,
            min_points: self.min_points,
            score_threshold: self.score_threshold,
            voxel_m: self.voxel_m,
            merge_threshold: self.merge_threshold,
        }
    }

    /// The parameters that change a viewpoint's predictions, for cache keys.
    pub fn prediction_key(&self) -> String {
        format!(
            "stride={} min_points={} score={} voxel={} merge={} min_frames={} top_k={}",
            self.stride,
            self.min_points,
            self.score_threshold,
            self.voxel_m,
            self.merge_threshold,
            self.min_frames,
            self.top_k
        )
    }
}
