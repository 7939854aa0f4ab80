//! Phase two's output: a checked experiment with every sweep expanded.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use vlnbound_core::Split;

use super::Location;

/// A validated experiment: what `vlnbound run` executes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Experiment {
    /// The file it came from.
    pub source: PathBuf,
    /// Experiment name.
    pub name: String,
    /// Description from the file.
    pub description: String,
    /// Output directory.
    pub output_dir: PathBuf,
    /// Seeds; every arm runs once per seed.
    pub seeds: Vec<u64>,
    /// Step budget per episode.
    pub max_steps: u32,
    /// Weight of S_obj in S_match.
    pub lambda: f64,
    /// Extra plugin directories.
    pub plugin_dirs: Vec<PathBuf>,
    /// Per plugin call timeout (`None`: no timeout).
    #[serde(with = "opt_secs")]
    pub call_timeout: Option<Duration>,
    /// The circuit breaker: an arm stops after this many failed episode runs in a row (0:
    /// never).
    #[serde(default)]
    pub max_consecutive_failures: u32,
    /// Worker threads (0: all cores).
    pub workers: usize,
    /// Concurrent LLM requests at most.
    pub max_concurrent_llm: usize,
    /// Whether per-step records are written.
    pub record_steps: bool,
    /// Whether bound arms are audited too (real arms always are).
    pub audit_perception: bool,
    /// The episodes.
    pub dataset: DatasetSpec,
    /// Default planner.
    pub planner: ModuleSpec,
    /// Navigator.
    pub navigator: ModuleSpec,
    /// Vocabulary mapper.
    pub vocabulary: ModuleSpec,
    /// Expanded arms, in file order, sweeps in order of their values.
    pub arms: Vec<ArmSpec>,
    /// Bucket edges of S_match.
    pub smatch_buckets: Vec<f64>,
    /// The paired tests' settings (`[analysis]`).
    #[serde(default)]
    pub paired: PairedSettings,
    /// The `[sensor]` table as written (`None`: defaults, used only if an arm needs frames).
    /// Left out of run manifests when absent, so those of sensor-free runs read as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<super::SensorSpec>,
    /// With `ideal = "sensor"`: the instance pixels an object needs over a viewpoint's turn to
    /// be in its ideal observation. `None`: the object table's visible sets (the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_visible_min_pixels: Option<u64>,
}

/// Which episodes to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DatasetSpec {
    /// A real R2R split.
    R2r {
        /// Split.
        split: Split,
        /// Data directory (`None`: `$VLNBOUND_DATA`).
        data: Option<PathBuf>,
        /// Scan filter (empty: all).
        scans: Vec<String>,
        /// Instruction-id filter (empty: all).
        episodes: Vec<String>,
        /// Seeded sample size.
        sample: Option<usize>,
        /// Sample seed.
        sample_seed: u64,
    },
    /// The synthetic world.
    Synthetic {
        /// World seed (the first of `world_seeds` when those are given).
        seed: u64,
        /// Replicate worlds (empty: the one world of `seed`): every arm runs on the episodes of
        /// each, in this order; instruction ids are prefixed `w<seed>-` so they stay distinct.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        world_seeds: Vec<u64>,
        /// Houses.
        houses: usize,
        /// Split.
        split: Split,
        /// Instruction-id filter (empty: all).
        episodes: Vec<String>,
        /// Seeded sample size.
        sample: Option<usize>,
        /// Sample seed.
        sample_seed: u64,
    },
}

impl DatasetSpec {
    /// The synthetic world seeds the dataset runs on (one for `seed`, the list for
    /// `world_seeds`); empty for R2R.
    pub fn worlds(&self) -> Vec<u64> {
        match self {
            DatasetSpec::R2r { .. } => Vec::new(),
            DatasetSpec::Synthetic { world_seeds, .. } if !world_seeds.is_empty() => world_seeds.clone(),
            DatasetSpec::Synthetic { seed, .. } => vec![*seed],
        }
    }
}

/// Settings of the paired tests behind the report's verdicts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairedSettings {
    /// Significance level (two-sided).
    pub alpha: f64,
    /// Equivalence tolerance of the saturation verdict, as a rate (0.03 = 3 SR points).
    pub tolerance: f64,
}

impl Default for PairedSettings {
    fn default() -> Self {
        Self { alpha: 0.05, tolerance: 0.03 }
    }
}

/// Where a module comes from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModuleSource {
    /// Compiled into vlnbound.
    Builtin(String),
    /// A plugin, by manifest name or path.
    Plugin(String),
    /// A command plugin: its command line (relative to the experiment file's directory).
    Command(Vec<String>),
}

/// Where a plugin module's instances run, and their memory limit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Placement {
    /// In the host process or a child process.
    #[serde(default)]
    pub isolation: vlnbound_plugin_host::Isolation,
    /// Address-space limit of the process, MiB.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub memory_limit_mb: Option<u64>,
}

/// A module and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModuleSpec {
    /// Where it comes from.
    pub source: ModuleSource,
    /// Parameters as JSON (converted from the TOML table).
    pub params: serde_json::Value,
    /// Key path of its table in the file, for errors.
    pub key_path: String,
    /// Position of its parameters in the file, for errors.
    pub location: Option<Location>,
    /// Where a plugin's instances run.
    #[serde(default)]
    pub placement: Placement,
}

/// Whether an arm is simulated perception (a bound), a real detector, or the language-only
/// floor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Simulated perception: drawn as bound curves.
    Bound,
    /// Real perception: drawn as points.
    Real,
    /// What a planner achieves from the instruction alone (no perception it relies on): drawn
    /// as a dashed horizontal line under the bounds, compared with them by paired tests.
    Floor,
}

/// One perception stage of an expanded arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageSpec {
    /// Plugin name or path; for a command, its command line (the name the arm shows).
    pub plugin: String,
    /// A command plugin's command line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<Vec<String>>,
    /// Where its instances run.
    #[serde(default)]
    pub placement: Placement,
    /// Parameters, sweep values included.
    pub params: serde_json::Value,
    /// Key path of the stage, for errors.
    pub key_path: String,
    /// Position of the stage's parameters.
    pub location: Option<Location>,
}

/// An arm as it runs: one point of its sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmSpec {
    /// Unique name, sweep values included (`masking[retention=0.2]`).
    pub name: String,
    /// The arm's name in the file.
    pub base: String,
    /// Bound or real.
    pub role: Role,
    /// Perception stages in order.
    pub stages: Vec<StageSpec>,
    /// The swept values of this point, by parameter name (`retention`, `target_iou`).
    pub swept: BTreeMap<String, serde_json::Value>,
    /// Proxies of a real arm that override its audited placement (`retention`, `target_iou`).
    pub measured: BTreeMap<String, f64>,
    /// The model card's offline proxies of a real arm (`retention` = AP@25, `target_iou` =
    /// instance box IoU), drawn as secondary markers.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub card: BTreeMap<String, f64>,
    /// Planner override.
    pub planner: Option<ModuleSpec>,
    /// Vocabulary override for the arm's detections (sweep values included).
    #[serde(default)]
    pub vocabulary: Option<ModuleSpec>,
}

impl ArmSpec {
    /// The value of control variable `key` (`retention` or `target_iou`) for this arm: the
    /// measured proxy for real arms, else the swept (stage, planner or vocabulary) or fixed
    /// parameter of any stage.
    pub fn control(&self, key: &str) -> Option<f64> {
        if let Some(v) = self.measured.get(key) {
            return Some(*v);
        }
        if let Some(v) = self.swept.get(key).and_then(serde_json::Value::as_f64) {
            return Some(v);
        }
        self.stages.iter().find_map(|s| s.params.get(key).and_then(serde_json::Value::as_f64))
    }
}

mod opt_secs {
    use std::time::Duration;

    use serde::{Deserialize, Deserializer, Serializer};

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Duration>, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.map(Duration::from_secs_f64))
    }

    pub fn serialize<S: Serializer>(d: &Option<Duration>, s: S) -> Result<S::Ok, S::Error> {
        match d {
            Some(d) => s.serialize_some(&d.as_secs_f64()),
            None => s.serialize_none(),
        }
    }
}
